"""The whole-climb figure of docs/guide/app.md: each piece's m–η ridge over the mass at lift-off,
where they cross, and the whole climb's posterior, on two simulated climbs and a recorded one.

    python -m scripts.plot_climb_ridges [--out docs/climb_ridges.png]

Each line is one 120-s piece's most likely η at each take-off mass (its EKF flying at that mass
less the fuel burnt before it), coloured by the piece's altitude; the black bar is the whole
climb's posterior mean ±2σ of the mass at its mean η; the star, the truth (the simulated η, or
the recorded mass at the posterior's η). About 3 min. Needs matplotlib.
"""

from __future__ import annotations

import argparse

import numpy as np

from core import load_flight
from core.mass import ClimbPosterior, climb_posterior
from scripts.evaluate_mass import (
    REAL_FLIGHTS,
    SIM_CASES,
    SIM_PIECE_THRUST_ERROR,
    SIM_THRUST_ERROR,
    simulate_case,
)

SIMULATED = ("C550 220 kt CAS climb, 15 min, ISA, NAC", "B737 290 kt CAS climb, 15 min, ISA, NAC")
RECORDED = "A320 QAR (openap)"


def panels() -> list[tuple[str, ClimbPosterior, float | None]]:
    """(title, posterior, true η or None) of each panel."""
    out = []
    for name in SIMULATED:
        case = next(c for c in SIM_CASES if c.name == name)
        post = climb_posterior(simulate_case(case), thrust_error=SIM_THRUST_ERROR,
                               piece_thrust_error=SIM_PIECE_THRUST_ERROR)
        out.append((f"{name} (simulated)", post, case.eta))
    post = climb_posterior(load_flight(REAL_FLIGHTS[RECORDED]))
    out.append((f"{RECORDED}, recorded (σ_piece from its evidence)", post, None))
    return out


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs/climb_ridges.png")
    a = p.parse_args()
    data = panels()
    fig, axes = plt.subplots(1, len(data), figsize=(5.2 * len(data), 4.6))
    for ax, (title, post, eta_true) in zip(axes, data, strict=True):
        alts = np.array(post.piece_altitude_ft)
        cmap = plt.get_cmap("viridis")
        span = max(float(np.ptp(alts)), 1.0)
        for piece, alt in zip(post.piece_posteriors, alts, strict=True):
            m, e = piece.ridge(share=0.0)
            ax.plot(m / 1000.0, e, color=cmap((alt - alts.min()) / span), lw=1.2)
        lo, hi = post.mass_kg - 2 * post.mass_std_kg, post.mass_kg + 2 * post.mass_std_kg
        ax.plot([lo / 1000.0, hi / 1000.0], [post.eta, post.eta], color="black", lw=3,
                label=f"whole climb: {post.mass_kg:,.0f} ± {2 * post.mass_std_kg:,.0f} kg (2σ)")
        if post.truth_mass_kg is not None:
            ax.plot(post.truth_mass_kg / 1000.0, post.eta if eta_true is None else eta_true,
                    marker="*", color="crimson", ms=14, ls="none",
                    label=f"truth {post.truth_mass_kg:,.0f} kg")
        ax.set_ylim(post.eta - 0.12, post.eta + 0.12)
        ax.set_xlabel("mass at lift-off (t)")
        ax.set_ylabel("η (effective thrust setting)")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8, loc="lower right")
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(alts.min(), alts.max()))
        fig.colorbar(sm, ax=ax, label="piece altitude (ft)")
    fig.suptitle("Each 120-s piece's m–η ridge: where they cross is the mass the climb says")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()

"""The consistency figure of docs/models/wind.md: NIS over time for the default and the tuned wind
settings, and the likelihood surface over R_alt and Q.

    python -m scripts.plot_wind_consistency [--flight F] [--out docs/wind_consistency.png]

Needs matplotlib (``pip install -e '.[docs]'``).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from threadpoolctl import threadpool_limits

from core import load_flight
from core.wind import TuneData, WindSettings, estimate_wind, likelihood_surface, tune_wind

SCHIPHOL = "sample_flights/schiphol_20170111_1200-1300UTC.csv.gz"


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--flight", default=SCHIPHOL)
    p.add_argument("--out", default="docs/wind_consistency.png")
    a = p.parse_args()
    with threadpool_limits(1):
        flight = load_flight(a.flight)
        default = WindSettings()
        data = TuneData.from_flight(flight, default)
        tuned = tune_wind(data, default)
        bias_start = replace(default, bias_var=4.0, r_alt=1.0)
        bias = tune_wind(TuneData.from_flight(flight, bias_start), bias_start)
        runs = [("defaults (R_alt 25, Q 0.001)", default),
                ("tuned, paper's model", tuned.settings),
                ("tuned, per-aircraft bias", bias.settings)]
        surf = likelihood_surface(data, tuned.settings, x_values=np.logspace(-1.3, 2.0, 12),
                                  y_values=np.logspace(-4.0, 0.0, 12))
        fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), constrained_layout=True)
        for ax, (label, s) in zip(axes.flat[:3], runs, strict=True):
            inn = estimate_wind(flight, s).runs["speed"].innovations()
            c = inn.summary()
            minutes = (inn.t - inn.t[0]) / 60.0
            ax.fill_between(minutes, inn.lower / inn.m, inn.upper / inn.m, step="mid",
                            color="tab:green", alpha=0.15, lw=0,
                            label="95 % χ² band (÷ m)")
            ax.semilogy(minutes, np.maximum(inn.nis / inn.m, 1e-4), ".", ms=2, color="tab:blue",
                        label="NIS / m, each second")
            run_mean, _ = inn.running(300.0)
            ax.semilogy(minutes, run_mean, color="black", lw=1.2, label="5-min mean")
            ax.axhline(1.0, color="gray", lw=0.8, ls="--")
            ax.set_ylim(1e-4, 1e3)
            ax.set_title(f"speed filter, {label}\nNIS/m {c.nis_mean:.2f}, "
                         f"{100 * c.nis_inside_95:.0f} % inside, log-lik {c.log_likelihood:.0f}",
                         fontsize=10)
            ax.set_xlabel("minutes")
        axes.flat[0].legend(loc="upper right", fontsize=8)
        ax = axes.flat[3]
        ll = surf.log_lik - np.nanmax(surf.log_lik)
        im = ax.pcolormesh(surf.x, surf.y, np.maximum(ll, -20000), shading="nearest",
                           cmap="viridis")
        ax.contour(surf.x, surf.y, ll, levels=[-1000, -100, -10], colors="white",
                   linewidths=0.7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.plot(*surf.best, "r*", ms=10, label="best on grid")
        ax.plot(default.r_alt, default.q, "wo", ms=6, label="defaults")
        ax.set_xlabel("R_alt (m/s)²")
        ax.set_ylabel("Q (m/s)²/s")
        ax.set_title("log-likelihood − max (paper's model; α, direction scale as tuned)",
                     fontsize=10)
        ax.legend(fontsize=8, loc="lower left")
        fig.colorbar(im, ax=ax)
        fig.suptitle(f"{flight.path.name}: innovation consistency of the wind filter")
        fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()

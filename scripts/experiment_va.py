"""Sun et al. experiment V.A in full: simulated B737-700, 60,000 kg, η 0.96, Σn2 noise.

Runs the filter at 1M particles (``--particles``) for several filter seeds and all four
assumed noise models, prints a table of final mass and η (mean ± std of the particles) and
the spread of the runs.

    .venv/bin/python scripts/experiment_va.py [--particles 1000000] [--seeds 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from core import load_flight
from core.mass import estimate_mass, simulate_climb


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=1_000_000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--sim-seed", type=int, default=0)
    args = ap.parse_args()
    path = Path(tempfile.mkdtemp()) / "va.csv"
    simulate_climb("B737", 60000.0, 0.96, noise="n2", seed=args.sim_seed).to_csv(path,
                                                                                  index=False)
    flight = load_flight(path)
    print(f"V.A: B737-700, 60,000 kg, η 0.96, true noise Σn2, {args.particles} particles")
    print(f"{'assumed':>7} {'seed':>4} {'mass kg':>9} {'± kg':>6} {'err %':>6} {'eta':>6} "
          f"{'± eta':>6} {'conv s':>6} {'s/run':>6}")
    for noise in ("n1", "n2", "n3", "n4"):
        masses, etas, stds = [], [], []
        for seed in range(args.seeds):
            t = time.perf_counter()
            e = estimate_mass(flight, particles=args.particles, noise_model=noise, seed=seed)
            dt = time.perf_counter() - t
            conv = "-" if e.converged_after_s is None else f"{e.converged_after_s:.0f}"
            print(f"{noise:>7} {seed:>4} {e.mass_kg:>9.0f} {e.mass_std_kg:>6.0f} "
                  f"{100 * (e.mass_kg / 60000 - 1):>+6.1f} {e.eta:>6.3f} {e.eta_std:>6.3f} "
                  f"{conv:>6} {dt:>6.1f}", flush=True)
            masses.append(e.mass_kg)
            etas.append(e.eta)
            stds.append(e.mass_std_kg)
        m = np.array(masses)
        print(f"{noise:>7}  all {m.mean():>9.0f} runs' std {m.std(ddof=1):.0f} kg, mean particle "
              f"std {np.mean(stds):.0f} kg, mean |err| {np.mean(np.abs(m / 60000 - 1)) * 100:.1f} %"
              f", η {np.mean(etas):.3f}")


if __name__ == "__main__":
    main()

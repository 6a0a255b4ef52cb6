"""Does ``--noise-model evidence`` find the noise of a flight? Prints the table of
docs/models/mass.md.

Simulated climbs (``core.mass.simulate``) with each of n1–n4 as the true noise, NACp/NACv
columns removed (so ``auto`` would say n3), several seeds with different mass, thrust setting
and a wind that grows (1.2 m/s per 1000 ft) and turns (up to ``--turn``, 5° per 1000 ft)
with altitude; then the bundled real climbs. For each: the model of
highest log evidence, the log evidence of the four, and the share of observations inside the
predictive 95 % interval of the chosen model.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python -m scripts.evaluate_evidence [--particles N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from core import load_flight
from core.mass import NOISE_MODELS, SegmentWindow, estimate_mass, simulate_climb

ROOT = Path(__file__).resolve().parents[1]
REAL = [("climb_BAW3AK_LFBO.csv", "A320"), ("climb_AFR34ZG_LFPG.csv", "A320"),
        ("climb_fuelflow_a320.csv", "A320")]


def _row(label: str, est) -> str:
    ev = est.evidence
    cells = " | ".join(f"{ev[n]['log_evidence']:,.0f}" for n in NOISE_MODELS)
    cov = est.predictive_inside_95
    return (f"| {label} | **{est.noise_model}** | {cells} | "
            f"{'–' if cov is None else f'{100 * cov:.0f} %'} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=5000)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=int, default=80, help="seconds of simulated climb")
    ap.add_argument("--turn", type=float, default=5.0,
                    help="largest turn of the simulated wind, degrees per 1000 ft")
    args = ap.parse_args()
    clock = time.perf_counter()
    header = ("| flight | chosen | " + " | ".join(f"log ev. {n}" for n in NOISE_MODELS)
              + " | inside 95 % |\n|---|---|" + "---|" * len(NOISE_MODELS) + "---|")
    print(header)
    right = total = 0
    with tempfile.TemporaryDirectory() as tmp:
        for true in NOISE_MODELS:
            for seed in range(args.seeds):
                rng = np.random.default_rng(100 + seed)
                mass = float(rng.uniform(45_000, 68_000))
                eta = float(rng.uniform(1.0 - 0.2 * (70_000 - mass) / 32_400 + 0.01, 1.0))
                top = np.radians(args.turn) / 304.8  # rad per m of climb
                turn = float(rng.uniform(-top, top))

                def wind(_t: float, z: float, turn: float = turn) -> tuple[float, float]:
                    speed = 5.0 + 0.004 * z
                    return speed * np.sin(1.0 + turn * z), speed * np.cos(1.0 + turn * z)

                frame = simulate_climb("B737", mass, eta, noise=true, seed=seed,
                                       duration_s=args.duration, wind=wind)
                path = Path(tmp) / f"{true}_{seed}.csv"
                frame.drop(columns=["nacp", "nacv"]).to_csv(path, index=False)
                est = estimate_mass(load_flight(path), target="5ab737",
                                    segment=SegmentWindow(0, args.duration,
                                                          relative=True), particles=args.particles,
                                    noise_model="evidence", seed=seed)
                right += est.noise_model == true
                total += 1
                print(_row(f"simulated, true {true}, seed {seed}", est), flush=True)
    for name, typecode in REAL:
        est = estimate_mass(load_flight(ROOT / "sample_flights" / name), aircraft=typecode,
                            particles=args.particles, noise_model="evidence", seed=0)
        print(_row(f"{name} (as {typecode})", est), flush=True)
    print(f"\nsimulated: the true model chosen in {right} of {total}; {args.particles} "
          f"particles; {time.perf_counter() - clock:.0f} s")


if __name__ == "__main__":
    main()

"""Build ``sample_flights/sample.csv`` (the app's default flight) and its wind truth.

The simulated terminal-area hour of :mod:`core.scenario_tma` (no third-party data): arrivals and
departures on runway 27 of a Schiphol-like airport with AMDAR-style winds, the target being the
paper's B737-700 (``48a737``, ``SIM737``) at 60,000 kg and η = 0.96 with Σn2 noise. Writes
``sample_flights/sample.csv`` and ``sample_flights/sample_wind_truth.csv``; the same seed gives
identical files. Usage: ``python -m scripts.build_sample_tma [--seed 0] [--out-dir DIR]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from core import write_tma

ROOT = Path(__file__).resolve().parents[1]
OUT_DIR = ROOT / "sample_flights"


def build(out_dir: Path = OUT_DIR, seed: int = 0) -> tuple[Path, Path]:
    """Write both files into ``out_dir``; returns their paths."""
    out, truth_out = out_dir / "sample.csv", out_dir / "sample_wind_truth.csv"
    frame, truth = write_tma(out, truth_out, seed=seed)
    print(f"{out}: {len(frame)} reports of {frame['icao24'].nunique()} aircraft, "
          f"{out.stat().st_size / 1e6:.2f} MB; {truth_out}: {len(truth)} truth rows")
    return out, truth_out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out-dir", type=Path, default=OUT_DIR)
    a = p.parse_args()
    build(a.out_dir, a.seed)


if __name__ == "__main__":
    main()

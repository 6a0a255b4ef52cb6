"""Is a cloud too small for its segment named? The depletion rule (``core.mass.collapse``:
Σ 1/ESS over the steps above ``DEPLETION``) against the truth, over particle counts and seeds.

Two sets of flights, each estimated with the command's defaults but for the particle count
(1,000–100,000) and the seed (0–5):

- **chosen on** (the threshold was read off these): the bundled sample's take-off, the two
  recorded A320 take-offs, and three climbs flown with openap's physics and first seen in the
  air (C550, B737, A320: the automatic segment is the longest, 119 s);
- **held out** (run once the threshold was fixed): three other types first seen in the air
  (A319, B738, E190) and three simulated take-offs (A321, B737, C550), masses drawn (seeded).

Printed per set and particle count: runs, how many the rule calls collapsed, and how often
±2σ covers the truth among those it names and among the rest (|error| > 4σ counted too).

    .venv/bin/python -m scripts.evaluate_collapse [--seeds 6] [--particles 1000,3000,...]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from core import Flight, load_flight
from core.mass import (
    DEPLETION,
    MassSettings,
    performance,
    prepare_mass_run,
    run_prepared,
    simulate_climb,
)

SAMPLES = Path(__file__).resolve().parents[1] / "sample_flights"
PARTICLES = (1000, 3000, 10_000, 30_000, 100_000)


def chosen_on(folder: Path) -> dict[str, Flight]:
    """The flights the threshold was chosen on."""
    flights = {name: load_flight(SAMPLES / name) for name in
               ("sample.csv", "climb_fuelflow_a320.csv", "climb_qar_a320.csv")}
    for typecode, mass, eta, alt_ft, tas_kt in (("C550", 6300.0, 0.99, 2500.0, 170.0),
                                                ("B737", 58_000.0, 0.95, 2000.0, 220.0),
                                                ("A320", 66_000.0, 0.96, 2500.0, 230.0)):
        path = folder / f"air_{typecode}.csv"
        simulate_climb(typecode, mass, eta, seed=5, duration_s=300, start_alt_ft=alt_ft,
                       start_tas_kt=tas_kt, hold="speed").to_csv(path, index=False)
        flights[f"in the air, {typecode}"] = load_flight(path)
    return flights


def held_out(folder: Path) -> dict[str, Flight]:
    """Other types in the air and simulated take-offs, masses drawn (seeded)."""
    flights = {}
    rng = np.random.default_rng(7)
    for i, typecode in enumerate(("A319", "B738", "E190")):
        p = performance(typecode)
        mass = p.oew_kg + (0.35 + 0.5 * rng.random()) * (p.mtow_kg - p.oew_kg)
        path = folder / f"held_air_{typecode}.csv"
        simulate_climb(typecode, mass, 0.97, seed=20 + i, duration_s=300,
                       start_alt_ft=1800.0 + 400.0 * i, start_tas_kt=200.0 + 10.0 * i,
                       hold="speed").to_csv(path, index=False)
        flights[f"in the air, {typecode}"] = load_flight(path)
    rng = np.random.default_rng(8)
    for i, typecode in enumerate(("A321", "B737", "C550")):
        p = performance(typecode)
        mass = p.oew_kg + (0.35 + 0.5 * rng.random()) * (p.mtow_kg - p.oew_kg)
        path = folder / f"held_takeoff_{typecode}.csv"
        simulate_climb(typecode, mass, 0.85, seed=30 + i, duration_s=40, start_alt_ft=50.0,
                       start_tas_kt=110.0 if typecode == "C550" else 150.0, hold="speed",
                       takeoff=True, flap_deg=10.0).to_csv(path, index=False)
        flights[f"take-off, {typecode}"] = load_flight(path)
    return flights


def runs(flight: Flight, particles: tuple[int, ...], seeds: int
         ) -> list[tuple[int, float, bool]]:
    """(particles, error in σ, named collapsed) of every run."""
    run = prepare_mass_run(flight, MassSettings())
    out = []
    for n in particles:
        for seed in range(seeds):
            one = dataclasses.replace(
                run, settings=dataclasses.replace(run.settings, particles=n, seed=seed),
                params=dataclasses.replace(run.params, particles=n))
            e = run_prepared(one)
            assert e.truth_mass_kg is not None and e.collapse is not None
            z = (e.mass_kg - e.truth_mass_kg) / e.mass_std_kg
            out.append((n, z, e.collapsed))
    return out


def table(name: str, rows: list[tuple[int, float, bool]], particles: tuple[int, ...]) -> None:
    print(f"\n{name}: ±2σ covers (|error| > 4σ)")
    print(f"{'particles':>10} {'runs':>5} {'named':>6}   {'named: covered':>16}   "
          f"{'the rest: covered':>18}")

    def cells(sel: list[tuple[int, float, bool]]) -> str:
        if not sel:
            return "-"
        cov = sum(abs(z) <= 2.0 for _, z, _ in sel)
        return f"{cov}/{len(sel)} ({sum(abs(z) > 4.0 for _, z, _ in sel)})"

    for n in (*particles, 0):
        sel = [r for r in rows if r[0] == n or n == 0]
        named = [r for r in sel if r[2]]
        rest = [r for r in sel if not r[2]]
        label = f"{n:,}" if n else "all"
        print(f"{label:>10} {len(sel):>5} {len(named):>6}   {cells(named):>16}   "
              f"{cells(rest):>18}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--particles", default=",".join(map(str, PARTICLES)))
    args = parser.parse_args()
    particles = tuple(int(x) for x in args.particles.split(","))
    print(f"depletion threshold Σ 1/ESS > {DEPLETION:g}; seeds 0-{args.seeds - 1}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, flights in (("chosen on", chosen_on(Path(tmp))),
                              ("held out", held_out(Path(tmp)))):
            rows = []
            for label, flight in flights.items():
                mine = runs(flight, particles, args.seeds)
                print(f"  {name}, {label}: named {sum(r[2] for r in mine)} of {len(mine)}",
                      flush=True)
                rows += mine
            table(name, rows, particles)


if __name__ == "__main__":
    main()

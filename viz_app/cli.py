"""The ``viz-app`` command: ``viz-app --flight F`` serves the browser app; ``estimate`` and
``simulate`` run headless.

Bad input ends with a one-line ``viz-app: error: ...`` on stderr and exit code 2, no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import NoReturn

from core import FlightDataError, ParameterError, limit_blas_threads, write_output

EXIT_BAD_INPUT = 2
EXIT_OUT_OF_MEMORY = 3
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports a writer its reader left


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors as the one-line error of the other bad input."""

    def error(self, message: str) -> NoReturn:
        raise ParameterError(f"{message} (see {self.prog} --help)")


@contextmanager
def saying_compiles() -> Iterator[None]:
    """On stderr, why the first run after an install is long: numba compiles the filters
    (core.compile_notice), which shows no progress of its own."""
    from core import FIRST_RUN, watching_compiles

    def first() -> None:
        print(f"viz-app: {FIRST_RUN} …", file=sys.stderr, flush=True)

    with watching_compiles(first) as watch:
        yield
    if watch.compiles:
        print(f"viz-app: compiled in {watch.seconds:.0f} s", file=sys.stderr, flush=True)


def _estimate_parser() -> argparse.ArgumentParser:
    from viz_app.commands.mass import add_estimate_arguments
    from viz_app.commands.parts import add_parts_arguments
    from viz_app.commands.wind import add_wind_arguments

    p = _Parser(prog="viz-app estimate",
                                description="Run both filters headless on a flight file.")
    p.add_argument("--flight", required=True, type=Path,
                   help="flight file (CSV, JSON lines), or a folder or quoted glob of its parts "
                        "(CSV, JSON lines, Parquet) read on Dask")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the estimates as JSON")
    add_wind_arguments(p)
    add_estimate_arguments(p)
    add_parts_arguments(p)
    return p


def cmd_estimate(argv: Sequence[str]) -> int:
    from core import ProgressBar, check_output, is_parts, load_flight
    from core.mass import check_aircraft_type, check_target
    from viz_app.commands.mass import run_estimate
    from viz_app.commands.wind import run_wind

    args = _estimate_parser().parse_args(argv)
    if args.aircraft is not None:  # before any file is read or filter compiled
        check_aircraft_type(args.aircraft)
    if args.json:
        check_output(args.json, "--json")
    if is_parts(args.flight):
        from viz_app.commands.parts import run_parts

        lines, wind, mass = run_parts(args)
        print("\n".join(lines))
    else:
        if args.scheduler or args.workers:
            if not args.flight.exists():
                raise ParameterError(f"--flight {args.flight}: no such folder of parts")
            raise ParameterError("--scheduler and --workers are for a --flight FOLDER of parts")
        flight = load_flight(args.flight, progress=ProgressBar(1, "decoding Mode-S frames"))
        if args.target:  # before the filters run
            check_target(flight, args.target)
        print(flight.report())
        with saying_compiles():
            wind, lines = run_wind(args, flight)
            print("\n".join(lines))
            mass, mass_lines = run_estimate(args, flight, wind)
            print("\n".join(mass_lines))
    if args.json:
        out: dict[str, object] = {}
        if wind is not None:
            out["wind"] = wind.to_json(args.profile_every)
        if mass is not None:
            out["mass"] = mass
        _write_json(args.json, out)
        print(f"wrote {args.json}")
    return 0


def _write_json(path: Path, data: dict[str, object]) -> None:
    """Through a unique temporary file renamed over ``path`` (core.output_file): an
    interrupted or failed run leaves the user's file as it was and no temporary file."""
    try:
        text = json.dumps(data, allow_nan=False) + "\n"
    except ValueError as exc:  # a NaN or infinity: not JSON
        raise ParameterError(f"--json {path}: the estimate holds a value JSON cannot hold "
                             f"({exc})") from None
    write_output(path, text, "--json")


def cmd_score(argv: Sequence[str]) -> int:
    from core import load_flight
    from viz_app.commands.wind import add_score_arguments, run_score

    p = _Parser(prog="viz-app score",
                description="Score the wind filter on aircraft it has not seen: hold out a share "
                            "of the aircraft, predict their reports from the profile of the "
                            "others, compare with persistence, the 10-min bin mean and the "
                            "power law.")
    p.add_argument("--flight", required=True, type=Path, help="flight file (CSV, JSON lines)")
    p.add_argument("--json", type=Path, metavar="OUT", help="write the scores as JSON")
    add_score_arguments(p)
    args = p.parse_args(argv)
    flight = load_flight(args.flight)
    with saying_compiles():
        result = run_score(args, flight)
    print(result.table())
    if args.json:
        _write_json(args.json, {"wind_score": result.to_json()})
        print(f"wrote {args.json}")
    return 0


def cmd_simulate(argv: Sequence[str]) -> int:
    from viz_app.commands.simulate import add_simulate_arguments, run_simulate

    p = _Parser(prog="viz-app simulate",
                                description="Write a simulated flight with a known answer.")
    add_simulate_arguments(p)
    return run_simulate(p.parse_args(argv))


def cmd_reproduce(argv: Sequence[str]) -> int:
    from viz_app.commands.reproduce import add_reproduce_arguments, run_reproduce

    p = _Parser(prog="viz-app reproduce",
                description="Rerun the papers' experiments and write a report beside their "
                            "numbers (rounds on Dask).")
    add_reproduce_arguments(p)
    return run_reproduce(p.parse_args(argv))


def cmd_serve(argv: Sequence[str]) -> int:
    from viz_app.server.serve import add_serve_arguments, serve

    p = _Parser(
        prog="viz-app", description="Browser tutor for the wind-profile Kalman filter and the "
        "mass/thrust particle filter. Subcommands: estimate, simulate, score, reproduce "
        "(see viz-app estimate -h).")
    add_serve_arguments(p)
    return serve(p.parse_args(argv))


COMMANDS = {"estimate": cmd_estimate, "simulate": cmd_simulate, "score": cmd_score,
            "reproduce": cmd_reproduce}


def main(argv: Sequence[str] | None = None) -> int:
    limit_blas_threads()  # before numpy loads OpenBLAS (core.threads)
    argv = list(sys.argv[1:] if argv is None else argv)
    command = COMMANDS.get(argv[0]) if argv else None
    try:
        if command is not None:
            return command(argv[1:])
        return cmd_serve(argv)
    except (FlightDataError, ParameterError) as exc:
        print(f"viz-app: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        # the readers and filters keep to the budget in docs/data.md; this is the last guard
        print("viz-app: error: out of memory: the input or the settings need more memory "
              "than this machine has (see the memory budget in the docs' flight data page)",
              file=sys.stderr)
        return EXIT_OUT_OF_MEMORY
    except KeyboardInterrupt as exc:
        print(f"viz-app: interrupted{f': {exc}' if str(exc) else ''}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout stopped (``| head``): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # for the exit's flush
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())

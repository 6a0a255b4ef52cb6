"""``viz-app estimate --flight FOLDER`` (or a glob): the parts of a file larger than memory
read on Dask (:mod:`core.parts_on_dask`), then both filters as on one file."""

from __future__ import annotations

import argparse

from core import ParameterError
from core.wind import WindEstimate
from viz_app.commands.mass import parse_segment, run_estimate
from viz_app.commands.wind import run_wind
from viz_app.shared.arg_types import positive_int

MISSING = ("--flight FOLDER reads its parts on Dask, with pyarrow for Parquet; they are not "
           "installed: pip install 'viz-app[parts]'")


def add_parts_arguments(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("a file in parts (--flight FOLDER or a quoted glob)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="an existing Dask scheduler (default: a local cluster)")
    g.add_argument("--workers", type=lambda s: positive_int(s, 1024), metavar="N",
                   help="local cluster size (default: all cores)")


def run_parts(args: argparse.Namespace) -> tuple[list[str], WindEstimate | None, dict | None]:
    """Read the parts, run both filters; the lines to print, the wind estimate, the mass
    JSON."""
    try:
        import dask.dataframe  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError:
        raise ParameterError(MISSING) from None
    from core import list_parts, read_parts
    from reproduce.runner import dask_client

    list_parts(args.flight)  # no parts, or a bad option: refused before the cluster starts
    parse_segment(args.segment)
    with dask_client(args.scheduler, args.workers) as client:
        parts = read_parts(args.flight, client)
        lines = [parts.report()]
        own = [] if not getattr(args, "own", None) else [args.own.strip().lower()]
        if own and own[0] not in parts.names:
            raise ParameterError(f"--own {own[0]}: no such aircraft in {args.flight} (it has "
                                 f"{', '.join(parts.names[:12])}"
                                 f"{', ...' if len(parts.names) > 12 else ''})")
        wind, wind_lines = run_wind(args, parts.flight_of(own), parts.observations)
        lines += wind_lines
        # the take-off fallback as one file's: when no aircraft climbs straight
        fallback = args.segment_choice == "takeoff" or (
            args.segment is None and args.segment_choice in ("auto", "whole"))
        target = parts.target(args.target, fallback)
        args.target = target
        mass, mass_lines = run_estimate(args, parts.flight_of([target] if target else []),
                                        wind)
        return lines + mass_lines, wind, mass

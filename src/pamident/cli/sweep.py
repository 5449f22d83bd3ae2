"""``pamident sweep``: simulate a grid of seat parameters on excitation classes.

One row per grid point and class (``docs/design.md``): the grid values as given, the
class, SEAT, the body's weighted rms, the travel, the end-stop contacts and the air
power; CSV, or Parquet when ``-o`` ends in ``.parquet``. Run again with the same
arguments it skips the points already in the file; a file of another sweep is refused.
Runs on this process, on local processes (``--workers``) or on a dask cluster
(``--scheduler``), with identical rows.
"""

from __future__ import annotations

from pathlib import Path

from ._common import (
    add_json_option,
    add_plot_option,
    check_outputs,
    check_plot_suffix,
    check_suffix,
    emit,
)
from ._design import ProgressBar, add_study_options, base_seat, classes, inputs_of

__all__ = ["register", "run"]

#: Suffixes of the results file.
RESULT_SUFFIXES = (".csv", ".parquet")


def register(subparsers) -> None:
    """Add the ``sweep`` sub-command."""
    p = subparsers.add_parser(
        "sweep",
        help="simulate a grid of seat parameters (gains, load mass, valve lag, ...) on "
             "excitation classes",
        description="Simulate the full factorial of --grid axes on each excitation class "
                    "and write one row per point and class: SEAT, body a_w, max |z|, "
                    "end-stop contacts, peak air power. Resumable: run again with the same "
                    "arguments and it skips the points already in -o.",
    )
    p.add_argument("--grid", metavar="NAME=LO:HI:N", action="append", default=[],
                   help="N values from LO to HI of a seat parameter (names as in --set: "
                        "ka1, ka2, passive.m1, valve.tau, controller.adc_bits, "
                        "controller.rate ...; values in its JSON units); repeatable, the "
                        "sweep runs every combination")
    add_study_options(p, duration=60.0)
    p.add_argument("-o", "--output", metavar="FILE", type=Path, default=None,
                   help="results file (.csv, or .parquet); rows already in it are kept and "
                        "not computed again")
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Run the sweep, print its summary, write the requested outputs; returns the exit code."""
    from pamident.design.grid import parse_axis
    from pamident.design.sweep import SweepSpec, run_sweep
    from pamident.errors import UsageError

    if not args.grid:
        raise UsageError("give at least one --grid NAME=LO:HI:N, e.g. --grid ka1=0:2400:9")
    check_outputs(inputs_of(args), [args.output, args.json, args.plot])
    check_suffix(args.output, RESULT_SUFFIXES, "the sweep's results")
    if args.output is not None and str(args.output) == "-":
        raise UsageError("-o needs a file name: the results file is resumable")
    if args.output is not None and Path(args.output).suffix.lower() == ".parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UsageError("writing .parquet needs pyarrow (pip install pyarrow); or use "
                             ".csv") from None
    check_plot_suffix(args.plot)
    seat = base_seat(args)
    axes = tuple(parse_axis(text, seat) for text in args.grid)
    spec = SweepSpec(axes, classes(args.excitation), args.duration, args.seed, seat,
                     args.internal_rate)
    bar = ProgressBar(not args.quiet)
    try:
        result = run_sweep(spec, output=args.output, workers=args.workers,
                           scheduler=args.scheduler, progress=bar)
    finally:
        bar.close()
    return emit(args, result.report(), document=result, figure=result.plot)

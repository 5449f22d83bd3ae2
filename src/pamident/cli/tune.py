"""``pamident tune``: the gains ka1, ka2 of lowest SEAT per class, within limits.

A coarse grid of gain pairs, then a local refinement, on the batched kernel
(``docs/design.md``); prints the recommended gains per class against the paper's
600 N·s/m and 900 N/m. The limits default to: travel ≤ 0.9 × the free stroke zb, no
end-stop contact, peak air power ≤ 100 W (about the most the paper's rig drew).
"""

from __future__ import annotations

from ._common import (
    add_json_option,
    add_plot_option,
    check_outputs,
    check_plot_suffix,
    emit,
    int_at_least,
    non_negative_float,
)
from ._design import ProgressBar, add_study_options, base_seat, classes, inputs_of

__all__ = ["register", "run"]


def _range(text: str) -> tuple[float, float]:
    import argparse

    lo, sep, hi = str(text).partition(":")
    try:
        values = (float(lo), float(hi))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW:HIGH, e.g. 0:4800") from None
    if not sep or not 0 <= values[0] < values[1] < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW:HIGH with 0 ≤ LOW < HIGH")
    return values


def _limit(text: str) -> float:
    """A limit, or ``none`` (no limit: infinity)."""
    if str(text).strip().lower() == "none":
        return float("inf")
    return non_negative_float(text)


def _finite_or_none(value):
    return None if value is None or value == float("inf") else value


def register(subparsers) -> None:
    """Add the ``tune`` sub-command."""
    p = subparsers.add_parser(
        "tune",
        help="recommend the control gains ka1, ka2 per excitation class",
        description="Find, for each excitation class, the gains ka1, ka2 of lowest SEAT "
                    "whose travel, end-stop contacts and peak air power stay within the "
                    "limits (a coarse grid, then a local refinement); compare with the "
                    "paper's 600 N·s/m and 900 N/m.",
    )
    add_study_options(p, duration=60.0)
    p.add_argument("--ka1-range", metavar="LOW:HIGH", type=_range, default=(0.0, 4800.0),
                   help="range of ka1 in N·s/m (default 0:4800)")
    p.add_argument("--ka2-range", metavar="LOW:HIGH", type=_range, default=(0.0, 3600.0),
                   help="range of ka2 in N/m (default 0:3600)")
    p.add_argument("--coarse", metavar="N", type=int_at_least(2, "a whole number"), default=7,
                   help="values per gain of the coarse grid (default 7: 49 pairs)")
    p.add_argument("--refine", metavar="N", type=int_at_least(0, "a whole number"), default=4,
                   help="rounds of local refinement, each halving the step (default 4)")
    p.add_argument("--max-travel", metavar="MM", type=_limit, default=None,
                   help="largest |z| in mm, or 'none' (default 0.9 × the free stroke zb: "
                        "16.2 mm for the shipped seat)")
    p.add_argument("--max-contacts", metavar="N", type=_limit, default=0.0,
                   help="most end-stop contacts per run, or 'none' (default 0)")
    p.add_argument("--max-air-power", metavar="W", type=_limit, default=100.0,
                   help="largest peak (1 s mean) air power in W, or 'none' (default 100, "
                        "about the most the paper's rig drew: 98.1 W on EM3)")
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Tune, print the recommended gains, write the requested outputs; returns the exit code."""
    from pamident.design.tune import TRAVEL_MARGIN, TuneLimits, tune_gains

    check_outputs(inputs_of(args), [args.json, args.plot])
    check_plot_suffix(args.plot)
    seat = base_seat(args)
    travel = (TRAVEL_MARGIN * seat.passive.zb * 1e3 if args.max_travel is None
              else _finite_or_none(args.max_travel))
    contacts = _finite_or_none(args.max_contacts)
    limits = TuneLimits(travel, None if contacts is None else int(contacts),
                        _finite_or_none(args.max_air_power))
    bar = ProgressBar(not args.quiet)
    try:
        result = tune_gains(seat, classes(args.excitation), duration=args.duration,
                            seed=args.seed, ka1_range=args.ka1_range, ka2_range=args.ka2_range,
                            coarse=args.coarse, refine=args.refine, limits=limits,
                            workers=args.workers, scheduler=args.scheduler, progress=bar,
                            internal_rate=args.internal_rate)
    finally:
        bar.close()
    return emit(args, result.report(), document=result, figure=result.plot)

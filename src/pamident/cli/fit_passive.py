"""``pamident fit-passive FILE``: identify springs, bumpers and friction (paper Fig. 2)."""

from __future__ import annotations

from ._common import (
    add_json_option,
    add_plot_option,
    add_recording_options,
    check_outputs,
    check_plot_suffix,
    emit,
    existing_file,
    parse_assignments,
    positive_float,
    recording_options,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit-passive",
        help="identify the passive sub-system from a slow force-displacement loop",
        description=("Fit springs (kc), end-stop bumpers (zb, kb, kb3, cb) and friction "
                     "(fd0, v0, c) to a quasi-static force-displacement test with columns "
                     "displacement_mm, force_N and velocity_mps and/or time_s. Parameters the "
                     "data do not determine (e.g. the bumpers when the loop never reaches "
                     "them, and always the mass m1) are reported as such and taken from the "
                     "defaults."),
    )
    p.add_argument("file", type=existing_file, metavar="FILE", help="passive test (CSV)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter at VALUE in SI units (the JSON's: kc N/m, zb m, "
                        "kb N/m, kb3 N/m^3, cb N*s/m, fd0 N, v0 m/s, c N*s/m); repeatable")
    p.add_argument("--mass", type=positive_float, metavar="KG",
                   help="body mass m1 for the result [kg] (not identifiable from this test; "
                        "default 70)")
    add_recording_options(p)
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from pamident.identification.passive import fit_passive
    from pamident.seat.passive_data import read_passive_forces

    fix = parse_assignments(args.fix, "--fix")
    check_outputs([args.file], [args.json, args.plot])
    check_plot_suffix(args.plot)
    data = read_passive_forces(args.file, **recording_options(args))
    result = fit_passive(data, fix=fix, mass=args.mass)
    return emit(args, result.report(), document=result, figure=result.plot)

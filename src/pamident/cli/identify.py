"""``pamident identify FILE``: the seat's parameters from a shaker test (grey-box, output error).

Reads a vibration test (``docs/formats.md#shaker-tests``), identifies springs, bumpers and
friction — with the controller active also the valve lag and dead time, the loop latency
and the muscle's scale — with the load mass known, and says how sure it is and how well the
identified seat reproduces the test and, with ``--validate``, another one
(:func:`pamident.identification.dynamic.identify_seat`, docs/cli.md#pamident-identify).
"""

from __future__ import annotations

from ._common import (
    add_json_option,
    add_plot_option,
    check_outputs,
    check_plot_suffix,
    emit,
    existing_file,
    int_at_least,
    parse_assignments,
    positive_float,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the ``identify`` sub-command."""
    from pamident.seat.controller import PROFILES

    p = subparsers.add_parser(
        "identify",
        help="identify the seat from a shaker test (output error, with uncertainty)",
        description=("Identify the seat's parameters from a vibration test with columns time_s, "
                     "platform_acc_mps2, body_acc_mps2, displacement_mm (and p1_bar, p2_bar, "
                     "u1_V, u2_V from an active seat): an equation-error start, then the seat "
                     "simulated on segments of the record and fitted with a robust loss. "
                     "Standard errors come from the final Jacobian; parameters the data do not "
                     "determine (bumpers never reached, ...) are reported as such."),
    )
    p.add_argument("file", type=existing_file, metavar="FILE", help="shaker test (CSV, MAT, TDMS, LVM)")
    p.add_argument("--mass", type=positive_float, metavar="KG",
                   help="load mass m1 [kg] (default: the header's m1_kg)")
    p.add_argument("--controller", choices=list(PROFILES), metavar="NAME",
                   help="controller that ran the test: " + ", ".join(PROFILES)
                        + " (default: the header's controller, else vented)")
    p.add_argument("--free", metavar="NAME,...",
                   help="quantities to fit (default: kc,zb,kb,kb3,cb,fd0,v0,c and with an "
                        "active controller valve_tau_s,muscle_mu_m; also valve_dead_time_s, "
                        "controller_latency_s)")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a quantity at VALUE in SI units (the JSON's: kc N/m, zb m, kb N/m, "
                        "kb3 N/m^3, cb N*s/m, fd0 N, v0 m/s, c N*s/m, valve_tau_s s, ...); repeatable")
    p.add_argument("--validate", type=existing_file, metavar="FILE",
                   help="a second shaker test to simulate the identified seat against")
    p.add_argument("--bootstrap", type=int_at_least(0), default=0, metavar="N",
                   help="also a bootstrap over record segments with N replicates (slow)")
    p.add_argument("--seed", type=int_at_least(0), default=0,
                   help="seed of the bootstrap and of the perturbed starts")
    p.add_argument("--starts", type=int_at_least(1), default=1, metavar="N",
                   help="starts of the output-error refinement, the best kept (default 1: "
                        "the equation-error one; each further start costs a screening)")
    p.add_argument("--segment", type=positive_float, metavar="S",
                   help="length of the simulated segments [s] (default 2, or 10 after a washout)")
    p.add_argument("--internal-rate", type=positive_float, default=10_000.0, metavar="HZ",
                   dest="internal_rate", help="internal rate of the simulations (default 10000)")
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    """Identify, then write the JSON and the figure; returns the exit code."""
    from pamident.errors import UsageError
    from pamident.identification.dynamic import identify_seat

    fix = parse_assignments(args.fix, "--fix")
    free = None
    if args.free is not None:
        free = [t.strip() for t in args.free.split(",") if t.strip()]
        if not free:
            raise UsageError("--free needs at least one name, e.g. --free kc,zb,kb")
    check_outputs([args.file, args.validate], [args.json, args.plot])
    check_plot_suffix(args.plot)
    result = identify_seat(args.file, mass=args.mass, controller=args.controller, free=free,
                           fix=fix, validate=args.validate, bootstrap=args.bootstrap,
                           seed=args.seed, starts=args.starts, segment_s=args.segment,
                           internal_rate=args.internal_rate)
    return emit(args, result.report(), document=result, figure=result.plot)

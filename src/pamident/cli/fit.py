"""``pamident fit FILE``: identify the muscle model from force tests (docs/cli.md#pamident-fit).

Reads a pam_forces table (:func:`pamident.muscle.forcedata.read_pam_forces`), fits the muscle
model over all pressure curves at once (:func:`pamident.identification.muscle.fit_muscle`),
prints the parameter table and what the data could and could not determine, and on
request writes the JSON of docs/cli.md#pamident-fit (``--json``, loadable by ``simulate --muscle``)
and a figure (``--plot``). ``--fix`` values are in the JSON's units (βm in degrees, νm in
metres). The input is never written; outputs appear whole or not at all.
"""

from __future__ import annotations

from pamident.errors import UsageError

from ._common import (
    add_json_option,
    add_plot_option,
    add_recording_options,
    check_outputs,
    check_plot_suffix,
    emit,
    existing_file,
    int_at_least,
    parse_assignments,
    recording_options,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the ``fit`` sub-command to ``subparsers``."""
    p = subparsers.add_parser(
        "fit",
        help="identify the muscle model (βm, μm, ηm, νm) from force tests",
        description=("Fit a pneumatic-muscle model to equal-pressure pair tests and "
                     "single-muscle isobars (pam_forces.csv: pressure_bar, displacement_mm, "
                     "force_N[, muscle, branch]), all pressures at once, minimising the "
                     "relative error per curve. Parameters the data cannot determine are "
                     "found from the data, set from documented priors and reported as not "
                     "identified."),
    )
    p.add_argument("file", type=existing_file, metavar="FILE", help="force tests (pam_forces CSV)")
    p.add_argument("--model", default="exponential", metavar="NAME",
                   help="muscle model: exponential (default), weibull, tondu_lopez, "
                        "chou_hannaford")
    p.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                   help="hold a parameter at VALUE in the JSON's units (beta_m in degrees, "
                        "nu_m in metres, mu_m and eta_m dimensionless); repeatable, or "
                        "comma-separated")
    p.add_argument("--prior", action="append", default=[], metavar="NAME=VALUE",
                   help="value used if the data cannot determine NAME (JSON units; defaults: "
                        "beta_m 23, eta_m 0.75); repeatable")
    p.add_argument("--error", choices=("relative", "absolute"), default="relative",
                   help="residual relative to each curve's force range (default, as the "
                        "paper) or in newtons")
    p.add_argument("--loss", choices=("linear", "soft_l1", "huber", "cauchy", "arctan"),
                   default="linear", help="robust loss against outliers (default linear)")
    p.add_argument("--starts", type=int_at_least(0), default=4, metavar="N",
                   help="local fits of the global first stage (default 4; 0 = from the "
                        "defaults only)")
    p.add_argument("--seed", type=int_at_least(0), default=0, metavar="N",
                   help="seed of the global first stage (default 0)")
    add_recording_options(p)
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def _assignments(items, model, option: str) -> dict[str, float]:
    """Parse ``NAME=VALUE`` items (JSON units) into SI values checked against ``model``."""
    out: dict[str, float] = {}
    for name, number in parse_assignments(items, option).items():
        out[name] = model.spec(name).from_json(number)  # UsageError naming the valid ones
        try:
            model.check_params({name: out[name]})
        except UsageError as exc:
            raise UsageError(f"{option} {name}: {exc}") from None
    return out


def run(args) -> int:
    """Run ``pamident fit`` (see the module docstring); returns the exit code."""
    from pamident.identification.muscle import fit_muscle
    from pamident.muscle.forcedata import read_pam_forces
    from pamident.muscle.models import get_model

    model = get_model(args.model)
    fix = _assignments(args.fix, model, "--fix")
    priors = _assignments(args.prior, model, "--prior")
    check_outputs([args.file], [args.json, args.plot])
    check_plot_suffix(args.plot)

    data = read_pam_forces(args.file, **recording_options(args))
    fit = fit_muscle(data, model=model, fix=fix, priors=priors, error=args.error,
                     loss=args.loss, starts=args.starts, seed=args.seed)
    return emit(args, fit.report(), document=fit, figure=fit.plot)

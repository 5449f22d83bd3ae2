"""``pamident fit FILE``: identify the muscle model from force tests (docs/cli.md#pamident-fit).

Reads a pam_forces table (:func:`pamident.muscle.forcedata.read_pam_forces`: isobaric or
isometric tests, or a continuous sweep binned into points), fits the muscle model over all
curves at once (:func:`pamident.identification.muscle.fit_muscle`; ``--model auto``
fits every model and keeps the best by BIC, :func:`pamident.identification.selection.select_model`),
prints the parameter table, what the data could and could not determine, and whether the
model describes the data at all (a lack-of-fit warning naming a better model), and on
request writes the JSON of docs/cli.md#pamident-fit (``--json``, loadable by ``simulate --muscle``)
and a figure (``--plot``); ``--progress`` shows how far a long fit is on standard error
(:mod:`pamident.cli.progress`). ``--fix`` values are in the JSON's units (βm in degrees, νm in
metres). The input is never written; outputs appear whole or not at all.
"""

from __future__ import annotations

from typing import Any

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
    positive_float,
    recording_options,
)
from .progress import add_progress_option, progress_for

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
                        "chou_hannaford, tondu_lopez_elastic, sarosi; auto fits every model "
                        "and keeps the best by BIC")
    p.add_argument("--hysteresis", action="store_true",
                   help="fit the loading and unloading branches with a hysteresis term "
                        "(tension x (1 +- chi)); without it the fit passes between them")
    p.add_argument("--diameter-mm", type=positive_float, default=None, metavar="MM",
                   help="muscle diameter [mm] (overrides the header's d_m_mm / d_m)")
    p.add_argument("--length-mm", type=positive_float, default=None, metavar="MM",
                   help="muscle rest length l_m0 [mm] (overrides the header's l_m0_mm / l_m0)")
    p.add_argument("--protocol", choices=("isobaric", "isometric"), default=None,
                   help="what a curve is: one pressure (isobaric) or one length (isometric); "
                        "default the header's protocol key, else recognised from the data")
    p.add_argument("--bin-width", type=positive_float, default=None, metavar="W",
                   help="bin width of a continuous sweep recording, in the swept variable's "
                        "unit (bar for an isometric sweep, mm for an isobaric one; default "
                        "0.1 bar / 0.5 mm)")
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
    add_progress_option(p)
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
    from pamident.identification.progress import span
    from pamident.identification.selection import name_better_model, select_model
    from pamident.muscle.forcedata import read_pam_forces
    from pamident.muscle.models import get_model

    auto = args.model == "auto"
    if auto and (args.fix or args.prior):
        raise UsageError("--fix and --prior name one model's parameters; give --model NAME "
                         "rather than auto")
    model = None if auto else get_model(args.model)
    fix = {} if auto else _assignments(args.fix, model, "--fix")
    priors = {} if auto else _assignments(args.prior, model, "--prior")
    check_outputs([args.file], [args.json, args.plot])
    check_plot_suffix(args.plot)

    mm: dict[str, Any] = {k: None if v is None else v * 1e-3
          for k, v in (("d_m", args.diameter_mm), ("l_m0", args.length_mm))}
    data = read_pam_forces(args.file, protocol=args.protocol, bin_width=args.bin_width,
                           **recording_options(args), **mm)
    options = dict(error=args.error, loss=args.loss, starts=args.starts, seed=args.seed,
                   hysteresis=args.hysteresis)
    bar = progress_for(args, "pamident fit")
    if bar is not None:
        bar(0.0, "starting the fit" + (" of every model" if auto else ""))
    try:
        if auto:
            fit = select_model(data, progress=bar, **options)
        else:
            assert model is not None          # given unless --model auto
            fit = fit_muscle(data, model=model, fix=fix, priors=priors, progress=bar,
                             **options)
            # only when the verdict is lack of fit: the other models, a second pass
            fit = name_better_model(fit, data, progress=span(bar, 0, 1, "other models"))
    finally:
        if bar is not None:
            bar.close()
    return emit(args, fit.report(), document=fit, figure=fit.plot)

"""Stages of the muscle fit (:func:`pamident.identification.muscle.fit_muscle`).

The pieces of the pipeline described there — initial parameters, least-squares options,
residual scatter, resolution of confounded parameters by priors, the final fit, standard
errors, notes and the identifiability record — one function each.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from pamident.errors import UsageError
from pamident.identification.identifiability import (
    COMBINATIONS,
    PRIOR_REASONS,
    Identifiability,
    combinations,
    not_identified,
    priors_to_fix,
    structural,
    verdict_sentence,
    weakly_determined,
    words,
)
from pamident.identification.multistart import local_fit, multistart, values_of
from pamident.identification.problem import MuscleProblem, cost
from pamident.identification.uncertainty import correlations, curve_covariance, parameter_stderr
from pamident.muscle.models import MuscleModel

if TYPE_CHECKING:  # pragma: no cover
    from pamident.identification.muscle import FitSettings

__all__: list[str] = []


def _check_choice(name: str, value: str, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise UsageError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _initial_parameters(model: MuscleModel, params, fix: Mapping[str, float]):
    """lmfit Parameters from the model's specs, the caller's Parameters and ``fix`` [SI]."""
    import lmfit

    out = lmfit.Parameters()
    for spec in model.specs:
        out.add(spec.name, value=spec.default, min=spec.min, max=spec.max)
    if params is not None:
        for name, par in params.items():
            if name not in out:
                model.spec(name)  # raises with the list of valid names
            out[name].set(min=par.min, max=par.max)
            out[name].set(value=par.value, vary=par.vary)
            if par.expr:
                out[name].set(expr=par.expr)
    for name, value in fix.items():
        model.check_params({name: value})
        out[name].set(value=float(value), vary=False, expr="")
    return out


def _lsq(loss: str, f_scale: float) -> dict:
    """least_squares options of the polishing and final fits."""
    tol = 1e-8
    return {"loss": loss, "f_scale": f_scale, "x_scale": "jac", "ftol": tol, "xtol": tol,
            "gtol": tol}


def _scatter(problem: MuscleProblem, runs, n_free: int, s: FitSettings):
    """Residual scatter σ of the best start, and the robust loss's f_scale from its MAD.

    With a robust loss the scatter the robust fit will see counts: outliers must not make a
    parameter look undetermined.
    """
    sigma = float(np.sqrt(2.0 * runs[0].cost / max(problem.n - n_free, 1)))
    f_scale = s.f_scale
    if s.loss != "linear":
        r = problem.residual(values_of(runs[0].result.params))
        mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
        if f_scale is None:
            f_scale = 2.5 * mad if mad > 0 else 1.0
        if mad > 0:
            sigma = min(sigma, mad)
    return sigma, f_scale


def _resolve(an, free: Sequence[str], model: MuscleModel, sigma: float, s: FitSettings):
    """Confounded parameters (sorted as the model's) and those to fix at their priors."""
    unidentified = not_identified(an, s.max_rel_stderr)
    confounded = [k for k in model.param_names if k in free and unidentified[free.index(k)]]
    to_fix = priors_to_fix(an, free, confounded, s.prior_order, sigma, s.rcond,
                           s.max_rel_stderr)
    # a parameter set from its prior is never reported as identified
    confounded = [k for k in model.param_names if k in confounded or k in to_fix]
    return confounded, to_fix


def _final_fit(problem: MuscleProblem, params1, to_fix, free, sigma: float, s: FitSettings):
    """Fit of what the data determine, the others at their priors.

    If fixing made the fit statistically worse than the unconstrained solution (Δcost ≥ σ²),
    the reduced problem gets its own global stage. Returns the minimizer, the result, the
    relative cost increase and whether the fit stayed worse.
    """
    params2 = params1.copy()
    for k in to_fix:
        params2[k].set(value=s.priors[k], vary=False)
    minimizer, result = local_fit(problem.residual, params2, **_lsq(s.loss, s.f_scale))
    cost1 = cost(problem.residual(values_of(params1)), s.loss, s.f_scale)

    def cost_of(res) -> float:
        return cost(problem.residual(values_of(res.params)), s.loss, s.f_scale)

    if to_fix and (cost_of(result) - cost1) / sigma**2 >= 1.0 and s.starts:
        reduced = [k for k in free if k not in to_fix]
        again = multistart(problem.residual, params2, reduced, starts=s.starts, seed=s.seed + 1,
                           spec_of=problem.model.spec, loss=s.loss, f_scale=s.f_scale)
        if again and again[0].cost < cost_of(result):
            minimizer, result = local_fit(problem.residual, again[0].result.params,
                                          **_lsq(s.loss, s.f_scale))
    curve_covariance(result, problem.groups, robust=s.loss != "linear")
    cost2 = cost_of(result)
    increase = float(max(cost2 - cost1, 0.0) / cost1) if cost1 > 0 else 0.0
    worse = bool(to_fix) and (cost2 - cost1) / sigma**2 >= 1.0
    return minimizer, result, increase, worse


def _uncertainty(result, model: MuscleModel, an, free, confounded, to_fix, values):
    """Standard errors and correlations of the identified parameters.

    A parameter fixed because it is only weakly determined (not flat) still carries
    uncertainty into the others: their standard errors conditional on its prior would be
    too small, so the marginal one from the analysis is used when it is larger.
    """
    stderr = parameter_stderr(result.params, model.param_names, undefined=confounded)
    weak = weakly_determined(an, free, to_fix)
    if weak:
        for k, se in stderr.items():
            if se is not None:
                stderr[k] = max(se, float(an.ln_stderr[free.index(k)]) * abs(values[k]))
    names = [k for k in model.param_names if stderr[k] is not None]
    return stderr, correlations(result.params, names)


def _notes(data, result, model, free, to_fix, increase, worse, vary, confounded) -> list[str]:
    """What the user should know: data remarks, convergence, priors that hurt, bounds."""
    notes = [str(n) for n in getattr(data, "notes", []) or []]
    if not result.success:
        notes.append(f"the final fit did not report convergence ({result.message})")
    if worse:
        notes.append("fixing the undetermined parameters at their priors made the fit "
                     f"worse (cost up by {100 * increase:.2g} %): the priors may not suit "
                     "these data; set them with priors=/--fix")
    for k in free:
        par = result.params[k]
        if k not in to_fix and (np.isclose(par.value, par.min, rtol=1e-6)
                                or np.isclose(par.value, par.max, rtol=1e-6)):
            spec = model.spec(k)
            notes.append(f"{spec.symbol} ended at its bound {spec.to_json(par.value):.4g} "
                         f"{spec.json_unit}")
    if not result.errorbars and any(vary[k] and k not in confounded for k in model.param_names):
        notes.append("the covariance matrix could not be estimated; standard errors are undefined")
    return notes


def _advice(problem: MuscleProblem, model: MuscleModel, confounded, structural_) -> str:
    """Which data would separate the confounded parameters, if any could."""
    def sym(ks):
        return words([model.spec(k).symbol for k in ks])

    n_iso = sum(1 for c in problem.curves if c[0] != 0)
    fixed = [k for k in confounded if k in structural_]
    separable = [k for k in confounded if k not in structural_]
    text = ""
    if separable:
        text += (f"Single-muscle isobars or pair tests at unequal pressures would separate "
                 f"{sym(separable)}. " if n_iso == 0 else
                 f"Isobars over a wider stroke or more pressures would separate {sym(separable)}. ")
    if fixed:
        text += (f"{sym(fixed)} cannot be separated by any force data in this model "
                 "(they enter every force through one combination); fix one from independent "
                 "knowledge if needed.")
    return text


def _identifiability(problem, model, geometry, analysis, free, confounded, to_fix, vary,
                     final_values, increase, result, fixed_by_user, rcond) -> Identifiability:
    """The record and the sentence of what the data determine."""
    params_a, values_a, an = analysis
    structural_ = structural(problem.rich(values_a).residual, params_a, values_a, free, rcond,
                             model.param_names) if confounded else []
    combos = combinations(COMBINATIONS.get(model.name, ()), geometry, free, values_a,
                          final_values, an.null, confounded, result)
    ident = Identifiability(
        analysed=tuple(free), singular_values=[float(x) for x in an.rel_sv],
        null_directions=[{k: float(c) for k, c in zip(free, v)} for v in an.null.T],
        determined=[k for k in free if k not in confounded], confounded=confounded,
        resolved_by_prior={k: float(final_values[k]) for k in to_fix},
        carriers=[k for k in confounded if k not in to_fix and vary[k]],
        fixed_by_user=fixed_by_user, combinations=combos, structural=structural_,
        cost_increase=increase)
    reasons = {k: PRIOR_REASONS.get((model.name, k), "model default") for k in model.param_names}
    ident.sentence = verdict_sentence(
        f"From these data ({problem.describe()}", ident, model.spec, subject="muscle",
        rel_sv=ident.singular_values, reasons=reasons,
        advice=_advice(problem, model, confounded, structural_))
    return ident


def _statistics(result) -> dict:
    """Statistics of the final lmfit fit, JSON-ready."""
    return {"chisqr": float(result.chisqr), "redchi": float(result.redchi),
            "aic": float(result.aic), "bic": float(result.bic),
            "ndata": int(result.ndata), "nvarys": int(result.nvarys),
            "nfev": int(result.nfev), "success": bool(result.success),
            "message": str(result.message)}

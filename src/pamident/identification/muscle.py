"""Identification of the muscle parameters from force–displacement–pressure data.

:func:`fit_muscle` fits the parameters of one muscle model (:data:`pamident.muscle.models.MODELS`)
to every curve of a :class:`pamident.muscle.forcedata.ForceData` at once — the paper's
equal-pressure pair tests and, when present, single-muscle isobars — with one set of
shared parameters, as the paper does for its Fig. 3 [1]_. It is a pipeline of the stages of
:mod:`pamident.identification` (``docs/identification.md``):

1. **Residual** (:class:`~pamident.identification.problem.MuscleProblem`): one residual
   vector over all curves, relative to each curve's force range (the paper's criterion) or
   in newtons.
2. **Global first stage** (:func:`~pamident.identification.multistart.multistart`): a
   Sobol screening of the parameter box and local fits from its best distinct points and
   the initial values; a bad initial guess does not matter.
3. **Identifiability from the data**
   (:mod:`~pamident.identification.identifiability`): SVD of the scaled sensitivity at the
   most degenerate of the equally good solutions; confounded parameters are fixed at
   documented priors (``priors``, in the order of :data:`~pamident.identification.identifiability.PRIOR_ORDER`) while that removes
   undetermined directions, and the rest are fitted given them; for flat directions the
   fitted force curves are unchanged (structural against practical non-identifiability
   [2]_). The determined combination (for the exponential model
   on pair data: νm and the lumped gain G =
   :meth:`~pamident.muscle.models.ExponentialModel.lumped_gain`) is named, with its value
   and standard error.
4. **Final fit** of the reduced problem with the requested loss (``soft_l1``/``huber``
   through :func:`scipy.optimize.least_squares`), with a covariance that gives each curve
   its own scatter (:func:`~pamident.identification.uncertainty.curve_covariance`).
   Not-identified parameters are reported with ``stderr = None``. ``conf_interval`` is
   fragile with bounds (lmfit issues #64, #308, #936) and is only offered, guarded, by
   :meth:`~pamident.identification.result.FitResult.conf_interval`.

Departure from the issue text: in the exponential model βm and μm enter *every* force only
through (2/tan²βm − 1)/μm, so even with single-muscle isobars only three of the four
parameters can be determined; the analysis finds this from the data and resolves βm by its
prior unless it is fixed.

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
.. [2] A. Raue et al., "Structural and practical identifiability analysis of partially
   observed dynamical models by exploiting the profile likelihood", Bioinformatics 25(15),
   1923–1929, 2009 (structural vs practical non-identifiability).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pamident.errors import DataError, RunError, UsageError
from pamident.identification.identifiability import (
    COMBINATIONS,
    PRIOR_ORDER,
    PRIOR_REASONS,
    Identifiability,
    combinations,
    most_degenerate,
    not_identified,
    priors_to_fix,
    structural,
    verdict_sentence,
    weakly_determined,
    words,
)
from pamident.identification.multistart import local_fit, multistart, values_of
from pamident.identification.problem import ERRORS, LOSSES, CurveError, MuscleProblem, cost
from pamident.identification.result import FitResult
from pamident.identification.uncertainty import correlations, curve_covariance, parameter_stderr
from pamident.muscle.models import Muscle, MuscleGeometry, MuscleModel, get_model

__all__ = ["FitSettings", "MuscleFit", "fit_muscle", "compare_models"]


# --------------------------------------------------------------------------------------
# The result
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FitSettings:
    """Settings that produced a :class:`MuscleFit` (recorded with the result).

    Parameters
    ----------
    model : str
        Muscle model name.
    error : str
        ``"relative"`` (per-curve force range) or ``"absolute"`` [N].
    loss : str
        Loss of :func:`scipy.optimize.least_squares`.
    f_scale : float
        Soft margin of the robust loss, in residual units (1 for ``linear``).
    starts : int
        Local fits of the global first stage (0: only the initial values).
    seed : int
        Seed of the Sobol screening.
    fix : dict
        Parameters fixed by the caller [SI].
    priors : dict
        Values used for parameters the data cannot determine [SI].
    prior_order : tuple of str
        Order in which confounded parameters are resolved by priors.
    rcond : float
        Relative singular value below which a direction counts as not determined.
    max_rel_stderr : float
        Relative standard error above which a direction counts as not determined.
    """

    model: str
    error: str
    loss: str
    f_scale: float
    starts: int
    seed: int
    fix: dict
    priors: dict
    prior_order: tuple[str, ...]
    rcond: float
    max_rel_stderr: float

    def to_dict(self, model: MuscleModel) -> dict:
        """JSON form (parameter values in JSON units).

        Parameters
        ----------
        model : MuscleModel
            Gives the JSON units of the parameters.
        """
        conv = lambda d: {k: model.spec(k).to_json(v) for k, v in d.items()}  # noqa: E731
        return {"model": self.model, "error": self.error, "loss": self.loss,
                "f_scale": self.f_scale, "starts": self.starts, "seed": self.seed,
                "fix": conv(self.fix), "priors": conv(self.priors),
                "prior_order": list(self.prior_order), "rcond": self.rcond,
                "max_rel_stderr": self.max_rel_stderr}

    @classmethod
    def from_dict(cls, data: Mapping, model: MuscleModel) -> FitSettings:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        data : mapping
            What :meth:`to_dict` wrote.
        model : MuscleModel
            Gives the JSON units of the parameters.
        """
        conv = lambda d: {k: model.spec(k).from_json(v) for k, v in d.items()}  # noqa: E731
        return cls(str(data["model"]), str(data["error"]), str(data["loss"]),
                   float(data["f_scale"]), int(data["starts"]), int(data["seed"]),
                   conv(data["fix"]), conv(data["priors"]), tuple(data["prior_order"]),
                   float(data["rcond"]), float(data["max_rel_stderr"]))


@dataclass
class MuscleFit(FitResult):
    """Result of :func:`fit_muscle`: the fitted muscle, its uncertainty and its errors.

    Parameters
    ----------
    muscle : Muscle
        The fitted muscle, ready for the simulator (the muscle part of a Seat).
    values : dict
        Parameter values [SI] (fitted, fixed or from priors).
    stderr : dict
        Standard errors [SI]; ``None`` where not defined (fixed, or not identified).
    vary : dict
        Whether each parameter was varied in the final fit.
    correlations : dict
        Correlation coefficients between identified parameters (``{a: {b: r}}``).
    per_curve : list of CurveError
        Errors per measured curve.
    per_pressure : list of dict
        ``pressure_bar``, ``max_relative_error`` [-], ``rms_error_N`` [N] per pressure.
    max_relative_error : float
        Largest per-curve relative error [-].
    rms_error_N : float
        RMS error over all points [N].
    max_error_N : float
        Largest absolute error over all points [N].
    statistics : dict
        ``chisqr``, ``redchi``, ``aic``, ``bic``, ``ndata``, ``nvarys``, ``nfev``,
        ``success``, ``message`` of the final lmfit fit (residuals as in ``error``).
    identifiability : Identifiability
        What the data determine and how the rest was resolved.
    data : ForceData or None
        The input measurements (``None`` for a fit read from JSON; see
        ``require_data``).
    settings : FitSettings
        The settings used.
    fitted_force : ndarray or None
        Model force at every data row [N].
    source : str or None
        Where the data came from (``ForceData.source``).
    starts : list of dict
        The global stage: start values [SI] and the cost each local fit reached.
    result : lmfit.minimizer.MinimizerResult
        The final lmfit result (parameters, covariance, ...).
    minimizer : lmfit.Minimizer
        The final minimizer (for :meth:`~pamident.identification.uncertainty.conf_interval`).
    notes : list of str
        Things the user should know (convergence, bounds reached, data remarks).
    """

    kind = "muscle_fit"

    muscle: Muscle
    values: dict
    stderr: dict
    vary: dict
    correlations: dict
    per_curve: list
    per_pressure: list
    max_relative_error: float
    rms_error_N: float
    max_error_N: float
    statistics: dict
    identifiability: Identifiability
    data: object
    settings: FitSettings
    fitted_force: np.ndarray | None
    source: str | None = None
    starts: list = field(default_factory=list)
    result: object = None
    minimizer: object = None
    notes: list = field(default_factory=list)

    @property
    def model(self) -> MuscleModel:
        """The fitted muscle model."""
        return self.muscle.model

    def specs(self):
        """Specs of the model's parameters."""
        return self.model.specs

    def combination(self, name: str) -> dict:
        """A determined combination by name (e.g. ``"lumped_gain"``); KeyError if absent.

        Parameters
        ----------
        name : str
            Name of a :class:`~pamident.identification.identifiability.Combination`.
        """
        for c in self.identifiability.combinations:
            if c["name"] == name:
                return c
        raise KeyError(name)

    def curves(self) -> list:
        """``(muscle, pressure_Pa, row indices, force range_N)`` of every curve fitted."""
        return self._problem(self.require_data()).curves

    def plot(self, ax=None, fig=None, **style):
        """Measured vs fitted force per pressure (pair curves, isobars) and residuals.

        Parameters
        ----------
        ax : sequence of matplotlib.axes.Axes, optional
            2 × (kinds of curve) axes to draw into, fits above residuals.
        fig : matplotlib.figure.Figure or SubFigure, optional
            Figure to draw into (a new one by default).
        **style
            Passed to :func:`pamident.plotting.fitplot.muscle_fit_plot`.

        Returns
        -------
        PamPlot
        """
        from pamident.plotting.fitplot import muscle_fit_plot

        return muscle_fit_plot(self, ax=ax, fig=fig, **style)

    # -- the protocol ---------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Key figures (see :meth:`~pamident.identification.result.FitResult.summary`) and the model name."""
        return {"model": self.model.name, **super().summary()}

    def _payload(self) -> dict:
        """The JSON of ``pamident fit --json`` (``docs/identification.md``); loads with
        ``Muscle.from_dict``."""
        return {
            "model": self.model.name,
            **self._shared_payload(),
            "constants": self.muscle.constants_json(),
            "per_pressure": self.per_pressure,
            "per_curve": [c.to_dict() for c in self.per_curve],
            "correlations": self.correlations,
            "settings": self.settings.to_dict(self.model),
        }

    @classmethod
    def _from_payload(cls, payload, provenance):
        muscle = Muscle.from_dict(payload)
        model = muscle.model
        fit = cls(muscle=muscle, **cls._shared_fields(payload, model.specs),
                  correlations=dict(payload.get("correlations", {})),
                  per_curve=[CurveError.from_dict(c) for c in payload.get("per_curve", [])],
                  per_pressure=list(payload["per_pressure"]),
                  identifiability=Identifiability.from_dict(payload["identifiability"],
                                                            model.spec),
                  data=None, settings=FitSettings.from_dict(payload["settings"], model),
                  fitted_force=None, source=payload.get("source"))
        fit._provenance = provenance
        return fit

    def _problem(self, data) -> MuscleProblem:
        return MuscleProblem(data, self.model, self.muscle.geometry, self.settings.error)

    def _measured_force(self):
        return np.asarray(self.require_data().force, dtype=float)

    def _read_data(self, path):
        from pamident.muscle.forcedata import read_pam_forces

        return read_pam_forces(path, geometry=self.muscle.geometry)

    def _predict(self, data):
        return self._problem(data).predict(self.values)

    def _title(self):
        return f"pamident fit: model {self.model.name} ({self.model.description})"

    def _data_text(self):
        n_pair = sum(1 for c in self.per_curve if c.muscle == 0)
        n_iso = len(self.per_curve) - n_pair
        return (f"{self.source if self.source else 'in memory'}: {n_pair} pair curve(s), "
                f"{n_iso} single-muscle isobar(s), {self.statistics['ndata']} points")

    def _settings_text(self):
        s = self.settings
        return (f"error {s.error}, loss {s.loss}"
                + (f" (f_scale {s.f_scale:.3g})" if s.loss != "linear" else "")
                + f", {s.starts} start(s), seed {s.seed}")

    def _error_lines(self):
        lines = [f"max relative error {100 * self.max_relative_error:.2f} % of the curve's "
                 f"force range; rms error {self.rms_error_N:.3g} N",
                 f"  {'p [bar]':>8} {'max rel. err [%]':>17} {'rms [N]':>9}"]
        for row in self.per_pressure:
            lines.append(f"  {row['pressure_bar']:>8.3g} {100 * row['max_relative_error']:>17.2f} "
                         f"{row['rms_error_N']:>9.3g}")
        return lines


# --------------------------------------------------------------------------------------
# Stages of the fit
# --------------------------------------------------------------------------------------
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


def _settings(model, fix, priors, error, loss, f_scale, starts, seed, prior_order, rcond,
              max_rel_stderr) -> FitSettings:
    """The checked settings (``f_scale`` may still be None: estimated in stage 1)."""
    error = _check_choice("error", error, ERRORS)
    loss = _check_choice("loss", loss, LOSSES)
    if int(starts) < 0:
        raise UsageError(f"starts must be ≥ 0, got {starts}")
    fix = {k: float(v) for k, v in (fix or {}).items()}
    for k in fix:
        model.spec(k)
    prior_values = model.check_params({k: float(v) for k, v in (priors or {}).items()})
    order = tuple(prior_order) if prior_order is not None else PRIOR_ORDER.get(
        model.name, model.param_names)
    for k in order:
        model.spec(k)
    order = order + tuple(k for k in model.param_names if k not in order)
    return FitSettings(model=model.name, error=error, loss=loss, f_scale=f_scale,
                       starts=int(starts), seed=seed, fix=fix, priors=prior_values,
                       prior_order=order, rcond=rcond, max_rel_stderr=max_rel_stderr)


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


def fit_muscle(data, *, model: str | MuscleModel = "exponential",
               fix: Mapping[str, float] | None = None,
               priors: Mapping[str, float] | None = None,
               params=None,
               error: str = "relative", loss: str = "linear", f_scale: float | None = None,
               starts: int = 4, seed: int = 0,
               geometry: MuscleGeometry | None = None,
               prior_order: Sequence[str] | None = None,
               rcond: float = 1e-6, max_rel_stderr: float = 2.0) -> MuscleFit:
    """Fit a muscle model to force data, all curves at once, and say what is determined.

    Parameters
    ----------
    data : ForceData
        Measurements (:func:`pamident.muscle.forcedata.read_pam_forces`): SI arrays
        ``pressure`` (gauge) [Pa], ``z`` [m], ``force`` [N], ``muscle`` (0 pair, 1, 2)
        and ``curves()``.
    model : str or MuscleModel
        A key of :data:`pamident.muscle.models.MODELS`.
    fix : mapping, optional
        Parameters held at the given values [SI: βm in rad, νm in m].
    priors : mapping, optional
        Values [SI] for parameters the data cannot determine; missing ones take the
        model's defaults (βm = 23°, ηm = 0.75 for the exponential model).
    params : lmfit.Parameters, optional
        Starting values, bounds [SI], ``vary`` and ``expr`` constraints; parameters not
        given take the model's defaults and bounds.
    error : {"relative", "absolute"}
        Residual normalised by each curve's force range (the paper's relative error), or
        in newtons.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        Loss of :func:`scipy.optimize.least_squares`; robust losses resist outliers.
    f_scale : float, optional
        Residual size where a robust loss starts to down-weight (residual units); by
        default 2.5 × the robust (MAD) scatter of a first linear fit.
    starts : int
        Local fits started from the best points of a Sobol screening of the parameter
        box, besides the initial values; 0 fits from the initial values only.
    seed : int
        Seed of the screening.
    geometry : MuscleGeometry, optional
        Muscle geometry; defaults to ``data.geometry`` (or the shipped muscle).
    prior_order : sequence of str, optional
        Order in which confounded parameters are fixed at priors (see
        :data:`~pamident.identification.identifiability.PRIOR_ORDER`).
    rcond : float
        Relative singular value below which a direction is structurally not determined.
    max_rel_stderr : float
        Relative standard error (in ln-parameter units) above which a direction counts
        as not determined by these data (practical non-identifiability, Raue et al. 2009).

    Returns
    -------
    MuscleFit

    Raises
    ------
    UsageError
        Unknown model, parameter, option, or a fixed value outside the bounds.
    DataError
        Fewer data points than varied parameters.
    RunError
        No start produced a finite fit.

    Examples
    --------
    >>> from pamident.muscle.forcedata import read_pam_forces
    >>> fit = fit_muscle(read_pam_forces("data/pam_forces.csv"), starts=0)
    >>> fit.max_relative_error < 0.10                     # the paper's bound
    True
    >>> round(fit.muscle.params["nu_m"] * 1e3)            # νm [mm]; the truth is 40 mm
    40
    """
    model = get_model(model)
    s = _settings(model, fix, priors, error, loss, f_scale, starts, seed, prior_order, rcond,
                  max_rel_stderr)
    geometry = geometry or getattr(data, "geometry", None) or MuscleGeometry()
    problem = MuscleProblem(data, model, geometry, s.error)
    params0 = _initial_parameters(model, params, s.fix)
    free = [k for k, p in params0.items() if p.vary and not p.expr]
    if problem.n <= len(free):
        raise DataError(f"{problem.n} data points cannot determine {len(free)} parameters")

    runs = multistart(problem.residual, params0, free, starts=s.starts, seed=s.seed,
                      spec_of=model.spec)                              # 1: global stage
    if not runs:
        raise RunError("the fit did not produce a finite result from any start; "
                       "check the data units and the model bounds")
    sigma, f_scale = _scatter(problem, runs, len(free), s)
    analysis = most_degenerate(problem.residual, runs, free, sigma, s.rcond,  # 2: analysis
                               s.max_rel_stderr, s.priors)
    params1 = analysis[0]
    if s.loss != "linear":
        params1 = local_fit(problem.residual, params1, **_lsq(s.loss, float(f_scale)))[1].params
    s = replace(s, f_scale=1.0 if s.loss == "linear" else float(f_scale))
    confounded, to_fix = _resolve(analysis[2], free, model, sigma, s)
    minimizer, result, increase, worse = _final_fit(problem, params1, to_fix, free, sigma, s)

    values = values_of(result.params)                                    # 3: what is known
    vary = {k: bool(result.params[k].vary and not result.params[k].expr)
            for k in model.param_names}
    stderr, correl = _uncertainty(result, model, analysis[2], free, confounded, to_fix, values)
    fixed_by_user = {k: float(p.value) for k, p in params0.items() if not p.vary and not p.expr}
    ident = _identifiability(problem, model, geometry, analysis, free, confounded, to_fix, vary,
                             values, increase, result, fixed_by_user, s.rcond)
    fitted = problem.predict(values)
    per_curve = problem.curve_errors(fitted)
    d = fitted - problem.force
    fit = MuscleFit(
        muscle=Muscle(model, values, geometry), values=values, stderr=stderr, vary=vary,
        correlations=correl, per_curve=per_curve, per_pressure=problem.per_pressure(fitted),
        max_relative_error=float(max(c.max_relative_error for c in per_curve)),
        rms_error_N=float(np.sqrt(np.mean(d**2))), max_error_N=float(np.max(np.abs(d))),
        statistics=_statistics(result), identifiability=ident, data=data, settings=s,
        fitted_force=fitted, source=getattr(data, "source", None),
        starts=[{"start": r.start, "cost": r.cost,
                 "end": {k: float(r.result.params[k].value) for k in free}} for r in runs],
        result=result, minimizer=minimizer,
        notes=_notes(data, result, model, free, to_fix, increase, worse, vary, confounded))
    fit._provenance = FitResult._provenance_of(fit.source, s.to_dict(model), s.seed)
    return fit


def _statistics(result) -> dict:
    """Statistics of the final lmfit fit, JSON-ready."""
    return {"chisqr": float(result.chisqr), "redchi": float(result.redchi),
            "aic": float(result.aic), "bic": float(result.bic),
            "ndata": int(result.ndata), "nvarys": int(result.nvarys),
            "nfev": int(result.nfev), "success": bool(result.success),
            "message": str(result.message)}


def compare_models(data, models: Sequence[str] | None = None, **kwargs):
    """Fit several muscle models to the same data and tabulate how well each does.

    Parameters
    ----------
    data : ForceData
        Measurements (see :func:`fit_muscle`).
    models : sequence of str, optional
        Model names; all of :data:`pamident.muscle.models.MODELS` by default.
    **kwargs
        Passed to :func:`fit_muscle` (``error``, ``loss``, ``seed``, ...).

    Returns
    -------
    table : pandas.DataFrame
        One row per model (index ``model``): ``n_params``, ``n_varied``,
        ``identified``, ``aic``, ``bic``, ``chisqr``, ``max_relative_error`` [-],
        ``rms_error_N`` [N]; sorted by AIC. ``table.attrs["fits"]`` holds the
        :class:`MuscleFit` of each model.

    Examples
    --------
    >>> from pamident.muscle.forcedata import read_pam_forces
    >>> data = read_pam_forces("data/pam_forces.csv")
    >>> table = compare_models(data, models=["exponential", "weibull"], starts=0)
    >>> list(table.index), "bic" in table.columns
    (['exponential', 'weibull'], True)
    """
    import pandas as pd

    from pamident.muscle.models import MODELS

    names = list(models) if models is not None else list(MODELS)
    rows, fits = [], {}
    for name in names:
        fit = fit_muscle(data, model=name, **kwargs)
        fits[name] = fit
        rows.append({"model": name, "n_params": len(fit.model.specs),
                     "n_varied": fit.statistics["nvarys"],
                     "identified": fit.identifiability.identified,
                     "aic": fit.aic, "bic": fit.bic, "chisqr": fit.chisqr,
                     "max_relative_error": fit.max_relative_error,
                     "rms_error_N": fit.rms_error_N})
    table = pd.DataFrame(rows).set_index("model").sort_values("aic")
    table.attrs["fits"] = fits
    return table

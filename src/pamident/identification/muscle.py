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
from pamident.identification._musclestages import (
    _check_choice,
    _final_fit,
    _identifiability,
    _initial_parameters,
    _lsq,
    _notes,
    _resolve,
    _scatter,
    _statistics,
    _uncertainty,
)
from pamident.identification.adequacy import Adequacy, assess
from pamident.identification.hysteresis import HYSTERESIS, HystereticModel, band_newtons
from pamident.identification.identifiability import PRIOR_ORDER, Identifiability, most_degenerate
from pamident.identification.multistart import local_fit, multistart, values_of
from pamident.identification.problem import ERRORS, LOSSES, CurveError, MuscleProblem
from pamident.identification.progress import Progress, span, step
from pamident.identification.result import FitResult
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
    hysteresis : bool
        Whether the loading/unloading band was fitted
        (:mod:`pamident.identification.hysteresis`).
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
    hysteresis: bool = False

    def fit_model(self) -> MuscleModel:
        """The model the fit varied: the muscle model, with χ when the band was fitted."""
        model = get_model(self.model)
        return HystereticModel(model) if self.hysteresis else model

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
                "max_rel_stderr": self.max_rel_stderr, "hysteresis": self.hysteresis}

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
        hysteresis = bool(data.get("hysteresis", False))
        if hysteresis and not isinstance(model, HystereticModel):
            model = HystereticModel(model)
        conv = lambda d: {k: model.spec(k).from_json(v) for k, v in d.items()}  # noqa: E731
        return cls(str(data["model"]), str(data["error"]), str(data["loss"]),
                   float(data["f_scale"]), int(data["starts"]), int(data["seed"]),
                   conv(data["fix"]), conv(data["priors"]), tuple(data["prior_order"]),
                   float(data["rcond"]), float(data["max_rel_stderr"]), hysteresis)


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
    adequacy : Adequacy or None
        Whether the model describes the data: the lack-of-fit verdict
        (:mod:`pamident.identification.adequacy`).
    protocol : dict
        ``name`` (``isobaric``/``isometric``), ``curves`` and the ``binning`` of a
        continuous sweep (or ``None``).
    band : dict or None
        The fitted hysteresis band in newtons (``max_half_width_N``, ``at_tension_N``);
        ``None`` without the hysteresis term.
    comparison : list of dict or None
        With model choice (:func:`pamident.identification.selection.select_model`): one
        entry per model tried (``model``, ``aic``, ``bic``, ``rms_error_N``,
        ``max_relative_error``, ``n_varied``, ``lack_of_fit``, ``chosen``).
    alternatives : dict or None
        The fits of every model tried, by name (in memory only; not written to JSON).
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
    adequacy: Adequacy | None = None
    protocol: dict = field(default_factory=lambda: {"name": "isobaric", "curves": 0,
                                                    "binning": None})
    band: dict | None = None
    comparison: list | None = None
    alternatives: dict | None = field(default=None, repr=False, compare=False)

    @property
    def model(self) -> MuscleModel:
        """The fitted muscle model."""
        return self.muscle.model

    @property
    def lack_of_fit(self) -> bool:
        """True when the residuals show structure the noise cannot explain."""
        return bool(self.adequacy is not None and self.adequacy.lack_of_fit)

    def specs(self):
        """Specs of the fitted parameters: the model's, and χ with the hysteresis term."""
        return self.model.specs + ((HYSTERESIS,) if self.settings.hysteresis else ())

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
        shared = self._shared_payload()
        # ``params`` is the muscle (``Muscle.from_dict``); χ has its own key
        chi = shared["params"].pop(HYSTERESIS.name, None)
        return {
            "model": self.model.name,
            **shared,
            "constants": self.muscle.constants_json(),
            "protocol": dict(self.protocol),
            "per_pressure": self.per_pressure,
            "per_curve": [c.to_dict() for c in self.per_curve],
            "correlations": self.correlations,
            "hysteresis": None if chi is None else {
                **chi, "term": "tension x (1 + s*chi), s = +1 loading, -1 unloading",
                **(self.band or {})},
            "adequacy": None if self.adequacy is None else self.adequacy.to_dict(),
            "comparison": self.comparison,
            "settings": self.settings.to_dict(self.settings.fit_model()),
        }

    @classmethod
    def _from_payload(cls, payload, provenance):
        muscle = Muscle.from_dict(payload)
        settings = FitSettings.from_dict(payload["settings"], muscle.model)
        fit_model = settings.fit_model()
        chi = payload.get("hysteresis")
        if chi is not None:
            payload = {**payload, "params": {**payload["params"], HYSTERESIS.name: chi}}
        adequacy = payload.get("adequacy")
        fit = cls(muscle=muscle, **cls._shared_fields(payload, fit_model.specs),
                  correlations=dict(payload.get("correlations", {})),
                  per_curve=[CurveError.from_dict(c) for c in payload.get("per_curve", [])],
                  per_pressure=list(payload["per_pressure"]),
                  identifiability=Identifiability.from_dict(payload["identifiability"],
                                                            fit_model.spec),
                  data=None, settings=settings, fitted_force=None, source=payload.get("source"),
                  adequacy=None if adequacy is None else Adequacy.from_dict(adequacy),
                  protocol=dict(payload.get("protocol") or {"name": "isobaric", "curves": 0,
                                                            "binning": None}),
                  band=None if chi is None else {k: chi[k] for k in ("max_half_width_N",
                                                                     "at_tension_N") if k in chi},
                  comparison=payload.get("comparison"))
        fit._provenance = provenance
        return fit

    def _problem(self, data) -> MuscleProblem:
        return MuscleProblem(data, self.settings.fit_model(), self.muscle.geometry,
                             self.settings.error)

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
        n_single = len(self.per_curve) - n_pair
        where = self.source if self.source else "in memory"
        binning = self.protocol.get("binning")
        binned = (f" (a sweep of {binning['samples']} samples binned in {binning['width']:g} "
                  f"{binning['unit']} bins)" if binning else "")
        if self.protocol.get("name") == "isometric":
            return (f"{where}: isometric tests, {n_pair} pair and {n_single} single-muscle "
                    f"curve(s) at held lengths, {self.statistics['ndata']} points{binned}")
        return (f"{where}: {n_pair} pair curve(s), {n_single} single-muscle isobar(s), "
                f"{self.statistics['ndata']} points{binned}")

    def _settings_text(self):
        s = self.settings
        return (f"error {s.error}, loss {s.loss}"
                + (f" (f_scale {s.f_scale:.3g})" if s.loss != "linear" else "")
                + f", {s.starts} start(s), seed {s.seed}")

    def _error_lines(self):
        lines = [f"max relative error {100 * self.max_relative_error:.2f} % of the curve's "
                 f"force range; rms error {self.rms_error_N:.3g} N"]
        if self.protocol.get("name") == "isometric":
            lines.append(f"  {'curve':>8} {'z [mm]':>8} {'max rel. err [%]':>17} {'rms [N]':>9}")
            for c in self.per_curve:
                what = "pair" if c.muscle == 0 else f"muscle {c.muscle}"
                lines.append(f"  {what:>8} {c.displacement_mm:>8.4g} "
                             f"{100 * c.max_relative_error:>17.2f} {c.rms_error_N:>9.3g}")
        else:
            lines.append(f"  {'p [bar]':>8} {'max rel. err [%]':>17} {'rms [N]':>9}")
            for row in self.per_pressure:
                lines.append(f"  {row['pressure_bar']:>8.3g} "
                             f"{100 * row['max_relative_error']:>17.2f} {row['rms_error_N']:>9.3g}")
        if self.band is not None:
            chi = self.values[HYSTERESIS.name]
            lines.append(f"hysteresis: tension x (1 ± {chi:.3g}) on loading/unloading, a band of "
                         f"± {self.band['max_half_width_N']:.3g} N at the largest tension "
                         f"({self.band['at_tension_N']:.4g} N)")
        return lines

    def _warning_lines(self):
        if not self.lack_of_fit:
            return []
        better = self.adequacy.better_model if self.adequacy is not None else None
        return [f"WARNING: the {self.model.name} model does not describe these data (lack of "
                "fit, see below)" + (f"; the {better} model does — use --model {better}"
                                     if better else "")]

    def _verdict_lines(self):
        lines = [] if self.adequacy is None else ["", self.adequacy.sentence]
        if self.comparison:
            lines += ["", "model choice by BIC (lowest first):",
                      f"  {'model':<21} {'BIC':>10} {'AIC':>10} {'rms [N]':>8} "
                      f"{'max rel. [%]':>12}  lack of fit"]
            for row in self.comparison:
                mark = "*" if row.get("chosen") else " "
                lines.append(f"{mark} {row['model']:<21} {row['bic']:>10.1f} {row['aic']:>10.1f} "
                             f"{row['rms_error_N']:>8.3g} {100 * row['max_relative_error']:>12.2f}"
                             f"  {'yes' if row.get('lack_of_fit') else 'no'}")
        return lines


# --------------------------------------------------------------------------------------
# Stages of the fit
# --------------------------------------------------------------------------------------
def _result(problem: MuscleProblem, values, stderr, vary, correl, ident, result,
            s: FitSettings, **extra) -> MuscleFit:
    """The fit record: the muscle (without the band), its errors, the verdict (stage 4)."""
    base, data = problem.base, problem.data
    fitted = problem.predict(values)
    per_curve = problem.curve_errors(fitted)
    d = fitted - problem.force
    return MuscleFit(
        muscle=Muscle(base, {k: values[k] for k in base.param_names}, problem.geometry),
        values=values, stderr=stderr, vary=vary,
        correlations=correl, per_curve=per_curve, per_pressure=problem.per_pressure(fitted),
        max_relative_error=float(max(c.max_relative_error for c in per_curve)),
        rms_error_N=float(np.sqrt(np.mean(d**2))), max_error_N=float(np.max(np.abs(d))),
        statistics=_statistics(result), identifiability=ident, data=data, settings=s,
        fitted_force=fitted, source=getattr(data, "source", None), result=result,
        adequacy=assess(problem, fitted, int(result.nvarys), base.name),
        protocol={"name": problem.protocol, "curves": len(problem.curves),
                  "binning": getattr(data, "binning", None)},
        band=(band_newtons(values["hysteresis"], problem.total_tension(values))
              if s.hysteresis else None), **extra)


def _fit_model(model, hysteresis: bool, data) -> MuscleModel:
    """The model to vary: the muscle model, wrapped with χ for the hysteresis term."""
    base = get_model(model)
    base = base.base if isinstance(base, HystereticModel) else base
    if hysteresis and not np.any(np.asarray(getattr(data, "branch", [""])) != ""):
        raise UsageError("the hysteresis term needs loading and unloading branches; these "
                         "data have no branch column")
    return HystereticModel(base) if hysteresis else base


def _settings(model, fix, priors, error, loss, f_scale, starts, seed, prior_order, rcond,
              max_rel_stderr, hysteresis=False) -> FitSettings:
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
                       prior_order=order, rcond=rcond, max_rel_stderr=max_rel_stderr,
                       hysteresis=bool(hysteresis))


def fit_muscle(data, *, model: str | MuscleModel = "exponential",
               fix: Mapping[str, float] | None = None,
               priors: Mapping[str, float] | None = None,
               params=None,
               error: str = "relative", loss: str = "linear", f_scale: float | None = None,
               starts: int = 4, seed: int = 0,
               geometry: MuscleGeometry | None = None,
               prior_order: Sequence[str] | None = None,
               rcond: float = 1e-6, max_rel_stderr: float = 2.0,
               hysteresis: bool = False, progress: Progress | None = None) -> MuscleFit:
    """Fit a muscle model to force data, all curves at once, and say what is determined.

    Parameters
    ----------
    data : ForceData
        Measurements (:func:`pamident.muscle.forcedata.read_pam_forces`): SI arrays
        ``pressure`` (gauge) [Pa], ``z`` [m], ``force`` [N], ``muscle`` (0 pair, 1, 2)
        and ``curves()``.
    model : str or MuscleModel
        A key of :data:`pamident.muscle.models.ALL_MODELS`.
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
    hysteresis : bool
        Fit the loading and unloading branches with the hysteresis term χ
        (:mod:`pamident.identification.hysteresis`); the muscle returned is the model
        without the band.
    progress : callable, optional
        ``progress(fraction, label)`` after each step (:mod:`pamident.identification.progress`).

    Returns
    -------
    MuscleFit
        With the lack-of-fit verdict in ``adequacy``
        (:func:`pamident.identification.adequacy.assess`).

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
    model = _fit_model(model, hysteresis, data)
    s = _settings(model, fix, priors, error, loss, f_scale, starts, seed, prior_order, rcond,
                  max_rel_stderr, hysteresis)
    geometry = geometry or getattr(data, "geometry", None) or MuscleGeometry()
    problem, params0, free = _problem(data, model, geometry, params, s)
    runs = multistart(problem.residual, params0, free, starts=s.starts, seed=s.seed,
                      spec_of=model.spec, progress=span(progress, 0, 0.9))  # 1: global stage
    if not runs:
        raise RunError("the fit did not produce a finite result from any start; "
                       "check the data units and the model bounds")
    sigma, f_scale = _scatter(problem, runs, len(free), s)
    step(progress, 0.9, "identifiability and final fit")              # 2: analysis
    analysis = most_degenerate(problem.residual, runs, free, sigma, s.rcond,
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
    fit = _result(problem, values, stderr, vary, correl, ident, result, s,
                  minimizer=minimizer, starts=_start_records(runs, free),
                  notes=_notes(data, result, model, free, to_fix, increase, worse, vary,
                               confounded))
    fit._provenance = FitResult._provenance_of(fit.source, s.to_dict(model), s.seed)
    step(progress, 1.0, "done")
    return fit


def _problem(data, model, geometry, params, s: FitSettings):
    """The residual, the start parameters and the varied names; refuses too few points."""
    problem = MuscleProblem(data, model, geometry, s.error)
    params0 = _initial_parameters(model, params, s.fix)
    free = [k for k, p in params0.items() if p.vary and not p.expr]
    if problem.n <= len(free):
        raise DataError(f"{problem.n} data points cannot determine {len(free)} parameters")
    return problem, params0, free


def _start_records(runs, free) -> list[dict]:
    """``start``, ``cost`` and ``end`` values of every local fit of the global stage."""
    return [{"start": r.start, "cost": r.cost,
             "end": {k: float(r.result.params[k].value) for k in free}} for r in runs]


def compare_models(data, models: Sequence[str] | None = None, **kwargs):
    """Fit several muscle models to the same data and tabulate how well each does.

    Parameters
    ----------
    data : ForceData
        Measurements (see :func:`fit_muscle`).
    models : sequence of str, optional
        Model names; all of :data:`pamident.muscle.models.MODELS` (the models linear in
        pressure) by default — :data:`~pamident.muscle.models.ALL_MODELS` adds the
        threshold models (model choice by BIC: :func:`pamident.identification.selection.select_model`).
    **kwargs
        Passed to :func:`fit_muscle` (``error``, ``loss``, ``seed``, ...).

    Returns
    -------
    table : pandas.DataFrame
        One row per model (index ``model``): ``n_params``, ``n_varied``,
        ``identified``, ``aic``, ``bic``, ``chisqr``, ``max_relative_error`` [-],
        ``rms_error_N`` [N], ``lack_of_fit``; sorted by AIC. ``table.attrs["fits"]`` holds the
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
                     "rms_error_N": fit.rms_error_N, "lack_of_fit": fit.lack_of_fit})
    table = pd.DataFrame(rows).set_index("model").sort_values("aic")
    table.attrs["fits"] = fits
    return table

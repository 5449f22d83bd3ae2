"""Identification of the passive sub-system from a slow force–displacement loop (paper Fig. 2 [3]_).

The passive parts of the seat (springs, end-stop bumpers, friction of the mechanism,
:mod:`pamident.seat.passive`, ``docs/model/equation-of-motion.md#passive-forces``) are identified from a quasi-static
test: a test machine moves the body through a displacement cycle that goes into the bumpers
while a load cell measures the force needed to hold it,

    F_lc(z, ż) = −F_p(z, ż) = kc·z + sign(z)·[kb·(|z|−zb) + kb3·(|z|−zb)³]·[|z|>zb]
                 + cb·ż·[|z|>zb] + Fd0·tanh(ż/v0) + c·ż.

For fixed (zb, v0) the load-cell force is *linear* in (kc, kb, kb3, cb, Fd0, c), all ≥ 0.
:func:`fit_passive` uses that, as a pipeline of the stages of :mod:`pamident.identification`:

1. **Global first stage**: a grid of (zb, v0) with a non-negative linear least-squares
   solve at each node (variable projection [1]_, so no starting values are needed); the
   best nodes start bounded local fits of all parameters together
   (:func:`~pamident.identification.multistart.local_fits`, the muscle fit's too) [2]_.
2. **Model choice**: the same for a model without bumpers; whether the bumpers were reached
   at all is decided from the data (Akaike information criterion, contact samples, a
   stiffening above the noise). When they were not, the bumper parameters are reported as
   not identified and kept at the prior, never "fitted".
3. **Verdict** per parameter from its precision (:func:`fit_passive`, Notes), reported in
   the shared record :class:`~pamident.identification.identifiability.Identifiability` and
   the status words of every fit; the covariance is
   :func:`~pamident.identification.uncertainty.curve_covariance` (one curve).

The body mass m1 does not enter a quasi-static test (the inertial force m1·z̈ is far below
the friction), so it cannot be identified here: it is taken from the user (``mass``) or the
prior and the report says so. The test data are read by :mod:`pamident.seat.passive_data`
and the shipped synthetic loop comes from :mod:`pamident.seat.synthetic`.

References
----------
.. [1] G. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection
   method and its applications", Inverse Problems 19(2), R1–R26, 2003.
.. [2] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", doi:10.5281/zenodo.11813.
.. [3] I. Maciejewski et al., "Controller of Pneumatic Muscles Implemented in Active Seat
   Suspension", Appl. Sci. 14(14), 6385, 2024 (Fig. 2: force characteristics of the
   passive sub-system).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.errors import DataError, UsageError, positive_number
from pamident.identification.equation_error import (  # noqa: F401 (LINEAR, NONLINEAR re-exported)
    AIC_BUMPER,
    BUMPER,
    LINEAR,
    MIN_CONTACT,
    NONLINEAR,
    PARAMS,
    choose_bumper_model,
)
from pamident.identification.identifiability import Identifiability, verdict_sentence
from pamident.identification.problem import PassiveProblem, design_matrix  # noqa: F401
from pamident.identification.result import FitResult
from pamident.seat.passive import PassiveParams
from pamident.seat.passive_data import check_passive_frame, derive_velocity, read_passive_forces
from pamident.seat.synthetic import SYNTHETIC_TRUTH

__all__ = ["PassiveFit", "fit_passive"]

_STATUS_OF_VERDICT = {"determined": "fitted", "consistent with zero": "consistent with zero",
                      "poorly determined": "not identified", "not determined": "prior",
                      "fixed": "fixed", "prior": "prior"}


@dataclass
class PassiveFit(FitResult):
    """Result of :func:`fit_passive`: the identified passive sub-system.

    Parameters
    ----------
    values : dict
        Parameter values [SI] (the prior for parameters the data do not determine).
    stderr : dict
        Standard errors [SI] (None where not defined: fixed or not determined).
    vary : dict
        Whether each parameter was fitted.
    status : dict
        The passive fit's verdict per parameter (``determined``, ``consistent with
        zero``, ``poorly determined``, ``not determined``, ``fixed``, ``prior``); the
        status words shared with every fit are ``params[name].status``.
    notes : list of str
        Identifiability and protocol statements in words.
    correlations : dict
        Correlation coefficients of fitted parameters (``{a: {b: r}}``; the JSON keeps
        its ``"a,b"`` layout).
    rms_error_N : float
        Root-mean-square residual [N].
    max_error_N : float
        Largest absolute residual [N].
    max_relative_error : float
        Largest absolute residual over the range of the measured force [-].
    statistics : dict
        ``chisqr``, ``redchi``, ``aic``, ``bic``, ``ndata``, ``nvarys``, ``nfev``,
        ``success``, ``message`` of the chosen model.
    identifiability : Identifiability
        What the data determine, in the record of every fit (with ``bumpers_reached``,
        ``delta_aic_bumpers``, ``not_determined`` and ``notes`` added).
    bumpers_reached : bool
        Whether the data show bumper contact (decided from the data, see :func:`fit_passive`).
    delta_aic_bumpers : float or None
        AIC of the no-bumper model minus that of the bumper model.
    data : pandas.DataFrame or None
        The data fitted (checked, with velocity); ``None`` for a fit read from JSON (see
        ``require_data``).
    fitted_force : ndarray or None
        Model load-cell force at the data points [N].
    model_values : dict
        Load-cell parameters of the chosen model [SI] (no bumpers: kb = kb3 = cb = 0),
        which gave ``fitted_force``.
    prior : pamident.seat.passive.PassiveParams
        Prior (values used for what the data do not determine).
    fixed : dict
        Load-cell parameters fixed by the user [SI].
    settings : dict
        ``fix`` [SI], ``mass`` [kg] and ``smooth_s`` [s] as given.
    source : str
        Where the data came from.
    velocity_source : str
        Whether the velocity was measured or derived (and how).
    result : lmfit.minimizer.MinimizerResult
        The final lmfit fit (in fitting units: mm, mm/s, N).
    minimizer : lmfit.Minimizer
        Its minimizer (for :meth:`~pamident.identification.uncertainty.conf_interval`).
    """

    kind = "passive_fit"

    values: dict
    stderr: dict
    vary: dict
    status: dict
    notes: list
    correlations: dict
    rms_error_N: float
    max_error_N: float
    max_relative_error: float
    statistics: dict
    identifiability: Identifiability
    bumpers_reached: bool
    delta_aic_bumpers: float | None
    data: object = field(repr=False)
    fitted_force: np.ndarray | None = field(repr=False)
    model_values: dict = field(default_factory=dict)
    prior: PassiveParams = field(default_factory=PassiveParams)
    fixed: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    source: str = ""
    velocity_source: str = ""
    result: object = field(default=None, repr=False)
    minimizer: object = field(default=None, repr=False)

    @property
    def passive(self) -> PassiveParams:
        """The identified sub-system as :class:`~pamident.seat.passive.PassiveParams`, ready for the simulator
        (the passive part of a Seat)."""
        return PassiveParams(**{k: self.values[k] for k in PassiveParams.names()})

    @property
    def rms_error(self) -> float:
        """Alias of ``rms_error_N`` (the name of earlier versions)."""
        return self.rms_error_N

    @property
    def fitted(self) -> np.ndarray:
        """Alias of ``fitted_force`` (the name of earlier versions)."""
        self.require_data()
        assert self.fitted_force is not None  # require_data computes it
        return self.fitted_force

    def specs(self):
        """Specs of the passive parameters (:meth:`~pamident.params.ParamSet.specs`)."""
        return PassiveParams.specs()

    def plot(self, ax=None, **style):
        """Measured loop and fitted model, residuals and the friction curve (paper Fig. 2).

        Parameters
        ----------
        ax : sequence of 3 matplotlib.axes.Axes, optional
            Axes for the loop, the residuals and the friction curve.
        **style
            Passed to :func:`pamident.plotting.fitplot.passive_fit_plot`.

        Returns
        -------
        PamPlot
        """
        from pamident.plotting.fitplot import passive_fit_plot

        return passive_fit_plot(self, ax=ax, **style)

    # -- the protocol ---------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Key figures (see :meth:`~pamident.identification.result.FitResult.summary`) and the bumper decision."""
        return {**super().summary(), "bumpers_reached": bool(self.bumpers_reached),
                "delta_aic_bumpers": self.delta_aic_bumpers}

    def _payload(self) -> dict:
        """The JSON of ``pamident fit-passive --json`` (SI values)."""
        out = self._shared_payload()
        for k, entry in out["params"].items():
            entry["verdict"] = self.status[k]
        flat: dict[str, float] = {}
        for k in PARAMS:  # the "a,b" layout of earlier versions
            for other, r in self.correlations.get(k, {}).items():
                flat[",".join(sorted((k, other)))] = r
        return {**out, "passive": self.passive.as_dict(), "aic": self.aic, "bic": self.bic,
                "correlations": flat, "fixed": dict(self.fixed), "prior": self.prior.as_dict(),
                "velocity_source": self.velocity_source, "success": self.success,
                "message": self.message, "settings": dict(self.settings),
                "fitted_model": dict(self.model_values)}

    @classmethod
    def _from_payload(cls, payload, provenance):
        nested: dict[str, dict[str, float]] = {}
        for key, r in payload.get("correlations", {}).items():
            a, b = key.split(",")
            nested.setdefault(a, {})[b] = r
            nested.setdefault(b, {})[a] = r
        ident = payload["identifiability"]
        fit = cls(**cls._shared_fields(payload, PassiveParams.specs()),
                  status={k: e["verdict"] for k, e in payload["params"].items()},
                  correlations=nested, identifiability=Identifiability.from_dict(ident),
                  bumpers_reached=bool(ident["bumpers_reached"]),
                  delta_aic_bumpers=ident["delta_aic_bumpers"], data=None, fitted_force=None,
                  model_values=dict(payload["fitted_model"]),
                  prior=PassiveParams(**payload["prior"]), fixed=dict(payload["fixed"]),
                  settings=dict(payload["settings"]), source=payload.get("source") or "",
                  velocity_source=payload.get("velocity_source", ""))
        fit._provenance = provenance
        return fit

    def _measured_force(self):
        return self.require_data()["force_N"].to_numpy(dtype=float)

    def _read_data(self, path):
        return read_passive_forces(path, smooth_s=self.settings.get("smooth_s", 0.1))

    def _predict(self, data):
        problem = PassiveProblem(data["displacement_mm"].to_numpy(dtype=float),
                                 data["velocity_mps"].to_numpy(dtype=float) * 1e3,
                                 data["force_N"].to_numpy(dtype=float))
        return problem.predict(PassiveProblem.eng(self.model_values))

    def _fit_units(self):
        return dict(PassiveProblem.to_si)

    def _title(self):
        return "pamident fit-passive: passive sub-system (springs, end-stop bumpers, friction)"

    def _data_text(self):
        return (f"{self.source or 'in memory'}: one force–displacement loop, "
                f"{self.statistics['ndata']} points; velocity {self.velocity_source or 'measured'}")

    def _settings_text(self):
        fix = ", ".join(f"{k} = {v:g}" for k, v in self.fixed.items())
        given = self.settings.get("mass") is not None or "m1" in (self.settings.get("fix") or {})
        return (f"load-cell law fitted by least squares; fixed: {fix or 'none'}; "
                f"m1 = {self.values['m1']:g} kg ({'given' if given else 'prior'})")

    def _error_lines(self):
        lines = [f"rms error {self.rms_error_N:.3g} N, max error {self.max_error_N:.3g} N "
                 f"({100 * self.max_relative_error:.2f} % of the loop's force range)"]
        strong = []
        for a in PARAMS:
            for b, r in self.correlations.get(a, {}).items():
                if PARAMS.index(b) > PARAMS.index(a) and abs(r) > 0.9:
                    strong.append(f"{a},{b} {r:+.2f}")
        if strong:
            lines.append("strong correlations: " + ", ".join(sorted(strong)))
        return lines


# --------------------------------------------------------------------------------------
# Stages of the fit
# --------------------------------------------------------------------------------------
def _parse_fix(fix: Mapping[str, float] | None, prior: PassiveParams):
    """Fixed load-cell parameters in fitting units, and a mass given as ``m1``."""
    fix = dict(fix or {})
    mass = None
    out = {}
    for k, val in fix.items():
        if k == "m1":
            mass = float(val)
            continue
        if k not in PARAMS:
            raise UsageError(f"cannot fix {k!r}; passive parameters are m1, {', '.join(PARAMS)}")
        val = float(val)
        if not (math.isfinite(val) and val >= 0):
            raise UsageError(f"fixed value of {k} must be a finite number ≥ 0, got {val!r}")
        if k in ("zb", "v0") and val <= 0:
            raise UsageError(f"fixed value of {k} must be > 0")
        out[k] = val / PassiveProblem.to_si[k]
    return out, mass


def _as_frame(data, smooth_s: float):
    """A checked passive table with velocity, and where it came from."""
    if isinstance(data, (str, os.PathLike)):
        data = read_passive_forces(data, smooth_s=smooth_s)
        return data, data.attrs.get("source", "")
    attrs = dict(getattr(data, "attrs", {}))
    source = attrs.get("source", "")
    if "velocity_source" not in attrs:
        data = check_passive_frame(data, source or "passive data", smooth_s=smooth_s)
        data.attrs.update({k: v for k, v in attrs.items() if k not in data.attrs})
    return data, source


def _bumper_verdict(problem, best, fixed_eng, prior_eng, reached, delta, values_eng,
                    stderr_eng, vary, status) -> str:
    """Bumpers not reached: their parameters come from the prior. Returns the note."""
    zmax = float(np.max(np.abs(problem.z)))
    if reached:
        n_contact = int(np.sum(np.abs(problem.z) > values_eng["zb"]))
        return (f"Bumper contact detected: {n_contact} samples beyond zb, up to "
                f"{zmax - values_eng['zb']:.3g} mm penetration (ΔAIC {delta:.1f} against a "
                "model without bumpers)." if delta is not None else
                "Bumper parameters fixed by the user.")
    for k in BUMPER:
        vary[k] = False
        if k not in fixed_eng:
            status[k] = "not determined"
            stderr_eng[k] = None
            values_eng[k] = prior_eng[k]
    if "zb" not in fixed_eng and values_eng["zb"] <= zmax:
        values_eng["zb"] = zmax
        zb_text = f"set to the largest |z| reached, {zmax:.3g} mm"
    else:
        zb_text = f"kept at {values_eng['zb']:.3g} mm"
    if delta is None:
        why = "too few samples at large |z|"
    elif delta <= AIC_BUMPER:
        why = f"ΔAIC = {delta:.1f} ≤ {AIC_BUMPER:g}"
    else:
        why = (f"ΔAIC = {delta:.1f}, but no end stop with {MIN_CONTACT} or more samples "
               "beyond it whose elastic force stands out of the noise")
    return (f"The loop never reaches the bumpers (max |z| = {zmax:.3g} mm; no stiffening "
            f"beyond the linear spring, {why}): zb, kb, kb3 and cb are not determined by "
            f"these data and are taken from the prior (zb {zb_text}; the data only say "
            f"zb ≥ {zmax:.3g} mm). Run the test beyond the free stroke to identify them.")


def _precision_verdict(problem, fixed_eng, values_eng, stderr_eng, status, notes) -> None:
    """Verdict of every other parameter from its standard error; friction-design notes."""
    zmax = float(np.max(np.abs(problem.z)))
    v = problem.v
    vmax = float(np.max(np.abs(v)))
    for k in PARAMS:
        if k in status:
            continue
        if k in fixed_eng:
            status[k] = "fixed"
            stderr_eng[k] = None
            continue
        val, se = values_eng[k], stderr_eng[k]
        if k == "kb3":
            pen = max(zmax - values_eng["zb"], 1e-9)
            ref = values_eng["kb"] / pen**2 if values_eng["kb"] > 0 else abs(val)
        elif k == "c":
            ref = values_eng["fd0"] / vmax if values_eng["fd0"] > 0 else abs(val)
        else:
            ref = abs(val)
        if se is None:
            status[k] = "poorly determined"
        elif val - 2 * se <= 0 and k in LINEAR:
            status[k] = "consistent with zero"
        elif 2 * se < 0.5 * ref:
            status[k] = "determined"
        else:
            status[k] = "poorly determined"
    speeds = np.abs(v[v != 0])
    v0 = values_eng["v0"]
    if "v0" not in fixed_eng and np.quantile(speeds, 0.05) > 3 * v0:
        status["v0"] = "poorly determined"
        notes.append(f"Friction is saturated at every speed tested (slowest ≈ "
                     f"{np.quantile(speeds, 0.05):.3g} mm/s ≫ v0): v0 has only an upper bound; "
                     "add a slower run to resolve it.")
    if "c" not in fixed_eng and vmax < 3 * v0:
        notes.append("No speed well above v0 was tested, so viscous friction c cannot be "
                     "told apart from the dry level Fd0.")


def _mass_note(data, m1: float, given: bool, smooth_s: float) -> list[str]:
    """m1 cannot be identified; the inertial force the quasi-static model leaves out."""
    notes = [f"m1 = {m1:g} kg is {'given by the user' if given else 'the prior'}: a "
             "quasi-static test does not excite inertia, so the body mass cannot be "
             "identified from it."]
    if "time_s" in data.columns:
        # For information only: an ideal test machine leaves inertia out of the load-cell
        # force, a real one does not, and the reversals are where it would show.
        acc = derive_velocity(data["time_s"].to_numpy(), data["velocity_mps"].to_numpy(),
                              smooth_s=smooth_s)
        f_inertia = m1 * float(np.sqrt(np.mean(acc**2)))
        notes.append(f"Inertial force m1·z̈ of this record ≈ {f_inertia:.3g} N rms; the "
                     "quasi-static model leaves it out (compare it with the rms error).")
    return notes


def _identifiability(problem, status, values_si, stderr_si, fixed_eng, m1_given, reached,
                     delta, notes) -> Identifiability:
    """The passive verdicts in the record (and the sentence) of every fit."""
    analysed = tuple(k for k in PARAMS if k not in fixed_eng)
    confounded = [k for k in analysed if status[k] in ("not determined", "poorly determined")]
    fixed_by_user = {k: values_si[k] for k in PARAMS if k in fixed_eng}
    prior = {k: values_si[k] for k in PARAMS if status[k] == "not determined"}
    if m1_given:
        fixed_by_user["m1"] = values_si["m1"]
    else:
        prior["m1"] = values_si["m1"]
    ident = Identifiability(
        analysed=analysed, singular_values=[], null_directions=[],
        determined=[k for k in analysed if k not in confounded], confounded=confounded,
        resolved_by_prior=prior, carriers=[], fixed_by_user=fixed_by_user, combinations=[],
        structural=[], cost_increase=None,
        consistent_with_zero=[k for k in analysed if status[k] == "consistent with zero"],
        extra={"bumpers_reached": reached, "delta_aic_bumpers": delta,
               "not_determined": [k for k, s in status.items() if s in ("not determined", "prior")],
               "notes": list(notes)})
    reasons = {k: "bumpers not reached" for k in BUMPER}
    reasons["m1"] = "a quasi-static test does not excite inertia"
    spec = PassiveParams.spec
    zmax = float(np.max(np.abs(problem.z)))
    vmax = float(np.max(np.abs(problem.v)))
    ident.sentence = verdict_sentence(
        f"From these data (one force–displacement loop, {problem.n} points, |z| up to "
        f"{zmax:.3g} mm, |ż| up to {vmax:.3g} mm/s", ident, spec, subject="passive sub-system",
        reasons=reasons, undefined=[k for k in confounded if stderr_si[k] is None],
        advice="" if reached else "A test beyond the free stroke would identify the bumpers.")
    return ident


def fit_passive(data, *, fix: Mapping[str, float] | None = None, mass: float | None = None,
                prior: PassiveParams | None = None, smooth_s: float = 0.1) -> PassiveFit:
    """Identify springs, bumpers and friction from a slow force–displacement loop.

    Parameters
    ----------
    data : pandas.DataFrame or path-like
        A passive test (see :func:`pamident.seat.passive_data.read_passive_forces`); a path
        is read first.
    fix : mapping of str to float, optional
        Parameters held at given values [SI, the units of :class:`~pamident.seat.passive.PassiveParams`], e.g.
        ``{"zb": 0.018}``; ``m1`` here sets the mass like ``mass``.
    mass : float, optional
        Body mass m1 [kg] for the returned :class:`~pamident.seat.passive.PassiveParams` (not identifiable from a
        quasi-static test); the prior's when omitted.
    prior : pamident.seat.passive.PassiveParams, optional
        Values for what the data do not determine (default: the seat's defaults with linear
        buffers, :data:`pamident.seat.synthetic.SYNTHETIC_TRUTH` — the simplest buffer law;
        the default seat's progressive kb3 is inferred for the simulated seat from the
        paper's text, not a prior on a measured loop).
    smooth_s : float
        Smoothing window [s] if the velocity has to be derived.

    Returns
    -------
    PassiveFit

    Notes
    -----
    Stage 1 scans 36 × 24 nodes of (zb, v0) with a non-negative least-squares solve of the
    six linear parameters at each; stage 2 refines the three best nodes with lmfit
    (``least_squares``, bounds ≥ 0) and keeps the best. The same is done for a model
    without bumpers; the bumpers count as reached only if at least 10 samples lie beyond
    the fitted zb, the bumper model lowers the AIC by more than 10 and its elastic force
    at the deepest penetration exceeds 3× the rms residual (a bumper must stiffen; a
    damping-only one is what a fit makes of reversals smeared by a derived velocity).
    Verdicts per parameter (``PassiveFit.status``): *determined* (status ``fitted``)
    when 2·stderr < half the parameter's scale (its value; for kb3 the value that would
    double the bumper force at the deepest penetration, for c the value that would double
    the friction at the highest speed), *consistent with zero* when the value is within
    2·stderr of its bound 0, else *poorly determined* (status ``not identified``).

    Examples
    --------
    >>> from pamident.seat.synthetic import synthesize_passive_loop
    >>> loop, truth = synthesize_passive_loop(seed=3, speeds=(0.005, 0.05), fs=25.0)
    >>> fit = fit_passive(loop)
    >>> abs(fit.passive.kc / truth["params"]["kc"] - 1) < 0.02    # spring rate within 2 %
    True
    """
    prior = SYNTHETIC_TRUTH if prior is None else prior
    data, source = _as_frame(data, smooth_s)
    fixed_eng, fix_mass = _parse_fix(fix, prior)
    m1_given = mass is not None or fix_mass is not None
    m1 = positive_number(mass if mass is not None else fix_mass if fix_mass is not None
                         else prior.m1, "mass [kg]")
    problem = PassiveProblem(data["displacement_mm"].to_numpy(dtype=float),
                             data["velocity_mps"].to_numpy(dtype=float) * 1e3,
                             data["force_N"].to_numpy(dtype=float))
    if not np.any(problem.v != 0):
        raise DataError(f"{source or 'passive data'}: the body never moves (velocity is zero "
                        "everywhere); friction cannot be identified")
    prior_eng = PassiveProblem.eng(prior.as_dict())
    best, reached, delta = choose_bumper_model(problem, fixed_eng, prior_eng)       # stages 1, 2

    values_eng, stderr_eng = dict(best.values), dict(best.stderr)            # stage 3
    vary = {k: k not in fixed_eng for k in PARAMS}
    status: dict[str, str] = {}
    notes = [_bumper_verdict(problem, best, fixed_eng, prior_eng, reached, delta, values_eng,
                             stderr_eng, vary, status)]
    _precision_verdict(problem, fixed_eng, values_eng, stderr_eng, status, notes)
    values_si = PassiveProblem.si(values_eng)
    # Fixed values exactly as given (not through the mm/N fitting units and back).
    values_si.update({k: float(v) for k, v in (fix or {}).items() if k in PARAMS})
    values_si["m1"] = m1
    stderr_si = {k: (None if stderr_eng.get(k) is None else stderr_eng[k] * PassiveProblem.to_si[k])
                 for k in PARAMS}
    stderr_si["m1"], status["m1"], vary["m1"] = None, "prior", False
    notes += _mass_note(data, m1, m1_given, smooth_s)
    ident = _identifiability(problem, status, values_si, stderr_si, fixed_eng, m1_given,
                             reached, delta, notes)
    fitted = problem.predict(best.values)
    y = problem.force
    settings = {"fix": {k: float(v) for k, v in (fix or {}).items()}, "mass": mass,
                "smooth_s": float(smooth_s)}
    n = problem.n
    fit = PassiveFit(
        values={k: values_si[k] for k in PassiveParams.names()},
        stderr={k: stderr_si[k] for k in PassiveParams.names()},
        vary={k: vary[k] for k in PassiveParams.names()},
        status={k: status[k] for k in PassiveParams.names()}, notes=notes,
        correlations=best.correl, rms_error_N=float(np.sqrt(np.mean((fitted - y) ** 2))),
        max_error_N=float(np.max(np.abs(fitted - y))),
        max_relative_error=float(np.max(np.abs(fitted - y)) / max(np.ptp(y), 1e-300)),
        statistics=best.statistics(n), identifiability=ident, bumpers_reached=reached,
        delta_aic_bumpers=None if delta is None else float(delta), data=data,
        fitted_force=fitted, model_values=PassiveProblem.si(best.values), prior=prior,
        fixed={k: values_si[k] for k in fixed_eng}, settings=settings, source=str(source),
        velocity_source=data.attrs.get("velocity_source", ""), result=best.result,
        minimizer=best.minimizer)
    fit._provenance = FitResult._provenance_of(source, {**settings, "prior": prior.to_dict()},
                                               None)
    return fit

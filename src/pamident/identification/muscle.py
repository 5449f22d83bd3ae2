"""Identification of the muscle parameters from force–displacement–pressure data.

:func:`fit_muscle` fits the parameters of one muscle model (:data:`pamident.muscle.models.MODELS`)
to every curve of a :class:`pamident.muscle.forcedata.ForceData` at once — the paper's
equal-pressure pair tests and, when present, single-muscle isobars — with one set of
shared parameters, as the paper does for its Fig. 3 [1]_. The steps:

1. **Residual.** One residual vector over all curves (lmfit has no multi-dataset API, so
   the curves are stacked into one :class:`lmfit.Minimizer`). With ``error="relative"``
   (the paper's criterion) each residual is divided by the force range of its curve
   (DESIGN §3.3 item 2: the pair force vanishes at z = 0, so a pointwise relative error
   would be unbounded there); ``error="absolute"`` keeps newtons.
2. **Global first stage.** A scrambled Sobol sample of the parameter box (log-uniform for
   bounds spanning more than a decade) is screened, and the best few distinct points plus
   the given initial values are polished by bounded least squares; the best one wins. A
   bad initial guess therefore does not matter.
3. **Identifiability from the data.** The sensitivity of the residuals to the logarithm of
   each parameter (the scaled Jacobian) is decomposed by SVD at every start that ended
   inside the best fit's joint 95 % confidence region (Δχ² < χ²₀.₉₅(n)); the most
   degenerate of these equally good solutions counts, because near a kink of the model
   (a muscle going slack at maximum contraction) the local sensitivity at the best point
   can miss a flat valley that the other solutions reveal. A direction is not determined
   when its singular value is below ``rcond`` × the largest (flat), or when the noise
   gives it a standard error above ``max_rel_stderr`` in ln-parameter units (weak,
   "practical" non-identifiability [2]_). Parameters in a flat direction, dominating a
   weak one, or with a marginal ln-standard error above ``max_rel_stderr`` are not
   identified. Confounded parameters are fixed at documented priors (``priors``), in the
   order of :data:`PRIOR_ORDER`, while that removes undetermined directions, and the rest
   are fitted given them; for flat directions the fitted force curves are unchanged.
   Not-identified parameters are reported with ``stderr = None``, and the determined
   combination (for the exponential model on pair data: νm and the lumped gain
   G = :meth:`~pamident.muscle.models.ExponentialModel.lumped_gain`) is named, with its value and
   standard error (delta method).
4. **Final fit** of the reduced problem with the requested loss (``soft_l1``/``huber``
   through :func:`scipy.optimize.least_squares`) in one lmfit Minimizer. Its covariance is
   replaced by a sandwich estimate that gives each curve its own scatter (the relative
   criterion weights curves by force range, not noise, so lmfit's single χ²ᵣ scaling
   mis-states the errors), with robust (MAD) scatters for a robust loss. ``conf_interval``
   is fragile with bounds (lmfit issues #64, #308, #936) and is only offered, guarded, by
   :meth:`MuscleFit.conf_interval`.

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
.. [3] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", Zenodo, doi:10.5281/zenodo.11813.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from pamident.errors import DataError, RunError, UsageError
from pamident.units import BAR
from pamident.muscle.models import ExponentialModel, Muscle, MuscleGeometry, MuscleModel, get_model

#: Order in which confounded parameters are resolved by their priors, per model: the
#: parameters with a physical prior first (braid angle, maximum contraction), so that
#: the purely empirical scaling μm is the one fitted. Models not listed use the order
#: of their ``specs``.
PRIOR_ORDER: dict[str, tuple[str, ...]] = {
    "exponential": ("beta_m", "eta_m", "mu_m", "nu_m"),
    "weibull": ("beta_m", "eta_m", "mu_m", "nu_m"),
    "tondu_lopez": ("alpha_0", "k"),
}

#: Why a prior value is reasonable, by (model, parameter); used in the report.
PRIOR_REASONS: dict[tuple[str, str], str] = {
    ("exponential", "beta_m"): "braid angle of the sleeve",
    ("exponential", "eta_m"): "maximum contraction of about 25 %",
    ("exponential", "mu_m"): "model default",
    ("weibull", "beta_m"): "braid angle of the sleeve",
    ("tondu_lopez", "alpha_0"): "braid angle of the sleeve",
    ("chou_hannaford", "alpha_0"): "braid angle of the sleeve",
}

ERRORS = ("relative", "absolute")
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")

#: Points of the Sobol screening per varied parameter (at least 64 in all).
_SCREEN_PER_PARAM = 32
#: Weight in an undetermined direction (unit vector in ln-parameter space) above which a
#: parameter counts as confounded.
_WEIGHT = 0.01
#: Tolerance (ftol, xtol, gtol) of the local fits of the global stage.
_STAGE1_TOL = 1e-6
#: Evaluations per (varied parameter + 1) allowed to each local fit of the global stage.
_STAGE1_NFEV = 40
#: Log-step of the central-difference sensitivity.
_LOG_STEP = 1e-4


# --------------------------------------------------------------------------------------
# Named combinations of parameters (what pair or isobar data determine)
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Combination:
    """A named function of the parameters that data may determine when they cannot.

    Parameters
    ----------
    name : str
        Identifier (JSON key).
    symbol : str
        Symbol used in the report.
    description : str
        The formula in words.
    unit : str
        Unit of :attr:`display_scale` × value.
    display_scale : float
        Factor from SI to ``unit``.
    params : tuple of str
        Parameters it depends on.
    func : callable
        ``func(geometry, values) -> float`` [SI] with ``values`` a dict of all parameters.
    """

    name: str
    symbol: str
    description: str
    unit: str
    display_scale: float
    params: tuple[str, ...]
    func: Callable[[MuscleGeometry, Mapping[str, float]], float]


def _braid_ratio(geometry, v):
    return ExponentialModel.braid_term(v["beta_m"]) / v["mu_m"]


def _weibull_ratio(geometry, v):
    return (1.0 - 2.0 * math.tan(v["beta_m"]) ** 2) / v["mu_m"]


def _tl_pair_gain(geometry, v):
    # Pair force of Tondu–Lopez at equal pressure: (π/4)dm²·p·(3/tan²α0)·4k·z/lm0.
    return 3.0 * v["k"] / math.tan(v["alpha_0"]) ** 2


#: Combinations tried when parameters are confounded, per model (fewest parameters first).
COMBINATIONS: dict[str, tuple[Combination, ...]] = {
    "exponential": (
        Combination("braid_ratio", "K", "(2/tan²βm − 1)/μm", "-", 1.0,
                    ("beta_m", "mu_m"), _braid_ratio),
        Combination("lumped_gain", "G",
                    "(π/4)·dm²·(2/tan²βm − 1)/μm·exp((1 − ηm)·lm0/νm)", "N/bar", BAR,
                    ("beta_m", "mu_m", "eta_m", "nu_m"),
                    lambda g, v: ExponentialModel.lumped_gain(g, **v)),
    ),
    "weibull": (
        Combination("braid_ratio", "K", "(1 − 2·tan²βm)/μm", "-", 1.0,
                    ("beta_m", "mu_m"), _weibull_ratio),
    ),
    "tondu_lopez": (
        Combination("pair_gain", "a·k", "3·k/tan²α0", "-", 1.0, ("alpha_0", "k"), _tl_pair_gain),
    ),
}


def _eng(spec) -> tuple[float, str]:
    """Engineering display scale and unit of a parameter (° for angles, mm for lengths)."""
    if spec.unit == "rad":
        return 180.0 / math.pi, "°"
    if spec.unit == "m":
        return 1e3, "mm"
    return 1.0, "-" if spec.unit in ("1", "") else spec.unit


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


# --------------------------------------------------------------------------------------
# The least-squares problem
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CurveError:
    """Fit error of one measured curve.

    Parameters
    ----------
    muscle : int
        0 for the pair, 1 or 2 for a single-muscle isobar.
    pressure_bar : float
        Gauge pressure of the curve [bar].
    n : int
        Number of points.
    force_range_N : float
        Range of the measured force, the normaliser of the relative error [N].
    max_relative_error : float
        max |fit − measured| / force range [-].
    rms_error_N : float
        Root-mean-square of fit − measured [N].
    """

    muscle: int
    pressure_bar: float
    n: int
    force_range_N: float
    max_relative_error: float
    rms_error_N: float

    def to_dict(self) -> dict:
        """The curve's entry of the JSON ``per_curve`` list."""
        return {"muscle": "pair" if self.muscle == 0 else self.muscle,
                "pressure_bar": self.pressure_bar, "n": self.n,
                "force_range_N": self.force_range_N,
                "max_relative_error": self.max_relative_error,
                "rms_error_N": self.rms_error_N}


class _Problem:
    """Stacked residual of all curves for one model (SI values in, residuals out)."""

    def __init__(self, data, model: MuscleModel, geometry: MuscleGeometry, error: str):
        self.data = data
        self.model = model
        self.geometry = geometry
        self.error = error
        pressure = np.asarray(data.pressure, dtype=float)
        z = np.asarray(data.z, dtype=float)
        self.force = np.asarray(data.force, dtype=float)
        muscle = np.asarray(data.muscle, dtype=int)
        self.n = self.force.size
        self.p_abs = pressure + geometry.p0
        # Muscle 1 pulls forward and is at lm0 − z, muscle 2 at lm0 + z (DESIGN §3.3 item 1).
        self.i1 = np.flatnonzero((muscle == 0) | (muscle == 1))
        self.i2 = np.flatnonzero((muscle == 0) | (muscle == 2))
        self.sign1 = np.where(muscle[self.i1] == 0, -1.0, 1.0)
        self.l1 = geometry.l_m0 - z[self.i1]
        self.l2 = geometry.l_m0 + z[self.i2]
        self.curves = []
        scale = np.ones(self.n)
        for m, p, mask in data.curves():
            idx = np.flatnonzero(mask)
            f = self.force[idx]
            rng = float(np.ptp(f)) if idx.size else 0.0
            if not rng > 0:
                rng = max(float(np.max(np.abs(f))) if idx.size else 0.0, 1.0)
            self.curves.append((int(m), float(p), idx, rng))
            if error == "relative":
                scale[idx] = rng
        self.scale = scale

    def predict(self, values: Mapping[str, float]) -> np.ndarray:
        """Model force of every row [N] (pair: load-cell convention F2 − F1)."""
        g, m = self.geometry, self.model
        out = np.zeros(self.n)
        out[self.i2] += m.force(self.p_abs[self.i2], self.l2, g, **values)
        out[self.i1] += self.sign1 * m.force(self.p_abs[self.i1], self.l1, g, **values)
        return out

    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        return (self.predict(values) - self.force) / self.scale

    def curve_errors(self, fitted: np.ndarray) -> list[CurveError]:
        out = []
        for m, p, idx, rng in self.curves:
            d = fitted[idx] - self.force[idx]
            out.append(CurveError(m, p / BAR, int(idx.size), rng,
                                  float(np.max(np.abs(d)) / rng) if idx.size else float("nan"),
                                  float(np.sqrt(np.mean(d**2))) if idx.size else float("nan")))
        return out


def _rich_problem(problem: _Problem):
    """Pair curves and both isobars at 1–8 bar over the data's stroke (structural check)."""
    z_data = np.asarray(problem.data.z, dtype=float)
    z = np.linspace(z_data.min(), z_data.max(), 25)
    pressures = np.linspace(1.0, 8.0, 8) * BAR
    P, M, Z = (a.ravel() for a in np.meshgrid(pressures, [0, 1, 2], z, indexing="ij"))
    blank = _Problem(_Design(P, Z, np.zeros_like(P), M), problem.model, problem.geometry,
                     "absolute")
    return blank, (P, Z, M)


class _Design:
    """Minimal force-data stand-in for a designed (not measured) set of rows."""

    def __init__(self, pressure, z, force, muscle):
        self.pressure, self.z, self.force, self.muscle = pressure, z, force, muscle

    def curves(self):
        keys = np.stack([self.muscle, self.pressure])
        for m, p in np.unique(keys, axis=1).T:
            yield int(m), float(p), (self.muscle == m) & (self.pressure == p)


# --------------------------------------------------------------------------------------
# Identifiability
# --------------------------------------------------------------------------------------
@dataclass
class Identifiability:
    """What the data determine, worked out from the scaled sensitivity at the solution.

    Parameters
    ----------
    analysed : tuple of str
        Parameters varied in the analysis (not fixed by the user).
    singular_values : list of float
        Singular values of the log-scaled sensitivity, relative to the largest [-].
    null_directions : list of dict
        Unit vectors (in ln-parameter space) the data do not determine.
    determined : list of str
        Parameters determined individually.
    confounded : list of str
        Parameters with weight in a null direction (not identified; stderr None).
    resolved_by_prior : dict
        Confounded parameters fixed at their prior [SI].
    carriers : list of str
        Confounded parameters fitted given the priors (they carry the combination).
    fixed_by_user : dict
        Parameters fixed by the caller [SI].
    combinations : list of dict
        Determined combinations of the confounded parameters (name, formula, value,
        stderr, unit).
    structural : list of str
        Confounded parameters that stay confounded for pair and isobar data at all
        pressures: the model itself cannot separate them, whatever the data.
    cost_increase : float
        Relative increase of the cost caused by fixing at priors (0 for an exact
        null direction).
    sentence : str
        The whole statement in words.
    """

    analysed: tuple[str, ...]
    singular_values: list[float]
    null_directions: list[dict]
    determined: list[str]
    confounded: list[str]
    resolved_by_prior: dict[str, float]
    carriers: list[str]
    fixed_by_user: dict[str, float]
    combinations: list[dict]
    structural: list[str]
    cost_increase: float
    sentence: str = ""

    @property
    def identified(self) -> bool:
        """True when every analysed parameter is determined by the data."""
        return not self.confounded

    def to_dict(self, model: MuscleModel | None = None) -> dict:
        """JSON form; parameter values in JSON units when ``model`` is given.

        Parameters
        ----------
        model : MuscleModel, optional
            Converts values of parameters to the JSON units of its specs.
        """
        conv = (lambda k, v: model.spec(k).to_json(v)) if model else (lambda k, v: v)
        return {
            "identified": self.identified,
            "sentence": self.sentence,
            "determined": list(self.determined),
            "not_identified": list(self.confounded),
            "resolved_by_prior": {k: conv(k, v) for k, v in self.resolved_by_prior.items()},
            "fitted_given_priors": list(self.carriers),
            "fixed_by_user": {k: conv(k, v) for k, v in self.fixed_by_user.items()},
            "combinations": self.combinations,
            "structural": self.structural,
            "analysed": list(self.analysed),
            "relative_singular_values": list(self.singular_values),
            "null_directions": self.null_directions,
            "cost_increase": self.cost_increase,
        }

    def __str__(self) -> str:
        return self.sentence


def _log_jacobian(fun: Callable[[dict], np.ndarray], values: Mapping[str, float],
                  names: Sequence[str], step: float = _LOG_STEP) -> np.ndarray:
    """Central-difference d fun / d ln θ for the parameters ``names`` (others held)."""
    cols = []
    for name in names:
        v = float(values[name])
        if v > 0:
            hi, lo, width = v * math.exp(step), v * math.exp(-step), 2 * step
        else:  # not positive: absolute step, scaled like a log-derivative of 1
            hi, lo, width = v + step, v - step, 2 * step
        cols.append((fun({**values, name: hi}) - fun({**values, name: lo})) / width)
    return np.column_stack(cols) if cols else np.zeros((0, 0))


@dataclass(frozen=True)
class _Analysis:
    """SVD of the ln-scaled sensitivity ``jac`` [residual per unit ln θ]."""

    jac: np.ndarray
    rel_sv: np.ndarray          # singular values / largest
    null: np.ndarray            # orthonormal basis of the undetermined directions (columns)
    structural_weight: np.ndarray  # per parameter: weight in the flat (rcond) directions
    ln_stderr: np.ndarray       # per parameter: marginal stderr of ln θ over the other ones
    practical_weight: np.ndarray  # per parameter: largest weight in a weak direction

    @property
    def deficiency(self) -> int:
        return int(self.null.shape[1])


def _analyse(jac: np.ndarray, sigma: float, rcond: float, max_rel_stderr: float) -> _Analysis:
    """Which directions and parameters the data do not determine.

    A right-singular direction is not determined when its singular value is below
    ``rcond`` × the largest (flat: structural for these data), or when the residual
    scatter ``sigma`` gives it a standard error above ``max_rel_stderr`` in ln-parameter
    units (practical). A parameter is not identified when it has weight in a flat
    direction, or when its marginal standard error over the remaining directions exceeds
    ``max_rel_stderr``.
    """
    n = jac.shape[1] if jac.ndim == 2 else 0
    if jac.size == 0:
        z = np.zeros(n)
        return _Analysis(jac, np.zeros(0), np.zeros((n, 0)), z, z, z)
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    smax = s[0] if s[0] > 0 else 1.0
    rel = s / smax
    flat = rel < rcond
    with np.errstate(divide="ignore"):
        dir_stderr = np.where(s > 0, sigma / np.where(s > 0, s, 1.0), np.inf)
    null = flat | (dir_stderr > max_rel_stderr)
    v = vt.T
    weight = np.linalg.norm(v[:, flat], axis=1) if flat.any() else np.zeros(n)
    ln_se = np.sqrt(np.sum(v[:, ~flat] ** 2 * dir_stderr[~flat] ** 2, axis=1))
    weak = null & ~flat
    practical = np.max(np.abs(v[:, weak]), axis=1) if weak.any() else np.zeros(n)
    return _Analysis(jac, rel, v[:, null], weight, ln_se, practical)


def _not_identified(a: _Analysis, max_rel_stderr: float) -> np.ndarray:
    """Parameters in a flat direction, too uncertain, or dominating a weak direction."""
    return ((a.structural_weight > _WEIGHT) | (a.ln_stderr > max_rel_stderr)
            | (a.practical_weight > 0.5))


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


@dataclass
class MuscleFit:
    """Result of :func:`fit_muscle`: the fitted muscle, its uncertainty and its errors.

    Parameters
    ----------
    muscle : Muscle
        The fitted muscle, ready for the simulator.
    values : dict
        Parameter values [SI] (fitted, fixed or from priors).
    stderr : dict
        Standard errors [SI]; ``None`` where not defined (fixed, or not identified).
    vary : dict
        Whether each parameter was varied in the final fit.
    correlations : dict
        Correlation coefficients between identified parameters.
    per_curve : list of CurveError
        Errors per measured curve.
    per_pressure : list of dict
        ``pressure_bar``, ``max_relative_error`` [-], ``rms_error_N`` [N] per pressure.
    max_relative_error : float
        Largest per-curve relative error [-].
    rms_error_N : float
        RMS error over all points [N].
    statistics : dict
        ``chisqr``, ``redchi``, ``aic``, ``bic``, ``ndata``, ``nvarys``, ``nfev``,
        ``success``, ``message`` of the final lmfit fit (residuals as in ``error``).
    identifiability : Identifiability
        What the data determine and how the rest was resolved.
    data : ForceData
        The input measurements.
    settings : FitSettings
        The settings used.
    fitted_force : ndarray
        Model force at every data row [N].
    starts : list of dict
        The global stage: start values [SI] and the cost each local fit reached.
    result : lmfit.minimizer.MinimizerResult
        The final lmfit result (parameters, covariance, ...).
    minimizer : lmfit.Minimizer
        The final minimizer (for :meth:`conf_interval`).
    notes : list of str
        Things the user should know (convergence, bounds reached, data remarks).
    """

    muscle: Muscle
    values: dict
    stderr: dict
    vary: dict
    correlations: dict
    per_curve: list
    per_pressure: list
    max_relative_error: float
    rms_error_N: float
    statistics: dict
    identifiability: Identifiability
    data: object
    settings: FitSettings
    fitted_force: np.ndarray
    starts: list = field(default_factory=list)
    result: object = None
    minimizer: object = None
    notes: list = field(default_factory=list)

    @property
    def model(self) -> MuscleModel:
        """The fitted muscle model."""
        return self.muscle.model

    @property
    def aic(self) -> float:
        """Akaike information criterion of the final fit."""
        return self.statistics["aic"]

    @property
    def bic(self) -> float:
        """Bayesian information criterion of the final fit."""
        return self.statistics["bic"]

    @property
    def chisqr(self) -> float:
        """Sum of squared residuals (in the units of ``settings.error``)."""
        return self.statistics["chisqr"]

    def combination(self, name: str) -> dict:
        """A determined combination by name (e.g. ``"lumped_gain"``); KeyError if absent.

        Parameters
        ----------
        name : str
            Name of a :class:`Combination`.
        """
        for c in self.identifiability.combinations:
            if c["name"] == name:
                return c
        raise KeyError(name)

    # -- output -------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The JSON of ``pamident fit --json`` (DESIGN §5.2); loads with ``Muscle.from_dict``."""
        from pamident import __version__

        model = self.model
        params = {}
        for spec in model.specs:
            k = spec.name
            se = self.stderr.get(k)
            params[k] = {"value": spec.to_json(self.values[k]),
                         "stderr": None if se is None else spec.to_json(se),
                         "vary": bool(self.vary[k]),
                         "unit": spec.json_unit,
                         "status": self._status(k)}
        source = getattr(self.data, "source", None)
        return {
            "model": model.name,
            "params": params,
            "constants": self.muscle.constants_json(),
            "max_relative_error": self.max_relative_error,
            "rms_error_N": self.rms_error_N,
            "per_pressure": self.per_pressure,
            "per_curve": [c.to_dict() for c in self.per_curve],
            "identifiability": self.identifiability.to_dict(model),
            "correlations": self.correlations,
            "statistics": self.statistics,
            "settings": self.settings.to_dict(model),
            "notes": list(self.notes),
            "source": None if source is None else str(source),
            "pamident_version": __version__,
        }

    def _status(self, name: str) -> str:
        ident = self.identifiability
        if name in ident.fixed_by_user:
            return "fixed"
        if name in ident.resolved_by_prior:
            return "prior"
        if name in ident.carriers:
            return "fitted given priors"
        if name in ident.confounded:
            return "not identified"
        return "fitted"

    def report(self) -> str:
        """A printable table in engineering units (βm in °, νm in mm) and the verdict."""
        model = self.model
        data = self.data
        muscle = np.asarray(data.muscle)
        n_pair = sum(1 for c in self.per_curve if c.muscle == 0)
        n_iso = len(self.per_curve) - n_pair
        lines = [f"pamident fit: model {model.name} ({model.description})"]
        src = getattr(data, "source", None)
        lines.append(f"data: {src if src else 'in memory'}: {n_pair} pair curve(s), "
                     f"{n_iso} single-muscle isobar(s), {muscle.size} points")
        s = self.settings
        lines.append(f"error {s.error}, loss {s.loss}"
                     + (f" (f_scale {_fmt(s.f_scale, 3)})" if s.loss != "linear" else "")
                     + f", {s.starts} start(s), seed {s.seed}")
        lines.append("")
        lines.append(f"  {'parameter':<10} {'value':>12} {'stderr':>12}  {'unit':<5} status")
        for spec in model.specs:
            k = spec.name
            scale, unit = _eng(spec)
            se = self.stderr.get(k)
            se_txt = "—" if se is None else _fmt(se * scale, 3)
            lines.append(f"  {spec.symbol:<10} {_fmt(self.values[k] * scale, 6):>12} "
                         f"{se_txt:>12}  {unit:<5} {self._status(k)}")
        for c in self.identifiability.combinations:
            se = c["stderr"]
            lines.append(f"  {c['symbol']:<10} {_fmt(c['value_display'], 6):>12} "
                         f"{'—' if se is None else _fmt(c['stderr_display'], 3):>12}  "
                         f"{c['unit']:<5} determined combination {c['formula']}")
        lines.append("")
        lines.append(f"max relative error {100 * self.max_relative_error:.2f} % of the curve's "
                     f"force range; rms error {_fmt(self.rms_error_N, 3)} N")
        lines.append(f"  {'p [bar]':>8} {'max rel. err [%]':>17} {'rms [N]':>9}")
        for row in self.per_pressure:
            lines.append(f"  {row['pressure_bar']:>8.3g} {100 * row['max_relative_error']:>17.2f} "
                         f"{row['rms_error_N']:>9.3g}")
        st = self.statistics
        lines.append(f"chi-square {_fmt(st['chisqr'], 4)}, reduced {_fmt(st['redchi'], 4)}, "
                     f"AIC {st['aic']:.1f}, BIC {st['bic']:.1f} "
                     f"({st['ndata']} points, {st['nvarys']} varied)")
        lines.append("")
        lines.append(self.identifiability.sentence)
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def plot(self, fig=None):
        """Measured vs fitted force per pressure (pair curves, isobars) and residuals.

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            Figure to draw into (a new one by default).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        data = self.data
        muscle = np.asarray(data.muscle)
        z_mm = np.asarray(data.z) * 1e3
        force = np.asarray(data.force)
        # one column per kind of curve present (isobars-only data get no empty pair panel)
        groups = []
        if np.any(muscle == 0):
            groups.append(("equal-pressure pair (load cell)", [0]))
        if np.any(muscle != 0):
            groups.append(("single-muscle isobars (▽ muscle 1, △ muscle 2)", [1, 2]))
        if fig is None:
            fig = plt.figure(figsize=(5.5 * len(groups), 6.5), layout="constrained")
        axes = fig.subplots(2, len(groups), sharex="col", squeeze=False,
                            gridspec_kw={"height_ratios": [3, 1]})
        pressures = sorted({c.pressure_bar for c in self.per_curve})
        cmap = plt.get_cmap("viridis")
        colour = {p: cmap(i / max(len(pressures) - 1, 1)) for i, p in enumerate(pressures)}
        markers = {0: "o", 1: "v", 2: "^"}
        for col, (title, which) in enumerate(groups):
            ax, axr = axes[0, col], axes[1, col]
            for c, (m, p, idx, _) in zip(self.per_curve, self._curve_index()):
                if m not in which:
                    continue
                ax.plot(z_mm[idx], force[idx], markers[m], ms=2.5, color=colour[c.pressure_bar],
                        alpha=0.6, label=None)
                # the model over the curve's own stroke: no extrapolation past the data
                problem_z = np.linspace(z_mm[idx].min(), z_mm[idx].max(), 200) * 1e-3
                p_gauge = np.full_like(problem_z, p)
                if m == 0:
                    fitted = self.muscle.pair_force(p_gauge, problem_z)
                else:
                    fitted = self.muscle.single_force(m, p_gauge, problem_z)
                label = f"{c.pressure_bar:.3g} bar" if m in (0, 1) else None
                ax.plot(problem_z * 1e3, fitted, "-", lw=1.0, color=colour[c.pressure_bar],
                        label=label)
                axr.plot(z_mm[idx], force[idx] - self.fitted_force[idx], markers[m], ms=2,
                         color=colour[c.pressure_bar], alpha=0.6)
            ax.set_title(title)
            ax.set_ylabel("force [N]")
            ax.grid(True, alpha=0.3)
            axr.axhline(0.0, color="k", lw=0.6)
            axr.set_ylabel("measured − fit [N]")
            axr.set_xlabel("displacement z [mm]")
            axr.grid(True, alpha=0.3)
        axes[0, 0].legend(fontsize="small", ncols=2, title="gauge pressure")
        fig.suptitle(f"Muscle model '{self.model.name}': max relative error "
                     f"{100 * self.max_relative_error:.2f} %")
        return fig

    def _curve_index(self):
        return [(m, p, idx, rng) for m, p, idx, rng in
                _Problem(self.data, self.model, self.muscle.geometry, self.settings.error).curves]

    def conf_interval(self, sigmas: Sequence[float] = (1, 2)) -> dict:
        """Profile-likelihood confidence intervals of the varied parameters, guarded.

        lmfit's ``conf_interval`` fails with bounds and near-flat directions (lmfit issues
        #64, #308, #936). When it fails, the intervals are taken from the covariance
        (value ± k·stderr) and ``"method"`` says so.

        Parameters
        ----------
        sigmas : sequence of float
            Confidence levels in standard deviations.

        Returns
        -------
        dict
            ``{"method": "profile" | "covariance", "reason": str, "intervals":
            {name: [(probability, bound), ...]}}`` [SI], each list in lmfit's layout:
            bounds from the lowest up, the fitted value in the middle as probability 0,
            e.g. ``[(0.954, lo2), (0.683, lo1), (0.0, best), (0.683, hi1), (0.954, hi2)]``.
        """
        import lmfit
        from scipy.special import erf

        names = [k for k, v in self.vary.items() if v and self.stderr.get(k) is not None]
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ci = lmfit.conf_interval(self.minimizer, self.result, p_names=names,
                                         sigmas=list(sigmas))
            return {"method": "profile", "reason": "",
                    "intervals": {k: [(float(pr), float(v)) for pr, v in rows]
                                  for k, rows in ci.items()}}
        except Exception as exc:  # noqa: BLE001 - lmfit raises many kinds here
            reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
        out = {}
        for k in names:
            rows = [(0.0, self.values[k])]
            for s in sigmas:
                prob = float(erf(s / math.sqrt(2)))
                rows += [(prob, self.values[k] - s * self.stderr[k]),
                         (prob, self.values[k] + s * self.stderr[k])]
            out[k] = sorted(rows, key=lambda row: row[1])
        return {"method": "covariance", "reason": reason, "intervals": out}


# --------------------------------------------------------------------------------------
# Fitting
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


def _values(params) -> dict[str, float]:
    return {k: float(v) for k, v in params.valuesdict().items()}


def _with(params, updates: Mapping[str, float]) -> dict[str, float]:
    """All parameter values after setting ``updates`` (constraint expressions re-evaluated)."""
    if not any(p.expr for p in params.values()):
        return {**_values(params), **updates}
    p = params.copy()
    for k, v in updates.items():
        p[k].value = v
    p.update_constraints()
    return _values(p)


def _sample_box(params, names: Sequence[str], n: int, seed: int, model: MuscleModel):
    """Scrambled Sobol points in the box of ``names`` (log-uniform over wide positive bounds)."""
    from scipy.stats import qmc

    lo, hi, logs = [], [], []
    for k in names:
        spec = model.spec(k)
        a = params[k].min if np.isfinite(params[k].min) else spec.min
        b = params[k].max if np.isfinite(params[k].max) else spec.max
        log = a > 0 and b / a > 10.0
        lo.append(math.log(a) if log else a)
        hi.append(math.log(b) if log else b)
        logs.append(log)
    m = max(int(math.ceil(math.log2(max(n, 2)))), 1)
    u = qmc.Sobol(d=len(names), scramble=True, seed=seed).random_base2(m)
    lo, hi, logs = np.array(lo), np.array(hi), np.array(logs)
    x = lo + u * (hi - lo)
    x[:, logs] = np.exp(x[:, logs])
    return x, u


def _local_fit(problem: _Problem, params, loss: str, f_scale: float, tol: float = 1e-8,
               max_nfev: int | None = None):
    """One bounded least-squares fit (lmfit Minimizer, method least_squares).

    ``tol`` is used for ``ftol``, ``xtol`` and ``gtol``; the global stage uses a looser
    one and caps the evaluations, since in a flat valley the trust-region steps crawl
    along it for no gain in cost.
    """
    import lmfit

    def resid(p):
        return problem.residual(p.valuesdict())

    minimizer = lmfit.Minimizer(resid, params, nan_policy="raise")
    with warnings.catch_warnings():
        # lmfit takes sqrt of a singular covariance's diagonal in confounded problems
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimizer.minimize(method="least_squares", loss=loss, f_scale=f_scale,
                                    x_scale="jac", ftol=tol, xtol=tol, gtol=tol,
                                    max_nfev=max_nfev)
    return minimizer, result


def _cost(r: np.ndarray, loss: str, f_scale: float) -> float:
    """0.5·Σ f_scale²·ρ((r/f_scale)²) as in scipy.optimize.least_squares."""
    z = (r / f_scale) ** 2
    if loss == "linear":
        rho = z
    elif loss == "soft_l1":
        rho = 2.0 * (np.sqrt(1.0 + z) - 1.0)
    elif loss == "huber":
        rho = np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0)
    elif loss == "cauchy":
        rho = np.log1p(z)
    else:  # arctan
        rho = np.arctan(z)
    return float(0.5 * f_scale**2 * np.sum(rho))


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
        :data:`PRIOR_ORDER`).
    rcond : float
        Relative singular value below which a direction is structurally not determined.
    max_rel_stderr : float
        Relative standard error (in ln-parameter units) above which a direction counts
        as not determined by these data (practical non-identifiability [2]_).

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
    """
    model = get_model(model)
    error = _check_choice("error", error, ERRORS)
    loss = _check_choice("loss", loss, LOSSES)
    if int(starts) < 0:
        raise UsageError(f"starts must be ≥ 0, got {starts}")
    starts = int(starts)
    fix = {k: float(v) for k, v in (fix or {}).items()}
    for k in fix:
        model.spec(k)
    prior_values = model.check_params({k: float(v) for k, v in (priors or {}).items()})
    order = tuple(prior_order) if prior_order is not None else PRIOR_ORDER.get(
        model.name, model.param_names)
    for k in order:
        model.spec(k)
    order = order + tuple(k for k in model.param_names if k not in order)
    if geometry is None:
        geometry = getattr(data, "geometry", None) or MuscleGeometry()

    problem = _Problem(data, model, geometry, error)
    params0 = _initial_parameters(model, params, fix)
    free = [k for k, p in params0.items() if p.vary and not p.expr]
    if problem.n <= len(free):
        raise DataError(f"{problem.n} data points cannot determine {len(free)} parameters")
    fixed_by_user = {k: float(p.value) for k, p in params0.items() if not p.vary and not p.expr}

    # -- stage 1: global screening, then local polishing of the best distinct points ----
    runs = _multistart(problem, params0, free, starts, seed, "linear", 1.0)
    if not runs:
        raise RunError("the fit did not produce a finite result from any start; "
                       "check the data units and the model bounds")
    best_cost = runs[0][0]
    dof = max(problem.n - len(free), 1)
    sigma = float(np.sqrt(2.0 * best_cost / dof))
    if loss != "linear":
        # the scatter the robust fit will see: outliers must not make a parameter look
        # undetermined
        r = problem.residual(_values(runs[0][1].params))
        mad = 1.4826 * float(np.median(np.abs(r - np.median(r))))
        if f_scale is None:
            f_scale = 2.5 * mad if mad > 0 else 1.0
        if mad > 0:
            sigma = min(sigma, mad)

    # -- stage 2: what the data determine -----------------------------------------------
    # Analysed at every start that ended statistically as good as the best (inside its
    # joint 95 % confidence region, Δχ² < χ²₀.₉₅(n)); the most degenerate one counts:
    # equally good fits elsewhere show a flat valley that the local sensitivity at the
    # best point can miss (e.g. where the fit exploits the kink of the model at maximum
    # contraction, which noise can favour by a few χ² units).
    from scipy.stats import chi2

    equal_fit = float(chi2.ppf(0.95, max(len(free), 1)))
    analysis = None
    for cost, res, _, _ in runs:
        if 2.0 * (cost - best_cost) / sigma**2 >= equal_fit and analysis is not None:
            continue
        v = _values(res.params)

        def resid_free(x, base=res.params):
            return problem.residual(_with(base, {k: x[k] for k in free}))

        an = _analyse(_log_jacobian(resid_free, v, free), sigma, rcond, max_rel_stderr)
        # ties: the solution nearest the priors (in ln units) is the one reported
        dist = sum(_log_ratio(v[k], prior_values[k]) ** 2 for k in free)
        if (analysis is None or an.deficiency > analysis[2].deficiency
                or (an.deficiency == analysis[2].deficiency and dist < analysis[3])):
            analysis = (res.params, v, an, dist)
    params_a, values_a, an, _ = analysis
    rel_sv, null = an.rel_sv, an.null
    params1 = params_a
    if loss != "linear":
        params1 = _local_fit(problem, params_a, loss, float(f_scale))[1].params
    f_scale = 1.0 if loss == "linear" else float(f_scale)
    values1 = _values(params1)
    r1 = problem.residual(values1)

    unidentified = _not_identified(an, max_rel_stderr)
    confounded = [k for k in model.param_names if k in free and unidentified[free.index(k)]]
    # Fix confounded parameters, in the prior order, while that removes undetermined
    # directions (a column whose removal lowers the deficiency lies in the null space).
    to_fix: list[str] = []
    remaining = list(free)
    deficiency = an.deficiency
    while deficiency and remaining:
        cand = [k for k in order if k in remaining and k in confounded] or \
            [k for k in order if k in remaining]
        picked, picked_def = cand[0], None
        for k in cand:
            cols = [free.index(j) for j in remaining if j != k]
            d = _analyse(an.jac[:, cols], sigma, rcond, max_rel_stderr).deficiency if cols else 0
            if d < deficiency:
                picked, picked_def = k, d
                break
        to_fix.append(picked)
        remaining.remove(picked)
        if picked_def is None:
            cols = [free.index(j) for j in remaining]
            picked_def = _analyse(an.jac[:, cols], sigma, rcond,
                                  max_rel_stderr).deficiency if cols else 0
        deficiency = picked_def
    for k in to_fix:  # a parameter set from its prior is never reported as identified
        if k not in confounded:
            confounded.append(k)
    confounded = [k for k in model.param_names if k in confounded]

    # -- stage 3: final fit of what the data determine ----------------------------------
    params2 = params1.copy()
    for k in to_fix:
        params2[k].set(value=prior_values[k], vary=False)
    minimizer, result = _local_fit(problem, params2, loss, f_scale)
    cost1 = _cost(r1, loss, f_scale)

    def worse(res) -> bool:  # statistically worse than the unconstrained solution
        return (_cost(problem.residual(_values(res.params)), loss, f_scale) - cost1) / sigma**2 >= 1.0

    if to_fix and worse(result) and starts:
        reduced = [k for k in free if k not in to_fix]
        again = _multistart(problem, params2, reduced, starts, seed + 1, loss, f_scale)
        if again and again[0][0] < _cost(problem.residual(_values(result.params)), loss, f_scale):
            minimizer, result = _local_fit(problem, again[0][1].params, loss, f_scale)
    _curve_covariance(result, problem, robust=loss != "linear")
    final_values = _values(result.params)
    cost2 = _cost(problem.residual(final_values), loss, f_scale)
    cost_increase = float(max(cost2 - cost1, 0.0) / cost1) if cost1 > 0 else 0.0

    fitted = problem.predict(final_values)
    per_curve = problem.curve_errors(fitted)
    per_pressure = _per_pressure(problem, fitted)
    notes = [str(n) for n in getattr(data, "notes", []) or []]
    if not result.success:
        notes.append(f"the final fit did not report convergence ({result.message})")
    if to_fix and worse(result):
        notes.append("fixing the undetermined parameters at their priors made the fit "
                     f"worse (cost up by {100 * cost_increase:.2g} %): the priors may not suit "
                     "these data; set them with priors=/--fix")
    for k in free:
        par = result.params[k]
        if k not in to_fix and (np.isclose(par.value, par.min, rtol=1e-6)
                                or np.isclose(par.value, par.max, rtol=1e-6)):
            spec = model.spec(k)
            notes.append(f"{spec.symbol} ended at its bound {_fmt(spec.to_json(par.value))} "
                         f"{spec.json_unit}")

    # -- uncertainty ---------------------------------------------------------------------
    vary = {k: bool(result.params[k].vary and not result.params[k].expr) for k in model.param_names}
    stderr: dict[str, float | None] = {}
    # A parameter fixed because it is only weakly determined (not flat) still carries
    # uncertainty into the others: their standard errors conditional on its prior would
    # be too small, so the marginal one from the analysis is used when it is larger.
    weak = [k for k in to_fix if an.structural_weight[free.index(k)] <= _WEIGHT]
    for k in model.param_names:
        se = result.params[k].stderr
        ok = vary[k] and k not in confounded and se is not None and np.isfinite(se) and se > 0
        stderr[k] = float(se) if ok else None
        if ok and weak:
            stderr[k] = max(stderr[k], float(an.ln_stderr[free.index(k)]) * abs(final_values[k]))
    ident_names = [k for k in model.param_names if stderr[k] is not None]
    correlations = {k: {j: float(c) for j, c in (result.params[k].correl or {}).items()
                        if j in ident_names}
                    for k in ident_names}
    if not result.errorbars and any(vary[k] and k not in confounded for k in model.param_names):
        notes.append("the covariance matrix could not be estimated; standard errors are undefined")

    structural: list[str] = []
    if confounded:
        structural = _structural(problem, params_a, values_a, free, rcond)
    combos = _combinations(model, geometry, free, values_a, final_values, null, confounded,
                           result)
    ident = Identifiability(
        analysed=tuple(free), singular_values=[float(x) for x in rel_sv],
        null_directions=[{k: float(c) for k, c in zip(free, v)} for v in null.T],
        determined=[k for k in free if k not in confounded],
        confounded=confounded,
        resolved_by_prior={k: float(final_values[k]) for k in to_fix},
        carriers=[k for k in confounded if k not in to_fix and vary[k]],
        fixed_by_user=fixed_by_user, combinations=combos, structural=structural,
        cost_increase=cost_increase)
    ident.sentence = _sentence(model, problem, ident, rel_sv)

    settings = FitSettings(model=model.name, error=error, loss=loss, f_scale=f_scale,
                           starts=starts, seed=seed, fix=dict(fix),
                           priors={k: prior_values[k] for k in model.param_names},
                           prior_order=order, rcond=rcond, max_rel_stderr=max_rel_stderr)
    statistics = {"chisqr": float(result.chisqr), "redchi": float(result.redchi),
                  "aic": float(result.aic), "bic": float(result.bic),
                  "ndata": int(result.ndata), "nvarys": int(result.nvarys),
                  "nfev": int(result.nfev), "success": bool(result.success),
                  "message": str(result.message)}
    d = fitted - problem.force
    return MuscleFit(
        muscle=Muscle(model, final_values, geometry), values=final_values, stderr=stderr,
        vary=vary, correlations=correlations, per_curve=per_curve, per_pressure=per_pressure,
        max_relative_error=float(max(c.max_relative_error for c in per_curve)),
        rms_error_N=float(np.sqrt(np.mean(d**2))), statistics=statistics,
        identifiability=ident, data=data, settings=settings, fitted_force=fitted,
        starts=[{"start": st, "cost": c, "end": {k: float(res.params[k].value) for k in free}}
                for c, res, _, st in runs],
        result=result, minimizer=minimizer, notes=notes)


def _curve_covariance(result, problem: _Problem, robust: bool) -> None:
    """Covariance that allows each curve its own scatter (sandwich estimator).

    The relative-error criterion weights every curve by its force range, not by its
    noise, so the residual scatter differs between curves (an isobar's noise is larger
    relative to its range than a pair curve's); lmfit's inv(JᵀJ)·χ²ᵣ assumes one scatter
    for all and mis-states the standard errors. Here
    cov = B⁻¹·(J̃ᵀ·Ω·J̃)·B⁻¹, B = J̃ᵀJ̃, Ω = diag(s_c²) with s_c the scatter of the
    residuals of curve c (rms, or 1.4826 × MAD for a robust loss, so that outliers the
    loss ignores do not count), with the n/(n − p) degrees-of-freedom correction. J̃ is the
    Jacobian least_squares reports (weighted by the loss for a robust one). Updates
    ``result`` (covar, stderr, correl) in place; leaves it alone if J̃ is rank deficient.
    """
    jac = getattr(result, "jac", None)
    names = list(result.var_names or [])
    if jac is None or not names:
        return
    r = np.asarray(result.residual, dtype=float)
    n, p = r.size, len(names)
    omega = np.empty(n)
    for _, _, idx, _ in problem.curves:
        rc = r[idx]
        s_c = (1.4826 * np.median(np.abs(rc - np.median(rc))) if robust
               else np.sqrt(np.mean(rc**2))) if idx.size else 0.0
        omega[idx] = s_c**2 * n / max(n - p, 1)
    try:
        b_inv = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        return
    covar = b_inv @ (jac.T @ (omega[:, None] * jac)) @ b_inv
    diag = np.diag(covar)
    if not np.all(np.isfinite(diag)) or np.any(diag <= 0):
        return
    result.covar = covar
    se = np.sqrt(diag)
    for i, k in enumerate(names):
        par = result.params[k]
        par.stderr = float(se[i])
        par.correl = {j: float(covar[i, m] / (se[i] * se[m])) for m, j in enumerate(names) if m != i}


def _log_ratio(a: float, b: float) -> float:
    return math.log(a / b) if a > 0 and b > 0 else a - b


def _multistart(problem: _Problem, params0, free: Sequence[str], starts: int, seed: int,
                loss: str, f_scale: float) -> list:
    """Local fits from the initial values and the best distinct Sobol points.

    Returns
    -------
    list of (cost, MinimizerResult, Minimizer, start values)
        Sorted by cost (best first); starts that failed or gave non-finite residuals
        are left out.
    """
    model = problem.model
    start_points = [{k: float(params0[k].value) for k in free}]
    if starts and free:
        x, u = _sample_box(params0, free, max(64, _SCREEN_PER_PARAM * len(free)), seed, model)
        with np.errstate(all="ignore"):
            costs = np.array([_cost(problem.residual(_with(params0, dict(zip(free, row)))),
                                    loss, f_scale) for row in x])
        costs = np.where(np.isfinite(costs), costs, np.inf)
        chosen: list[int] = []
        for i in np.argsort(costs):
            if len(chosen) == starts or not np.isfinite(costs[i]):
                break
            if all(np.max(np.abs(u[i] - u[j])) > 0.1 for j in chosen):
                chosen.append(int(i))
        start_points += [{k: float(v) for k, v in zip(free, x[i])} for i in chosen]
    runs = []
    for sp in start_points:
        p = params0.copy()
        for k, v in sp.items():
            p[k].value = v
        try:
            minimizer, res = _local_fit(problem, p, loss, f_scale, tol=_STAGE1_TOL,
                                        max_nfev=_STAGE1_NFEV * (len(free) + 1))
        except (ValueError, FloatingPointError):
            continue
        if not np.all(np.isfinite(res.residual)):
            continue
        runs.append((_cost(res.residual, loss, f_scale), res, minimizer, sp))
    runs.sort(key=lambda t: t[0])
    return runs


def _structural(problem: _Problem, params1, values1, free, rcond) -> list[str]:
    """Parameters that stay confounded for pair and isobar data at all pressures.

    The model's forces at the solution on a rich design (pair curves and both isobars at
    1–8 bar over the data's stroke) stand in for measurements; directions still flat
    there are a property of the model, not of the data design.
    """
    blank, (P, Z, M) = _rich_problem(problem)
    rich = _Problem(_Design(P, Z, blank.predict(values1), M), problem.model,
                    problem.geometry, "relative")
    jac = _log_jacobian(lambda v: rich.residual(_with(params1, {k: v[k] for k in free})),
                        values1, free)
    an = _analyse(jac, 0.0, max(rcond, 1e-8), np.inf)
    w = an.structural_weight
    return [k for k in problem.model.param_names if k in free and w[free.index(k)] > _WEIGHT]


def _per_pressure(problem: _Problem, fitted: np.ndarray) -> list[dict]:
    rows: dict[float, list] = {}
    for m, p, idx, rng in problem.curves:
        key = round(p / BAR, 9)
        rows.setdefault(key, []).append((idx, rng))
    out = []
    for key in sorted(rows):
        idx = np.concatenate([i for i, _ in rows[key]])
        rel = max(float(np.max(np.abs(fitted[i] - problem.force[i])) / r) for i, r in rows[key]
                  if i.size)
        d = fitted[idx] - problem.force[idx]
        out.append({"pressure_bar": key, "max_relative_error": rel,
                    "rms_error_N": float(np.sqrt(np.mean(d**2)))})
    return out


def _combinations(model, geometry, free, values1, final_values, null, confounded,
                  result) -> list[dict]:
    """Named combinations of confounded parameters that the null directions leave unchanged."""
    if not confounded:
        return []
    n_needed = len(confounded) - null.shape[1]
    out = []
    for comb in sorted(COMBINATIONS.get(model.name, ()), key=lambda c: len(c.params)):
        if len(out) >= n_needed:
            break
        if not set(comb.params) & set(confounded):
            continue
        grad = _log_jacobian(lambda v: np.array([math.log(comb.func(geometry, v))]),
                             values1, free)[0]
        norm = float(np.linalg.norm(grad))
        # 5 %: directions found from the spread of equal-fit starts are chords of a
        # curved valley, orthogonal to the invariant only approximately
        if norm == 0 or np.any(np.abs(null.T @ grad) > 0.05 * norm):
            continue
        value = float(comb.func(geometry, final_values))
        se = _delta_stderr(lambda v: comb.func(geometry, v), final_values, result)
        out.append({"name": comb.name, "symbol": comb.symbol, "formula": comb.description,
                    "value": value, "stderr": se, "unit_si": "N/Pa" if comb.unit == "N/bar" else "-",
                    "unit": comb.unit, "value_display": value * comb.display_scale,
                    "stderr_display": None if se is None else se * comb.display_scale,
                    "params": list(comb.params)})
    return out


def _delta_stderr(func, values, result) -> float | None:
    """Standard error of func(values) from the final covariance (delta method)."""
    names = list(result.var_names or [])
    covar = getattr(result, "covar", None)
    if not names or covar is None:
        return None
    grad = []
    for k in names:
        v = values[k]
        h = 1e-6 * max(abs(v), 1e-12)
        grad.append((func({**values, k: v + h}) - func({**values, k: v - h})) / (2 * h))
    grad = np.array(grad)
    var = float(grad @ covar @ grad)
    return math.sqrt(var) if var >= 0 and np.isfinite(var) else None


def _sentence(model: MuscleModel, problem: _Problem, ident: Identifiability, rel_sv) -> str:
    """The identifiability verdict in words."""
    def sym(ks):
        ks = [model.spec(k).symbol for k in ks]
        return ks[0] if len(ks) == 1 else ", ".join(ks[:-1]) + " and " + ks[-1]

    def val(k, v):
        spec = model.spec(k)
        scale, unit = _eng(spec)
        return f"{spec.symbol} = {_fmt(v * scale)}" + ("" if unit == "-" else f" {unit}")

    n_pair = sum(1 for c in problem.curves if c[0] == 0)
    n_iso = len(problem.curves) - n_pair
    pressures = sorted({round(c[1] / BAR, 6) for c in problem.curves})
    p_txt = (f"{pressures[0]:.3g} bar" if len(pressures) == 1
             else f"{pressures[0]:.3g}–{pressures[-1]:.3g} bar")
    text = (f"From these data ({n_pair} equal-pressure pair curve(s) and {n_iso} single-muscle "
            f"isobar(s) at {p_txt}, {problem.n} points")
    if ident.fixed_by_user:
        text += ", with " + ", ".join(val(k, v) for k, v in ident.fixed_by_user.items()) + \
            " fixed by the user"
    text += ") "
    if not ident.analysed:
        return text + ("no parameter was fitted (all are fixed by the user): the errors are "
                       "those of the given muscle on these data.")
    if not ident.confounded:
        smin = min(rel_sv) if len(rel_sv) else float("nan")
        return text + (f"all {len(ident.analysed)} fitted parameters ({sym(ident.analysed)}) "
                       f"are determined (smallest relative singular value of the scaled "
                       f"sensitivity {smin:.1e}).")
    combos = []
    for c in ident.combinations:
        t = f"{c['symbol']} = {c['formula']} = {_fmt(c['value_display'])}"
        if c["stderr_display"] is not None:
            t += f" ± {_fmt(c['stderr_display'], 2)}"
        combos.append(t + ("" if c["unit"] == "-" else f" {c['unit']}"))
    n_comb = len(ident.confounded) - len(ident.null_directions)
    what = [model.spec(k).symbol for k in ident.determined]
    what += combos if combos else [f"{max(n_comb, 0)} combination(s) of {sym(ident.confounded)}"]
    text += "only " + (what[0] if len(what) == 1 else ", ".join(what[:-1]) + " and " + what[-1])
    text += " are determined; "
    text += (f"{sym(ident.confounded)} enter the force only through "
             + ("that combination" if combos and n_comb == 1 else "these combinations")
             + " and are not identified (the scaled sensitivity has "
             f"{len(ident.null_directions)} undetermined direction(s)): their standard errors "
             "are undefined (null). ")
    if ident.resolved_by_prior:
        pri = ", ".join(f"{val(k, v)} ({PRIOR_REASONS.get((model.name, k), 'model default')})"
                        for k, v in ident.resolved_by_prior.items())
        text += f"Resolved by priors: {pri}"
        if ident.carriers:
            text += f"; {sym(ident.carriers)} fitted given them"
        text += (", which leaves the fitted forces unchanged. " if ident.cost_increase < 1e-3
                 else f" (cost up by {100 * ident.cost_increase:.2g} %). ")
    structural = [k for k in ident.confounded if k in ident.structural]
    separable = [k for k in ident.confounded if k not in ident.structural]
    if separable:
        text += (f"Single-muscle isobars or pair tests at unequal pressures would separate "
                 f"{sym(separable)}. " if n_iso == 0 else
                 f"Isobars over a wider stroke or more pressures would separate {sym(separable)}. ")
    if structural:
        text += (f"{sym(structural)} cannot be separated by any force data in this model "
                 "(they enter every force through one combination); fix one from independent "
                 "knowledge if needed.")
    return text.strip()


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

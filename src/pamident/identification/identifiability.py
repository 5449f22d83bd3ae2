"""What the data determine: sensitivity analysis, priors, combinations, verdict and sentence.

Both fits end with the same statement — which parameters the data determine, which they do
not, how the rest was resolved — in one record, :class:`Identifiability`, one status per
parameter (:func:`parameter_status`, :data:`STATUSES`) and one sentence
(:func:`verdict_sentence`). How the muscle fit works it out (``docs/identification.md``):

* **Sensitivity.** The sensitivity of the residuals to the logarithm of each parameter (the
  scaled Jacobian, :func:`log_jacobian`) is decomposed by SVD (:func:`analyse`). A
  direction is not determined when its singular value is below ``rcond`` × the largest
  (flat), or when the noise gives it a standard error above ``max_rel_stderr`` in
  ln-parameter units (weak, "practical" non-identifiability [1]_). Parameters in a flat
  direction, dominating a weak one, or with a marginal ln-standard error above
  ``max_rel_stderr`` are not identified (:func:`not_identified`).
* **Equally good solutions.** The analysis runs at every start that ended inside the best
  fit's joint 95 % confidence region and the most degenerate one counts
  (:func:`most_degenerate`): near a kink of the model (a muscle going slack at maximum
  contraction) the local sensitivity at the best point can miss a flat valley that the
  other solutions reveal.
* **Priors.** Confounded parameters are fixed at documented priors in the order of
  :data:`PRIOR_ORDER` while that removes undetermined directions (:func:`priors_to_fix`);
  the rest are fitted given them.
* **Combinations and structure.** The determined combinations of confounded parameters
  (:data:`COMBINATIONS`) are named with value and standard error (:func:`combinations`), and
  :func:`structural` tells parameters that no force data could separate (a property of the
  model) from those a richer test would.

The passive fit decides from the precision of each parameter and a model comparison for the
bumpers (:mod:`pamident.identification.passive`), and reports through the same record.

References
----------
.. [1] A. Raue et al., "Structural and practical identifiability analysis of partially
   observed dynamical models by exploiting the profile likelihood", Bioinformatics 25(15),
   1923–1929, 2009 (structural vs practical non-identifiability).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.identification.uncertainty import delta_stderr
from pamident.muscle.models import ExponentialModel, MuscleGeometry
from pamident.units import BAR

__all__ = ["STATUSES", "PRIOR_ORDER", "PRIOR_REASONS", "Combination", "COMBINATIONS",
           "log_jacobian", "Analysis", "analyse", "not_identified", "weakly_determined",
           "most_degenerate", "priors_to_fix", "structural", "combinations",
           "Identifiability", "parameter_status", "display_unit", "words", "value_text",
           "verdict_sentence"]

#: Status of a parameter in a fit result, the same words for every fit.
STATUSES = ("fitted", "fixed", "prior", "fitted given priors", "not identified",
            "consistent with zero")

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

#: Weight in an undetermined direction (unit vector in ln-parameter space) above which a
#: parameter counts as confounded.
_WEIGHT = 0.01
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
        Unit of ``display_scale`` × value.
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


# --------------------------------------------------------------------------------------
# The SVD analysis of the scaled sensitivity
# --------------------------------------------------------------------------------------
def log_jacobian(fun: Callable[[dict], np.ndarray], values: Mapping[str, float],
                 names: Sequence[str], step: float = _LOG_STEP) -> np.ndarray:
    """Central-difference d fun / d ln θ for the parameters ``names`` (others held).

    Parameters
    ----------
    fun : callable
        ``fun(values)`` → residual vector.
    values : mapping
        Where to differentiate [SI].
    names : sequence of str
        Parameters to differentiate by (a parameter that is not positive gets an absolute
        step, scaled like a log-derivative of 1).
    step : float
        Step in ln θ.
    """
    cols = []
    for name in names:
        v = float(values[name])
        if v > 0:
            hi, lo, width = v * math.exp(step), v * math.exp(-step), 2 * step
        else:
            hi, lo, width = v + step, v - step, 2 * step
        cols.append((fun({**values, name: hi}) - fun({**values, name: lo})) / width)
    return np.column_stack(cols) if cols else np.zeros((0, 0))


@dataclass(frozen=True)
class Analysis:
    """SVD of the ln-scaled sensitivity ``jac`` [residual per unit ln θ].

    Parameters
    ----------
    jac : ndarray
        The sensitivity, one column per analysed parameter.
    rel_sv : ndarray
        Singular values relative to the largest.
    null : ndarray
        Orthonormal basis of the undetermined directions (columns).
    structural_weight : ndarray
        Per parameter: weight in the flat (``rcond``) directions.
    ln_stderr : ndarray
        Per parameter: marginal standard error of ln θ over the determined directions.
    practical_weight : ndarray
        Per parameter: largest weight in a weak direction.
    """

    jac: np.ndarray
    rel_sv: np.ndarray
    null: np.ndarray
    structural_weight: np.ndarray
    ln_stderr: np.ndarray
    practical_weight: np.ndarray

    @property
    def deficiency(self) -> int:
        """Number of undetermined directions."""
        return int(self.null.shape[1])


def analyse(jac: np.ndarray, sigma: float, rcond: float, max_rel_stderr: float) -> Analysis:
    """Which directions and parameters the data do not determine.

    A right-singular direction is not determined when its singular value is below
    ``rcond`` × the largest (flat: structural for these data), or when the residual
    scatter ``sigma`` gives it a standard error above ``max_rel_stderr`` in ln-parameter
    units (practical). A parameter is not identified when it has weight in a flat
    direction, or when its marginal standard error over the remaining directions exceeds
    ``max_rel_stderr``.

    Parameters
    ----------
    jac : ndarray
        ln-scaled sensitivity (:func:`log_jacobian`).
    sigma : float
        Residual scatter (residual units).
    rcond : float
        Relative singular value below which a direction is flat.
    max_rel_stderr : float
        Standard error in ln-parameter units above which a direction is weak.
    """
    n = jac.shape[1] if jac.ndim == 2 else 0
    if jac.size == 0:
        z = np.zeros(n)
        return Analysis(jac, np.zeros(0), np.zeros((n, 0)), z, z, z)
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
    return Analysis(jac, rel, v[:, null], weight, ln_se, practical)


def not_identified(a: Analysis, max_rel_stderr: float) -> np.ndarray:
    """Parameters in a flat direction, too uncertain, or dominating a weak direction.

    Parameters
    ----------
    a : Analysis
        The analysis.
    max_rel_stderr : float
        Largest marginal standard error in ln-parameter units of an identified parameter.
    """
    return ((a.structural_weight > _WEIGHT) | (a.ln_stderr > max_rel_stderr)
            | (a.practical_weight > 0.5))


def weakly_determined(a: Analysis, free: Sequence[str], names: Sequence[str]) -> list[str]:
    """Of ``names``, those without weight in a flat direction (only weakly determined).

    Parameters
    ----------
    a : Analysis
        The analysis of the parameters ``free``.
    free : sequence of str
        The analysed parameters (the columns of ``a.jac``).
    names : sequence of str
        Parameters to check.
    """
    return [k for k in names if a.structural_weight[free.index(k)] <= _WEIGHT]


def _log_ratio(a: float, b: float) -> float:
    return math.log(a / b) if a > 0 and b > 0 else a - b


def most_degenerate(residual: Callable, runs: Sequence, free: Sequence[str], sigma: float,
                    rcond: float, max_rel_stderr: float, priors: Mapping[str, float]):
    """The analysis at the most degenerate of the equally good solutions.

    Every start that ended statistically as good as the best (inside its joint 95 %
    confidence region, Δχ² < χ²₀.₉₅(n)) is analysed and the one with the most undetermined
    directions counts: equally good fits elsewhere show a flat valley that the local
    sensitivity at the best point can miss (e.g. where the fit exploits the kink of the model
    at maximum contraction, which noise can favour by a few χ² units). Ties go to the
    solution nearest the priors (in ln units).

    Parameters
    ----------
    residual : callable
        ``residual(values)`` → residual vector, all parameter values [SI].
    runs : sequence of Run
        The global stage, best first (:func:`pamident.identification.multistart.multistart`).
    free : sequence of str
        The varied parameters.
    sigma : float
        Residual scatter (residual units).
    rcond, max_rel_stderr : float
        See :func:`analyse`.
    priors : mapping
        Prior values [SI] of the varied parameters.

    Returns
    -------
    params : lmfit.Parameters
        The solution analysed.
    values : dict
        Its parameter values [SI].
    analysis : Analysis
    """
    from scipy.stats import chi2

    from pamident.identification.multistart import values_of, with_values

    best_cost = runs[0].cost
    equal_fit = float(chi2.ppf(0.95, max(len(free), 1)))
    chosen = None
    for run in runs:
        if 2.0 * (run.cost - best_cost) / sigma**2 >= equal_fit and chosen is not None:
            continue
        v = values_of(run.result.params)

        def resid_free(x, base=run.result.params):
            return residual(with_values(base, {k: x[k] for k in free}))

        an = analyse(log_jacobian(resid_free, v, free), sigma, rcond, max_rel_stderr)
        dist = sum(_log_ratio(v[k], priors[k]) ** 2 for k in free)
        if (chosen is None or an.deficiency > chosen[2].deficiency
                or (an.deficiency == chosen[2].deficiency and dist < chosen[3])):
            chosen = (run.result.params, v, an, dist)
    assert chosen is not None  # the first run is always chosen
    return chosen[:3]


def priors_to_fix(an: Analysis, free: Sequence[str], confounded: Sequence[str],
                  order: Sequence[str], sigma: float, rcond: float,
                  max_rel_stderr: float) -> list[str]:
    """Confounded parameters to fix at their priors, in ``order``, while that helps.

    A column whose removal lowers the deficiency lies in the null space: parameters are
    fixed one at a time, the first in ``order`` that lowers it, until no undetermined
    direction is left.

    Parameters
    ----------
    an : Analysis
        The analysis of the varied parameters ``free``.
    free : sequence of str
        The varied parameters (the columns of ``an.jac``).
    confounded : sequence of str
        The parameters not identified (tried first).
    order : sequence of str
        Order of preference (:data:`PRIOR_ORDER`), covering every parameter.
    sigma, rcond, max_rel_stderr : float
        See :func:`analyse`.
    """
    def deficiency_without(removed: Sequence[str]) -> int:
        cols = [free.index(j) for j in free if j not in removed]
        return analyse(an.jac[:, cols], sigma, rcond, max_rel_stderr).deficiency if cols else 0

    to_fix: list[str] = []
    remaining = list(free)
    deficiency = an.deficiency
    while deficiency and remaining:
        cand = [k for k in order if k in remaining and k in confounded] or \
            [k for k in order if k in remaining]
        picked, picked_def = cand[0], None
        for k in cand:
            d = deficiency_without([*to_fix, k])
            if d < deficiency:
                picked, picked_def = k, d
                break
        to_fix.append(picked)
        remaining.remove(picked)
        deficiency = deficiency_without(to_fix) if picked_def is None else picked_def
    return to_fix


def structural(rich_residual: Callable, params, values: Mapping[str, float],
               free: Sequence[str], rcond: float, names: Sequence[str]) -> list[str]:
    """Parameters that stay confounded on a rich design: the model cannot separate them.

    Parameters
    ----------
    rich_residual : callable
        ``rich_residual(values)`` → residual vector of the model's own forces on a rich
        test design (:meth:`~pamident.identification.problem.MuscleProblem.rich`), all parameter values [SI].
    params : lmfit.Parameters
        The solution (for constraint expressions).
    values : mapping
        Its parameter values [SI].
    free : sequence of str
        The varied parameters.
    rcond : float
        See :func:`analyse` (at least 1e-8 is used).
    names : sequence of str
        All parameter names, in the order of the result.
    """
    from pamident.identification.multistart import with_values

    jac = log_jacobian(lambda v: rich_residual(with_values(params, {k: v[k] for k in free})),
                       values, free)
    w = analyse(jac, 0.0, max(rcond, 1e-8), np.inf).structural_weight
    return [k for k in names if k in free and w[free.index(k)] > _WEIGHT]


def combinations(candidates: Sequence[Combination], geometry: MuscleGeometry,
                 free: Sequence[str], values: Mapping[str, float],
                 final_values: Mapping[str, float], null: np.ndarray,
                 confounded: Sequence[str], result) -> list[dict]:
    """Named combinations of confounded parameters that the null directions leave unchanged.

    Parameters
    ----------
    candidates : sequence of Combination
        Combinations of the model (:data:`COMBINATIONS`).
    geometry : MuscleGeometry
        Muscle geometry.
    free : sequence of str
        The varied parameters (the rows of ``null``).
    values : mapping
        The solution analysed [SI].
    final_values : mapping
        The final fit [SI] (where the combination is evaluated).
    null : ndarray
        Undetermined directions (columns, ln-parameter space).
    confounded : sequence of str
        The parameters not identified.
    result : lmfit.minimizer.MinimizerResult
        The final fit (covariance of the delta method).
    """
    if not confounded:
        return []
    n_needed = len(confounded) - null.shape[1]
    out: list[dict] = []
    for comb in sorted(candidates, key=lambda c: len(c.params)):
        if len(out) >= n_needed:
            break
        if not set(comb.params) & set(confounded):
            continue
        # (the closures below are called at once, while comb is this one)
        grad = log_jacobian(lambda v: np.array([math.log(comb.func(geometry, v))]),  # noqa: B023
                            values, free)[0]
        norm = float(np.linalg.norm(grad))
        # 5 %: directions found from the spread of equal-fit starts are chords of a
        # curved valley, orthogonal to the invariant only approximately
        if norm == 0 or np.any(np.abs(null.T @ grad) > 0.05 * norm):
            continue
        value = float(comb.func(geometry, final_values))
        se = delta_stderr(lambda v: comb.func(geometry, v), final_values, result)  # noqa: B023
        out.append({"name": comb.name, "symbol": comb.symbol, "formula": comb.description,
                    "value": value, "stderr": se, "unit_si": "N/Pa" if comb.unit == "N/bar" else "-",
                    "unit": comb.unit, "value_display": value * comb.display_scale,
                    "stderr_display": None if se is None else se * comb.display_scale,
                    "params": list(comb.params)})
    return out


# --------------------------------------------------------------------------------------
# The verdict
# --------------------------------------------------------------------------------------
#: Keys of :meth:`Identifiability.to_dict` (any other key of a fit's record is ``extra``).
_KEYS = ("identified", "sentence", "determined", "not_identified", "resolved_by_prior",
         "fitted_given_priors", "fixed_by_user", "consistent_with_zero", "combinations",
         "structural", "analysed", "relative_singular_values", "null_directions",
         "cost_increase")


@dataclass
class Identifiability:
    """What the data determine, and how the rest was resolved (one record for every fit).

    Parameters
    ----------
    analysed : tuple of str
        Parameters varied in the analysis (not fixed by the user).
    singular_values : list of float
        Singular values of the log-scaled sensitivity, relative to the largest [-] (empty
        when the fit decides otherwise).
    null_directions : list of dict
        Unit vectors (in ln-parameter space) the data do not determine.
    determined : list of str
        Parameters determined individually.
    confounded : list of str
        Parameters the data do not identify (with weight in a null direction, too
        uncertain, or set from a prior); reported as ``not_identified``.
    resolved_by_prior : dict
        Parameters set to their prior [SI].
    carriers : list of str
        Confounded parameters fitted given the priors (they carry the combination).
    fixed_by_user : dict
        Parameters fixed by the caller [SI].
    combinations : list of dict
        Determined combinations of the confounded parameters (name, formula, value,
        stderr, unit).
    structural : list of str
        Confounded parameters that stay confounded for any data the fit could be given: the
        model itself cannot separate them.
    cost_increase : float or None
        Relative increase of the cost caused by fixing at priors (0 for an exact null
        direction; ``None`` where not evaluated).
    sentence : str
        The whole statement in words.
    consistent_with_zero : list of str
        Determined parameters whose value is within two standard errors of their bound 0.
    extra : dict
        Keys a fit adds to the JSON record (e.g. ``bumpers_reached`` of the passive fit).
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
    cost_increase: float | None
    sentence: str = ""
    consistent_with_zero: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def identified(self) -> bool:
        """True when every analysed parameter is determined by the data."""
        return not self.confounded

    def to_dict(self, spec_of: Callable | None = None) -> dict:
        """JSON form; parameter values in JSON units when ``spec_of`` is given.

        Parameters
        ----------
        spec_of : callable, optional
            ``spec_of(name)`` → :class:`~pamident.params.ParamSpec`; converts the values of
            parameters to the JSON units of their specs.
        """
        conv = (lambda k, v: spec_of(k).to_json(v)) if spec_of else (lambda k, v: v)
        out = {
            "identified": self.identified,
            "sentence": self.sentence,
            "determined": list(self.determined),
            "not_identified": list(self.confounded),
            "resolved_by_prior": {k: conv(k, v) for k, v in self.resolved_by_prior.items()},
            "fitted_given_priors": list(self.carriers),
            "fixed_by_user": {k: conv(k, v) for k, v in self.fixed_by_user.items()},
            "consistent_with_zero": list(self.consistent_with_zero),
            "combinations": self.combinations,
            "structural": self.structural,
            "analysed": list(self.analysed),
            "relative_singular_values": list(self.singular_values),
            "null_directions": self.null_directions,
            "cost_increase": self.cost_increase,
        }
        return {**out, **self.extra}

    @classmethod
    def from_dict(cls, data: Mapping, spec_of: Callable | None = None) -> Identifiability:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        data : mapping
            What :meth:`to_dict` wrote.
        spec_of : callable, optional
            As for :meth:`to_dict` (JSON units back to SI).
        """
        conv = (lambda k, v: spec_of(k).from_json(v)) if spec_of else (lambda k, v: v)
        return cls(
            analysed=tuple(data.get("analysed", ())),
            singular_values=list(data.get("relative_singular_values", [])),
            null_directions=list(data.get("null_directions", [])),
            determined=list(data.get("determined", [])),
            confounded=list(data.get("not_identified", [])),
            resolved_by_prior={k: conv(k, v) for k, v in data.get("resolved_by_prior", {}).items()},
            carriers=list(data.get("fitted_given_priors", [])),
            fixed_by_user={k: conv(k, v) for k, v in data.get("fixed_by_user", {}).items()},
            combinations=list(data.get("combinations", [])),
            structural=list(data.get("structural", [])),
            cost_increase=data.get("cost_increase"),
            sentence=str(data.get("sentence", "")),
            consistent_with_zero=list(data.get("consistent_with_zero", [])),
            extra={k: v for k, v in data.items() if k not in _KEYS})

    def __str__(self) -> str:
        return self.sentence


def parameter_status(name: str, ident: Identifiability) -> str:
    """The status of one parameter (one of :data:`STATUSES`).

    ``fixed`` (held by the caller), ``prior`` (set to its prior: the data do not determine
    it), ``fitted given priors`` (confounded, fitted once others were set to priors),
    ``not identified``, ``consistent with zero`` (determined, within two standard errors
    of its bound 0) or ``fitted``.

    Parameters
    ----------
    name : str
        Parameter name.
    ident : Identifiability
        The fit's record.
    """
    if name in ident.fixed_by_user:
        return "fixed"
    if name in ident.resolved_by_prior:
        return "prior"
    if name in ident.carriers:
        return "fitted given priors"
    if name in ident.confounded:
        return "not identified"
    if name in ident.consistent_with_zero:
        return "consistent with zero"
    return "fitted"


#: Engineering display of SI units: unit → (shown unit, factor from SI).
_DISPLAY = {"rad": ("°", 180.0 / math.pi), "m": ("mm", 1e3), "N/m": ("kN/m", 1e-3),
            "N/m^3": ("N/mm^3", 1e-9), "m/s": ("mm/s", 1e3), "Pa": ("bar", 1e-5)}


def display_unit(spec) -> tuple[float, str]:
    """Engineering display scale and unit of a parameter (° for angles, mm for lengths ...).

    Parameters
    ----------
    spec : ParamSpec
        The parameter.

    Returns
    -------
    scale : float
        Factor from SI to the shown unit.
    unit : str
        The shown unit (``-`` for dimensionless).
    """
    if spec.unit in _DISPLAY:
        unit, scale = _DISPLAY[spec.unit]
        return scale, unit
    return 1.0, "-" if spec.unit in ("1", "") else spec.unit


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def words(items: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``.

    Parameters
    ----------
    items : sequence of str
        At least one item.
    """
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def value_text(spec, value: float) -> str:
    """``βm = 23 °``: symbol, value and unit in engineering units.

    Parameters
    ----------
    spec : ParamSpec
        The parameter.
    value : float
        Its value [SI].
    """
    scale, unit = display_unit(spec)
    return f"{spec.symbol} = {_fmt(value * scale)}" + ("" if unit == "-" else f" {unit}")


def verdict_sentence(intro: str, ident: Identifiability, spec_of: Callable, *,
                     subject: str, rel_sv: Sequence[float] | None = None,
                     reasons: Mapping[str, str] | None = None, advice: str = "",
                     undefined: Sequence[str] = ()) -> str:
    """The identifiability verdict in words (one sentence structure for every fit).

    Parameters
    ----------
    intro : str
        The data in words (``"From these data (8 pair curves ..., 1616 points"``, without
        the closing parenthesis: the parameters fixed by the user are added).
    ident : Identifiability
        The record.
    spec_of : callable
        ``spec_of(name)`` → :class:`~pamident.params.ParamSpec` (symbols, units).
    subject : str
        What the fit describes, for the case that nothing was fitted (``"muscle"``).
    rel_sv : sequence of float, optional
        Relative singular values of the scaled sensitivity, when the verdict comes from it.
    reasons : mapping, optional
        Why each prior is reasonable, by parameter.
    advice : str
        What data would resolve more, appended.
    undefined : sequence of str
        Not-identified parameters without a standard error (default: all of them when the
        verdict comes from the sensitivity).
    """
    def sym(ks):
        return words([spec_of(k).symbol for k in ks])

    text = intro
    if ident.fixed_by_user:
        text += ", with " + ", ".join(value_text(spec_of(k), v)
                                      for k, v in ident.fixed_by_user.items()) + \
            " fixed by the user"
    text += ") "
    if not ident.analysed:
        return text + ("no parameter was fitted (all are fixed by the user): the errors are "
                       f"those of the given {subject} on these data.")
    zero = [k for k in ident.determined if k in ident.consistent_with_zero]
    zero_text = (f"; {sym(zero)} {'is' if len(zero) == 1 else 'are'} consistent with zero "
                 "(within two standard errors of 0)" if zero else "")
    if not ident.confounded:
        text += f"all {len(ident.analysed)} fitted parameters ({sym(ident.analysed)}) are determined"
        if rel_sv is not None:
            smin = min(rel_sv) if len(rel_sv) else float("nan")
            text += (f" (smallest relative singular value of the scaled sensitivity "
                     f"{smin:.1e})")
        text += zero_text + ". "
    elif rel_sv is not None:
        text += _svd_part(ident, spec_of, sym)
    else:
        what = [spec_of(k).symbol for k in ident.determined]
        text += (words(what) + (" is" if len(what) == 1 else " are") + " determined" + zero_text
                 + "; " if what else "")
        missing = [k for k in ident.confounded if k in undefined]
        text += (f"{sym(ident.confounded)} {'is' if len(ident.confounded) == 1 else 'are'} not "
                 "identified by these data")
        if missing:
            text += (": their standard errors are undefined (null)" if missing == ident.confounded
                     else f" (standard error undefined, null, for {sym(missing)})")
        text += ". "
    if ident.resolved_by_prior:
        reasons = reasons or {}
        groups: list[tuple[str, list[str]]] = []  # consecutive priors with one reason
        for k, v in ident.resolved_by_prior.items():
            why = reasons.get(k, "model default")
            if not groups or groups[-1][0] != why:
                groups.append((why, []))
            groups[-1][1].append(value_text(spec_of(k), v))
        pri = ", ".join(f"{words(vals)} ({why})" for why, vals in groups)
        text += f"Resolved by priors: {pri}"
        if ident.carriers:
            text += f"; {sym(ident.carriers)} fitted given them"
        if ident.cost_increase is None:
            text += ". "
        else:
            text += (", which leaves the fitted forces unchanged. " if ident.cost_increase < 1e-3
                     else f" (cost up by {100 * ident.cost_increase:.2g} %). ")
    return (text + advice).strip()


def _svd_part(ident: Identifiability, spec_of: Callable, sym: Callable) -> str:
    """What is determined when the sensitivity has undetermined directions."""
    combos = []
    for c in ident.combinations:
        t = f"{c['symbol']} = {c['formula']} = {_fmt(c['value_display'])}"
        if c["stderr_display"] is not None:
            t += f" ± {_fmt(c['stderr_display'], 2)}"
        combos.append(t + ("" if c["unit"] == "-" else f" {c['unit']}"))
    n_comb = len(ident.confounded) - len(ident.null_directions)
    what = [spec_of(k).symbol for k in ident.determined]
    what += combos if combos else [f"{max(n_comb, 0)} combination(s) of {sym(ident.confounded)}"]
    text = "only " + words(what) + " are determined; "
    return text + (f"{sym(ident.confounded)} enter the force only through "
                   + ("that combination" if combos and n_comb == 1 else "these combinations")
                   + " and are not identified (the scaled sensitivity has "
                   f"{len(ident.null_directions)} undetermined direction(s)): their standard "
                   "errors are undefined (null). ")

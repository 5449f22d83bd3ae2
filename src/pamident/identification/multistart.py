"""Global first stage of the fits: screened start points, then local least-squares fits.

A bad initial guess must not matter, so every fit starts from several points and keeps the
best local solution:

* :func:`sobol_points` screens a scrambled Sobol sample of the parameter box (log-uniform
  for bounds spanning more than a decade) and keeps the best few *distinct* points — the
  muscle fit's screen; the passive fit screens its (zb, v0) grid by non-negative linear
  least squares instead (variable projection, :mod:`pamident.identification.passive`);
* :func:`local_fit` is one bounded least-squares fit (lmfit ``Minimizer`` with scipy's
  ``least_squares`` [1]_, [2]_);
* :func:`local_fits` polishes a list of starts with it and sorts the solutions by cost —
  the one function both fits use;
* :func:`multistart` is the muscle fit's whole stage: initial values plus the Sobol points,
  polished with loose tolerances (in a flat valley the trust-region steps crawl along it for
  no gain in cost).

References
----------
.. [1] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", Zenodo, doi:10.5281/zenodo.11813.
.. [2] I. M. Sobol', "On the distribution of points in a cube and the approximate
   evaluation of integrals", USSR Comput. Math. Math. Phys. 7(4), 86–112, 1967.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from typing import Any, NamedTuple

import numpy as np

from pamident.identification.problem import cost
from pamident.identification.progress import Progress, span, step

__all__ = ["Run", "values_of", "with_values", "sample_box", "sobol_points", "local_fit",
           "local_fits", "multistart"]

#: Points of the Sobol screening per varied parameter (at least 64 in all).
_SCREEN_PER_PARAM = 32
#: Tolerance (ftol, xtol, gtol) of the local fits of the global stage.
_STAGE1_TOL = 1e-6
#: Evaluations per (varied parameter + 1) allowed to each local fit of the global stage.
_STAGE1_NFEV = 40

Residual = Callable[[Mapping[str, float]], np.ndarray]


class Run(NamedTuple):
    """One local fit of the global stage.

    Attributes
    ----------
    cost : float
        Cost reached (:func:`pamident.identification.problem.cost`).
    result : lmfit.minimizer.MinimizerResult
        The fit.
    minimizer : lmfit.Minimizer
        Its minimizer.
    start : dict
        Start values of the varied parameters.
    """

    cost: float
    result: Any
    minimizer: Any
    start: dict


def values_of(params) -> dict[str, float]:
    """All parameter values of lmfit ``Parameters`` as floats.

    Parameters
    ----------
    params : lmfit.Parameters
        The parameters.
    """
    return {k: float(v) for k, v in params.valuesdict().items()}


def with_values(params, updates: Mapping[str, float]) -> dict[str, float]:
    """All parameter values after setting ``updates`` (constraint expressions re-evaluated).

    Parameters
    ----------
    params : lmfit.Parameters
        The parameters (not changed).
    updates : mapping
        New values by name.
    """
    if not any(p.expr for p in params.values()):
        return {**values_of(params), **updates}
    p = params.copy()
    for k, v in updates.items():
        p[k].value = v
    p.update_constraints()
    return values_of(p)


def sample_box(params, names: Sequence[str], n: int, seed: int, spec_of: Callable):
    """Scrambled Sobol points in the box of ``names`` (log-uniform over wide positive bounds).

    Parameters
    ----------
    params : lmfit.Parameters
        Bounds (infinite ones are replaced by the spec's).
    names : sequence of str
        Parameters to sample.
    n : int
        Least number of points (rounded up to a power of two).
    seed : int
        Seed of the scrambling.
    spec_of : callable
        ``spec_of(name)`` → :class:`~pamident.params.ParamSpec`.

    Returns
    -------
    x : ndarray, shape (m, len(names))
        The points [SI].
    u : ndarray, shape (m, len(names))
        The same in unit-cube coordinates.
    """
    from scipy.stats import qmc

    lo, hi, logs = [], [], []
    for k in names:
        spec = spec_of(k)
        a = params[k].min if np.isfinite(params[k].min) else spec.min
        b = params[k].max if np.isfinite(params[k].max) else spec.max
        log = a > 0 and b / a > 10.0
        lo.append(math.log(a) if log else a)
        hi.append(math.log(b) if log else b)
        logs.append(log)
    m = max(int(math.ceil(math.log2(max(n, 2)))), 1)
    u = qmc.Sobol(d=len(names), scramble=True, seed=seed).random_base2(m)
    lo_a, hi_a, log_a = np.array(lo), np.array(hi), np.array(logs)
    x = lo_a + u * (hi_a - lo_a)
    x[:, log_a] = np.exp(x[:, log_a])
    return x, u


def sobol_points(residual: Residual, params0, free: Sequence[str], starts: int, seed: int,
                 spec_of: Callable, cost_of: Callable[[np.ndarray], float]) -> list[dict]:
    """The ``starts`` best distinct points of a Sobol screening of the parameter box.

    Parameters
    ----------
    residual : callable
        ``residual(values)`` → residual vector, for all parameter values [SI].
    params0 : lmfit.Parameters
        Bounds and the values of the parameters not screened.
    free : sequence of str
        Parameters screened.
    starts : int
        How many points to keep.
    seed : int
        Seed of the Sobol scrambling.
    spec_of : callable
        ``spec_of(name)`` → :class:`~pamident.params.ParamSpec` (bounds where lmfit's are
        infinite).
    cost_of : callable
        Cost of a residual vector.

    Returns
    -------
    list of dict
        Start values of ``free``, best first; points closer than 0.1 of the box in every
        coordinate to a better one are skipped.
    """
    x, u = sample_box(params0, free, max(64, _SCREEN_PER_PARAM * len(free)), seed, spec_of)
    with np.errstate(all="ignore"):
        costs = np.array([cost_of(residual(with_values(params0, dict(zip(free, row)))))
                          for row in x])
    costs = np.where(np.isfinite(costs), costs, np.inf)
    chosen: list[int] = []
    for i in np.argsort(costs):
        if len(chosen) == starts or not np.isfinite(costs[i]):
            break
        if all(np.max(np.abs(u[i] - u[j])) > 0.1 for j in chosen):
            chosen.append(int(i))
    return [{k: float(v) for k, v in zip(free, x[i])} for i in chosen]


def local_fit(residual: Residual, params, **least_squares_kw):
    """One bounded least-squares fit (lmfit Minimizer, method ``least_squares``).

    Parameters
    ----------
    residual : callable
        ``residual(values)`` → residual vector, ``values`` the dict of all parameters.
    params : lmfit.Parameters
        Start values, bounds, ``vary`` and constraints.
    **least_squares_kw
        Passed to :func:`scipy.optimize.least_squares` through lmfit (``loss``,
        ``f_scale``, ``x_scale``, ``ftol``, ``max_nfev`` ...); lmfit's defaults otherwise.

    Returns
    -------
    minimizer : lmfit.Minimizer
    result : lmfit.minimizer.MinimizerResult
    """
    import lmfit

    def resid(p):
        return residual(p.valuesdict())

    minimizer = lmfit.Minimizer(resid, params, nan_policy="raise")
    with warnings.catch_warnings():
        # lmfit takes sqrt of a singular covariance's diagonal in confounded problems
        warnings.simplefilter("ignore", RuntimeWarning)
        result = minimizer.minimize(method="least_squares", **least_squares_kw)
    return minimizer, result


def local_fits(residual: Residual, starts: Sequence, cost_of: Callable[[np.ndarray], float],
               points: Sequence[dict] | None = None, progress: Progress | None = None,
               **least_squares_kw) -> list[Run]:
    """Local fits from several starts, best first.

    Parameters
    ----------
    residual : callable
        ``residual(values)`` → residual vector.
    starts : sequence of lmfit.Parameters
        One set of start parameters per fit.
    cost_of : callable
        Cost of a residual vector (the sort key).
    points : sequence of dict, optional
        The start values to record with each run (default: the varied values of each start).
    progress : callable, optional
        ``progress(fraction, label)`` after each local fit
        (:mod:`pamident.identification.progress`).
    **least_squares_kw
        Passed to :func:`local_fit`.

    Returns
    -------
    list of Run
        Sorted by cost (stable: the earlier start wins a tie); starts that failed or gave
        non-finite residuals are left out.
    """
    runs = []
    for i, params in enumerate(starts):
        point = points[i] if points is not None else {
            k: float(p.value) for k, p in params.items() if p.vary}
        try:
            minimizer, res = local_fit(residual, params, **least_squares_kw)
        except (ValueError, FloatingPointError):
            continue
        finally:
            step(progress, (i + 1) / len(starts), f"start {i + 1} of {len(starts)}")
        if not np.all(np.isfinite(res.residual)):
            continue
        runs.append(Run(cost_of(res.residual), res, minimizer, point))
    runs.sort(key=lambda run: run.cost)
    return runs


def multistart(residual: Residual, params0, free: Sequence[str], *, starts: int, seed: int,
               spec_of: Callable, loss: str = "linear", f_scale: float = 1.0,
               progress: Progress | None = None) -> list[Run]:
    """Local fits from the initial values and the best distinct Sobol points.

    Parameters
    ----------
    residual : callable
        ``residual(values)`` → residual vector, for all parameter values [SI].
    params0 : lmfit.Parameters
        Initial values, bounds and constraints.
    free : sequence of str
        The varied parameters.
    starts : int
        Sobol points polished besides the initial values (0: the initial values only).
    seed : int
        Seed of the screening.
    spec_of : callable
        ``spec_of(name)`` → :class:`~pamident.params.ParamSpec`.
    loss : str
        Loss of the local fits and of their cost.
    f_scale : float
        Soft margin of a robust loss (residual units).
    progress : callable, optional
        ``progress(fraction, label)`` after the screening and after each local fit
        (:mod:`pamident.identification.progress`).

    Returns
    -------
    list of Run
        Sorted by cost (best first).
    """
    cost_of = partial(cost, loss=loss, f_scale=f_scale)
    points = [{k: float(params0[k].value) for k in free}]
    screened = bool(starts and free)
    if screened:
        step(progress, 0.0, "screening the parameter box")
        points += sobol_points(residual, params0, free, starts, seed, spec_of, cost_of)
    params = []
    for sp in points:
        p = params0.copy()
        for k, v in sp.items():
            p[k].value = v
        params.append(p)
    tol = _STAGE1_TOL
    # the screening costs about as much as one local fit
    share = 1.0 / (len(points) + 1) if screened else 0.0
    step(progress, share, f"{len(points)} local fit(s)")
    return local_fits(residual, params, cost_of, points, span(progress, share, 1.0),
                      loss=loss, f_scale=f_scale,
                      x_scale="jac", ftol=tol, xtol=tol, gtol=tol,
                      max_nfev=_STAGE1_NFEV * (len(free) + 1))

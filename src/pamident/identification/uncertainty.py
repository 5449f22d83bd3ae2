"""Uncertainty of fitted parameters: covariance, standard errors, delta method, intervals.

:func:`curve_covariance`
    The covariance of the final fit, with each curve's own scatter (sandwich estimator [2]_):
    both fits use it; for one curve and a least-squares loss it is lmfit's own
    inv(JᵀJ)·χ²ᵣ [1]_.
:func:`hac_covariance`
    The covariance of a fit to time series whose residuals are correlated in time (the
    simulation error of a shaker test): a sandwich whose middle sums the score products
    over lags within each block of the record (Newey–West [3]_), with the weights of a
    robust loss; or the delete-one-block jackknife of the cluster sandwich (CR3 [4]_).
:func:`parameter_stderr`, :func:`correlations`
    Standard errors and correlations of the parameters the data determine (``None`` where
    they are not defined).
:func:`delta_stderr`
    Standard error of a function of the parameters (delta method), e.g. a combination the
    data determine when its parameters are confounded.
:func:`conf_interval`
    Profile-likelihood intervals, guarded: lmfit's ``conf_interval`` fails with bounds and
    near-flat directions (lmfit issues #64, #308, #936), and then the intervals come from the
    covariance (value ± k·stderr) and say so.

References
----------
.. [1] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", Zenodo, doi:10.5281/zenodo.11813.
.. [2] H. White, "A heteroskedasticity-consistent covariance matrix estimator and a direct
   test for heteroskedasticity", Econometrica 48(4), 817–838, 1980 (the sandwich).
.. [3] W. K. Newey, K. D. West, "A simple, positive semi-definite, heteroskedasticity and
   autocorrelation consistent covariance matrix", Econometrica 55(3), 703–708, 1987.
.. [4] A. C. Cameron, D. L. Miller, "A practitioner's guide to cluster-robust inference",
   J. Human Resources 50(2), 317–372, 2015 (few clusters: the jackknife CR3).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np

__all__ = ["curve_covariance", "hac_covariance", "parameter_stderr", "correlations",
           "delta_stderr", "conf_interval"]


def curve_covariance(result, groups: Sequence[np.ndarray], robust: bool) -> None:
    """Covariance that allows each group of residuals (curve) its own scatter.

    The relative-error criterion of the muscle fit weights every curve by its force range,
    not by its noise, so the residual scatter differs between curves (an isobar's noise is
    larger relative to its range than a pair curve's); lmfit's inv(JᵀJ)·χ²ᵣ assumes one
    scatter for all and mis-states the standard errors. Here
    cov = B⁻¹·(J̃ᵀ·Ω·J̃)·B⁻¹, B = J̃ᵀJ̃, Ω = diag(s_c²) with s_c the scatter of the
    residuals of group c (rms, or 1.4826 × MAD for a robust loss, so that outliers the
    loss ignores do not count), with the n/(n − p) degrees-of-freedom correction (White 1980). J̃ is
    the Jacobian least_squares reports (weighted by the loss for a robust one).

    With a single group and a least-squares loss, Ω = χ²ᵣ·I and the sandwich is lmfit's own
    estimate χ²ᵣ·B⁻¹, which is then kept as lmfit computed it (the passive loop is one
    curve).

    Parameters
    ----------
    result : lmfit.minimizer.MinimizerResult
        The final fit; its ``covar``, and the ``stderr`` and ``correl`` of its parameters,
        are updated in place. Left alone if J̃ is rank deficient.
    groups : sequence of ndarray
        Residual indices of each group (:attr:`~pamident.identification.problem.MuscleProblem.groups`).
    robust : bool
        Robust (MAD) scatters, for a robust loss.
    """
    jac = getattr(result, "jac", None)
    names = list(result.var_names or [])
    if jac is None or not names or (len(groups) == 1 and not robust):
        return
    r = np.asarray(result.residual, dtype=float)
    n, p = r.size, len(names)
    omega = np.empty(n)
    for idx in groups:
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


def hac_covariance(jac: np.ndarray, residual: np.ndarray, blocks: Sequence[np.ndarray],
                   weights: np.ndarray | None = None, lags: int | str | None = None):
    """Autocorrelation-consistent covariance of a least-squares (or M-) estimate.

    cov = B⁻¹·S·B⁻¹·n/(n − p) with B = Σ w·JᵀJ and S = Σ over blocks and lags |l| ≤ L of
    (1 − |l|/(L + 1))·Σ_t g_t·g_{t−l}ᵀ, the scores g_t = Σ_channels w·r·J at time t. With
    ``lags=0`` and one channel this is the heteroskedasticity-consistent sandwich; residuals
    that are correlated over L samples (neighbouring samples of a simulation error are)
    would otherwise make the standard errors too small by about √(correlation length).

    Parameters
    ----------
    jac : ndarray, shape (n, p)
        Jacobian of the residuals at the solution.
    residual : ndarray, shape (n,)
        Residuals at the solution.
    blocks : sequence of ndarray
        Residual indices per block, shape (channels, T) each, columns in time order (a
        segment of the record, one row per compared channel); lags do not cross blocks.
    weights : ndarray, optional
        ρ'(r²) of a robust loss per residual (default 1: least squares).
    lags : int, "block" or "jackknife", optional
        Bandwidth L (default: from the residuals' autocorrelation, see Notes); ``"block"``
        counts every lag within a block with weight one (the cluster-robust sandwich:
        blocks taken as independent, anything within a block as correlated);
        ``"jackknife"`` is the delete-one-block jackknife of that sandwich (CR3, the
        module's reference [4]: each block's score through (B − B_g)⁻¹ instead of B⁻¹: with few blocks for the
        parameters the plain sandwich is too small, since the fit has already absorbed part
        of each block's error).

    Returns
    -------
    cov : ndarray, shape (p, p) or None
        None when B is singular.
    lags : int
        The bandwidth used.

    Notes
    -----
    The default bandwidth is twice the lag at which the autocorrelation of the scores
    (summed over parameters, normalised per parameter) first falls below 0.1, at least 1
    and at most a quarter of the shortest block.
    """
    J = np.asarray(jac, dtype=float)
    r = np.asarray(residual, dtype=float)
    n, p = J.shape
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=float)
    B = (J * w[:, None]).T @ J
    try:
        b_inv = np.linalg.inv(B)
    except np.linalg.LinAlgError:
        return None, 0
    score = J * (w * r)[:, None]
    series: list[np.ndarray] = [score[idx].sum(axis=0) for idx in blocks]            # (T, p) per block
    if lags == "jackknife":
        return _cluster_jackknife(J, w, B, b_inv, blocks, series)
    if lags == "block":
        S = sum(np.outer(g.sum(axis=0), g.sum(axis=0)) for g in series)
        cov = b_inv @ S @ b_inv * len(series) / max(len(series) - 1, 1)
        return cov, max(g.shape[0] for g in series)
    if lags is None:
        norm = np.sqrt(np.maximum(np.sum(score**2, axis=0), 1e-300))
        s = np.concatenate([x / norm for x in series]).sum(axis=1)
        s = s - s.mean()
        var = float(s @ s)
        shortest = min(x.shape[0] for x in series)
        lag = 0
        for k in range(1, max(shortest // 4, 1)):
            if var <= 0 or float(s[k:] @ s[:-k]) / var < 0.1:
                break
            lag = k
        lags = int(min(max(2 * lag, 1), max(shortest // 4, 1)))
    n_lags = int(lags)
    S = np.zeros((p, p))
    for g in series:
        S += g.T @ g
        for k in range(1, n_lags + 1):
            c = g[k:].T @ g[:-k]
            S += (1.0 - k / (n_lags + 1.0)) * (c + c.T)
    cov = b_inv @ S @ b_inv * n / max(n - p, 1)
    return cov, n_lags


def _cluster_jackknife(J, w, B, b_inv, blocks, series):
    """(G − 1)/G · Σ_g d_g·d_gᵀ, d_g = (B − B_g)⁻¹·s_g: the one-step shift of the estimate
    when block g is left out (B⁻¹·s_g where the rest alone is singular)."""
    G = len(series)
    S = np.zeros_like(B)
    for idx, g in zip(blocks, series):
        rows = np.asarray(idx).ravel()
        Bg = (J[rows] * w[rows, None]).T @ J[rows]
        s = g.sum(axis=0)
        try:
            d = np.linalg.solve(B - Bg, s)
        except np.linalg.LinAlgError:
            d = b_inv @ s
        if not np.all(np.isfinite(d)):
            d = b_inv @ s
        S += np.outer(d, d)
    return S * (G - 1) / max(G, 1), max(x.shape[0] for x in series)


def parameter_stderr(params, names: Sequence[str], undefined: Sequence[str] = ()
                     ) -> dict[str, float | None]:
    """Standard error of each parameter, ``None`` where it is not defined.

    Parameters
    ----------
    params : lmfit.Parameters
        Parameters of the final fit.
    names : sequence of str
        Parameters to report.
    undefined : sequence of str
        Parameters whose standard error is not defined (not identified, set from a prior).

    Returns
    -------
    dict
        ``None`` for fixed or constrained parameters, those in ``undefined``, and where the
        covariance gave no finite, positive value.
    """
    out: dict[str, float | None] = {}
    for k in names:
        par = params[k]
        se = par.stderr
        ok = (par.vary and not par.expr and k not in undefined and se is not None
              and np.isfinite(se) and se > 0)
        out[k] = float(se) if ok else None
    return out


def correlations(params, names: Sequence[str]) -> dict[str, dict[str, float]]:
    """Correlation coefficients between the parameters ``names`` (``{a: {b: r}}``).

    Parameters
    ----------
    params : lmfit.Parameters
        Parameters of the final fit.
    names : sequence of str
        Parameters with a defined standard error.
    """
    return {k: {j: float(c) for j, c in (params[k].correl or {}).items() if j in names}
            for k in names}


def delta_stderr(func: Callable[[Mapping[str, float]], float], values: Mapping[str, float],
                 result) -> float | None:
    """Standard error of ``func(values)`` from the final covariance (delta method).

    Parameters
    ----------
    func : callable
        ``func(values)`` → float, of all parameter values [SI].
    values : mapping
        The fitted values [SI].
    result : lmfit.minimizer.MinimizerResult
        The final fit (its ``covar`` over ``var_names``).
    """
    names = list(result.var_names or [])
    covar = getattr(result, "covar", None)
    if not names or covar is None:
        return None
    grad = []
    for k in names:
        v = values[k]
        h = 1e-6 * max(abs(v), 1e-12)
        grad.append((func({**values, k: v + h}) - func({**values, k: v - h})) / (2 * h))
    g = np.array(grad)
    var = float(g @ covar @ g)
    return math.sqrt(var) if var >= 0 and np.isfinite(var) else None


def conf_interval(minimizer, result, values: Mapping[str, float],
                  stderr: Mapping[str, float | None], sigmas: Sequence[float] = (1, 2),
                  to_si: Mapping[str, float] | None = None) -> dict:
    """Profile-likelihood confidence intervals of the determined parameters, guarded.

    Parameters
    ----------
    minimizer : lmfit.Minimizer or None
        The final minimizer (``None`` for a fit read back from a file: the covariance
        intervals are given, and ``"reason"`` says why).
    result : lmfit.minimizer.MinimizerResult or None
        The final fit.
    values : mapping
        Fitted values [SI].
    stderr : mapping
        Standard errors [SI]; parameters with ``None`` are left out.
    sigmas : sequence of float
        Confidence levels in standard deviations.
    to_si : mapping, optional
        Factor from the minimizer's parameter units to SI, per parameter (the passive fit
        works in mm and N); none: the minimizer works in SI.

    Returns
    -------
    dict
        ``{"method": "profile" | "covariance", "reason": str, "intervals":
        {name: [(probability, bound), ...]}}`` [SI], each list in lmfit's layout: bounds
        from the lowest up, the fitted value in the middle as probability 0, e.g.
        ``[(0.954, lo2), (0.683, lo1), (0.0, best), (0.683, hi1), (0.954, hi2)]``.
    """
    import lmfit
    from scipy.special import erf

    known = {k: se for k, se in stderr.items() if se is not None}
    names = list(known)
    if minimizer is None or result is None:
        reason = "the profile needs the fit in memory (this result was read from a file)"
    else:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ci = lmfit.conf_interval(minimizer, result, p_names=names, sigmas=list(sigmas))
            scale = to_si or {}
            return {"method": "profile", "reason": "",
                    "intervals": {k: [(float(pr), float(v) * scale.get(k, 1.0)) for pr, v in rows]
                                  for k, rows in ci.items()}}
        except Exception as exc:  # lmfit raises many kinds here
            reason = f"{type(exc).__name__}: {exc}".splitlines()[0]
    out = {}
    for k in names:
        rows = [(0.0, values[k])]
        for s in sigmas:
            prob = float(erf(s / math.sqrt(2)))
            rows += [(prob, values[k] - s * known[k]), (prob, values[k] + s * known[k])]
        out[k] = sorted(rows, key=lambda row: row[1])
    return {"method": "covariance", "reason": reason, "intervals": out}

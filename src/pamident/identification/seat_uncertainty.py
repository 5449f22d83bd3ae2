"""Stage 4 of the dynamic identification: how sure the identified seat is.

:func:`estimate_uncertainty` gives the covariance of the output-error estimate from its final
Jacobian — autocorrelation-consistent (:func:`pamident.identification.uncertainty.hac_covariance`:
neighbouring samples of a simulation error are correlated, so the plain inv(JᵀJ)·σ² would
be too small) — plus two systematic shifts it cannot see (:func:`systematic_shifts`): how
far the estimate moves when the simulator's internal rate is halved (the discretisation of
the contact instants) and when the measured platform acceleration, the input of every
simulation, carries another realisation of its own sensor noise (errors in the input, which
output error does not model [1]_). Each is a one-step (Gauss–Newton) shift at the estimate,
added to the covariance as a rank-one term, so the standard errors reported are the
statistical ones widened by what the simulation and the input noise leave uncertain
(``docs/identification.md#dynamic-identification``). On request a bootstrap over segments.
:func:`score_test` decides whether a quantity held at zero (the cubic bumper term) is needed.

References
----------
.. [1] L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999
   (ch. 9: asymptotic distribution of the estimate; errors in the input).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pamident.errors import RunError
from pamident.identification import output_error as oe

__all__ = ["estimate_uncertainty", "systematic_shifts", "optimum_resolution", "secant_curvature",
           "score_test"]


def systematic_shifts(prep, stage: dict, *, loss: str, f_scale: float, draws: int = 2,
                      seed: int = 0) -> dict[str, np.ndarray]:
    """One-step shifts of the estimate under the simulation's and the input's own errors.

    With H = Jᵀ·W·J at the estimate, a change δr of the residual moves the minimum by
    Δθ = −H⁻¹·Jᵀ·W·δr. ``numerical``: δr from simulating at half the internal rate (for a
    first-order error in the step, the shift from h to 2h is the error at h);
    ``input_noise``: the rms over ``draws`` of δr from the platform acceleration with
    another realisation of its estimated sensor noise added.

    Parameters
    ----------
    prep : Prepared
        Stage 1 (the record and its noise).
    stage : dict
        Stage 3 (``fit`` and ``sim``).
    loss, f_scale : str, float
        The loss of the fit.
    draws : int
        Noise realisations of the input check.
    seed : int
        Seed of those realisations.

    Returns
    -------
    dict
        ``numerical`` and ``input_noise``: shift per free quantity [SI], in the order of
        ``stage["fit"].free``.
    """
    fit, sim = stage["fit"], stage["sim"]
    seat = oe.seat_with(prep.seat, prep.params, fit.values)
    J, r0 = fit.jac, fit.residual
    w = oe.loss_weights(r0, loss, f_scale)
    H = (J * w[:, None]).T @ J

    def shift(other) -> np.ndarray:
        try:
            r = other.residual(seat)
            return -np.linalg.solve(H, J.T @ (w * (r - r0)))
        except (np.linalg.LinAlgError, RunError):
            return np.zeros(J.shape[1])

    out = {"numerical": shift(sim.variant(internal_rate=0.5 * sim.rate_int))}
    sigma = prep.noise.get("platform_acc", 0.0)
    rec = sim.record
    if sigma > 0 and draws > 0:
        rng = np.random.default_rng([seed, 11])
        steps = [shift(sim.variant(record=dataclasses.replace(
            rec, platform_acc=rec.platform_acc + rng.normal(0.0, sigma, rec.n))))
            for _ in range(int(draws))]
        out["input_noise"] = np.sqrt(np.mean(np.square(steps), axis=0))
    return out


def optimum_resolution(prep, stage: dict, *, loss: str, f_scale: float,
                       seed: int = 0) -> dict | None:
    """How closely an optimiser can locate the minimum of a jagged cost: 2ε·H⁻¹.

    The cost jumps by ε (rms, :func:`~pamident.identification.oe_multistart.cost_jitter`)
    when contact instants cross the simulator's internal steps; near the minimum its smooth
    part is ½·ΔᵀHΔ with H = Jᵀ·W·J, so every point where the smooth rise is below ε is as
    good as the minimum to the optimiser. The covariance 2ε·H⁻¹ has that region as its
    one-standard-error ellipsoid.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    stage : dict
        Stage 3 (``fit`` and ``sim``).
    loss, f_scale : str, float
        The loss of the fit.
    seed : int
        Seed of the moves that measure ε.

    Returns
    -------
    dict or None
        ``jitter`` (ε [cost units]) and ``cov`` (2ε·H⁻¹ [SI], free quantities in the order
        of ``stage["fit"].free``); None when H is singular.
    """
    from pamident.identification.oe_multistart import cost_jitter

    fit, sim = stage["fit"], stage["sim"]
    eps = cost_jitter(sim, prep.seat, prep.params, fit, loss=loss, f_scale=f_scale, seed=seed)
    w = oe.loss_weights(fit.residual, loss, f_scale)
    try:
        Hinv = np.linalg.inv((fit.jac * w[:, None]).T @ fit.jac)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(Hinv)):
        return None
    return {"jitter": float(eps), "cov": 2.0 * eps * Hinv}


def secant_curvature(prep, stage: dict, jitter: float, *, loss: str, f_scale: float,
                     directions: int = 3) -> dict | None:
    """The curvature of the cost along its flattest directions, measured over a range
    where the smooth rise stands above the jumps; the covariance transformed to it.

    A Jacobian taken by differences of a jagged cost carries noise, and its JᵀWJ is then
    too large exactly where the cost is flat (the noise adds to every direction), so the
    covariance is too small there: on the shipped synthetic tests, in the direction where a
    lower friction level and a larger viscous damping trade off. Along each of the
    ``directions`` eigenvectors of the scaled H = JᵀWJ with the smallest eigenvalues, the
    cost is evaluated at ±m, where the quadratic model rises by R = max(20·ε, 20)
    (ε = ``jitter``): q = (c(+m) + c(−m) − 2·c(θ))/(2R) is the measured over the modelled
    curvature. Where q < 1 the eigenvalue is scaled by max(q, 0.02) (a direction along
    which the cost does not rise at all counts as 50 times flatter than modelled), and the
    covariance is transformed by T = H'⁻¹·H.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    stage : dict
        Stage 3 (``fit`` and ``sim``).
    jitter : float
        ε, the rms jump of the cost [cost units].
    loss, f_scale : str, float
        The loss of the fit.
    directions : int
        Flattest directions measured.

    Returns
    -------
    dict or None
        ``transform`` (T), ``ratios`` (q per measured direction), ``rise`` (R); None when H
        is singular or nothing can be measured.
    """
    from pamident.identification.problem import cost

    fit, sim = stage["fit"], stage["sim"]
    free = list(fit.free)
    if not free or any(prep.params[k].quantum > 0 for k in free):
        return None
    w = oe.loss_weights(fit.residual, loss, f_scale)
    H = (fit.jac * w[:, None]).T @ fit.jac
    d = np.sqrt(np.maximum(np.diag(H), 1e-300))
    lam, U = np.linalg.eigh(H / np.outer(d, d))
    if not np.all(np.isfinite(lam)) or lam[0] <= 0:
        return None
    rise = max(20.0 * float(jitter), 20.0)
    c0 = cost(fit.residual, loss, f_scale)
    ratios = []
    new = lam.copy()
    for i in range(min(int(directions), len(free))):
        step = (U[:, i] / d) * np.sqrt(2.0 * rise / lam[i])
        costs = []
        for sign in (1.0, -1.0):
            v = dict(fit.values)
            for j, k in enumerate(free):
                spec = prep.params[k].spec
                v[k] = float(np.clip(v[k] + sign * step[j], spec.min, spec.max))
            try:
                costs.append(cost(sim.residual(oe.seat_with(prep.seat, prep.params, v)),
                                  loss, f_scale))
            except RunError:
                costs.append(float("nan"))
        if not all(np.isfinite(costs)):
            continue
        q = (costs[0] + costs[1] - 2.0 * c0) / (2.0 * rise)
        ratios.append(float(q))
        if q < 1.0:
            new[i] = lam[i] * max(q, 0.02)
    if not ratios:
        return None
    Hs_new = (U * new) @ U.T
    H_new = Hs_new * np.outer(d, d)
    try:
        T = np.linalg.solve(H_new, H)
    except np.linalg.LinAlgError:
        return None
    return {"transform": T, "ratios": ratios, "rise": rise}


def estimate_uncertainty(prep, stage: dict, *, loss: str, f_scale: float,
                bootstrap: int = 0, seed: int = 0, hac_lags="jackknife", checks: bool = True) -> dict:
    """Stage 4: covariance from the final Jacobian (autocorrelation-consistent); bootstrap.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    stage : dict
        Stage 3.
    loss, f_scale : str, float
        The loss of the fit (its weights enter the covariance).
    bootstrap : int
        Replicates of a bootstrap over segments (0: none); each refits from the estimate.
    seed : int
        Seed of the resampling.
    hac_lags : int, "block", "jackknife" or None
        Bandwidth of :func:`~pamident.identification.uncertainty.hac_covariance`
        (``"block"``: segments independent, everything within one correlated;
        ``"jackknife"``: the same, each segment's score as the shift of the estimate when it
        is left out, which stays honest with few segments per parameter).
    checks : bool
        Add the systematic shifts of :func:`systematic_shifts` and the resolution of
        :func:`optimum_resolution` to the covariance.

    Returns
    -------
    dict
        ``stderr`` and ``correlations`` of the free quantities (total), ``cov``, ``lags``,
        ``budget`` (per quantity ``statistical``, ``numerical``, ``input_noise``,
        ``optimum`` [SI]: :func:`optimum_resolution`, ``curvature``: the widening of
        :func:`secant_curvature`), ``jitter`` (ε), ``curvature`` (``ratios``, ``rise``),
        ``bootstrap`` (None, or ``replicates``, ``stderr``, ``values``).
    """
    from pamident.identification.uncertainty import hac_covariance

    fit, sim = stage["fit"], stage["sim"]
    free = fit.free
    out: dict[str, Any] = {"stderr": {}, "correlations": {}, "cov": None, "lags": 0,
                           "budget": {}, "bootstrap": None}
    if not free:
        return out
    w = oe.loss_weights(fit.residual, loss, f_scale)
    cov, lags = hac_covariance(fit.jac, fit.residual, sim.blocks(), w, lags=hac_lags)
    out["lags"] = lags
    if cov is not None and checks:
        shifts = systematic_shifts(prep, stage, loss=loss, f_scale=f_scale, seed=seed)
        stat = np.sqrt(np.maximum(np.diag(cov), 0.0))
        out["budget"] = {k: {"statistical": float(stat[i]),
                             **{name: float(abs(d[i])) for name, d in shifts.items()}}
                         for i, k in enumerate(free)}
        for d in shifts.values():
            cov = cov + np.outer(d, d)
        res = optimum_resolution(prep, stage, loss=loss, f_scale=f_scale, seed=seed)
        if res is not None:
            out["jitter"] = res["jitter"]
            for i, k in enumerate(free):
                out["budget"][k]["optimum"] = float(np.sqrt(max(res["cov"][i, i], 0.0)))
            cov = cov + res["cov"]
        curv = secant_curvature(prep, stage, out.get("jitter", 0.0), loss=loss,
                                f_scale=f_scale)
        if curv is not None:
            T = curv["transform"]
            wide = T @ cov @ T.T
            before = np.diag(cov).copy()
            grow = np.maximum(np.diag(wide), before)
            scale = np.sqrt(grow / np.maximum(np.diag(wide), 1e-300))
            cov = wide * np.outer(scale, scale)
            out["curvature"] = {"ratios": curv["ratios"], "rise": curv["rise"]}
            for i, k in enumerate(free):
                out["budget"][k]["curvature"] = float(np.sqrt(max(grow[i] - before[i], 0.0)))
    if cov is not None and np.all(np.isfinite(np.diag(cov))) and np.all(np.diag(cov) > 0):
        se = np.sqrt(np.diag(cov))
        out["cov"] = cov
        out["stderr"] = {k: float(s) for k, s in zip(free, se)}
        corr = cov / np.outer(se, se)
        out["correlations"] = {a: {b: float(corr[i, j]) for j, b in enumerate(free) if j != i}
                               for i, a in enumerate(free)}
    if bootstrap:
        rng = np.random.default_rng(seed)
        segs = sim.segments
        reps = []
        for _ in range(int(bootstrap)):
            pick = [segs[i] for i in rng.integers(0, len(segs), len(segs))]
            try:
                rep = oe.refine(sim, prep.seat, prep.params, fit.values, free, loss=loss,
                                f_scale=f_scale, tol=1e-4, max_nfev=8 * (len(free) + 1),
                                segments=pick)
            except RunError:
                continue
            reps.append([rep.values[k] for k in free])
        if len(reps) >= 2:
            arr = np.array(reps)
            out["bootstrap"] = {"replicates": len(reps), "requested": int(bootstrap),
                                "seed": int(seed),
                                "stderr": {k: float(s) for k, s in zip(free, arr.std(axis=0, ddof=1))},
                                "values": {k: arr[:, i].tolist() for i, k in enumerate(free)}}
    return out




def score_test(prep, stage: dict, keys: Sequence[str], *, loss: str,
               f_scale: float) -> dict:
    """Whether quantities held at zero are needed: a one-step estimate and its
    autocorrelation-consistent standard error at the restricted fit.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    stage : dict
        Stage 3 (the fit with ``keys`` held).
    keys : sequence of str
        The quantities tested.
    loss, f_scale : str, float
        The loss of the fit.

    Returns
    -------
    dict
        Per key ``estimate`` [SI], ``stderr`` [SI] and ``needed`` (estimate above twice
        its standard error: the data call for it).
    """
    from pamident.identification.uncertainty import hac_covariance

    fit, sim = stage["fit"], stage["sim"]
    out: dict[str, Any] = {}
    if not keys:
        return out
    cols = oe.jacobian(sim, prep.seat, prep.params, fit.values, list(keys), fit.residual)
    J = np.hstack([fit.jac, cols])
    w = oe.loss_weights(fit.residual, loss, f_scale)
    cov, _ = hac_covariance(J, fit.residual, sim.blocks(), w, lags="block")
    try:
        step = -np.linalg.solve((J * w[:, None]).T @ J, J.T @ (w * fit.residual))
    except np.linalg.LinAlgError:
        return out
    p = fit.jac.shape[1]
    for i, k in enumerate(keys):
        est = float(fit.values[k] + step[p + i])
        se = float(math.sqrt(cov[p + i, p + i])) if cov is not None and cov[p + i, p + i] > 0 else None
        out[k] = {"estimate": est, "stderr": se, "needed": bool(se is not None and est > 2.0 * se)}
    return out

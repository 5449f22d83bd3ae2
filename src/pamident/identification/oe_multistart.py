"""The output-error refinement made robust on a jagged cost: continuation, starts, polish.

The simulation error of a seat with bumpers and friction is not a smooth function of the
parameters: a contact begins at an internal step of the simulator and the damping force
cb·ż switches on there, friction reverses within a step, so as a parameter moves these
instants jump from step to step and the cost jumps with them (:func:`cost_jitter`). A
forward-difference Jacobian of such a cost is noisy (on the shipped EM5 test its columns
changed by 20–60 % with the step), the trust region shrinks on the jumps, and a single
refinement from the equation-error start stopped 20 % above the cost reached from the
truth, with kb 8 % and c 9 % off (``docs/identification.md#dynamic-identification``).
:func:`refine_multistart` is the output-error stage that replaces it:

1. optionally several starts — the equation-error start and seeded log-normal
   perturbations of it (:data:`SPREAD`) — screened by short refinements on every other
   segment, the best kept;
2. a refinement with the bumper onset held (:data:`HOLD_FIRST`): zb decides which samples
   are in contact, and refined together with the rest from an imprecise start it walked
   into a neighbouring minimum (zb 0.7 or 1.3 % high, kb 8 or 15 % high);
3. the start states of the segments fitted at that seat
   (:meth:`~pamident.identification.shooting.SegmentSimulator.fit_initial_states`);
4. all quantities freed from three starts of the held ones (:data:`HELD_OFFSETS`),
   screened, the best refined to convergence;
5. :func:`polish`: Gauss–Newton steps with a central-difference Jacobian and a search on
   the cost itself, which keeps descending where the trust region stopped.

:func:`cost_jitter` measures the jumps at the estimate; the uncertainty stage uses it
(:func:`~pamident.identification.seat_uncertainty.optimum_resolution`,
:func:`~pamident.identification.seat_uncertainty.secant_curvature`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from pamident.errors import RunError
from pamident.identification import output_error as oe

__all__ = ["SPREAD", "STARTS", "SCREEN_NFEV", "HOLD_FIRST",
           "HELD_OFFSETS", "central_jacobian", "polish", "perturbed_starts", "refine_multistart",
           "cost_jitter"]

#: Relative spread (standard deviation of the logarithm) of the perturbed starts per
#: quantity: about the error of the equation-error start on the shipped synthetic tests
#: (kc and zb within 1 %, the bumper, friction and viscous terms within 5–15 %); other
#: quantities 5 %.
SPREAD = {"kc": 0.01, "zb": 0.01, "kb": 0.10, "kb3": 0.10, "cb": 0.15, "fd0": 0.05,
          "v0": 0.15, "c": 0.15}
#: Starts of the output-error refinement by default (the equation-error start included).
STARTS = 1
#: Function evaluations of each screening refinement.
SCREEN_NFEV = 10
#: Quantities held at their (equation-error) start in a first refinement, freed in the
#: second: the bumper onset decides which samples are in contact, and refined together
#: with the rest from an imprecise start it walks into a neighbouring minimum (zb 0.7 or
#: 1.3 % high with kb 8 or 15 % high on the shipped EM5 test), where the bumper stiffness
#: makes up for the smaller penetration.
HOLD_FIRST = ("zb",)
#: Relative offsets of the held quantities where the second refinement starts (the best
#: end kept): the minima the bumper onset falls into lie a few tenths of a percent apart.
HELD_OFFSETS = (0.0, -0.005, 0.005)


def perturbed_starts(start: Mapping[str, float], free: Sequence[str],
                     params: Mapping[str, oe.DynamicParam], n: int, seed: int) -> list[dict]:
    """The start and ``n − 1`` seeded log-normal perturbations of its free quantities.

    Parameters
    ----------
    start : mapping
        Start values [SI] of every quantity.
    free : sequence of str
        Quantities perturbed (quantised ones, the dead time and the latency, are not).
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params` (the bounds).
    n : int
        Number of starts, the unperturbed one first.
    seed : int
        Seed of the perturbations.

    Returns
    -------
    list of dict
        The starts [SI].
    """
    rng = np.random.default_rng([int(seed), 14])
    out = [dict(start)]
    for _ in range(max(int(n), 1) - 1):
        s = dict(start)
        for k in free:
            p = params[k]
            if p.quantum > 0:
                continue
            value = float(start[k]) * float(np.exp(rng.normal(0.0, SPREAD.get(k, 0.05))))
            s[k] = float(np.clip(value, p.spec.min, p.spec.max))
        out.append(s)
    return out


def refine_multistart(sim, seat0, params: Mapping[str, oe.DynamicParam],
                      start: Mapping[str, float], free: Sequence[str], *, starts: int = STARTS,
                      seed: int = 0, loss: str = "soft_l1", f_scale: float = 3.0,
                      tol: float = 1e-3, rel: float = 1e-2,
                      screen_nfev: int = SCREEN_NFEV,
                      continuation: bool = True) -> tuple[oe.OutputErrorFit, dict]:
    """The output-error stage: starts, continuation in the bumper onset, polish.

    With ``starts`` > 1 each start (:func:`perturbed_starts`) is refined for
    ``screen_nfev`` evaluations on every other segment and the best end point (by the cost
    over all segments) goes on. Then (``continuation``) the quantities of
    :data:`HOLD_FIRST` are held while the rest are refined (tolerance 1e-2), the
    segments' start states are fitted at that seat
    (:meth:`~pamident.identification.shooting.SegmentSimulator.fit_initial_states`),
    all quantities are screened from the held ones moved by :data:`HELD_OFFSETS`, the best
    refined with ``tol`` and polished (:func:`polish`). The simulator keeps the start-state
    responses: its cost is the objective of the result.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params`.
    start : mapping
        Start values [SI] (the equation-error stage).
    free : sequence of str
        Quantities varied.
    starts : int
        Number of starts.
    seed : int
        Seed of the perturbed starts.
    loss : str
        Robust loss.
    f_scale : float
        Margin of the loss [residual-scale units].
    tol : float
        Relative tolerance of the final refinement.
    rel : float
        Scale of the finite-difference steps.
    screen_nfev : int
        Function evaluations of each screening refinement.
    continuation : bool
        Hold the quantities of :data:`HOLD_FIRST` at their start values in a first
        refinement, then free them.

    Returns
    -------
    fit : OutputErrorFit
        The final refinement (its ``nfev`` counts the screens too).
    record : dict
        ``starts``, ``seed``, ``screen_costs`` (cost over all segments after each screen
        of the starts, the unperturbed one first; empty with one start), ``chosen`` (index
        of the start kept), ``start`` (its values [SI]), ``held_first`` (the quantities
        held), ``held_costs`` (cost after each screen from :data:`HELD_OFFSETS`),
        ``polish_steps`` (steps of :func:`polish` that lowered the cost).
    """
    from pamident.identification.problem import cost

    kw: dict[str, Any] = dict(loss=loss, f_scale=f_scale, rel=rel)
    n0 = sim.evaluations
    held = [k for k in HOLD_FIRST if k in free] if continuation else []
    first = [k for k in free if k not in held]
    record: dict = {"starts": 1, "seed": int(seed), "screen_costs": [], "chosen": 0,
                    "held_first": held, "start": dict(start)}
    begin = dict(start)
    half = sim.segments[::2] if len(sim.segments) >= 4 else None
    if int(starts) > 1 and free and len(sim.segments) >= 2:
        ends, costs = [], []
        for s in perturbed_starts(start, first, params, starts, seed):
            try:
                f = oe.refine(sim, seat0, params, s, first, tol=tol, max_nfev=screen_nfev,
                              segments=half, **kw)
                c = cost(sim.residual(oe.seat_with(seat0, params, f.values)), loss, f_scale)
            except RunError:                    # a start that diverges is dropped
                continue
            ends.append(f.values)
            costs.append(float(c) if np.isfinite(c) else float("inf"))
        if not ends:
            raise RunError("output-error refinement failed from every start")
        chosen = int(np.argmin(costs))
        begin = dict(ends[chosen])
        record.update(starts=int(starts), screen_costs=costs, chosen=chosen, start=dict(begin))
    if held and first:
        # only a start for the second refinement: a looser tolerance is enough
        begin = dict(oe.refine(sim, seat0, params, begin, first, tol=max(tol, 1e-2),
                               **kw).values)
    # the start-state responses, at a seat much nearer the optimum than the start
    sim.fit_initial_states(oe.seat_with(seat0, params, begin))
    screens = []
    for o in (HELD_OFFSETS if held else (0.0,)):
        b = {**begin, **{k: float(np.clip(begin[k] * (1.0 + o), params[k].spec.min,
                                          params[k].spec.max)) for k in held}}
        try:
            f = oe.refine(sim, seat0, params, b, free, tol=tol, max_nfev=screen_nfev,
                          segments=half, **kw)
            screens.append((cost(sim.residual(oe.seat_with(seat0, params, f.values)), loss,
                                 f_scale), f))
        except RunError:
            continue
    if not screens:
        raise RunError("output-error refinement failed from every start of the held quantities")
    record["held_costs"] = [float(c) for c, _ in screens] if held else []
    fit = min(screens, key=lambda x: x[0])[1]
    fit = oe.refine(sim, seat0, params, fit.values, free, tol=tol, **kw)
    fit, record["polish_steps"] = polish(sim, seat0, params, fit, loss=loss, f_scale=f_scale,
                                         rel=rel, iterations=4)
    fit.nfev = sim.evaluations - n0
    return fit, record


def central_jacobian(sim, seat0, params: Mapping[str, oe.DynamicParam],
                     values: Mapping[str, float], free: Sequence[str],
                     rel: float = 1e-2) -> np.ndarray:
    """Central-difference Jacobian of the scaled residual [per SI unit of each quantity].

    Two simulations per column: the first-order error of a forward difference cancels,
    and the jumps of the cost (:func:`cost_jitter`) enter each column over twice the step.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params`.
    values : mapping
        Where [SI, every identified quantity].
    free : sequence of str
        Columns.
    rel : float
        Scale of the steps (1e-2: each quantity's own ``DynamicParam.step``).
    """
    steps = oe._steps(params, values, free, rel)
    seats, spans = [], []
    for k, h in zip(free, steps):
        p = params[k].spec
        lo, hi = max(values[k] - abs(h), p.min), min(values[k] + abs(h), p.max)
        seats += [oe.seat_with(seat0, params, {**values, k: hi}),
                  oe.seat_with(seat0, params, {**values, k: lo})]
        spans.append(hi - lo)
    rs = sim.residuals(seats)
    return np.column_stack([(rs[2 * i] - rs[2 * i + 1]) / d for i, d in enumerate(spans)])


def polish(sim, seat0, params: Mapping[str, oe.DynamicParam], fit: oe.OutputErrorFit, *,
           loss: str = "soft_l1", f_scale: float = 3.0, rel: float = 1e-2,
           iterations: int = 6) -> tuple[oe.OutputErrorFit, int]:
    """Gauss–Newton steps with a central-difference Jacobian and a search on the cost.

    A trust-region fit on a jagged cost stops where a noisy Jacobian's model no longer
    predicts the change; the cost along the line to a better point still falls. Each step
    here takes the Levenberg–Marquardt direction (damping 10⁻³ and 10⁻¹ of the diagonal)
    from :func:`central_jacobian` and tries the fractions 1, ½, ¼ of it, keeping the lowest
    cost; it stops when none is lower.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params`.
    fit : OutputErrorFit
        The refinement to polish.
    loss : str
        Robust loss.
    f_scale : float
        Margin of the loss [residual-scale units].
    rel : float
        Scale of the finite-difference steps.
    iterations : int
        Most steps.

    Returns
    -------
    fit : OutputErrorFit
        At the polished point, with its residual, central-difference Jacobian and cost.
    steps : int
        Steps that lowered the cost.
    """
    from pamident.identification.problem import cost

    free = list(fit.free)
    if not free:
        return fit, 0
    values, r = dict(fit.values), fit.residual
    c0 = cost(r, loss, f_scale)
    J = central_jacobian(sim, seat0, params, values, free, rel)
    taken = 0
    for _ in range(int(iterations)):
        w = oe.loss_weights(r, loss, f_scale)
        H = (J * w[:, None]).T @ J
        g = J.T @ (w * r)
        best = None
        for lam in (1e-3, 1e-1):
            try:
                d = -np.linalg.solve(H + lam * np.diag(np.diag(H)), g)
            except np.linalg.LinAlgError:
                continue
            for t in (1.0, 0.5, 0.25):
                v = {**values, **{k: float(np.clip(values[k] + t * d[i], params[k].spec.min,
                                                   params[k].spec.max))
                                  for i, k in enumerate(free)}}
                try:
                    rv = sim.residual(oe.seat_with(seat0, params, v))
                except RunError:
                    continue
                cv = cost(rv, loss, f_scale)
                if cv < c0 and (best is None or cv < best[0]):
                    best = (cv, v, rv)
        if best is None:
            break
        c0, values, r = best
        taken += 1
        J = central_jacobian(sim, seat0, params, values, free, rel)
    out = oe.OutputErrorFit(values, free, r, J, float(c0), fit.nfev, fit.success,
                            f"{fit.message}; {taken} polishing steps", fit.result,
                            fit.minimizer, fit.trace)
    return out, taken


def cost_jitter(sim, seat0, params: Mapping[str, oe.DynamicParam], fit: oe.OutputErrorFit, *,
                loss: str = "soft_l1", f_scale: float = 3.0, draws: int = 4,
                seed: int = 0) -> float:
    """The rms jump of the cost at the estimate, at the scale of its statistical resolution.

    Each draw moves the continuous free quantities by ±Δ, Δ ~ N(0, H⁻¹) with H = Jᵀ·W·J
    (one statistical standard error of the plain least-squares covariance, in every
    direction at once), and takes j = ½·(c(θ+Δ) + c(θ−Δ)) − c(θ) − ½·ΔᵀHΔ: the gradient
    cancels in the pair, the quadratic model is subtracted, what is left is where contacts
    and friction reversals fall within the internal steps.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params`.
    fit : OutputErrorFit
        The estimate (values, residual, Jacobian).
    loss : str
        Robust loss.
    f_scale : float
        Margin of the loss [residual-scale units].
    draws : int
        Number of ± pairs.
    seed : int
        Seed of the moves.

    Returns
    -------
    float
        rms of j [cost units, 0.5·Σρ of the scaled residuals]; 0 when nothing can move.
    """
    from pamident.identification.problem import cost

    free = list(fit.free)
    cols = [i for i, k in enumerate(free) if params[k].quantum == 0]
    if not cols or draws <= 0:
        return 0.0
    w = oe.loss_weights(fit.residual, loss, f_scale)
    J = fit.jac[:, cols]
    H = (J * w[:, None]).T @ J
    try:
        L = np.linalg.cholesky(np.linalg.inv(H))
    except np.linalg.LinAlgError:
        return 0.0
    rng = np.random.default_rng([int(seed), 15])
    c0 = cost(fit.residual, loss, f_scale)

    def at(delta) -> float:
        v = dict(fit.values)
        for i, d in zip(cols, delta):
            k = free[i]
            v[k] = float(np.clip(v[k] + d, params[k].spec.min, params[k].spec.max))
        return cost(sim.residual(oe.seat_with(seat0, params, v)), loss, f_scale)

    jumps = []
    for _ in range(int(draws)):
        delta = L @ rng.normal(size=len(cols))
        try:
            jumps.append(0.5 * (at(delta) + at(-delta)) - c0 - 0.5 * delta @ H @ delta)
        except RunError:
            continue
    return float(np.sqrt(np.mean(np.square(jumps)))) if jumps else 0.0

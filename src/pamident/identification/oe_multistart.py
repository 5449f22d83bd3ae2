"""Several starts of the output-error refinement, the best cost kept; the cost's jitter.

The simulation error of a seat with bumpers and friction is not a smooth function of the
parameters: a contact begins at an internal step of the simulator, and the damping force
cb·ż switches on there, so when a parameter moves the contact instants jump from step to
step and the cost jumps with them (at 10 kHz by about 1 % of its value, much more than
the rise of its smooth trend over one standard error). A forward-difference Jacobian of
such a cost is noisy (its columns change by 20–60 % with the step), the trust region
shrinks on the jumps, and a single refinement stops wherever the jumps hide the trend —
on the shipped EM5 test at a cost 20 % above the minimum near the truth
(``docs/identification.md#dynamic-identification``). Two remedies live here:

* :func:`refine_multistart`: the refinement from several starts — the equation-error
  start and seeded log-normal perturbations of it (:data:`SPREAD`) — each screened by a
  short refinement on every other segment, ranked by the cost of the whole record, and the
  best refined to convergence;
* :func:`cost_jitter`: the size of the jumps at the optimum (the rms change of the cost
  when the parameters move far below their standard errors), from which
  :func:`~pamident.identification.seat_uncertainty.estimate_uncertainty` widens the
  covariance by the region where the smooth cost rises by that much: an optimiser on this
  cost cannot locate the minimum more closely.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pamident.errors import RunError
from pamident.identification import output_error as oe

__all__ = ["SPREAD", "STARTS", "SCREEN_NFEV", "HOLD_FIRST", "perturbed_starts", "refine_multistart",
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
    """The output-error refinement from several starts; the best refined to convergence.

    Each start (:func:`perturbed_starts`) is refined for ``screen_nfev`` evaluations on
    every other segment (half the simulations), the end points are ranked by the cost over
    all segments, and the best is refined with ``tol``. With ``starts`` = 1 this is
    :func:`~pamident.identification.output_error.refine` from ``start``.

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
        ``starts``, ``seed``, ``screen_costs`` (cost over all segments after each screen,
        the unperturbed start first), ``chosen`` (index of the start refined), ``start``
        (its values [SI]).
    """
    from pamident.identification.problem import cost

    kw = dict(loss=loss, f_scale=f_scale, rel=rel)
    n0 = sim.evaluations
    held = [k for k in HOLD_FIRST if k in free] if continuation else []
    first = [k for k in free if k not in held]
    record: dict = {"starts": 1, "seed": int(seed), "screen_costs": [], "chosen": 0,
                    "held_first": held, "start": dict(start)}
    begin = dict(start)
    if int(starts) > 1 and free and len(sim.segments) >= 2:
        half = sim.segments[::2]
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
        best = int(np.argmin(costs))
        begin = dict(ends[best])
        record.update(starts=int(starts), screen_costs=costs, chosen=best, start=dict(begin))
    if held and first:
        begin = dict(oe.refine(sim, seat0, params, begin, first, tol=tol, **kw).values)
        record["held_first_cost"] = float(cost(sim.residual(oe.seat_with(seat0, params, begin)),
                                               loss, f_scale))
    fit = oe.refine(sim, seat0, params, begin, free, tol=tol, **kw)
    fit.nfev = sim.evaluations - n0
    return fit, record


def cost_jitter(sim, seat0, params: Mapping[str, oe.DynamicParam], values: Mapping[str, float],
                free: Sequence[str], *, loss: str = "soft_l1", f_scale: float = 3.0,
                draws: int = 6, size: float = 1e-4, seed: int = 0) -> float:
    """The rms jump of the cost when the free quantities move far below their errors.

    Each draw moves every continuous free quantity by a seeded relative ``size`` (its
    typical magnitude at zero): the smooth part of the cost changes by a negligible amount,
    what changes is where contacts begin within the internal steps.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`~pamident.identification.output_error.dynamic_params`.
    values : mapping
        The estimate [SI].
    free : sequence of str
        Quantities moved.
    loss : str
        Robust loss.
    f_scale : float
        Margin of the loss [residual-scale units].
    draws : int
        Number of moves.
    size : float
        Relative size of a move [-].
    seed : int
        Seed of the moves.

    Returns
    -------
    float
        rms of cost(moved) − cost(estimate) [cost units, 0.5·Σρ of the scaled residuals].
    """
    from pamident.identification.problem import cost

    keys = [k for k in free if params[k].quantum == 0]
    if not keys or draws <= 0:
        return 0.0
    rng = np.random.default_rng([int(seed), 15])
    c0 = cost(sim.residual(oe.seat_with(seat0, params, values)), loss, f_scale)
    jumps = []
    for _ in range(int(draws)):
        v = dict(values)
        for k in keys:
            scale = abs(values[k]) if values[k] != 0 else params[k].typical
            v[k] = float(np.clip(values[k] + size * scale * rng.normal(),
                                 params[k].spec.min, params[k].spec.max))
        try:
            jumps.append(cost(sim.residual(oe.seat_with(seat0, params, v)), loss, f_scale) - c0)
        except RunError:
            continue
    return float(np.sqrt(np.mean(np.square(jumps)))) if jumps else 0.0

"""Output-error refinement: the seat simulated on segments of a shaker test and fitted to it.

The identified seat must reproduce the recording when it is *simulated* from the measured
platform acceleration alone — the simulation error of ``idnlgrey``/``nlgreyest`` [1]_,
not the one-step force balance of :mod:`pamident.identification.equation_error`. The
simulator is the project's own compiled kernel (:func:`pamident.seat.kernel.run_kernel`),
so the model fitted is the model simulated everywhere else.

The record is cut into segments (:class:`~pamident.identification.shooting.SegmentSimulator`).
Each starts at the state the equation-error stage estimated, or is simulated from
``washout_s`` before its start, from rest, so that the state the simulation starts from
has been forgotten by the time the residual counts (a damped seat forgets it within a few
of its time constants).
That keeps a small error of the parameters from accumulating into a drifted phase over the
whole record — the point of multiple shooting [2]_ — without free initial states. Outputs and
measurements are compared in the same band: the simulated outputs are computed at
``upsample`` × the recording rate, decimated through an anti-alias filter, and both are
low-passed (zero phase, at ``prefilter`` × fs) before they are compared, so that contact
transients the recording's own anti-alias filter smoothed do not count as model error.
Sensor offsets of each channel are projected out.

The Jacobian is taken by forward differences, one simulation per varied parameter
(:meth:`~pamident.identification.shooting.SegmentSimulator.residuals` evaluates all perturbed parameter sets in one call:
the place where a batched kernel, K parameter sets per compiled call, would take them all
at once). The fit itself is :func:`pamident.identification.multistart.local_fit` with a
robust loss.

References
----------
.. [1] L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999
   (output-error models, ch. 4.2; prefiltering, ch. 14).
.. [2] H. G. Bock, K. J. Plitt, "A multiple shooting algorithm for direct solution of
   optimal control problems", IFAC Proc. 17(2), 1603–1608, 1984.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from pamident.errors import RunError

# the simulator of the segments lives in pamident.identification.shooting; these names are
# used here and by the pipeline as oe.Record, oe.SegmentSimulator
from pamident.identification.shooting import Record, Segment, SegmentSimulator  # noqa: F401
from pamident.params import ParamSpec

__all__ = ["DynamicParam", "dynamic_params", "seat_with", "quiet_controller", "OutputErrorFit",
           "jacobian", "refine", "robust_scale", "loss_weights"]


# --------------------------------------------------------------------------------------
# The identified quantities and the seat they set
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DynamicParam:
    """One quantity the dynamic identification can fit.

    Parameters
    ----------
    key : str
        Its name in the JSON (``kc``, ``valve_tau_s`` ...).
    seat_name : str
        The Seat parameter it sets (``passive.kc``, ``valve.tau``, ``controller.latency``).
    spec : ParamSpec
        Symbol, SI unit, bounds and description (the spec the result reports it with).
    quantum : float
        Step the simulator resolves it to [SI] (0: continuous): the valve dead time is
        resolved to the internal step, the loop latency to whole loop periods.
    typical : float
        A typical magnitude [SI]: the finite-difference step of a value at zero, and the
        scale of its sensitivity.
    step : float
        Relative finite-difference step: the simulated outputs move in small jumps as
        contact instants cross the internal steps, so the step must be large against
        those, and small where the outputs are most sensitive (the bumper onset).
    """

    key: str
    seat_name: str
    spec: ParamSpec
    quantum: float = 0.0
    typical: float = 1.0
    step: float = 1e-2


def dynamic_params(seat, internal_rate: float) -> dict[str, DynamicParam]:
    """The quantities a shaker test can identify for ``seat``, by JSON key.

    The passive parts by their spec names (bounds from their specs); the valve time
    constant ``valve_tau_s`` and dead time ``valve_dead_time_s``, the loop latency
    ``controller_latency_s`` (latency × loop period) and, for a muscle model with the
    scale μm, ``muscle_mu_m`` (the muscle force is ∝ 1/μm).

    Parameters
    ----------
    seat : Seat
        The prior seat (its families' specs and its controller's loop period).
    internal_rate : float
        Internal rate of the simulation [Hz] (the dead time's quantum).
    """
    from pamident.seat.passive import PassiveParams
    from pamident.seat.shaker import IDENTIFIED
    from pamident.seat.valves import ValveParams

    typical = {"kc": 5e3, "zb": 0.02, "kb": 1e5, "kb3": 1e9, "cb": 500.0, "fd0": 20.0,
               "v0": 0.01, "c": 50.0}
    steps = {"kc": 1e-2, "zb": 1e-3, "kb": 3e-2, "kb3": 1e-2, "cb": 3e-2, "fd0": 3e-2,
             "v0": 3e-2, "c": 5e-2}
    bounds = {"kc": (0.0, 1e6), "zb": (1e-4, 0.2), "kb": (0.0, 1e8), "kb3": (0.0, 1e14),
              "cb": (0.0, 1e5), "fd0": (0.0, 1e4), "v0": (1e-5, 1.0), "c": (0.0, 1e5)}
    key_of = {v: k for k, v in IDENTIFIED.items()}
    out = {}
    for spec in PassiveParams.specs():
        if spec.name == "m1":
            continue
        lo, hi = bounds[spec.name]
        key = key_of[f"passive.{spec.name}"]
        out[key] = DynamicParam(key, f"passive.{spec.name}", _spec_like(spec, key, lo, hi), 0.0,
                                typical[spec.name], steps[spec.name])
    key = key_of["valve.tau"]
    out[key] = DynamicParam(key, "valve.tau", _spec_like(ValveParams.spec("tau"), key, 0.0, 1.0),
                            0.0, 0.03)
    key = key_of["valve.dead_time"]
    out[key] = DynamicParam(key, "valve.dead_time",
                            _spec_like(ValveParams.spec("dead_time"), key, 0.0, 0.2),
                            1.0 / internal_rate, 0.005)
    prof = seat.controller
    if prof.mode == "sampled":
        key = key_of["controller.latency"]
        out[key] = DynamicParam(
            key, "controller.latency",
            ParamSpec(key, "TL", prof.latency * prof.period, 0.0, 32 * prof.period, "s",
                      description="loop latency: controller samples × loop period"),
            prof.period, prof.period)
    if "mu_m" in seat.muscle.params:
        mu = seat.muscle.model.spec("mu_m")
        key = key_of["muscle.mu_m"]
        out[key] = DynamicParam(key, "muscle.mu_m",
                                _spec_like(mu, key, max(mu.min, 1e-3), min(mu.max, 1e3)), 0.0,
                                float(seat.muscle.params["mu_m"]), 3e-3)
    return out


def quiet_controller(seat):
    """``seat`` with its controller's sensor noise and jitter off (same timing).

    The identification simulates the expected response, a deterministic and smooth function
    of the parameters; the noise of one recording cannot be reproduced anyway.

    Parameters
    ----------
    seat : Seat
        The seat.
    """
    if seat.controller.mode != "sampled":
        return seat
    from pamident.seat.controller import get_profile

    # the name stays the profile's: the timing is the same, and results name it
    return seat.with_(controller=get_profile(seat.controller, input_noise=0.0, jitter=0.0,
                                             name=seat.controller.name))


def _spec_like(spec: ParamSpec, key: str, lo: float, hi: float) -> ParamSpec:
    """The spec of a Seat parameter under its JSON key, SI in JSON, with fit bounds."""
    return ParamSpec(key, spec.symbol, spec.default, lo, hi, spec.unit,
                     description=spec.description)


def seat_with(seat, params: Mapping[str, DynamicParam], values: Mapping[str, float]):
    """The seat with identified quantities set [SI, by JSON key].

    Parameters
    ----------
    seat : Seat
        The prior seat.
    params : mapping
        :func:`dynamic_params`.
    values : mapping
        Values by JSON key [SI]; the latency in seconds becomes whole loop periods.
    """
    changes = {}
    for key, value in values.items():
        p = params[key]
        if p.seat_name == "controller.latency":
            value = int(round(float(value) / seat.controller.period))
        changes[p.seat_name.replace(".", "__")] = value
    return seat.with_(**changes) if changes else seat


# --------------------------------------------------------------------------------------
# The refinement
# --------------------------------------------------------------------------------------
@dataclass
class OutputErrorFit:
    """Result of :func:`refine`.

    Parameters
    ----------
    values : dict
        Every identified quantity [SI, by JSON key] (free and held).
    free : list of str
        The varied quantities.
    residual : ndarray
        Final scaled residual.
    jac : ndarray
        Jacobian of the raw scaled residual at the solution (one column per free quantity,
        per unit of its SI value).
    cost : float
        Final cost of the loss.
    nfev : int
        Simulations of the whole record spent (function evaluations; Jacobian columns
        included).
    success : bool
        Whether the optimiser converged.
    message : str
        The optimiser's message.
    result : lmfit.minimizer.MinimizerResult or None
        The lmfit fit.
    minimizer : lmfit.Minimizer or None
        Its minimizer.
    trace : list of (int, float)
        (simulations so far, cost) at every new point the optimiser tried.
    """

    values: dict
    free: list
    residual: np.ndarray
    jac: np.ndarray
    cost: float
    nfev: int
    success: bool
    message: str
    result: object = field(default=None, repr=False)
    minimizer: object = field(default=None, repr=False)
    trace: list = field(default_factory=list)


def _steps(params: Mapping[str, DynamicParam], values: Mapping[str, float],
           free: Sequence[str], rel: float) -> list[float]:
    out = []
    for k in free:
        p = params[k]
        r = p.step * rel / 1e-2
        h = p.quantum if p.quantum > 0 else max(r * abs(values[k]), 1e-3 * p.typical)
        if values[k] + h > p.spec.max:
            h = -h
        out.append(h)
    return out


def jacobian(sim: SegmentSimulator, seat0, params: Mapping[str, DynamicParam],
             values: Mapping[str, float], free: Sequence[str], base: np.ndarray | None = None,
             rel: float = 1e-2, segments: Sequence[Segment] | None = None) -> np.ndarray:
    """Forward-difference Jacobian of the scaled residual [per SI unit of each quantity].

    Quantised quantities (dead time, latency) step by one quantum: the secant over the
    simulator's own resolution.

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`dynamic_params`.
    values : mapping
        Where [SI, every identified quantity].
    free : sequence of str
        Columns.
    base : ndarray, optional
        The residual at ``values`` if already computed.
    rel : float
        Scale of the relative steps of continuous quantities (1e-2: each quantity's own
        ``DynamicParam.step``).
    segments : sequence of Segment, optional
        Default: all segments.
    """
    steps = _steps(params, values, free, rel)
    seats = [seat_with(seat0, params, {**values, k: values[k] + h}) for k, h in zip(free, steps)]
    if base is None:
        seats.append(seat_with(seat0, params, values))
    rs = sim.residuals(seats, segments)
    r0 = base if base is not None else rs.pop()
    return np.column_stack([(r - r0) / h for r, h in zip(rs, steps)]) if free else \
        np.zeros((r0.size, 0))


def refine(sim: SegmentSimulator, seat0, params: Mapping[str, DynamicParam],
           start: Mapping[str, float], free: Sequence[str], *, loss: str = "soft_l1",
           f_scale: float = 3.0, tol: float = 1e-5, max_nfev: int | None = None,
           segments: Sequence[Segment] | None = None, rel: float = 1e-2) -> OutputErrorFit:
    """Minimise the simulation error over the free quantities (bounded, robust loss).

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record.
    seat0 : Seat
        The prior seat.
    params : mapping
        :func:`dynamic_params`.
    start : mapping
        Start values [SI] of every quantity in ``params`` that the fit may touch.
    free : sequence of str
        Quantities varied.
    loss : str
        Loss of :func:`scipy.optimize.least_squares` (:data:`~pamident.identification.problem.LOSSES`).
    f_scale : float
        Residual size (in residual-scale units) where the robust loss starts to down-weight.
    tol : float
        ``ftol``, ``xtol`` and ``gtol``.
    max_nfev : int, optional
        Most iterations' function evaluations (default 30 × (free + 1)).
    segments : sequence of Segment, optional
        Segments counted (a bootstrap resample; default all).
    rel : float
        Scale of the finite-difference steps (1e-2: each quantity's own
        ``DynamicParam.step``).

    Returns
    -------
    OutputErrorFit
    """
    import lmfit

    from pamident.identification.multistart import local_fit
    from pamident.identification.problem import cost

    pars = lmfit.Parameters()
    for k, v in start.items():
        p = params[k].spec
        pars.add(k, value=float(np.clip(v, p.min, p.max)), min=p.min, max=p.max, vary=k in free)
    cache: dict = {}
    trace: list = []
    n0 = sim.evaluations

    def values_of(pvals) -> dict:
        return {k: float(pvals[k]) for k in start}

    def residual(pvals):
        v = values_of(pvals)
        key = tuple(v[k] for k in free)
        if key not in cache:
            cache.clear()
            cache[key] = sim.residual(seat_with(seat0, params, v), segments)
            trace.append((sim.evaluations - n0, cost(cache[key], loss, f_scale)))
        return cache[key]

    def jac(p):
        v = values_of(p.valuesdict())
        return jacobian(sim, seat0, params, v, free, residual(v), rel=rel, segments=segments)

    if not free:
        given = dict(start)
        r = residual(given)
        return OutputErrorFit(given, [], r, np.zeros((r.size, 0)), cost(r, loss, f_scale),
                              sim.evaluations - n0, True, "nothing to fit")
    # xtol and gtol tiny: near the optimum the trust region shrinks on the jitter of the
    # simulated outputs, and that must not end the fit while the cost still falls
    kw = dict(loss=loss, f_scale=f_scale, x_scale="jac", jac=jac, ftol=tol, xtol=1e-10, gtol=1e-10,
              max_nfev=max_nfev or 40)
    try:
        minimizer, res = local_fit(residual, pars, **kw)
    except (ValueError, FloatingPointError, RunError) as exc:
        raise RunError(f"output-error refinement failed: {exc}") from None
    values = {k: float(res.params[k].value) for k in start}
    r = residual(values)
    J = jacobian(sim, seat0, params, values, free, r, rel=rel, segments=segments)
    return OutputErrorFit(values, list(free), r, J, cost(r, loss, f_scale),
                          sim.evaluations - n0, bool(res.success), str(res.message), res,
                          minimizer, trace)


def robust_scale(r: np.ndarray) -> float:
    """1.4826 × the median absolute deviation (the rms of Gaussian residuals).

    Parameters
    ----------
    r : ndarray
        Residuals.
    """
    r = np.asarray(r, dtype=float)
    return float(1.4826 * np.median(np.abs(r - np.median(r))))


def loss_weights(r: np.ndarray, loss: str, f_scale: float) -> np.ndarray:
    """ρ'(z), z = (r/f_scale)²: the weight a robust loss gives each residual.

    Parameters
    ----------
    r : ndarray
        Residuals.
    loss : str
        Loss name.
    f_scale : float
        Soft margin.
    """
    z = (np.asarray(r, dtype=float) / f_scale) ** 2
    if loss == "linear":
        return np.ones_like(z)
    if loss == "soft_l1":
        return 1.0 / np.sqrt(1.0 + z)
    if loss == "huber":
        return np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1e-300)))
    if loss == "cauchy":
        return 1.0 / (1.0 + z)
    return 1.0 / (1.0 + z * z)  # arctan

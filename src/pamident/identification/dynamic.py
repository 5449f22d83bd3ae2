"""Identification of the seat from a vibration (shaker) test: grey-box, output error.

:func:`identify_seat` answers the question of MATLAB's ``idnlgrey``/``nlgreyest`` for the
seat [1]_: which parameters make the model reproduce this recording, how sure are we, and does
it predict a test it was not fitted on (the shaker tests of the paper's Section 4 [3]_)? With the load mass known (ISO 10326-1 tests use an
inert mass [2]_), it identifies the passive parts — springs, bumper onset, stiffness and
damping, friction level and velocity scale, viscous damping — and, with the controller
active, the valve time constant and dead time, the loop latency and the muscle's scale.
It is a pipeline of stages (``docs/identification.md#dynamic-identification``):

1. **Data** (:func:`prepare`): the channels in SI, the prior seat (mass and controller
   from the arguments or the file's header), the sensor noise of each channel from its
   spectral floor, the excited band of the platform.
2. **Equation error** (:func:`~pamident.identification.dynamic.equation_error`, :mod:`pamident.identification.equation_error`):
   the body's force balance m1·a1 = F_p(z, ż) + F_m with ż from a smoother of the
   kinematics, fitted by variable projection as a load-cell law — a fast, robust start that
   needs no starting values and decides from the data whether the bumpers were reached;
   with an active seat, the valve lag and dead time from the recorded voltages and
   pressures and the loop latency from the recorded voltages.
3. **Output error** (:func:`~pamident.identification.dynamic.output_error`, :mod:`pamident.identification.output_error`):
   the seat simulated by the compiled kernel on segments of the record, each from the
   estimated state or after a washout, fitted with a robust loss (optionally first at a
   coarse internal rate): the bumper onset held first, the segments' start states fitted,
   a polish on the jagged cost (:mod:`pamident.identification.oe_multistart`).
4. **Uncertainty** (:func:`~pamident.identification.seat_uncertainty.estimate_uncertainty`):
   standard errors and correlations from the final Jacobian with an
   autocorrelation-consistent covariance (the delete-one-segment jackknife of
   :func:`~pamident.identification.uncertainty.hac_covariance`), widened by the shifts the
   simulator's resolution and the input's noise cause and by the resolution and measured
   flatness of the jagged cost; on request a bootstrap over segments.
5. **Verdict** (:func:`verdict`): per parameter the status words of every fit — not
   reached bumpers are ``prior``, flat or too uncertain directions ``not identified``,
   values within two standard errors of zero ``consistent with zero`` — in the record and
   the sentence of :mod:`pamident.identification.identifiability`.
6. **Validation** (:func:`validation`): the identified seat simulated over the whole
   record from rest (and over a second record when given), NRMSE of each channel against
   the noise floor, and the verdict in words when the model does not describe the data.

The result is a :class:`~pamident.identification.seatfit.SeatIdentification` (kind
``seat_identification``).

References
----------
.. [1] L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999.
.. [2] ISO 10326-1:2016, Mechanical vibration — Laboratory method for evaluating vehicle
   seat vibration — Part 1: Basic requirements.
.. [3] I. Maciejewski et al., "Controller of Pneumatic Muscles Implemented in Active Seat
   Suspension", Appl. Sci. 14(14), 6385, 2024 (Section 4: the shaker tests).
"""

from __future__ import annotations

import math
import os
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.errors import DataError, UsageError
from pamident.identification import equation_error as ee
from pamident.identification import output_error as oe
from pamident.identification import seat_uncertainty
from pamident.units import BAR

__all__ = ["HOLD_FREE", "ACTIVE_FREE", "MIN_DURATION", "MAX_REL_STDERR", "TESTED", "Prepared",
           "prepare",
           "equation_error", "output_error", "verdict", "validation",
           "identify_seat"]

#: Quantities fitted by default with the muscles held (``vented``, ``passive``).
HOLD_FREE = ("kc", "zb", "kb", "kb3", "cb", "fd0", "v0", "c")
#: Quantities fitted by default with the controller active (the delays come from the
#: equation-error stage when voltages and pressures are recorded).
ACTIVE_FREE = (*HOLD_FREE, "valve_tau_s", "muscle_mu_m")
#: Shortest record identified [s].
MIN_DURATION = 10.0
#: Largest relative standard error of an identified parameter (larger: not identified).
MAX_REL_STDERR = 0.5
#: Quantities held at zero until the data call for them (a score test at the fit without
#: them): the cubic bumper term, which a few millimetres of penetration hardly separate
#: from the linear one.
TESTED = ("kb3",)


@dataclass
class Prepared:
    """A shaker test ready for identification.

    Parameters
    ----------
    record : Record
        The channels in SI.
    seat : Seat
        The prior seat (mass, controller with its noise off, user's fixed values).
    params : dict
        The identifiable quantities (:func:`~pamident.identification.output_error.dynamic_params`).
    free : list of str
        Quantities the user wants fitted (before the data have their say).
    fixed : dict
        Quantities the user fixed [SI].
    noise : dict
        Estimated sensor noise per channel [SI].
    band : tuple of float
        Excited band of the platform [Hz].
    source : str
        Where the data came from.
    meta : dict
        The file's header.
    notes : list of str
        What the preparation had to say.
    mass_source : str
        ``argument``, ``header`` or ``seat``.
    known : dict
        Seat values taken as known, not identified, by dotted name: ``value`` [SI] and
        ``source`` (``argument``, ``header``, ``seat`` or ``default``) — the load mass and
        the mounting of the muscles always, other seat parameters the user fixed.
    """

    record: Any
    seat: Any
    params: dict
    free: list
    fixed: dict
    noise: dict
    band: tuple
    source: str
    meta: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    mass_source: str = "argument"
    known: dict = field(default_factory=dict)

    @property
    def active(self) -> bool:
        """Whether the controller modulates the muscle pressures."""
        return bool(self.seat.controller.uses_air)

    def channels(self) -> list[str]:
        """Channels the simulation is compared with."""
        out = ["body_acc", "z"]
        if self.active:
            out += [c for c in ("p1", "p2") if self.record.has(c)]
        return out


def _as_test(data):
    """A :class:`~pamident.seat.shaker_data.ShakerTest` from a path, a test or a frame."""
    from pamident.io.timeseries import validate_timeseries
    from pamident.seat.shaker_data import REQUIRED, ShakerTest, read_shaker_test

    if isinstance(data, ShakerTest):
        return data
    if isinstance(data, (str, os.PathLike)):
        return read_shaker_test(data)
    if hasattr(data, "columns"):
        frame = data.copy()
        source = str(data.attrs.get("source", "in memory"))
        frame.attrs["fs"] = validate_timeseries(frame, source, REQUIRED)
        return ShakerTest(frame, dict(data.attrs.get("meta", {})), source)
    raise UsageError(f"data must be a file, a ShakerTest or a DataFrame, got {type(data).__name__}")


def _record(test):
    """The channels of a test in SI (the platform velocity integrated when not recorded)."""
    from pamident.seat.motion import VELOCITY_F_LO
    from pamident.signals.excitation import integrate_acceleration

    f = test.frame
    fs = test.fs
    def col(c):
        return (f[c].to_numpy(dtype=float) if c in f.columns else None)
    acc = col("platform_acc_mps2")
    vel = col("platform_vel_mps")
    if vel is None:
        vel, _ = integrate_acceleration(acc, fs, VELOCITY_F_LO)
    def bar(c):
        return (None if col(c) is None else col(c) * BAR)
    return oe.Record(fs, acc, np.asarray(vel, dtype=float), col("body_acc_mps2"),
                     col("displacement_mm") * 1e-3, bar("p1_bar"), bar("p2_bar"),
                     col("u1_V"), col("u2_V"), test.source)


def _excited_band(acc, fs: float) -> tuple[float, float]:
    """Where the platform's PSD stands 10× above its noise floor [Hz]."""
    from scipy.signal import welch

    nper = int(min(acc.size, max(256, 2 ** int(math.log2(max(acc.size // 8, 256))))))
    f, p = welch(acc, fs=fs, nperseg=nper)
    floor = np.median(p[(f >= ee.NOISE_BAND[0] * fs) & (f <= ee.NOISE_BAND[1] * fs)])
    above = np.flatnonzero(p > 10.0 * max(floor, 1e-300))
    if above.size == 0:
        raise DataError("the platform acceleration has no content above its noise floor: "
                        "this is not a shaker test (check platform_acc_mps2)")
    return float(f[above[0]]), float(f[above[-1]])


def prepare(data, *, mass: float | None = None, controller: str | None = None, seat=None,
            free: Sequence[str] | None = None, fix: Mapping[str, float] | None = None,
            internal_rate: float = 10_000.0) -> Prepared:
    """Stage 1: the data in SI, the prior seat, what is free, the noise of each channel.

    Parameters
    ----------
    data : path-like, ShakerTest or pandas.DataFrame
        The shaker test (``docs/formats.md#shaker-tests``).
    mass : float, optional
        Load mass m1 [kg] (else the header's ``m1_kg``, else ``seat``'s when given).
    controller : str, optional
        Controller profile (else the header's ``controller``, else ``seat``'s, else
        ``vented`` when no pressures were recorded).
    seat : Seat, optional
        The prior seat (default :class:`pamident.seat.seat.Seat`'s defaults).
    free : sequence of str, optional
        Quantities to fit (JSON keys; default :data:`HOLD_FREE` or :data:`ACTIVE_FREE`).
    fix : mapping, optional
        Quantities held at values [SI, JSON keys]; other seat parameters by dotted or
        short name (``mounting.contraction``) are taken as known values [SI].
    internal_rate : float
        Internal rate of the final simulations [Hz].
    """
    from pamident.seat.controller import PROFILES
    from pamident.seat.seat import Seat

    test = _as_test(data)
    rec = _record(test)
    if rec.duration < MIN_DURATION:
        raise DataError(f"{test.source}: the record is {rec.duration:.3g} s long; identifying the "
                        f"seat needs at least {MIN_DURATION:g} s of vibration (a minute or two "
                        "is typical)")
    notes = []
    given_seat = seat is not None
    seat = Seat() if seat is None else seat
    m1, mass_source = mass, "argument"
    if m1 is None and test.mass is not None:
        m1, mass_source = test.mass, "header"
    if m1 is None and given_seat:
        m1, mass_source = seat.passive.m1, "seat"
    if m1 is None:
        raise UsageError(f"{test.source}: the load mass is not known; give --mass KG (mass=) or "
                         "a header line '# m1_kg: ...' (ISO 10326 tests use an inert mass)")
    name = controller or test.controller or (seat.controller.name if given_seat else None)
    if name is None:
        if rec.has("p1") or rec.has("u1"):
            raise UsageError(f"{test.source}: the file holds muscle pressures or voltages; say "
                             "which controller ran (--controller NAME, or a header line "
                             "'# controller: NAME')")
        name = "vented"
        notes.append("No controller named: the muscles are taken as vented.")
    if isinstance(name, str) and name not in PROFILES:
        raise UsageError(f"unknown controller {name!r}; profiles are {', '.join(PROFILES)}")
    seat = oe.quiet_controller(seat.with_(m1=float(m1), controller=name))
    fix = {k: float(v) for k, v in (fix or {}).items()}
    seat, known, fix = _known_values(seat, test, fix, given_seat)
    params = oe.dynamic_params(seat, internal_rate)
    if not seat.controller.uses_air:
        # muscles held: valves and controller do nothing, the muscle scale only enters
        # with the springs (a pneumatic spring at the set level is not told from kc)
        params = {k: v for k, v in params.items() if v.seat_name.startswith("passive.")}
    unknown = [k for k in [*fix, *(free or [])] if k not in params]
    if unknown:
        raise UsageError(f"cannot identify {', '.join(map(repr, unknown))} with the "
                         f"{seat.controller.name} controller; quantities are {', '.join(params)}")
    for k, v in fix.items():
        spec = params[k].spec
        if not (math.isfinite(v) and spec.min <= v <= spec.max):
            raise UsageError(f"--fix {k}={v:g} is outside [{spec.min:g}, {spec.max:g}] {spec.unit}")
    seat = oe.seat_with(seat, params, fix)
    default = ACTIVE_FREE if seat.controller.uses_air else HOLD_FREE
    free = [k for k in (free if free is not None else default) if k in params and k not in fix]
    noise = {c: ee.white_noise_std(getattr(rec, c), rec.fs)
             for c in ("platform_acc", "body_acc", "z", "p1", "p2", "u1", "u2") if rec.has(c)}
    band = _excited_band(rec.platform_acc, rec.fs)
    known = {"passive.m1": {"value": float(m1), "source": mass_source}, **known}
    return Prepared(rec, seat, params, free, dict(fix), noise, band, test.source, dict(test.meta),
                    notes, mass_source, known)


def _known_values(seat, test, fix: dict, given_seat: bool):
    """The seat values taken as known, not identified: the mounting of the muscles (from
    ``fix["mounting.contraction"]``, else the header's ``mounting_contraction``, else the
    given seat's, else the default :class:`~pamident.seat.mounting.Mounting`) and any other
    seat parameter named in ``fix`` that is not an identified quantity.

    Returns the seat with them, ``{dotted name: {"value", "source"}}`` and the rest of
    ``fix`` (the identified quantities held by the user)."""
    from pamident.seat.shaker import IDENTIFIED

    by_dotted = {v: k for k, v in IDENTIFIED.items()}
    specs = seat.parameters()
    known, rest = {}, {}
    for key, value in fix.items():
        try:
            dotted = key if key in IDENTIFIED else seat.resolve(key)
        except UsageError:
            rest[key] = value                   # refused below as not identifiable
            continue
        if dotted in IDENTIFIED or dotted in by_dotted:
            rest[by_dotted.get(dotted, dotted)] = value
            continue
        if dotted == "passive.m1":
            raise UsageError("give the load mass with --mass KG (mass=), not --fix")
        spec = specs[dotted]
        if not (math.isfinite(value) and spec.min <= value <= spec.max):
            raise UsageError(f"--fix {key}={value:g} is outside [{spec.min:g}, {spec.max:g}] "
                             f"{spec.unit}")
        known[dotted] = {"value": value, "source": "argument"}
    if "mounting.contraction" not in known:
        eps = test.mounting
        source = "header" if eps is not None else ("seat" if given_seat else "default")
        known["mounting.contraction"] = {"value": float(seat.mounting.contraction
                                                        if eps is None else eps),
                                         "source": source}
    seat = seat.with_(**{d.replace(".", "__"): k["value"] for d, k in known.items()})
    return seat, known, rest


# --------------------------------------------------------------------------------------
# Stage 2: equation error
# --------------------------------------------------------------------------------------
def _lag_stage(prep: Prepared, zs, vs, out: dict) -> None:
    """Valve lag and dead time, loop latency from recorded voltages and pressures."""
    rec, seat = prep.record, prep.seat
    prof = seat.controller
    period = prof.period
    body_vel = vs + rec.platform_vel
    u1c, u2c, p1c, p2c = ee.commanded_pressures(seat, zs, body_vel)
    lat0 = prof.latency * period if prof.mode == "sampled" else 0.0
    hold = (lat0 + 0.5 * period) if prof.mode == "sampled" else 0.0
    if rec.has("u1") and rec.has("u2"):
        lat = ee.fit_lag([u1c, u2c], [rec.u1, rec.u2], rec.fs, lag=False,
                         max_delay=max(0.05, 8 * period))
        out["lag_fits"]["latency"] = lat
        if prof.mode == "sampled" and "controller_latency_s" not in prep.fixed:
            steps = max(0, int(round(lat.delay / period - 0.5)))
            out["values"]["controller_latency_s"] = steps * period
            out["stderr"]["controller_latency_s"] = lat.delay_stderr
        if rec.has("p1") and rec.has("p2"):
            from pamident.seat.valves import valve_target

            valve = ee.fit_lag([valve_target(rec.u1, seat.valve), valve_target(rec.u2, seat.valve)],
                               [rec.p1, rec.p2], rec.fs, lag=True)
            out["lag_fits"]["valve"] = valve
            for key, value, se in (("valve_tau_s", valve.tau, valve.tau_stderr),
                                   ("valve_dead_time_s", valve.delay, valve.delay_stderr)):
                if key not in prep.fixed:
                    out["values"][key], out["stderr"][key] = value, se
    elif rec.has("p1") and rec.has("p2"):
        total = ee.fit_lag([p1c, p2c], [rec.p1, rec.p2], rec.fs, lag=True)
        out["lag_fits"]["command_to_pressure"] = total
        if "valve_tau_s" not in prep.fixed:
            out["values"]["valve_tau_s"] = total.tau
            out["stderr"]["valve_tau_s"] = total.tau_stderr
        if "valve_dead_time_s" not in prep.fixed:
            out["values"]["valve_dead_time_s"] = max(total.delay - hold, 0.0)
            out["stderr"]["valve_dead_time_s"] = total.delay_stderr
        out["notes"].append("No valve voltages recorded: the loop latency and the valve dead "
                            "time enter only through their sum "
                            f"({1e3 * total.delay:.3g} ms with the half period of the hold); "
                            "the latency is kept at the prior and the rest given to the dead "
                            "time. Recording u1_V and u2_V would separate them.")
        out["sum_only"] = ["valve_dead_time_s", "controller_latency_s"]


def equation_error(prep: Prepared, *, starts: int = 1) -> dict:
    """Stage 2: the force balance fitted as a load-cell law; the delays of an active seat.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    starts : int
        Best nodes of the linear stage polished per model (:func:`~pamident.identification.equation_error.fit_law`).

    Returns
    -------
    dict
        ``values`` (start values of every quantity [SI]), ``stderr`` (of the delays found
        here), ``bumpers_reached``, ``delta_aic_bumpers``, ``rms_N`` (of the force
        balance), ``lag_fits``, ``notes``, ``sum_only`` and ``elapsed_s``.
    """
    from pamident.identification.problem import PassiveProblem

    t0 = time.perf_counter()
    rec, seat = prep.record, prep.seat
    rel = rec.body_acc - rec.platform_acc
    zs, vs = ee.relative_state(rec.z, rel, rec.fs, prep.noise["z"],
                               math.hypot(prep.noise["body_acc"], prep.noise["platform_acc"]))
    out: dict[str, Any] = {"values": {}, "stderr": {}, "lag_fits": {}, "notes": [],
                           "sum_only": []}
    if prep.active:
        _lag_stage(prep, zs, vs, out)
    seat_ee = oe.seat_with(seat, prep.params, out["values"])
    if prep.active and rec.has("p1") and rec.has("p2"):
        fm = ee.muscle_force(seat_ee, zs, rec.p1, rec.p2)
    elif prep.active:
        _, _, p1c, p2c = ee.commanded_pressures(seat_ee, zs, vs + rec.platform_vel)
        v = seat_ee.valve
        delay = v.dead_time + (seat_ee.controller.latency + 0.5) * seat_ee.controller.period
        fm = ee.muscle_force(seat_ee, zs, ee.first_order_lag(p1c, rec.fs, v.tau, delay),
                             ee.first_order_lag(p2c, rec.fs, v.tau, delay))
    else:
        from pamident.seat.plant import initial_command
        from pamident.seat.valves import valve_target

        hold = float(valve_target(initial_command(seat.controller, seat.valve,
                                                  seat.muscle.geometry.p0), seat.valve))
        fm = ee.muscle_force(seat, zs, hold, hold)
    problem = PassiveProblem(zs * 1e3, vs * 1e3, fm - seat.passive.m1 * rec.body_acc)
    fixed_eng = PassiveProblem.eng({k: v for k, v in prep.fixed.items() if k in ee.PARAMS})
    prior_eng = PassiveProblem.eng(seat.passive.values())
    best, reached, delta = ee.choose_bumper_model(problem, fixed_eng, prior_eng, starts,
                                                  "equation-error stage")
    law = PassiveProblem.si(best.values)
    out["values"].update({k: v for k, v in law.items() if k not in prep.fixed})
    out.update(bumpers_reached=bool(reached), delta_aic_bumpers=delta, state=(zs, vs),
               rms_N=float(np.sqrt(np.mean(best.residual ** 2))),
               max_abs_z=float(np.max(np.abs(rec.z))), elapsed_s=time.perf_counter() - t0,
               law=law)
    return out


# --------------------------------------------------------------------------------------
# Stage 3: output error
# --------------------------------------------------------------------------------------
def _prefilter(prep: Prepared, prefilter_hz: float | None) -> float:
    """Cut-off of the common low-pass as a fraction of fs: twice the top of the excited
    band, within [10 Hz, 0.3·fs] (contact transients above it are smoothed on both sides)."""
    fs = prep.record.fs
    hz = prefilter_hz if prefilter_hz is not None else min(max(2.0 * prep.band[1], 10.0), 0.3 * fs)
    if not 0 < hz < 0.45 * fs:
        raise UsageError(f"prefilter {hz:g} Hz must lie between 0 and 0.45·fs = {0.45 * fs:g} Hz")
    return hz / fs


def output_error(prep: Prepared, start: Mapping[str, float], free: Sequence[str], *,
                 state=None, segment_s: float = 10.0, washout_s: float = 2.0,
                 internal_rate: float = 10_000.0, coarse_rate: float = 2_000.0,
                 prefilter_hz: float | None = None, loss: str = "soft_l1",
                 f_scale: float = 3.0, tol: float = 1e-3, starts: int = 1,
                 seed: int = 0) -> dict:
    """Stage 3: the simulation error minimised (optionally at a coarse internal rate first).

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    start : mapping
        Start values [SI] of every quantity (stage 2).
    free : sequence of str
        Quantities varied.
    state : tuple of ndarray, optional
        Estimated displacement and velocity at every sample (stage 2): segments start at
        that state (:class:`~pamident.identification.shooting.SegmentSimulator`);
        without it, after a washout from rest.
    segment_s, washout_s : float
        Segment length and washout [s] (:class:`~pamident.identification.shooting.SegmentSimulator`).
    internal_rate : float
        Internal rate of the final simulations [Hz].
    coarse_rate : float
        Internal rate of a first, coarse refinement [Hz] (0: none).
    prefilter_hz : float, optional
        Cut-off of the common low-pass [Hz] (default: twice the top of the excited band,
        within 10 Hz and 0.3·fs).
    loss : str
        Robust loss.
    f_scale : float
        Where the loss starts to down-weight, in units of each channel's residual scale.
    tol : float
        Relative tolerance of the final refinement (``ftol``, ``xtol``, ``gtol``).
    starts : int
        Starts of the final refinement
        (:func:`~pamident.identification.oe_multistart.refine_multistart`; 1: the given one).
    seed : int
        Seed of the perturbed starts.

    Returns
    -------
    dict
        ``fit`` (:class:`~pamident.identification.output_error.OutputErrorFit`), ``sim``
        (the final simulator), ``scales``, ``prefilter_Hz``, ``start_rms``, ``stages``
        (the last with ``multistart``, the record of the starts).
    """
    from pamident.identification.oe_multistart import refine_multistart

    rec, seat = prep.record, prep.seat
    channels = prep.channels()
    pre = _prefilter(prep, prefilter_hz)
    base = {c: max(prep.noise.get(c, 0.0), 1e-3 * float(np.std(getattr(rec, c))), 1e-12)
            for c in channels}
    kw = dict(channels=channels, segment_s=segment_s, washout_s=washout_s, prefilter=pre,
              initial_state=state)
    values = {k: float(v) for k, v in start.items()}
    stages = []
    plan = ([(coarse_rate, 1, 2e-2, 1e-2)] if coarse_rate else []) + [(internal_rate, 2, 1e-2, tol)]
    sim = None
    for rate, upsample, rel, tol in plan:
        sim = oe.SegmentSimulator(rec, seat, scales=base, internal_rate=rate, upsample=upsample,
                                  **kw)

        # residual scale of each channel: its robust scatter at the start, so that both
        # outputs weigh alike and the loss's margin is in units of the typical error
        parts = sim.residual_parts(oe.seat_with(seat, prep.params, values))
        start_rms = {}
        for c in sim.channels:
            r = np.concatenate(parts[c])
            start_rms[c] = float(np.sqrt(np.mean(r**2))) * base[c]
            sim.scales[c] = base[c] * max(oe.robust_scale(r), 1.0)
        t0 = time.perf_counter()
        fit, ms = refine_multistart(sim, seat, prep.params, values, free, loss=loss,
                                    f_scale=f_scale, tol=tol, rel=rel,
                                    starts=starts if rate == internal_rate else 1, seed=seed)
        values = dict(fit.values)
        stages.append({"internal_rate_Hz": sim.rate_int, "upsample": upsample,
                       "simulations": fit.nfev, "elapsed_s": time.perf_counter() - t0,
                       "cost": fit.cost, "message": fit.message, "start_rms": start_rms,
                       "multistart": {k: v for k, v in ms.items() if k != "start"},
                       "trace": [(int(n), float(c)) for n, c in fit.trace]})
    assert sim is not None                      # at least one stage ran
    return {"fit": fit, "sim": sim, "scales": dict(sim.scales), "prefilter_Hz": pre * rec.fs,
            "stages": stages}


# --------------------------------------------------------------------------------------
# Stage 5: verdict — in pamident.identification.seatfit (shared with the result)
# Stage 6: validation
# --------------------------------------------------------------------------------------
def verdict(prep: Prepared, ee_stage: dict, oe_stage: dict, unc: dict, *,
            max_rel_stderr: float = MAX_REL_STDERR):
    """Stage 5: the status of every quantity and the identifiability record.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    ee_stage, oe_stage, unc : dict
        Stages 2, 3 and 4.
    max_rel_stderr : float
        Largest relative standard error of an identified quantity.

    Returns
    -------
    statuses : dict
        Status per quantity (:data:`~pamident.identification.identifiability.STATUSES`).
    ident : Identifiability
        The record, with the sentence.
    """
    from pamident.identification.seatfit import judge

    return judge(prep, ee_stage, oe_stage, unc, max_rel_stderr=max_rel_stderr)


def validation(prep: Prepared, seat, sim, test=None) -> dict:
    """Stage 6: the seat simulated over a whole record from rest; NRMSE per channel.

    Parameters
    ----------
    prep : Prepared
        Stage 1 (of the identification record).
    seat : Seat
        The identified seat.
    sim : SegmentSimulator
        The final simulator (its rates and prefilter).
    test : path-like, ShakerTest or DataFrame, optional
        Another record to validate on (default: the identification record itself).

    Returns
    -------
    dict
        ``source``, ``nrmse``, ``fit_percent``, ``noise_floor`` (NRMSE of the sensor noise
        alone), ``adequacy`` (``lack_of_fit``, ``sentence``), ``series`` (time and the
        measured and simulated channels, not written to JSON), ``washout_s``.
    """
    from pamident.identification.seatfit import adequacy_verdict, nrmse_table

    if test is None:
        rec, noise, source = prep.record, prep.noise, prep.source
        run_seat = seat
        s = sim
    else:
        other = prepare(test, mass=None if _as_test(test).mass else seat.passive.m1,
                        controller=_as_test(test).controller or seat.controller.name,
                        seat=seat)
        rec, noise, source = other.record, other.noise, other.source
        run_seat = oe.seat_with(seat, other.params, {})
        if other.seat.passive.m1 != seat.passive.m1:
            run_seat = run_seat.with_(m1=other.seat.passive.m1)
        s = oe.SegmentSimulator(rec, run_seat, channels=prep.channels(), scales=sim.scales,
                                segment_s=sim.segment_s, washout_s=sim.washout_s,
                                internal_rate=sim.rate_int, upsample=sim.upsample,
                                prefilter=sim.prefilter)
    free = s.free_run(run_seat)
    table = nrmse_table(s, run_seat, free, noise)
    out = {"source": str(source), **table,
           "adequacy": adequacy_verdict(table, "the identification record" if test is None
                                else "the validation record"),
           "washout_s": s.washout_s, "mass_kg": float(run_seat.passive.m1),
           "series": {"time": rec.time, "platform_acc": rec.platform_acc,
                      "body_acc": rec.body_acc, "z": rec.z,
                      **{f"{k}_sim": v for k, v in free.items()},
                      **{c: getattr(rec, c) for c in ("p1", "p2") if rec.has(c)}}}
    return out


# --------------------------------------------------------------------------------------
# The pipeline
# --------------------------------------------------------------------------------------
def identify_seat(data, *, mass: float | None = None, controller: str | None = None,
                  seat=None, free: Sequence[str] | None = None,
                  fix: Mapping[str, float] | None = None, validate=None,
                  segment_s: float | None = None, washout_s: float = 2.0,
                  internal_rate: float = 10_000.0, coarse_rate: float = 0.0,
                  prefilter_hz: float | None = None, loss: str = "soft_l1",
                  f_scale: float = 3.0, tol: float = 1e-3, bootstrap: int = 0, seed: int = 0,
                  max_rel_stderr: float = MAX_REL_STDERR, shooting: str = "auto",
                  starts: int = 1):
    """Identify the seat from a shaker test (grey-box, output error).

    Parameters
    ----------
    data : path-like, ShakerTest or pandas.DataFrame
        The recording: ``time_s``, ``platform_acc_mps2``, ``body_acc_mps2``,
        ``displacement_mm``, optionally ``p1_bar``, ``p2_bar``, ``u1_V``, ``u2_V``
        (``docs/formats.md#shaker-tests``).
    mass : float, optional
        Load mass m1 [kg]; else the header's ``m1_kg``. The mounting of the muscles is
        known as well: ``fix={"mounting.contraction": ...}``, else the header's
        ``mounting_contraction``, else ``seat``'s.
    controller : str, optional
        Controller profile that ran the test; else the header's ``controller``.
    seat : Seat, optional
        Prior seat: the model structure and every value not identified (default: the
        library's default seat).
    free : sequence of str, optional
        Quantities to fit, by JSON key (``kc``, ``zb``, ``kb``, ``kb3``, ``cb``, ``fd0``,
        ``v0``, ``c``, ``valve_tau_s``, ``valve_dead_time_s``, ``controller_latency_s``,
        ``muscle_mu_m``); default all passive ones, with an active controller also
        ``valve_tau_s`` and ``muscle_mu_m``.
    fix : mapping, optional
        Quantities held at values [SI, JSON keys]; other seat parameters by dotted or
        short name (``mounting.contraction``) are taken as known values [SI].
    validate : path-like, ShakerTest or pandas.DataFrame, optional
        A second record to simulate the identified seat against.
    segment_s : float, optional
        Length of a segment of the output-error stage [s] (default 2 s when segments start
        at the estimated state, 10 s after a washout).
    washout_s : float
        Simulated time before each segment that does not count, when segments start from
        rest [s].
    internal_rate : float
        Internal rate of the final simulations [Hz].
    coarse_rate : float
        Internal rate of a first, coarse refinement [Hz] (0: none).
    prefilter_hz : float, optional
        Cut-off of the low-pass applied to measured and simulated outputs alike [Hz].
    tol : float
        Relative tolerance of the output-error fit.
    loss : str
        Robust loss of the output-error fit (:data:`~pamident.identification.problem.LOSSES`).
    f_scale : float
        Margin of the robust loss, in units of each channel's typical residual.
    bootstrap : int
        Replicates of a bootstrap over segments (0: none).
    seed : int
        Seed of the bootstrap and of the perturbed starts.
    max_rel_stderr : float
        Largest relative standard error of an identified quantity.
    starts : int
        Starts of the output-error refinement, the best kept (1: the equation-error one).
    shooting : {"auto", "state", "washout"}
        How each segment starts: at the state the equation-error stage estimated (a shaped
        lead-in brings the simulation there), or from rest before a washout; ``auto``:
        the estimated state with the muscles held, the washout with the controller active
        (whose muscle pressures have no estimated state).

    Returns
    -------
    SeatIdentification

    Examples
    --------
    >>> from pamident.seat.shaker import synthesize_shaker_test, truth_seat
    >>> frame, truth = synthesize_shaker_test(truth_seat("vented"), duration=40.0, seed=3)
    >>> fit = identify_seat(frame, mass=70.0, controller="vented", coarse_rate=0)
    >>> abs(fit.values["kc"] / truth["params"]["kc"] - 1) < 0.02
    True
    """
    from pamident.identification.seatfit import build_result

    _check_options(loss, segment_s, internal_rate, f_scale, tol, washout_s, coarse_rate,
                   shooting)
    t0 = time.perf_counter()
    prep = prepare(data, mass=mass, controller=controller, seat=seat, free=free, fix=fix,
                   internal_rate=internal_rate)                                   # 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ee_stage = equation_error(prep)                                           # 2
        free_now, tested = _free_given_data(prep, ee_stage)
        start = _start_values(prep, ee_stage, tested)
        mode = shooting if shooting != "auto" else ("washout" if prep.active else "state")
        segment_s = segment_s if segment_s is not None else (2.0 if mode == "state" else 10.0)
        state = ee_stage["state"] if mode == "state" else None
        common: dict[str, Any] = dict(segment_s=segment_s, state=state, washout_s=washout_s,
                                      internal_rate=internal_rate, prefilter_hz=prefilter_hz,
                                      loss=loss, f_scale=f_scale, tol=tol)
        oe_stage = output_error(prep, start, free_now, coarse_rate=coarse_rate,      # 3
                                starts=starts, seed=seed, **common)
        tests = seat_uncertainty.score_test(prep, oe_stage, tested, loss=loss, f_scale=f_scale)
        oe_stage = _refit_if_needed(prep, oe_stage, tests, free_now, common)      # 3b
        unc = seat_uncertainty.estimate_uncertainty(prep, oe_stage, loss=loss,       # 4
                                                    f_scale=f_scale, bootstrap=bootstrap, seed=seed)
        unc["tested"] = tests
    statuses, ident = verdict(prep, ee_stage, oe_stage, unc, max_rel_stderr=max_rel_stderr)  # 5
    seat_id = oe.seat_with(prep.seat, prep.params, oe_stage["fit"].values)
    checks = [validation(prep, seat_id, oe_stage["sim"])]                         # 6
    if validate is not None:
        checks.append(validation(prep, seat_id, oe_stage["sim"], validate))
    settings = {**_known_settings(prep), "segment_s": float(segment_s),
                "washout_s": float(washout_s), "internal_rate_Hz": float(internal_rate),
                "coarse_rate_Hz": float(coarse_rate),
                "prefilter_Hz": oe_stage["prefilter_Hz"], "loss": loss, "f_scale": float(f_scale),
                "tol": float(tol), "bootstrap": int(bootstrap), "shooting": mode, "seed": int(seed),
                "starts": int(starts),
                "max_rel_stderr": float(max_rel_stderr),
                "validate": None if validate is None else str(checks[-1]["source"])}
    return build_result(prep, ee_stage, oe_stage, unc, statuses, ident, seat_id, checks,
                        settings, time.perf_counter() - t0)


def _refit_if_needed(prep: Prepared, oe_stage: dict, tests: dict, free: list, common: dict):
    """Stage 3 again, from its estimate, with the quantities a score test found needed."""
    needed = [k for k, t in tests.items() if t["needed"]]
    if not needed:
        return oe_stage
    again = {**oe_stage["fit"].values, **{k: tests[k]["estimate"] for k in needed}}
    out = output_error(prep, again, free + needed, **common)
    out["stages"] = oe_stage["stages"] + out["stages"]
    return out


def _check_options(loss, segment_s, internal_rate, f_scale, tol, washout_s, coarse_rate,
                   shooting) -> None:
    """One line for an option of :func:`identify_seat` out of its range."""
    from pamident.identification.problem import LOSSES

    if loss not in LOSSES:
        raise UsageError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    for name, value in (("segment_s", 1.0 if segment_s is None else segment_s),
                        ("internal_rate", internal_rate), ("f_scale", f_scale), ("tol", tol)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise UsageError(f"{name} must be a positive number, got {value!r}")
    if not (washout_s >= 0 and coarse_rate >= 0):
        raise UsageError("washout_s and coarse_rate must be ≥ 0")
    if shooting not in ("auto", "state", "washout"):
        raise UsageError(f"shooting must be auto, state or washout, got {shooting!r}")


def _start_values(prep: Prepared, ee_stage: dict, tested) -> dict:
    """Start of the output-error stage: the equation-error values, the prior where the
    data say nothing (bumpers not reached), zero for what a score test decides."""
    start = {k: prep.fixed.get(k, ee_stage["values"].get(k, _prior(prep, k)))
             for k in prep.params}
    if not ee_stage["bumpers_reached"]:
        # the law without bumpers says nothing about them: they keep the prior's values
        start.update({k: prep.fixed.get(k, _prior(prep, k)) for k in ee.BUMPER})
    start.update({k: 0.0 for k in tested})
    return start


def _known_settings(prep: Prepared) -> dict:
    """The settings an identification takes as known: mass, mounting, controller, fixes."""
    return {"mass_kg": float(prep.seat.passive.m1), "mass_source": prep.mass_source,
            "mounting_contraction": float(prep.seat.mounting.contraction),
            "mounting_source": prep.known["mounting.contraction"]["source"],
            "known": {k: dict(v) for k, v in prep.known.items()},
            "controller": prep.seat.controller.name, "free": list(prep.free),
            "fix": dict(prep.fixed)}


def _prior(prep: Prepared, key: str) -> float:
    """The prior value [SI] of a quantity (from the prior seat)."""
    from pamident.seat.shaker import identified_values

    return identified_values(prep.seat)[key]


def _free_given_data(prep: Prepared, ee_stage: dict) -> tuple[list[str], list[str]]:
    """The user's free quantities less what the data cannot move (bumpers not reached,
    delays already found from recorded voltages and pressures), and those held at zero
    until a score test says the data need them (the cubic bumper term)."""
    free = list(prep.free)
    if not ee_stage["bumpers_reached"]:
        free = [k for k in free if k not in ee.BUMPER]
    found = set(ee_stage["stderr"]) - {"valve_tau_s"}
    free = [k for k in free if k not in found]
    tested = [k for k in TESTED if k in free]
    return [k for k in free if k not in tested], tested

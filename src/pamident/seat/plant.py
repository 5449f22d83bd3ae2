"""Closed-loop simulation of the horizontal seat suspension (docs/model/equation-of-motion.md).

The isolated body (mass m1) rides on a platform moving with a given acceleration. In the
relative coordinate z = q1x − qsx (paper Eq. 1, docs/model/equation-of-motion.md)

    m1·(z̈ + q̈sx) = F_p(z, ż) + F1 − F2,     F_i = max(p_i·g(l_i) − e(l_i), 0),

with the passive force F_p of :mod:`pamident.seat.passive`, muscle 1 at l1 = lc − z pulling
forward and muscle 2 at l2 = lc + z pulling backward — lc = lm0·(1 − ε0), the muscles
mounted pre-contracted by ε0 (:class:`pamident.seat.mounting.Mounting`) — and the gauge
pressures p_i
delivered by the valves (:mod:`pamident.seat.valves`). The controller
(:mod:`pamident.seat.controller`) samples z and the absolute body velocity at its own rate,
computes the desired force (:mod:`pamident.seat.control_law`), inverts the muscle model, maps
pressures to voltages (Eq. 6), and holds its outputs in between (zero-order hold).

Numerics
--------
* Fixed internal step h = 1/``internal_rate`` (default 10 kHz), rounded up to an integer
  multiple of the input rate so that every input sample is an internal instant. The
  platform acceleration and velocity are interpolated linearly between input samples.
* Mechanics: velocity Verlet with a velocity predictor (kick–drift–kick, the force at the
  new position evaluated with the predicted velocity and reused for the next half-kick):
  second order, one evaluation of the force per step. The check that matters: halving h
  changes the body-acceleration rms by far less than 1 % (``tests/test_plant.py``).
* Valve pressures: the first-order lag is integrated exactly for the command held over
  each step, so the pressure at the end of the step is exact and the force at the new
  position uses it.
* Controller instants, latency, jitter and valve dead time are resolved to the internal
  step; the instants and the sensor noise are drawn up front from ``seed``.
* Muscles: the model's pressure gain g(l) and elastic term e(l) (every shipped model is
  F = max((p − p0)·g(l) − e(l), 0); e = 0 for the paper's) are
  tabulated on a uniform grid of z (step :data:`GAIN_TABLE_STEP` = 0.025 mm, covering
  ±(zb + :data:`GAIN_TABLE_MARGIN`)) for both muscles and interpolated linearly, for the
  forward force and for the controller's inverse alike; any model works. The largest
  interpolation error, checked at the grid midpoints, is recorded in
  ``SimulationResult.gain_table`` (3e-7 of g(lm0) for the shipped muscle; 3e-5 for a
  Tondu–Lopez muscle, in the one cell where its gain drops to zero). Outside the
  grid the end values are held and a warning says so.

Engines
-------
One kernel source serves both engines, and one kernel serves one seat and many
(:mod:`pamident.seat.kernel`: K seats sharing a schedule are stepped together, a single
run is K = 1; :func:`pamident.seat.batch.simulate_batch`). ``engine="numba"`` compiles it
with ``numba.njit(cache=True)`` — the passive law is the same
:func:`pamident.seat.passive.passive_force_scalar`, compiled inside, its friction tanh a
bounded rational approximation (``docs/design.md``) — so compilation (a few seconds in a
fresh process) is paid once per installation; later processes load it from the cache.
``engine="numpy"`` runs the very same kernel in the Python interpreter on plain lists: no
compiler needed, but some 30–100× slower. ``engine="auto"`` uses numba when it can be
imported. ``benchmarks/bench_simulate.py`` and ``benchmarks/bench_sweep.py`` measure it
against ``scipy.signal.sosfilt`` on the same samples.

Outputs are sampled at the input instants (every r-th internal step), the time series of
docs/formats.md#time-series.
"""

from __future__ import annotations

import functools
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import DataError, DataWarning, PamidentError, UsageError
from pamident.muscle.models import Muscle
from pamident.results import InputFile, Provenance, Result
from pamident.seat.control_law import ControlGains
from pamident.seat.controller import ControllerProfile, dac_output
from pamident.seat.kernel import OUTPUTS, numba_available
from pamident.seat.metrics import AIR_POWER_WINDOW, air_power_rows, run_summaries
from pamident.seat.motion import VELOCITY_F_LO, PlatformMotion, band_limited_noise, platform_motion  # noqa: F401 (re-exported)
from pamident.seat.mounting import Mounting
from pamident.seat.passive import PassiveParams
from pamident.seat.seat import Seat
from pamident.seat.valves import ValveParams, pressure_to_voltage
from pamident.units import BAR

__all__ = ["simulate", "SimulationResult", "gain_table", "elastic_table", "initial_command",
           "MAX_STEPS",
           "GAIN_TABLE_STEP", "GAIN_TABLE_MARGIN", "AIR_POWER_WINDOW", "ENGINES",
           "numba_available", "PlatformMotion", "band_limited_noise", "platform_motion"]

#: Grid step of the tabulated muscle gains [m].
GAIN_TABLE_STEP = 2.5e-5
#: The gain grid covers |z| ≤ zb + this margin [m] (bumper penetration included).
GAIN_TABLE_MARGIN = 0.05
ENGINES = ("auto", "numba", "numpy")

# -- the simulator -----------------------------------------------------------------------

def gain_table(muscle: Muscle, zb: float, step: float = GAIN_TABLE_STEP,
               margin: float = GAIN_TABLE_MARGIN, mounting: Mounting | None = None):
    """Tabulate both muscles' pressure gains on a uniform grid of z.

    The one table serves the forward model and the controller's inverse, so both see the
    muscles at the same mounted lengths.

    Parameters
    ----------
    muscle : Muscle
        The muscle model (must be affine in pressure, as all shipped models are; the
        elastic terms are tabulated by :func:`elastic_table`).
    zb : float
        Free stroke [m]; the grid covers |z| ≤ zb + margin.
    step : float
        Grid step [m].
    margin : float
        Extra stroke covered beyond the bumpers [m].
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133).

    Returns
    -------
    z : ndarray
        Grid [m].
    g1, g2 : ndarray
        g(lc − z) and g(lc + z) [N/Pa], lc = lm0·(1 − ε0).
    info : dict
        Grid description and the largest linear-interpolation error at the midpoints,
        absolute [N/Pa] and relative to g(lm0).
    """
    if not getattr(muscle.model, "pressure_affine", False):
        raise UsageError(f"muscle model {muscle.model.name!r} is not affine in pressure; "
                         "the simulator needs F = max((p − p0)·g(l) − e(l), 0)")
    half = zb + margin
    n = int(math.ceil(2 * half / step)) + 1
    z = np.linspace(-half, half, n)
    mounting = Mounting() if mounting is None else mounting
    l1, l2 = mounting.lengths(muscle, z)
    g1 = np.asarray(muscle.gain(l1), dtype=float)
    g2 = np.asarray(muscle.gain(l2), dtype=float)
    zmid = 0.5 * (z[1:] + z[:-1])
    m1, m2 = mounting.lengths(muscle, zmid)
    err = max(float(np.max(np.abs(0.5 * (g1[1:] + g1[:-1]) - muscle.gain(m1)))),
              float(np.max(np.abs(0.5 * (g2[1:] + g2[:-1]) - muscle.gain(m2)))))
    g_nom = float(muscle.gain(muscle.geometry.l_m0))
    info = {"z_min_m": -half, "z_max_m": half, "step_m": float(z[1] - z[0]), "points": n,
            "mount_contraction": mounting.contraction, "interpolation": "linear", "max_abs_error_N_per_Pa": err,
            "max_error_rel_to_g_lm0": err / g_nom if g_nom > 0 else float("nan")}
    return z, g1, g2, info


def elastic_table(muscle: Muscle, z, mounting: Mounting | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Tabulate both muscles' elastic terms on the grid of :func:`gain_table`.

    Parameters
    ----------
    muscle : Muscle
        The muscle model.
    z : ndarray
        The grid of :func:`gain_table` [m].
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133), as for
        :func:`gain_table`.

    Returns
    -------
    e1, e2 : ndarray
        e(lc − z) and e(lc + z) [N], lc = lm0·(1 − ε0); empty arrays for a model linear in
        pressure (e = 0), which the kernel then skips.
    """
    if muscle.model.pressure_linear:
        return np.zeros(0), np.zeros(0)
    l1, l2 = (Mounting() if mounting is None else mounting).lengths(muscle, z)
    return (np.ascontiguousarray(muscle.elastic(l1), dtype=float),
            np.ascontiguousarray(muscle.elastic(l2), dtype=float))


#: Most internal steps one simulation may take (≈ 1.4 h of seat motion at 10 kHz); a few
#: arrays of this length are allocated for the controller schedule.
MAX_STEPS = 50_000_000


def _schedule(profile: ControllerProfile, n_steps: int, rate_int: float, valve: ValveParams,
              rng: np.random.Generator):
    """Controller sample instants, output application instants and sensor noise."""
    n_dead = int(round(valve.dead_time * rate_int))
    if profile.mode == "hold":
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, np.zeros(0), np.zeros(0)
    if profile.mode == "continuous":
        samp = np.arange(n_steps + 1, dtype=np.int64)
        latency = 0
    else:
        if profile.rate > rate_int:
            raise UsageError(f"controller rate {profile.rate:g} Hz exceeds the internal rate "
                             f"{rate_int:g} Hz; raise internal_rate")
        period = 1.0 / profile.rate
        k = np.arange(int(math.floor(n_steps / rate_int * profile.rate)) + 1)
        t = k * period
        if profile.jitter > 0:
            jit = rng.standard_normal(k.size)
            jit *= profile.jitter
            t += np.clip(jit, -0.45 * period, 0.45 * period, out=jit)
        samp = np.rint(np.maximum(t, 0.0, out=t) * rate_int).astype(np.int64)
        # strictly increasing instants even if jitter and rounding make two coincide
        idx = np.arange(samp.size, dtype=np.int64)
        samp = np.maximum.accumulate(samp - idx) + idx
        samp = samp[samp <= n_steps]
        latency = profile.latency
    never = n_steps + 1 + n_dead + 1
    appl = np.full(samp.size, never, np.int64)
    if latency < samp.size:
        appl[:samp.size - latency] = samp[latency:]
    applv = np.where(appl < never, appl + n_dead, never)
    if profile.mode == "sampled" and profile.input_noise > 0:
        noise = rng.standard_normal((2, samp.size))
        noise *= profile.input_noise
        noise_z, noise_v = noise
    else:
        noise_z = np.zeros(samp.size)
        noise_v = np.zeros(samp.size)
    return samp, appl, applv, noise_z, noise_v


def initial_command(profile: ControllerProfile, valve: ValveParams, p0: float) -> float:
    """Valve voltage before the simulation starts (the seat at rest) [V].

    Parameters
    ----------
    profile : ControllerProfile
        The controller; ``hold`` profiles command ``hold_pressure``.
    valve : ValveParams
        The valves (Eq. 6 gain and range).
    p0 : float
        Atmospheric pressure [Pa]: a controller at rest demands no force, so Eq. 6 maps
        the inverse model's p0 to the set-level voltage (≈1.013 V).

    Returns
    -------
    float
        Voltage [V] (through the DAC for a sampled controller).
    """
    if profile.mode == "hold":
        return float(pressure_to_voltage(profile.hold_pressure, valve))
    return float(dac_output(pressure_to_voltage(p0, valve), profile, valve.u_max))


def simulate(platform, seat: Seat | None = None, *, internal_rate: float = 10_000.0,
             seed: int = 0, engine: str = "auto", muscle: Muscle | None = None,
             passive: PassiveParams | None = None,
             controller: str | ControllerProfile | None = None,
             gains: ControlGains | None = None, valve: ValveParams | None = None
             ) -> SimulationResult:
    """Simulate the seat suspension driven by a platform motion, in closed loop.

    Parameters
    ----------
    platform : Excitation, PlatformMotion or pandas.DataFrame
        Platform motion (see :func:`pamident.seat.motion.platform_motion`).
    seat : Seat, optional
        The seat (default: the shipped synthetic seat with the ``atmega328p`` controller).
    internal_rate : float
        Internal integration rate [Hz]; rounded up to a multiple of the input rate.
    seed : int
        Seed of the controller's timing jitter and sensor noise.
    engine : {"auto", "numba", "numpy"}
        Compiled kernel, or the same kernel interpreted (no numba needed, much slower).
    muscle : Muscle, optional
        Replaces the seat's muscle (the valve follows its rating unless given).
    passive : PassiveParams, optional
        Replaces the seat's passive parts.
    controller : str or ControllerProfile, optional
        Replaces the seat's controller (a :data:`pamident.seat.controller.PROFILES` name or
        a profile from :func:`pamident.seat.controller.get_profile`).
    gains : ControlGains, optional
        Replaces the seat's gains (default ka1 = 600 N·s/m, ka2 = 900 N/m).
    valve : ValveParams, optional
        Replaces the seat's valves (default km = 1 bar/V, τ = 30 ms, no dead time,
        delivering at most the muscle's rated pressure).

    Returns
    -------
    SimulationResult
        The time series at the input instants (``docs/formats.md``), with the seat and
        every setting that produced it.

    Examples
    --------
    >>> from pamident.seat.motion import band_limited_noise
    >>> run = simulate(band_limited_noise(duration=5.0, rms=0.5, seed=1), controller="ideal")
    >>> run.summary()["seat"] < 1.0
    True
    """
    seat = seat if seat is not None else Seat()
    if not isinstance(seat, Seat):
        raise UsageError(f"seat must be a Seat, got {type(seat).__name__}")
    overrides = {k: v for k, v in (("muscle", muscle), ("passive", passive), ("gains", gains),
                                   ("valve", valve), ("controller", controller))
                 if v is not None}
    if overrides:
        seat = seat.with_(**overrides)
    from pamident.seat.batch import prepare_run, run_group, run_notes

    run = prepare_run(platform, internal_rate, seed, engine)
    (out,), (outside,), (table_info,) = run_group(run, [seat])
    notes = run_notes(run, outside, table_info)
    for note in notes[len(run.notes):]:
        warnings.warn(note, DataWarning, stacklevel=2)
    return result_of(run, seat, out, table_info, notes)


def result_of(run, seat: Seat, out: np.ndarray, table_info: dict,
              notes: list) -> SimulationResult:
    """The :class:`SimulationResult` of one seat's kernel outputs.

    Parameters
    ----------
    run : pamident.seat.batch.PreparedRun
        The prepared run.
    seat : Seat
        The seat simulated.
    out : ndarray, shape (len(OUTPUTS), n_in)
        Its kernel outputs (each series contiguous: the result's arrays are views).
    table_info : dict
        Its gain table's description.
    notes : list of str
        Its notes.
    """
    motion = run.motion
    col = dict(zip(OUTPUTS, out))
    return SimulationResult(
        time=motion.time - motion.time[0], platform_acc=motion.acceleration,
        platform_vel=motion.velocity, body_acc=col["acc"], body_vel=col["zd"] + motion.velocity,
        z=col["z"], p1=col["p1"], p2=col["p2"], u1=col["u1"], u2=col["u2"],
        force_demand=col["fd"], force_achieved=col["fa"], z_measured=col["zm"],
        vel_measured=col["vm"], fs=motion.fs, seat=seat, internal_rate=run.rate_int,
        requested_internal_rate=run.requested_internal_rate, seed=run.seed,
        engine=run.engine, source=dict(motion.source), gain_table=table_info, notes=notes)


# -- the result --------------------------------------------------------------------------

@dataclass
class SimulationResult(Result):
    """Time series of a simulation (``docs/formats.md``) and every parameter that produced it.

    Parameters
    ----------
    time : numpy.ndarray
        Time [s] from 0, at the input instants.
    platform_acc, platform_vel : numpy.ndarray
        Platform acceleration [m/s²] and velocity [m/s].
    body_acc, body_vel : numpy.ndarray
        Absolute acceleration [m/s²] and velocity [m/s] of the isolated body.
    z : numpy.ndarray
        Suspension displacement, body minus platform [m].
    p1, p2 : numpy.ndarray
        Gauge pressures in muscle 1 (pulls forward) and 2 [Pa].
    u1, u2 : numpy.ndarray
        Valve voltages [V].
    force_demand : numpy.ndarray
        Desired force F* of the command being applied [N].
    force_achieved : numpy.ndarray
        Net muscle force F1 − F2 on the body [N]; it includes the set-level pneumatic
        spring p0·(g(l1) − g(l2)), so it differs from the demand even with ideal valves.
    z_measured, vel_measured : numpy.ndarray
        The controller's latest readings of z [m] and body velocity [m/s] (after noise,
        saturation and ADC quantisation).
    fs : float
        Sampling rate of the series [Hz] (the input rate).
    seat : Seat
        The seat simulated (muscle, passive parts, gains, valves, controller profile;
        also reachable as ``muscle``, ``passive``, ``gains``, ``valve``, ``profile``).
    internal_rate : float
        Internal integration rate used [Hz].
    requested_internal_rate : float
        Internal rate asked for [Hz].
    seed : int
        Seed of jitter and noise.
    engine : str
        ``"numba"`` or ``"numpy"``.
    source : dict
        Description of the platform motion.
    gain_table : dict
        Grid and interpolation error of the tabulated muscle gains.
    notes : list of str
        Warnings raised during the run.
    """

    time: np.ndarray
    platform_acc: np.ndarray
    platform_vel: np.ndarray
    body_acc: np.ndarray
    body_vel: np.ndarray
    z: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    force_demand: np.ndarray
    force_achieved: np.ndarray
    z_measured: np.ndarray
    vel_measured: np.ndarray
    fs: float
    seat: Seat
    internal_rate: float
    requested_internal_rate: float
    seed: int
    engine: str
    source: dict
    gain_table: dict
    notes: list = field(default_factory=list)

    kind = "simulation"

    # -- the seat's parts, by the names used before the Seat existed --------------------
    @property
    def muscle(self) -> Muscle:
        """The seat's muscle model."""
        return self.seat.muscle

    @property
    def passive(self) -> PassiveParams:
        """The seat's passive parts."""
        return self.seat.passive

    @property
    def gains(self) -> ControlGains:
        """The seat's control gains."""
        return self.seat.gains

    @property
    def valve(self) -> ValveParams:
        """The seat's valves."""
        return self.seat.valve

    @property
    def profile(self) -> ControllerProfile:
        """The seat's controller profile."""
        return self.seat.controller

    @property
    def lengths(self) -> tuple[np.ndarray, np.ndarray]:
        """Muscle lengths (l1, l2) [m] over the record, as mounted on the seat
        (lm0·(1 − ε0) ∓ z, :meth:`pamident.seat.seat.Seat.lengths`)."""
        return self.seat.lengths(self.z)

    @functools.cached_property
    def air_power(self) -> np.ndarray:
        """Flow power of the air charged into both muscles [W], Σ max(ṁ_i, 0)·R·T
        (:func:`pamident.seat.airpower.air_power`, volume by virtual work on the force law),
        computed on first use.

        Zero for profiles without control (``passive``, ``vented``: the muscles are held,
        docs/model/controllers.md); NaN, with a note, when the air-power model rejects the histories.
        """
        if not self.profile.uses_air:
            return np.zeros(self.time.size)
        try:
            (power,) = air_power_rows(self.time, self.p1, self.p2, self.z, self.muscle,
                                      self.seat.mounting)
        except PamidentError as exc:
            self.notes.append(f"air power not computed: {exc}")
            return np.full(self.time.size, np.nan)
        return np.ascontiguousarray(power)

    @property
    def air_exergy(self) -> np.ndarray:
        """Isothermal exergy of the charged air [W]: :attr:`air_power` × ln(p_s/p0), the
        supply at the valves' maximum, p_s = p0 + ``valve.p_max_gauge``
        (:func:`pamident.seat.airpower.exergy_factor`)."""
        from pamident.seat.airpower import exergy_factor

        p0 = self.muscle.geometry.p0
        return self.air_power * exergy_factor(p0 + self.valve.p_max_gauge, p0)

    @property
    def duration(self) -> float:
        """Length of the record [s]."""
        return float(self.time[-1])

    @property
    def contact(self) -> np.ndarray:
        """Samples with the body on an end-stop bumper (|z| > zb)."""
        return np.abs(self.z) > self.passive.zb

    def summary(self) -> dict[str, Any]:
        """Key figures: weighted rms of platform and body, SEAT, stroke, bumper contacts, air.

        Computed once and kept (a result read back from its JSON keeps the stored one).

        Returns
        -------
        dict
            ``platform_aw_mps2``, ``body_aw_mps2`` (ISO 2631-1 Wd-weighted rms; plain rms
            with ``weighting`` "none" if :mod:`pamident.signals.comfort` is unavailable),
            ``platform_rms_mps2``, ``body_rms_mps2`` (unweighted), ``seat``,
            ``max_abs_z_mm``, ``endstop_contacts`` (entries into |z| > zb),
            ``time_in_contact_s``, ``peak_air_power_W`` (flow power Σ max(ṁ, 0)·R·T, peak
            of the trailing moving average over ``air_power_window_s``),
            ``peak_air_exergy_W`` (the same for the isothermal exergy, × ln(p_s/p0)),
            ``air_power_window_s``, ``mean_air_power_W``, ``max_pressure_bar``, plus
            controller, duration and rates (docs/model/analysis.md#air-power).
        """
        if getattr(self, "_summary", None) is None:
            self._summary = self._compute_summary()
        return dict(self._summary)

    def _compute_summary(self) -> dict[str, Any]:
        # the figures of a batch of runs (pamident.seat.metrics) for this one run; the air
        # power computed on the way is kept for to_frame()
        if "air_power" in self.__dict__:
            given = self.__dict__["air_power"].reshape(1, -1)
        else:
            given = None
        (summary,), (air,), (notes,) = run_summaries(
            self.time, self.fs, self.platform_acc, self.body_acc, self.z, self.p1, self.p2,
            [self.seat], self.internal_rate, air_power=given)
        self.__dict__.setdefault("air_power", air)
        self.notes.extend(n for n in notes if n not in self.notes)
        return summary

    def parameters(self) -> dict[str, Any]:
        """Everything that produced the result, JSON-ready (SI; muscle in fit-JSON units)."""
        return {
            **self.seat.to_dict(),
            "internal_rate_Hz": self.internal_rate,
            "requested_internal_rate_Hz": self.requested_internal_rate,
            "fs_Hz": self.fs,
            "seed": self.seed,
            "engine": self.engine,
            "platform": self.source,
            "gain_table": self.gain_table,
        }

    @property
    def provenance(self) -> Provenance:
        """The seat, the settings and the platform motion that produced the run."""
        inputs = self.source.get("path")
        files: tuple[InputFile, ...] = ()
        if inputs and self.source.get("sha256"):
            files = (InputFile(str(inputs), str(self.source["sha256"])),)
        return Provenance(files, self.parameters(), self.seed)

    def _payload(self) -> dict[str, Any]:
        return {"summary": self.summary(), "parameters": self.parameters(),
                "notes": list(self.notes)}

    @classmethod
    def _from_payload(cls, payload, provenance):
        """A summary-only result: the seat, the settings and the figures, no samples.

        The JSON of a simulation holds its summary and parameters, not its time series;
        read back it answers ``summary()``, ``report()``, ``seat`` and ``parameters()``,
        while ``plot()`` and ``to_frame()`` say that the samples are not there.
        """
        params = dict(payload["parameters"])
        empty = np.zeros(0)
        result = cls(
            time=empty, platform_acc=empty, platform_vel=empty, body_acc=empty,
            body_vel=empty, z=empty, p1=empty, p2=empty, u1=empty, u2=empty,
            force_demand=empty, force_achieved=empty, z_measured=empty, vel_measured=empty,
            fs=float(params["fs_Hz"]), seat=Seat.from_dict(params),
            internal_rate=float(params["internal_rate_Hz"]),
            requested_internal_rate=float(params["requested_internal_rate_Hz"]),
            seed=int(params["seed"]), engine=str(params["engine"]),
            source=dict(params.get("platform", {})), gain_table=dict(params["gain_table"]),
            notes=list(payload.get("notes", [])))
        result._summary = dict(payload["summary"])
        return result

    @property
    def has_series(self) -> bool:
        """Whether the time series are here (False for a result read from its JSON)."""
        return self.time.size > 0

    def _require_series(self, what: str) -> None:
        if not self.has_series:
            raise DataError(f"this simulation was read from its JSON summary and holds no "
                            f"time series, so it has no {what}; simulate again with "
                            "pamident.simulate(platform, result.seat, seed=result.seed)")

    def report(self) -> str:
        """The run in a few lines: controller, platform, comfort, travel, air."""
        return _report_lines(self.summary(), self.profile, self.source, self.fs,
                             self.internal_rate, self.engine, self.notes)

    def to_frame(self, measured: bool = False):
        """The §5.1 time series as a DataFrame (engineering units in the column names).

        Parameters
        ----------
        measured : bool
            Also add the controller's readings ``z_measured_mm`` and ``vel_measured_mps``.
        """
        import pandas as pd

        self._require_series("time-series frame")
        cols = {
            "time_s": self.time,
            "platform_acc_mps2": self.platform_acc,
            "platform_vel_mps": self.platform_vel,
            "body_acc_mps2": self.body_acc,
            "body_vel_mps": self.body_vel,
            "displacement_mm": self.z * 1e3,
            "p1_bar": self.p1 / BAR,
            "p2_bar": self.p2 / BAR,
            "u1_V": self.u1,
            "u2_V": self.u2,
            "force_demand_N": self.force_demand,
            "force_achieved_N": self.force_achieved,
            "air_power_W": self.air_power,
        }
        if measured:
            cols["z_measured_mm"] = self.z_measured * 1e3
            cols["vel_measured_mps"] = self.vel_measured
        frame = pd.DataFrame(cols)
        frame.attrs["fs"] = self.fs
        return frame

    def header(self) -> dict[str, str]:
        """Metadata lines of the CSV header: source and all parameters (compact JSON)."""
        from pamident import __version__

        meta = {"source": f"pamident {__version__} simulate (synthetic)",
                "platform": json.dumps(_plain(self.source), separators=(",", ":"))}
        for key, value in self.parameters().items():
            if key != "platform":
                meta[key] = json.dumps(_plain(value), separators=(",", ":"))
        return meta

    def to_csv(self, path) -> Path:
        """Write the time series with a metadata header (atomically).

        Parameters
        ----------
        path : path-like
            Destination CSV.
        """
        from pamident.io.timeseries import write_timeseries

        return write_timeseries(path, self.to_frame(), self.header())

    def plot(self, ax=None, *, t_range=None, **style):
        """Figure: accelerations, displacement, pressures and voltages against time
        (:func:`pamident.plotting.timeplot.simulation_plot`).

        Parameters
        ----------
        ax : sequence of 4 matplotlib.axes.Axes, optional
            Axes for the four panels (a new figure otherwise).
        t_range : tuple of float, optional
            (start, end) [s] to show (default: all).
        **style
            Passed to the plot function (``lw`` ...).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.timeplot import simulation_plot

        return simulation_plot(self, ax=ax, t_range=t_range, **style)


def _report_lines(s: dict, profile: ControllerProfile, source: dict, fs: float,
                  internal_rate: float, engine: str, notes) -> str:
    unit = "aw" if s["weighting"] == "Wd" else "rms"
    lines = [
        f"simulation: {profile}",
        f"  platform: {_describe_source(source)}, {s['duration_s']:.1f} s at {fs:g} Hz "
        f"(internal {internal_rate:g} Hz, {engine})",
        f"  platform {unit} {s['platform_aw_mps2']:.3f} m/s², body {unit} "
        f"{s['body_aw_mps2']:.3f} m/s², SEAT {s['seat']:.3f}",
        f"  max |z| {s['max_abs_z_mm']:.1f} mm, end-stop contacts {s['endstop_contacts']} "
        f"({s['time_in_contact_s']:.2f} s)",
        f"  peak air power ({s.get('air_power_window_s', AIR_POWER_WINDOW):g} s mean) "
        f"{_fmt(s['peak_air_power_W'], 'W')} flow, "
        f"{_fmt(s.get('peak_air_exergy_W', float('nan')), 'W')} exergy; "
        f"max pressure {s['max_pressure_bar']:.2f} bar",
    ]
    lines += [f"  note: {n}" for n in notes]
    return "\n".join(lines)


def _fmt(value: float, unit: str) -> str:
    return f"{value:.1f} {unit}" if math.isfinite(value) else "n/a"


def _describe_source(source: dict) -> str:
    name = source.get("name") or source.get("kind", "platform")
    extra = [f"{k} {source[k]}" for k in ("seed", "scale") if k in source]
    return f"{name}" + (f" ({', '.join(extra)})" if extra else "")


def _plain(obj):
    """JSON-ready copy (tuples → lists, numpy scalars → floats)."""
    from pamident.io.outputs import to_json_text

    return json.loads(to_json_text(obj))

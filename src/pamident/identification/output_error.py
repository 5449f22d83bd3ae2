"""Output-error refinement: the seat simulated on segments of a shaker test and fitted to it.

The identified seat must reproduce the recording when it is *simulated* from the measured
platform acceleration alone — the simulation error of ``idnlgrey``/``nlgreyest`` [1]_,
not the one-step force balance of :mod:`pamident.identification.equation_error`. The
simulator is the project's own compiled kernel (:func:`pamident.seat.kernel.run_kernel`),
so the model fitted is the model simulated everywhere else.

The record is cut into segments (``segment_s``, 10 s by default). Each is simulated from
``washout_s`` before its start, from rest, so that the state the simulation starts from
has been forgotten by the time the residual counts (a damped seat forgets it within a few
of its time constants; :attr:`SegmentSimulator.washout_check` measures what is left).
That keeps a small error of the parameters from accumulating into a drifted phase over the
whole record — the point of multiple shooting — without free initial states. Outputs and
measurements are compared in the same band: the simulated outputs are computed at
``upsample`` × the recording rate, decimated through an anti-alias filter, and both are
low-passed (zero phase, at ``prefilter`` × fs) before they are compared, so that contact
transients the recording's own anti-alias filter smoothed do not count as model error.
Sensor offsets of each channel are projected out.

The Jacobian is taken by forward differences, one simulation per varied parameter
(:meth:`SegmentSimulator.residuals` evaluates all perturbed parameter sets in one call:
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

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from pamident.errors import DataError, RunError, UsageError
from pamident.params import ParamSpec

__all__ = ["DynamicParam", "dynamic_params", "seat_with", "quiet_controller", "Record", "Segment",
           "SegmentSimulator", "OutputErrorFit", "jacobian", "refine", "robust_scale",
           "loss_weights", "CHANNELS"]

#: Recorded channels the simulation is compared with: record attribute → kernel output
#: column (:data:`pamident.seat.kernel.OUTPUTS`).
CHANNELS = {"body_acc": "acc", "z": "z", "p1": "p1", "p2": "p2"}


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
    steps = {"kc": 2e-3, "zb": 1e-3, "kb": 3e-3, "kb3": 1e-2, "cb": 1e-2, "fd0": 3e-3,
             "v0": 3e-2, "c": 1e-2}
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

    return seat.with_(controller=get_profile(seat.controller, input_noise=0.0, jitter=0.0))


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
# The recording and its segments
# --------------------------------------------------------------------------------------
@dataclass
class Record:
    """A shaker test ready for simulation, SI (``docs/formats.md#shaker-tests``).

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    platform_acc, platform_vel : ndarray
        Platform acceleration [m/s²] and velocity [m/s] (integrated when not recorded).
    body_acc : ndarray
        Body acceleration [m/s²].
    z : ndarray
        Suspension displacement [m].
    p1, p2 : ndarray or None
        Muscle gauge pressures [Pa], when recorded.
    u1, u2 : ndarray or None
        Valve voltages [V], when recorded.
    source : str
        Where the record came from.
    """

    fs: float
    platform_acc: np.ndarray
    platform_vel: np.ndarray
    body_acc: np.ndarray
    z: np.ndarray
    p1: np.ndarray | None = None
    p2: np.ndarray | None = None
    u1: np.ndarray | None = None
    u2: np.ndarray | None = None
    source: str = ""

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.body_acc.size)

    @property
    def duration(self) -> float:
        """Length [s]."""
        return (self.n - 1) / self.fs

    @property
    def time(self) -> np.ndarray:
        """Time from 0 [s]."""
        return np.arange(self.n) / self.fs

    def has(self, name: str) -> bool:
        """Whether channel ``name`` was recorded.

        Parameters
        ----------
        name : str
            ``p1``, ``u1`` ...
        """
        return getattr(self, name) is not None


@dataclass(frozen=True)
class Segment:
    """A stretch of the record whose simulation error counts.

    Parameters
    ----------
    start, stop : int
        Record samples counted, ``[start, stop)``.
    sim_start, sim_stop : int
        Record samples simulated (the washout before, a tail after for the filters).
    """

    start: int
    stop: int
    sim_start: int
    sim_stop: int


def _segments(n: int, fs: float, segment_s: float, washout_s: float, tail_s: float,
              settle_s: float | None = None):
    """Segments of the record: after a washout from rest, or (``settle_s`` given) started
    at a measured state, the first ``settle_s`` of each not counted (filter transients)."""
    length = max(int(round(segment_s * fs)), 1)
    tail = int(round(tail_s * fs))
    w = int(round((washout_s if settle_s is None else settle_s) * fs))
    if n - w < max(length // 2, int(2 * fs)):
        raise DataError(f"the record ({n / fs:.3g} s) is too short for a {w / fs:g} s "
                        "washout and a segment of data; record longer or lower washout_s")
    if settle_s is None:
        count = max(1, int(round((n - w) / length)))
        edges = np.linspace(w, n, count + 1).round().astype(int)
        return [Segment(int(a), int(b), max(0, int(a) - w), min(n, int(b) + tail))
                for a, b in zip(edges[:-1], edges[1:])]
    count = max(1, int(round(n / length)))
    edges = np.linspace(0, n, count + 1).round().astype(int)
    return [Segment(int(a) + w, int(b), int(a), min(n, int(b) + tail))
            for a, b in zip(edges[:-1], edges[1:]) if int(b) - int(a) > 2 * w]


def _fir_taps(fc: float, fs: float) -> int:
    """Odd length of a Kaiser low-pass with 60 dB stop band and a transition as wide as fc."""
    from scipy.signal import kaiserord

    n, _ = kaiserord(60.0, min(fc, 0.45 * fs) / (0.5 * fs))
    return int(n) | 1


def _half_length(fc: float, fs: float) -> int:
    return _fir_taps(fc, fs) // 2


def _lowpass_fir(fc: float, fs: float) -> np.ndarray:
    """Linear-phase low-pass with cut-off ``fc`` [Hz] at rate ``fs`` [Hz] (the same
    continuous-time response at any rate: the transition is set in hertz)."""
    from scipy.signal import firwin, kaiser_beta

    return firwin(_fir_taps(fc, fs), fc, window=("kaiser", kaiser_beta(60.0)), fs=fs)


# --------------------------------------------------------------------------------------
# The simulator of the segments
# --------------------------------------------------------------------------------------
class SegmentSimulator:
    """Simulate a seat on the segments of a record and compare with the measurement.

    Parameters
    ----------
    record : Record
        The measurement.
    seat : Seat
        The prior seat (model structure, controller, everything not identified).
    channels : sequence of str
        Compared channels (keys of :data:`CHANNELS` the record has).
    scales : mapping
        Residual scale per channel [its SI unit]: residuals are divided by it.
    segment_s : float
        Length of a segment [s].
    washout_s : float
        Simulated time before each segment whose error does not count [s].
    internal_rate : float
        Internal integration rate [Hz] (rounded up to a multiple of the simulated input rate).
    upsample : int
        The simulation's input and output rate, as a multiple of the recording rate.
    prefilter : float
        Cut-off of the common zero-phase low-pass, as a fraction of the recording rate.
    offsets : bool
        Project out a constant offset of each channel (sensor offsets).
    segments : sequence of Segment, optional
        Segments to use (default: cut the record by ``segment_s``).
    initial_state : tuple of ndarray, optional
        Estimated displacement [m] and velocity [m/s] at every record sample: each segment
        then starts at the state of its first sample (a shaped lead-in of ``lead_s`` brings
        the simulation there from rest) instead of after a washout.
    lead_s : float
        Length of the shaped lead-in [s].
    settle_s : float, optional
        Start of each segment not counted when it starts at a measured state [s] (default:
        two periods of the prefilter's cut-off).
    """

    def __init__(self, record: Record, seat, *, channels: Sequence[str], scales: Mapping[str, float],
                 segment_s: float = 10.0, washout_s: float = 2.0, internal_rate: float = 2000.0,
                 upsample: int = 2, prefilter: float = 0.3, offsets: bool = True,
                 segments: Sequence[Segment] | None = None, initial_state=None,
                 lead_s: float = 0.1, settle_s: float | None = None):
        from scipy.signal import resample_poly

        self.record = record
        self.channels = [c for c in channels if record.has(c)]
        if not self.channels:
            raise UsageError("no channel to compare the simulation with")
        self.scales = {c: float(scales[c]) for c in self.channels}
        self.upsample = max(1, int(upsample))
        self.fs_sim = record.fs * self.upsample
        self.r = max(1, int(math.ceil(internal_rate / self.fs_sim - 1e-9)))
        self.rate_int = self.r * self.fs_sim
        self.offsets = bool(offsets)
        self.prefilter = float(prefilter)
        self.segment_s, self.washout_s = float(segment_s), float(washout_s)
        tail_s = _half_length(self.prefilter * record.fs, record.fs) / record.fs + 0.02
        self.initial_state = None
        if initial_state is not None:
            self.initial_state = tuple(np.asarray(a, dtype=float) for a in initial_state)
            settle_s = tail_s if settle_s is None else settle_s
        else:
            settle_s = None
        self.settle_s = settle_s
        self.lead_s = float(lead_s)
        self.segments = list(segments) if segments is not None else _segments(
            record.n, record.fs, segment_s, washout_s, tail_s, settle_s)
        fc = self.prefilter * record.fs
        self._h_rec = _lowpass_fir(fc, record.fs)
        self._h_sim = _lowpass_fir(fc, self.fs_sim)
        self._filt = lambda x: np.convolve(x, self._h_rec, mode="same")
        self._down = ((lambda x: resample_poly(x, 1, self.upsample, window=("kaiser", 8.0)))
                      if self.upsample > 1 else (lambda x: x))
        acc = record.platform_acc
        vel = record.platform_vel
        if self.upsample > 1:
            acc = resample_poly(acc, self.upsample, 1, window=("kaiser", 8.0), padtype="line")
            vel = resample_poly(vel, self.upsample, 1, window=("kaiser", 8.0), padtype="line")
        self._acc, self._vel = np.ascontiguousarray(acc), np.ascontiguousarray(vel)
        self.measured = {c: self._filt(getattr(record, c)) for c in self.channels}
        self.zmax = float(np.max(np.abs(record.z)))
        self._tables: dict = {}
        self._schedules: dict = {}
        self.evaluations = 0

    def lowpass(self, x) -> np.ndarray:
        """The common zero-phase low-pass of measured and simulated outputs.

        Parameters
        ----------
        x : array_like
            A channel at the recording rate.
        """
        return self._filt(np.asarray(x, dtype=float))

    # -- pieces of one run ------------------------------------------------------------
    def _table(self, seat):
        from pamident.seat.plant import gain_table

        key = (seat.muscle.model.name, tuple(sorted(seat.muscle.params.items())),
               seat.muscle.geometry)
        if key not in self._tables:
            z, g1, g2, _ = gain_table(seat.muscle, max(self.zmax, seat.passive.zb) + 0.01)
            self._tables = {key: (z[0], (z.size - 1) / (z[-1] - z[0]), g1, g2)}
        return self._tables[key]

    def _schedule(self, seat, n_steps: int):
        # plant._schedule is the simulator's own controller timing; with no jitter and no
        # noise it draws nothing from the generator
        from pamident.seat.plant import _schedule

        prof = seat.controller
        key = (prof.mode, prof.rate, prof.latency, round(seat.valve.dead_time * self.rate_int),
               n_steps)
        if key not in self._schedules:
            if len(self._schedules) > 64:
                self._schedules.clear()
            self._schedules[key] = _schedule(prof, n_steps, self.rate_int, seat.valve,
                                             np.random.default_rng(0))
        return self._schedules[key]

    def _lead_in(self, seat, a: int):
        """Platform acceleration and velocity that bring the seat from rest to the
        estimated state at record sample ``a`` in ``lead_s``: a quintic z*(t) with zero
        state and acceleration at the start, the state and the measured relative
        acceleration at the end, and a_p = F(z*, ż*)/m1 − z̈* (the inverse of the model)."""
        from pamident.identification.equation_error import muscle_force
        from pamident.seat.passive import passive_force
        from pamident.seat.plant import initial_command
        from pamident.seat.valves import valve_target

        u = self.upsample
        z0, v0 = float(self.initial_state[0][a]), float(self.initial_state[1][a])
        hold = float(valve_target(initial_command(seat.controller, seat.valve,
                                                  seat.muscle.geometry.p0), seat.valve))
        m1 = seat.passive.m1

        def force(z, v):
            return passive_force(z, v, seat.passive) + muscle_force(seat, z, hold, hold)

        T = self.lead_s
        L = max(int(round(T * self.fs_sim)), 4)
        T = L / self.fs_sim
        a0 = float(force(z0, v0)) / m1 - float(self._acc[a * u])
        M = np.array([[T**3, T**4, T**5], [3 * T**2, 4 * T**3, 5 * T**4],
                      [6 * T, 12 * T**2, 20 * T**3]])
        c3, c4, c5 = np.linalg.solve(M, [z0, v0, a0])
        t = np.arange(L) / self.fs_sim
        zt = c3 * t**3 + c4 * t**4 + c5 * t**5
        vt = 3 * c3 * t**2 + 4 * c4 * t**3 + 5 * c5 * t**4
        at = 6 * c3 * t + 12 * c4 * t**2 + 20 * c5 * t**3
        acc = force(zt, vt) / m1 - at
        # platform velocity continuous at the junction (the controller reads body velocity)
        vel = float(self._vel[a * u]) - (np.cumsum(acc[::-1])[::-1]) / self.fs_sim
        return acc, vel

    def _run(self, seat, a: int, b: int, lead: bool = False) -> np.ndarray:
        """Kernel outputs for record samples [a, b) at the simulation rate (from the
        estimated state at ``a`` when ``lead``, else from rest)."""
        from pamident.seat.kernel import kernel_params, numba_available, run_kernel
        from pamident.seat.plant import initial_command
        from pamident.seat.valves import valve_target

        u = self.upsample
        acc = self._acc[a * u:(b - 1) * u + 1]
        vel = self._vel[a * u:(b - 1) * u + 1]
        skip = 0
        if lead:
            lacc, lvel = self._lead_in(seat, a)
            acc, vel, skip = np.concatenate([lacc, acc]), np.concatenate([lvel, vel]), lacc.size
        n_steps = (acc.size - 1) * self.r
        lo, inv, g1, g2 = self._table(seat)
        samp, appl, applv, nz, nv = self._schedule(seat, n_steps)
        u_init = initial_command(seat.controller, seat.valve, seat.muscle.geometry.p0)
        ph = kernel_params(seat, 1.0 / self.rate_int, lo, inv,
                           float(valve_target(u_init, seat.valve)), u_init)
        out, _ = run_kernel("numba" if numba_available() else "numpy",
                            np.ascontiguousarray(acc), np.ascontiguousarray(vel), self.r,
                            g1, g2, ph, samp, appl, applv, nz, nv)
        self.evaluations += 1
        return out[skip:]

    def outputs(self, seat, segments: Sequence[Segment] | None = None) -> dict[str, list]:
        """Simulated, decimated and prefiltered channels on each segment's counted part.

        Parameters
        ----------
        seat : Seat
            The seat to simulate.
        segments : sequence of Segment, optional
            Default: all segments.
        """
        from pamident.seat.kernel import OUTPUTS

        cols = {c: OUTPUTS.index(CHANNELS[c]) for c in self.channels}
        out: dict[str, list] = {c: [] for c in self.channels}
        lead = self.initial_state is not None
        for seg in (self.segments if segments is None else segments):
            sim = self._run(seat, seg.sim_start, seg.sim_stop, lead)
            i0, i1 = seg.start - seg.sim_start, seg.stop - seg.sim_start
            for c, j in cols.items():
                # the prefilter at the simulation rate is the anti-alias filter too: its
                # cut-off lies far below the recording's Nyquist frequency
                y = np.convolve(sim[:, j], self._h_sim, mode="same")[::self.upsample]
                out[c].append(y[i0:i1])
        if not all(np.all(np.isfinite(np.concatenate(v))) for v in out.values()):
            raise RunError("the simulation diverged (non-finite state) at these parameters")
        return out

    def residual_parts(self, seat, segments: Sequence[Segment] | None = None):
        """Scaled residuals (simulated − measured) per channel and segment.

        Parameters
        ----------
        seat : Seat
            The seat to simulate.
        segments : sequence of Segment, optional
            Default: all segments.
        """
        segs = self.segments if segments is None else list(segments)
        sim = self.outputs(seat, segs)
        parts = {}
        for c in self.channels:
            r = [(s - self.measured[c][g.start:g.stop]) / self.scales[c]
                 for s, g in zip(sim[c], segs)]
            if self.offsets:
                mean = float(np.mean(np.concatenate(r)))
                r = [x - mean for x in r]
            parts[c] = r
        return parts

    def residual(self, seat, segments: Sequence[Segment] | None = None) -> np.ndarray:
        """The stacked residual vector, channel by channel, segment by segment.

        Parameters
        ----------
        seat : Seat
            The seat to simulate.
        segments : sequence of Segment, optional
            Default: all segments.
        """
        parts = self.residual_parts(seat, segments)
        return np.concatenate([np.concatenate(parts[c]) for c in self.channels])

    def residuals(self, seats: Sequence, segments: Sequence[Segment] | None = None):
        """Residual vectors of several seats (the finite-difference columns of a Jacobian).

        One simulation per seat and segment today; a batched kernel (K parameter sets in
        one compiled call) would run them together.

        Parameters
        ----------
        seats : sequence of Seat
            The seats.
        segments : sequence of Segment, optional
            Default: all segments.
        """
        return [self.residual(s, segments) for s in seats]

    def blocks(self, segments: Sequence[Segment] | None = None) -> list[np.ndarray]:
        """Residual indices per segment, one row per channel, in time order (for the
        autocorrelation-consistent covariance).

        Parameters
        ----------
        segments : sequence of Segment, optional
            Default: all segments.
        """
        segs = self.segments if segments is None else list(segments)
        lengths = [g.stop - g.start for g in segs]
        per_channel = sum(lengths)
        out, offset = [], 0
        for length in lengths:
            rows = [c * per_channel + offset + np.arange(length) for c in range(len(self.channels))]
            out.append(np.vstack(rows))
            offset += length
        return out

    def free_run(self, seat, input_noise: float = 0.0, seed: int = 0) -> dict[str, np.ndarray]:
        """The seat simulated over the whole record from rest at its first sample, decimated
        (not prefiltered): what a user compares with the recording.

        Parameters
        ----------
        seat : Seat
            The seat.
        input_noise : float
            White noise [m/s²] added to the platform acceleration first (what the sensor
            noise of the input alone does to the simulation).
        seed : int
            Seed of that noise.
        """
        from pamident.seat.kernel import OUTPUTS

        saved = self._acc, self._vel
        if input_noise > 0:
            from scipy.signal import resample_poly

            rng = np.random.default_rng(seed)
            extra = rng.normal(0.0, input_noise, self.record.n)
            if self.upsample > 1:
                extra = resample_poly(extra, self.upsample, 1, window=("kaiser", 8.0))
            self._acc = np.ascontiguousarray(self._acc + extra[:self._acc.size])
        try:
            sim = self._run(seat, 0, self.record.n)
        finally:
            self._acc, self._vel = saved
        names = {"body_acc": "acc", "z": "z", "p1": "p1", "p2": "p2", "u1": "u1", "u2": "u2"}
        return {k: self._down(sim[:, OUTPUTS.index(v)])[:self.record.n] for k, v in names.items()}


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
        :attr:`DynamicParam.step`).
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
        :attr:`DynamicParam.step`).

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
        v = dict(start)
        r = residual(v)
        return OutputErrorFit(v, [], r, np.zeros((r.size, 0)), cost(r, loss, f_scale),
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

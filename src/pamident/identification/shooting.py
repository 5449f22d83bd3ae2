"""Multiple shooting on a shaker test: the record cut into segments, the seat simulated on each.

:class:`Record` holds a shaker test in SI; :class:`Segment` is a stretch of it whose
simulation error counts; :class:`SegmentSimulator` runs the project's compiled kernel
(:func:`pamident.seat.kernel.run_kernel`) on every segment (multiple shooting [1]_) — each started after a washout
from rest, or at the state the equation-error stage estimated (a shaped lead-in brings the
simulation there) — and compares the decimated, prefiltered outputs with the measurement
alike filtered [2]_. It is the simulator of the output-error refinement
(:mod:`pamident.identification.output_error`), of the validation and of the uncertainty
checks (``docs/identification.md#dynamic-identification``).

References
----------
.. [1] H. G. Bock, K. J. Plitt, "A multiple shooting algorithm for direct solution of
   optimal control problems", IFAC Proc. 17(2), 1603–1608, 1984.
.. [2] L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall, 1999
   (prefiltering, ch. 14).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from pamident.errors import DataError, RunError, UsageError

__all__ = ["Record", "Segment", "SegmentSimulator", "CHANNELS"]

#: Recorded channels the simulation is compared with: record attribute → kernel output
#: column (:data:`pamident.seat.kernel.OUTPUTS`).
CHANNELS = {"body_acc": "acc", "z": "z", "p1": "p1", "p2": "p2"}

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
                for a, b in itertools.pairwise(edges)]
    count = max(1, int(round(n / length)))
    edges = np.linspace(0, n, count + 1).round().astype(int)
    return [Segment(int(a) + w, int(b), int(a), min(n, int(b) + tail))
            for a, b in itertools.pairwise(edges) if int(b) - int(a) > 2 * w]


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
        self._state_shift = (0.0, 0.0)
        self._basis: dict | None = None

    def variant(self, *, record: Record | None = None, internal_rate: float | None = None,
                initial_state=None) -> SegmentSimulator:
        """The same simulator (segments, scales, filters, start states) on another record
        of the same length or at another internal rate: the checks of the uncertainty.

        Parameters
        ----------
        record : Record, optional
            Another record of the same test (the input with extra noise ...).
        internal_rate : float, optional
            Another internal integration rate [Hz].
        initial_state : tuple of ndarray, optional
            Other estimated start states [m, m/s] (the start-state responses of
            :meth:`fit_initial_states` are kept).
        """
        rec = self.record if record is None else record
        out = SegmentSimulator(rec, None, channels=self.channels, scales=self.scales,
                               segment_s=self.segment_s, washout_s=self.washout_s,
                               internal_rate=internal_rate or self.rate_int,
                               upsample=self.upsample, prefilter=self.prefilter,
                               offsets=self.offsets, segments=self.segments,
                               initial_state=(self.initial_state if initial_state is None
                                              else initial_state), lead_s=self.lead_s,
                               settle_s=self.settle_s)
        out._basis = self._basis
        return out

    def fit_initial_states(self, seat, steps: tuple[float, float] | None = None) -> None:
        """Project the errors of the estimated segment start states out of the residuals.

        The state each segment starts at comes from a smoother of noisy measurements; with a
        lightly damped seat its error rings through the whole segment and, left in the
        residual, biases the friction and bumper estimates. Here the response of every
        segment's outputs to a shift of its start displacement and velocity is taken by
        two simulations (all segments at once, at ``seat``), and from then on each
        segment's residual is made orthogonal to those two directions: the start state is
        fitted, linearised, as ``idnlgrey``'s estimated initial states are, without adding
        parameters to the fit. Without estimated start states (washout) nothing is done.

        Parameters
        ----------
        seat : Seat
            The seat at which the responses are taken (the start of the refinement).
        steps : tuple of float, optional
            Shifts of displacement [m] and velocity [m/s] (default 1 % of the standard
            deviation of the estimated state).
        """
        if self.initial_state is None:
            return
        if steps is None:
            steps = (max(1e-2 * float(np.std(self.initial_state[0])), 1e-9),
                     max(1e-2 * float(np.std(self.initial_state[1])), 1e-9))
        self._basis = None
        base = self.outputs(seat)
        cols = []
        for i, h in enumerate(steps):
            shift = [0.0, 0.0]
            shift[i] = float(h)
            self._state_shift = (shift[0], shift[1])
            try:
                moved = self.outputs(seat)
            finally:
                self._state_shift = (0.0, 0.0)
            cols.append({c: [(m - b) / h for m, b in zip(moved[c], base[c])]
                         for c in self.channels})
        self._basis = {g: {c: np.column_stack([cols[0][c][j], cols[1][c][j]])
                           for c in self.channels}
                       for j, g in enumerate(self.segments)}

    def _project_states(self, parts: dict, segs) -> None:
        """Each segment's scaled residuals less their fit on the start-state responses."""
        assert self._basis is not None
        for j, g in enumerate(segs):
            basis = self._basis.get(g)
            if basis is None:
                continue
            S = np.vstack([basis[c] / self.scales[c] for c in self.channels])
            r = np.concatenate([parts[c][j] for c in self.channels])
            coef, *_ = np.linalg.lstsq(S, r, rcond=1e-10)
            fitted = S @ coef
            start = 0
            for c in self.channels:
                n = parts[c][j].size
                parts[c][j] = parts[c][j] - fitted[start:start + n]
                start += n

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
               seat.muscle.geometry, seat.mounting)
        if key not in self._tables:
            z, g1, g2, _ = gain_table(seat.muscle, max(self.zmax, seat.passive.zb) + 0.01,
                                      mounting=seat.mounting)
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
        assert self.initial_state is not None   # set when the record is prepared
        z0 = float(self.initial_state[0][a]) + self._state_shift[0]
        v0 = float(self.initial_state[1][a]) + self._state_shift[1]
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
        """Scaled residuals (simulated − measured) per channel and segment (sensor offsets
        and, after :meth:`fit_initial_states`, the start-state errors projected out).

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
        if self._basis is not None:
            self._project_states(parts, segs)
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

"""Many seats simulated together: one platform motion, one kernel call per schedule.

:func:`simulate_batch` runs K seats on one platform motion — the gain pairs of a sweep,
the load masses of a study, the Monte Carlo draws of a fitted seat — with the batched
kernel (:mod:`pamident.seat.kernel`): the seats that share a controller schedule
(:func:`schedule_key`) are stepped together in one compiled call, several calls when
they do not, and their key figures are computed together (:mod:`pamident.seat.metrics`).
Every seat's run is the one :func:`pamident.seat.plant.simulate` gives it with the same
seed, to the last digit, whatever else is in the batch (``docs/design.md``).

:func:`pamident.seat.plant.simulate` itself is one seat through :func:`prepare_run` and
:func:`run_group`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from pamident.errors import DataWarning, RunError, UsageError
from pamident.seat.kernel import kernel_params, numba_available, run_kernel_batch
from pamident.seat.metrics import AIR_POWER_WINDOW, run_summaries
from pamident.seat.motion import PlatformMotion, platform_motion
from pamident.seat.plant import (
    ENGINES,
    MAX_STEPS,
    SimulationResult,
    _schedule,
    elastic_table,
    gain_table,
    initial_command,
    result_of,
)
from pamident.seat.seat import Seat
from pamident.seat.valves import valve_target

__all__ = ["simulate_batch", "PreparedRun", "prepare_run", "schedule_key", "run_group",
           "run_notes", "BATCH_SIZE"]

#: Seats stepped together in one kernel call by default: enough for their steps to
#: overlap in the processor, few enough that the outputs (≈ 5 MB per seat and minute at
#: 1 kHz) stay small.
BATCH_SIZE = 16


@dataclass(frozen=True)
class PreparedRun:
    """A platform motion checked and resolved to the internal step (:func:`prepare_run`).

    Parameters
    ----------
    motion : PlatformMotion
        The platform motion.
    engine : str
        ``"numba"`` or ``"numpy"``.
    r : int
        Internal steps per input sample.
    rate_int : float
        Internal rate [Hz].
    n_steps : int
        Internal steps of the record.
    seed : int
        Seed of the controller's jitter and sensor noise.
    requested_internal_rate : float
        Internal rate asked for [Hz].
    notes : tuple of str
        Notes on the record itself (too short for the air-power window).
    """

    motion: PlatformMotion
    engine: str
    r: int
    rate_int: float
    n_steps: int
    seed: int
    requested_internal_rate: float
    notes: tuple = ()


def prepare_run(platform, internal_rate: float = 10_000.0, seed: int = 0,
                engine: str = "auto") -> PreparedRun:
    """Check the settings of a simulation and resolve the platform motion and the step.

    Parameters
    ----------
    platform : Excitation, PlatformMotion or pandas.DataFrame
        Platform motion (see :func:`pamident.seat.motion.platform_motion`).
    internal_rate : float
        Internal integration rate [Hz]; rounded up to a multiple of the input rate.
    seed : int
        Seed of the controller's timing jitter and sensor noise.
    engine : {"auto", "numba", "numpy"}
        Compiled kernel, or the same kernel interpreted.

    Raises
    ------
    UsageError
        A bad setting, or a record too long for memory.
    """
    motion = platform_motion(platform)
    if engine not in ENGINES:
        raise UsageError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        engine = "numba" if numba_available() else "numpy"
    if engine == "numba" and not numba_available():
        raise UsageError("engine 'numba' requested but numba is not installed; use engine='numpy'")
    if not (isinstance(internal_rate, (int, float)) and math.isfinite(internal_rate)
            and internal_rate > 0):
        raise UsageError(f"internal_rate must be a positive number, got {internal_rate!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"seed must be an integer ≥ 0, got {seed!r}")

    fs = motion.fs
    r = max(1, int(math.ceil(internal_rate / fs - 1e-9)))
    rate_int = r * fs
    n_in = motion.time.size
    n_steps = (n_in - 1) * r
    if n_steps > MAX_STEPS:
        # the controller schedule holds a few int64/float arrays per step (continuous mode:
        # one entry per internal step), so refuse before memory runs out, not after
        raise UsageError(
            f"{n_steps:.3g} internal steps ({motion.time[-1]:g} s at {rate_int:g} Hz) exceed "
            f"the limit of {MAX_STEPS:.0e}; shorten the record or lower internal_rate")
    notes: tuple[str, ...] = ()
    if motion.duration < AIR_POWER_WINDOW * (1 - 1e-9):
        notes = (f"the record ({motion.duration:.3g} s) is shorter than the "
                 f"{AIR_POWER_WINDOW:g} s air-power window: no peak air power",)
    return PreparedRun(motion, engine, r, rate_int, n_steps, int(seed), float(internal_rate),
                       notes)


def schedule_key(seat: Seat, rate_int: float) -> tuple:
    """What the controller schedule of ``seat`` depends on (seats with equal keys share it).

    The sample instants, the latency, the valve dead time in internal steps, the jitter
    and the sensor noise are drawn once per run from its seed; seats that agree on these
    run together in one kernel call (:func:`run_group`).

    Parameters
    ----------
    seat : Seat
        The seat.
    rate_int : float
        Internal rate [Hz].
    """
    p = seat.controller
    sampled = p.mode == "sampled"
    return (p.mode, p.rate if sampled else None, p.jitter if sampled else None,
            p.latency if sampled else None, p.input_noise if sampled else None,
            int(round(seat.valve.dead_time * rate_int)) if p.mode != "hold" else None)


def run_group(run: PreparedRun, seats) -> tuple[np.ndarray, np.ndarray, list]:
    """Simulate seats that share one controller schedule, in one kernel call.

    Parameters
    ----------
    run : PreparedRun
        The platform motion and the step (:func:`prepare_run`).
    seats : sequence of Seat
        Seats with one :func:`schedule_key`.

    Returns
    -------
    out : ndarray, shape (K, len(OUTPUTS), n_in)
        Kernel outputs of every seat.
    outside : ndarray of int, shape (K,)
        Internal steps each seat spent beyond its tabulated stroke.
    tables : list of dict
        The gain table description of each seat.

    Raises
    ------
    UsageError
        Seats with different schedules.
    RunError
        A run diverged.
    """
    seats = list(seats)
    keys = {schedule_key(seat, run.rate_int) for seat in seats}
    if len(keys) != 1:
        raise UsageError("the seats of one kernel call must share the controller schedule "
                         "(mode, rate, jitter, latency, input noise, valve dead time)")
    first = seats[0]
    rng = np.random.default_rng(run.seed)
    samp, appl, applv, noise_z, noise_v = _schedule(first.controller, run.n_steps, run.rate_int,
                                                    first.valve, rng)
    tables: dict[tuple, tuple] = {}
    parts_g1, parts_g2, goff, glast, params, infos = [], [], [], [], [], []
    parts_e1, parts_e2, eon = [], [], []
    used = 0
    for seat in seats:
        key = (id(seat.muscle), seat.passive.zb, seat.mounting.contraction)
        if key not in tables:
            zgrid, g1, g2, info = gain_table(seat.muscle, seat.passive.zb,
                                             mounting=seat.mounting)
            e1, e2 = elastic_table(seat.muscle, zgrid, mounting=seat.mounting)
            tables[key] = (zgrid, used, info, e1.size > 0)
            parts_g1.append(g1)
            parts_g2.append(g2)
            # elastic terms in the layout of the gains (zeros where a model has none)
            parts_e1.append(e1 if e1.size else np.zeros_like(g1))
            parts_e2.append(e2 if e2.size else np.zeros_like(g2))
            used += g1.size
        zgrid, offset, info, elastic = tables[key]
        goff.append(offset)
        glast.append(zgrid.size - 1)
        eon.append(int(elastic))
        infos.append(info)
        u_init = initial_command(seat.controller, seat.valve, seat.muscle.geometry.p0)
        params.append(kernel_params(seat, 1.0 / run.rate_int, zgrid[0],
                                    (zgrid.size - 1) / (zgrid[-1] - zgrid[0]),
                                    float(valve_target(u_init, seat.valve)), u_init))
    acc = np.ascontiguousarray(run.motion.acceleration, dtype=float)
    vel = np.ascontiguousarray(run.motion.velocity, dtype=float)
    out, outside = run_kernel_batch(run.engine, acc, vel, run.r, np.concatenate(parts_g1),
                                    np.concatenate(parts_g2), goff, glast, params, samp, appl,
                                    applv, noise_z, noise_v, np.concatenate(parts_e1),
                                    np.concatenate(parts_e2), eon)
    if not np.all(np.isfinite(out)):
        raise RunError("the simulation diverged (non-finite state); check the parameters")
    return out, outside, infos


def run_notes(run: PreparedRun, outside: int, table_info: dict) -> list[str]:
    """The notes of one run: the record's, and leaving the tabulated stroke.

    Parameters
    ----------
    run : PreparedRun
        The prepared run.
    outside : int
        Internal steps spent beyond the tabulated stroke.
    table_info : dict
        The gain table's description.
    """
    notes = list(run.notes)
    if outside:
        notes.append(f"the suspension left the tabulated stroke |z| ≤ "
                     f"{table_info['z_max_m'] * 1e3:.0f} mm in {int(outside)} internal steps; "
                     "muscle gains were held at the grid ends")
    return notes


def simulate_batch(platform, seats, *, internal_rate: float = 10_000.0, seed: int = 0,
                   engine: str = "auto", series: bool = False, batch_size: int = BATCH_SIZE
                   ) -> list[SimulationResult]:
    """Simulate many seats on one platform motion, in batches of the compiled kernel.

    Parameters
    ----------
    platform : Excitation, PlatformMotion or pandas.DataFrame
        Platform motion (see :func:`pamident.seat.motion.platform_motion`).
    seats : sequence of Seat
        The seats; any parameters may differ (those of the controller schedule too: the
        seats are grouped by :func:`schedule_key`).
    internal_rate : float
        Internal integration rate [Hz]; rounded up to a multiple of the input rate.
    seed : int
        Seed of the controller's jitter and sensor noise, the same for every seat (each
        seat's run is the one ``simulate(platform, seat, seed=seed)`` gives).
    engine : {"auto", "numba", "numpy"}
        Compiled kernel, or the same kernel interpreted.
    series : bool
        Keep every run's time series (memory: ≈ 5 MB per seat and minute at 1 kHz);
        by default only the key figures are kept, as in a result read from its JSON.
    batch_size : int
        Most seats in one kernel call.

    Returns
    -------
    list of SimulationResult
        One per seat, in order; ``summary()`` gives its key figures.

    Examples
    --------
    >>> from pamident.seat.motion import band_limited_noise
    >>> from pamident.seat.plant import simulate
    >>> motion = band_limited_noise(duration=3.0, rms=0.5, seed=1)
    >>> seats = [Seat().with_(ka1=k) for k in (300.0, 600.0, 1200.0)]
    >>> runs = simulate_batch(motion, seats)
    >>> [r.summary()["seat"] for r in runs] == [simulate(motion, s).summary()["seat"]
    ...                                         for s in seats]
    True
    """
    seats = list(seats)
    for seat in seats:
        if not isinstance(seat, Seat):
            raise UsageError(f"seats must be Seat objects, got {type(seat).__name__}")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise UsageError(f"batch_size must be a whole number ≥ 1, got {batch_size!r}")
    run = prepare_run(platform, internal_rate, seed, engine)
    groups: dict[tuple, list[int]] = {}
    for index, seat in enumerate(seats):
        groups.setdefault(schedule_key(seat, run.rate_int), []).append(index)
    results: list = [None] * len(seats)
    for members in groups.values():
        for start in range(0, len(members), batch_size):
            chunk = members[start:start + batch_size]
            for index, result in zip(chunk, _run_chunk(run, [seats[i] for i in chunk], series)):
                results[index] = result
    return results


def _run_chunk(run: PreparedRun, seats: list, series: bool) -> list[SimulationResult]:
    """One kernel call and the key figures of its seats."""
    from pamident.seat.kernel import OUTPUTS

    out, outside, tables = run_group(run, seats)
    col = {name: i for i, name in enumerate(OUTPUTS)}
    motion = run.motion
    time = motion.time - motion.time[0]
    summaries, air, air_notes = run_summaries(
        time, motion.fs, motion.acceleration, out[:, col["acc"]], out[:, col["z"]],
        out[:, col["p1"]], out[:, col["p2"]], seats, run.rate_int)
    results = []
    for k, seat in enumerate(seats):
        notes = run_notes(run, int(outside[k]), tables[k]) + air_notes[k]
        for note in notes[len(run.notes):]:
            if note.startswith("the suspension left"):
                warnings.warn(note, DataWarning, stacklevel=3)
        if series:
            # a copy, so that a kept result does not hold the whole batch's outputs
            result = result_of(run, seat, out[k].copy() if len(seats) > 1 else out[k],
                               tables[k], notes)
            result.__dict__["air_power"] = air[k]
        else:
            result = _summary_only(run, seat, tables[k], notes)
        result._summary = summaries[k]
        results.append(result)
    return results


def _summary_only(run: PreparedRun, seat: Seat, table_info: dict, notes: list
                  ) -> SimulationResult:
    empty = np.zeros(0)
    return SimulationResult(
        time=empty, platform_acc=empty, platform_vel=empty, body_acc=empty, body_vel=empty,
        z=empty, p1=empty, p2=empty, u1=empty, u2=empty, force_demand=empty,
        force_achieved=empty, z_measured=empty, vel_measured=empty, fs=run.motion.fs,
        seat=seat, internal_rate=run.rate_int,
        requested_internal_rate=run.requested_internal_rate, seed=run.seed,
        engine=run.engine, source=dict(run.motion.source), gain_table=table_info,
        notes=notes)

"""Key figures of simulated runs, computed for many runs at once.

:meth:`pamident.seat.plant.SimulationResult.summary` and
:func:`pamident.seat.batch.simulate_batch` both take their figures from
:func:`run_summaries`: the weighted rms of the body (ISO 2631-1 Wd, one filter call for
all runs), SEAT, travel, end-stop contacts, air power and pressure
(``docs/design.md``). Each run's figures are computed from its own samples with the
same arithmetic whatever else is in the batch, so a run summarised alone or among
others gives the same numbers to the last digit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pamident.errors import PamidentError
from pamident.units import BAR

__all__ = ["run_summaries", "air_power_rows", "contact_entries", "AIR_POWER_WINDOW"]

#: Window of the moving average whose peak is the reported air power [s]
#: (``docs/model/analysis.md``).
AIR_POWER_WINDOW = 1.0


def _rms(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def contact_entries(z, zb: float) -> int:
    """Number of entries into end-stop contact |z| > zb (a record starting in contact counts one).

    Parameters
    ----------
    z : array_like
        Suspension displacement [m].
    zb : float
        Bumper onset [m].

    Examples
    --------
    >>> contact_entries([0.0, 0.02, 0.0, -0.02, -0.03, 0.0], 0.018)
    2
    """
    contact = np.abs(np.asarray(z, dtype=float)) > zb
    if contact.size == 0:
        return 0
    return int(np.count_nonzero(contact[1:] & ~contact[:-1]) + bool(contact[0]))


def _rows(x) -> np.ndarray:
    """A (K, n) C-contiguous float array from one run (n,) or K runs (K, n)."""
    x = np.asarray(x, dtype=float)
    return np.ascontiguousarray(x.reshape(1, -1) if x.ndim == 1 else x)


def air_power_rows(time, p1, p2, z, muscle, mounting=None):
    """Flow power drawn by both muscles of K runs of one muscle [W], shape (K, n).

    One call of :func:`pamident.seat.airpower.pair_air_power` for all runs: each run's
    two muscles summed as :func:`pamident.seat.airpower.air_power` sums them for a single
    run.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s].
    p1, p2 : array_like, shape (K, n) or (n,)
        Gauge pressures of muscle 1 and 2 [Pa].
    z : array_like, shape like ``p1``
        Suspension displacement [m].
    muscle : pamident.muscle.models.Muscle
        The muscle of every run.
    mounting : pamident.seat.mounting.Mounting, optional
        How the muscles are mounted on the seat: their lengths are lc ∓ z,
        lc = lm0·(1 − ε0) (default: the seat's default mounting).

    Raises
    ------
    PamidentError
        When the air-power model rejects the histories.
    """
    from pamident.seat.airpower import pair_air_power
    from pamident.seat.mounting import Mounting

    centre = (Mounting() if mounting is None else mounting).centre_length(muscle)
    return pair_air_power(time, _rows(p1), _rows(p2), _rows(z), muscle, centre)


def _peak_air_power(time, power, duration: float) -> float:
    if duration < AIR_POWER_WINDOW * (1 - 1e-9) or not np.all(np.isfinite(power)):
        return float("nan")
    try:
        from pamident.seat.airpower import peak_moving_average
    except ImportError:
        return float("nan")
    return float(peak_moving_average(time, power, window=AIR_POWER_WINDOW))


def _exergy_factor(seat) -> float:
    """ln(p_s/p0) of a seat, the supply at its valves' maximum (exergy per flow power)."""
    from pamident.seat.airpower import exergy_factor

    p0 = seat.muscle.geometry.p0
    return exergy_factor(p0 + seat.valve.p_max_gauge, p0)


def _weighted(platform_acc, body_acc, fs):
    """Weighting name, platform a_w and the body a_w of every run."""
    try:
        from pamident.signals.comfort import weighted_rms, weighted_rms_rows
    except ImportError:
        return ("none (plain rms: pamident.signals.comfort unavailable)",
                _rms(platform_acc), [_rms(row) for row in body_acc])
    return ("Wd", weighted_rms(platform_acc, fs, "Wd"),
            [float(a) for a in weighted_rms_rows(body_acc, fs, "Wd")])


def run_summaries(time, fs: float, platform_acc, body_acc, z, p1, p2, seats: Sequence,
                  internal_rate: float,
                  air_power=None) -> tuple[list[dict[str, Any]], list[np.ndarray], list[list[str]]]:
    """Key figures of K runs driven by one platform motion.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s] from 0.
    fs : float
        Sampling rate [Hz].
    platform_acc : array_like, shape (n,)
        Platform acceleration [m/s²].
    body_acc, z, p1, p2 : array_like, shape (K, n) or (n,)
        Body acceleration [m/s²], displacement [m], gauge pressures [Pa] of each run.
    seats : sequence of Seat
        The seat of each run.
    internal_rate : float
        Internal integration rate [Hz] (recorded in the figures).
    air_power : array_like, shape (K, n), optional
        Air power of each run [W], if already computed (else computed here, one call per
        muscle).

    Returns
    -------
    summaries : list of dict
        Per run: ``controller``, ``duration_s``, ``fs_Hz``, ``internal_rate_Hz``,
        ``weighting``, ``platform_aw_mps2``, ``body_aw_mps2`` (ISO 2631-1 Wd-weighted rms;
        plain rms with ``weighting`` "none" if :mod:`pamident.signals.comfort` is
        unavailable), ``seat``, ``platform_rms_mps2``, ``body_rms_mps2``,
        ``max_abs_z_mm``, ``endstop_contacts`` (entries into |z| > zb),
        ``time_in_contact_s``, ``peak_air_power_W`` (flow power Σ max(ṁ, 0)·R·T, peak
        of the trailing moving average over ``air_power_window_s``),
        ``peak_air_exergy_W`` (the same for the isothermal exergy, × ln(p_s/p0), p_s the
        valves' maximum), ``air_power_window_s``, ``mean_air_power_W``,
        ``max_pressure_bar`` (``docs/model/analysis.md#air-power``).
    air : list of ndarray
        The flow power of each run [W] (zeros for profiles without control, NaN with a
        note when the air-power model rejects the histories).
    notes : list of list of str
        What each run's user should know.
    """
    time = np.asarray(time, dtype=float)
    body, zz, pp1, pp2 = _rows(body_acc), _rows(z), _rows(p1), _rows(p2)
    seats = list(seats)
    duration = float(time[-1])
    weighting, aw_p, aw_b = _weighted(platform_acc, body, fs)
    air, notes = _air(time, pp1, pp2, zz, seats, air_power)
    rms_p = _rms(platform_acc)
    out = []
    for k, seat in enumerate(seats):
        contact = np.abs(zz[k]) > seat.passive.zb
        entries = contact_entries(zz[k], seat.passive.zb)
        # the exergy is the flow power times a constant: the same window peaks for both
        peak = _peak_air_power(time, air[k], duration)
        out.append({
            "controller": seat.controller.name,
            "duration_s": duration,
            "fs_Hz": fs,
            "internal_rate_Hz": internal_rate,
            "weighting": weighting,
            "platform_aw_mps2": aw_p,
            "body_aw_mps2": aw_b[k],
            "seat": aw_b[k] / aw_p if aw_p > 0 else float("nan"),
            "platform_rms_mps2": rms_p,
            "body_rms_mps2": _rms(body[k]),
            "max_abs_z_mm": float(np.max(np.abs(zz[k]))) * 1e3,
            "endstop_contacts": entries,
            "time_in_contact_s": float(np.count_nonzero(contact)) / fs,
            "peak_air_power_W": peak,
            "peak_air_exergy_W": peak * _exergy_factor(seat),
            "air_power_window_s": AIR_POWER_WINDOW,
            "mean_air_power_W": float(np.mean(air[k])),
            "max_pressure_bar": float(max(pp1[k].max(), pp2[k].max())) / BAR,
        })
    return out, air, notes


def _air(time, p1, p2, z, seats, given):
    """Air power of every run, computed once per muscle shared by several runs."""
    n_runs, n = z.shape
    notes: list[list[str]] = [[] for _ in range(n_runs)]
    if given is not None:
        return [np.ascontiguousarray(row) for row in _rows(given)], notes
    air: list = [np.zeros(n) for _ in range(n_runs)]
    groups: dict[tuple[int, float], list[int]] = {}
    muscles = {}
    for k, seat in enumerate(seats):
        if seat.controller.uses_air:
            key = (id(seat.muscle), seat.mounting.contraction)
            groups.setdefault(key, []).append(k)
            muscles[key] = (seat.muscle, seat.mounting)
    for key, index in groups.items():
        muscle, mounting = muscles[key]
        # one muscle for all runs: the rows as they are, no copies
        sel = slice(None) if index == list(range(n_runs)) else index
        try:
            rows = air_power_rows(time, p1[sel], p2[sel], z[sel], muscle, mounting)
        except PamidentError as exc:
            for k in index:
                notes[k].append(f"air power not computed: {exc}")
                air[k] = np.full(n, math.nan)
            continue
        for k, row in zip(index, rows):
            air[k] = np.ascontiguousarray(row)
    return air, notes

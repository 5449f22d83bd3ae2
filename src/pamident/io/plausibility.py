"""Physical plausibility of recorded values: catch unit slips before they become results.

A force test recorded in kN, a passive test timed in ms, accelerations in mm/s² all load
without error and fit to confident nonsense (μm at its bound, cb = 5·10⁵ N·s/m, a 9 m
stroke). Each check here compares a statistic of a column with the range the quantity
can have on a seat suspension or a muscle test rig and, outside it, names the unit that
would bring it inside ("forces look like kN: max 0.63; pass --unit force=kN or
convert"). A column whose unit the user declared (``units=`` / ``--unit``) or the file
stated is not second-guessed: only values that overflow the computation are refused
then. Conversions the file's own units make certain are done by
:func:`pamident.io.channels.apply_channel_map` (with a note), never guessed here.

The ranges are deliberately wide — they are to catch factors of 10–1000, not to judge
a measurement:

========================  =========================  ==================================
column                    statistic, range           slips named outside it
========================  =========================  ==================================
accelerations [m/s²]      rms ≤ 30, peak ≤ 500       mm/s², cm/s²
displacement_mm           peak ≤ 500; peak ≥ 0.05    µm; m
pressures [bar, gauge]    peak ≤ 12                  kPa, Pa, psi, mbar
velocities [m/s]          peak ≤ 5                   mm/s
valve voltages [V]        peak ≤ 30                  mV
forces [N]                peak ≤ 1e5                 —
time axis                 rate ≥ 10 Hz, ≤ 4 h        ms
muscle test               F/(p·πd²/4) in 0.05–60     kN (forces), MPa (pressures)
========================  =========================  ==================================

The muscle-test bound follows from the ideal McKibben muscle, whose force is at most
p·πd²/4·(3/tan²β₀ − 1) [1]_: about 40 times the piston force for a braid angle β₀ of
15°, less for any real muscle.

References
----------
.. [1] C.-P. Chou and B. Hannaford, "Measurement and modeling of McKibben pneumatic
   artificial muscles", IEEE Trans. Robotics and Automation 12(1), 90–102, 1996.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pamident.errors import DataError
from pamident.units import unit_factor

__all__ = ["Range", "RANGES", "OVERFLOW", "check_column", "check_table", "check_rate",
           "check_force_test", "check_passive_table", "known_units", "MAX_FORCE_RATIO",
           "MIN_FORCE_RATIO", "MAX_TEST_DURATION_S", "MIN_PASSIVE_RATE"]

#: Magnitude beyond which values overflow squared residuals and spectra.
OVERFLOW = 1e150
#: Largest muscle force over the piston force p·πd²/4 (ideal muscle at β₀ = 15° gives 41).
MAX_FORCE_RATIO = 60.0
#: Smallest largest-force over piston-force ratio of a muscle test worth fitting.
MIN_FORCE_RATIO = 0.05
#: Longest test a time axis in seconds is taken for, before ms is suspected [s].
MAX_TEST_DURATION_S = 4 * 3600.0
#: Lowest sampling rate of a passive force–displacement test [Hz] (quasi-static rigs log
#: at a few Hz; a time axis in ms puts a 100 Hz log at 0.1 Hz).
MIN_PASSIVE_RATE = 1.0


@dataclass(frozen=True)
class Range:
    """What a column's values can be.

    Parameters
    ----------
    what : str
        The quantity in words (``"accelerations"``).
    unit : str
        The column's unit.
    rms_max : float or None
        Largest plausible rms.
    peak_max : float or None
        Largest plausible |value|.
    peak_min : float or None
        Smallest plausible largest |value| (when the column varies at all).
    slips : tuple of str
        Units a value outside the range is likely in, most likely first.
    """

    what: str
    unit: str
    rms_max: float | None = None
    peak_max: float | None = None
    peak_min: float | None = None
    slips: tuple = ()


_ACC = Range("accelerations", "m/s2", rms_max=30.0, peak_max=500.0, slips=("mm/s2", "cm/s2"))
_VEL = Range("velocities", "m/s", peak_max=5.0, slips=("mm/s",))
_PRESSURE = Range("pressures", "bar", peak_max=12.0, slips=("kPa", "psi", "mbar", "Pa"))

#: Column → its :class:`Range`.
RANGES = {
    "platform_acc_mps2": _ACC,
    "body_acc_mps2": _ACC,
    "platform_vel_mps": _VEL,
    "body_vel_mps": _VEL,
    "velocity_mps": _VEL,
    "displacement_mm": Range("displacements", "mm", peak_max=500.0, peak_min=0.05,
                             slips=("um", "m")),
    "platform_disp_mm": Range("platform displacements", "mm", peak_max=1000.0, slips=("um",)),
    "p1_bar": _PRESSURE,
    "p2_bar": _PRESSURE,
    "pressure_bar": _PRESSURE,
    "u1_V": Range("valve voltages", "V", peak_max=30.0, slips=("mV",)),
    "u2_V": Range("valve voltages", "V", peak_max=30.0, slips=("mV",)),
    "force_N": Range("forces", "N", peak_max=1e5),
    "force_demand_N": Range("forces", "N", peak_max=1e5),
    "force_achieved_N": Range("forces", "N", peak_max=1e5),
}


def _stem(column: str) -> str:
    from pamident.io.channels import column_stem

    return column_stem(column)


def _overflow(values: np.ndarray, column: str, source: str) -> None:
    finite = values[np.isfinite(values)]
    if finite.size and float(np.max(np.abs(finite))) > OVERFLOW:
        raise DataError(f"{source}: {column} has values up to {np.max(np.abs(finite)):.3g}, "
                        "which overflow the computation; check the units or the scale")


def _inside(rng: Range, rms: float, peak: float, factor: float) -> bool:
    r, p = rms * factor, peak * factor
    return ((rng.rms_max is None or r <= rng.rms_max) and
            (rng.peak_max is None or p <= rng.peak_max) and
            (rng.peak_min is None or p >= rng.peak_min))


#: How a unit is named in a sentence.
_SAY = {"m": "metres", "um": "µm", "mm/s2": "mm/s²", "cm/s2": "cm/s²", "m/s2": "m/s²"}


def _slip_message(source, column, rng, stat, value, fits) -> str:
    unit = fits[0]
    names = " or ".join(_SAY.get(u, u) for u in fits)
    return (f"{source}: {rng.what} in {column} look like {names}, not {_SAY.get(rng.unit, rng.unit)}: {stat} "
            f"{value:.3g}; pass --unit {_stem(column)}={unit} or convert the column")


def check_column(values, column: str, source: str = "table", *, declared: bool = False) -> None:
    """Refuse a column whose values are outside what its quantity can be, naming the slip.

    Parameters
    ----------
    values : array_like
        The column (NaN ignored).
    column : str
        Its pamident name (``platform_acc_mps2``); columns without a ``RANGES`` entry
        are only checked for overflow.
    source : str
        Named in the message.
    declared : bool
        The unit was declared by the user or stated by the file: only overflow is
        refused.

    Raises
    ------
    DataError
        Naming the statistic, its value and the likely unit.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    finite = v if bool(np.isfinite(v).all()) else v[np.isfinite(v)]
    if finite.size == 0:
        return
    peak = max(float(np.max(finite)), -float(np.min(finite)))
    if peak > OVERFLOW:
        raise DataError(f"{source}: {column} has values up to {peak:.3g}, which overflow the "
                        "computation; check the units or the scale")
    rng = RANGES.get(column)
    if declared or rng is None:
        return
    # the rms is never above the peak: computed only when the peak could exceed its bound
    rms = (float(np.std(finite)) if rng.rms_max is not None and peak > rng.rms_max else 0.0)
    if rng.peak_min is not None and (peak == 0.0 or float(np.ptp(finite)) == 0.0):
        return  # a constant column says nothing about its unit
    if _inside(rng, rms, peak, 1.0):
        return
    fits = [u for u in rng.slips if _inside(rng, rms, peak, unit_factor(u, rng.unit))]
    too_small = rng.peak_min is not None and peak < rng.peak_min
    stat, value = ("max |value|", peak)
    if not too_small and rng.rms_max is not None and rms > rng.rms_max:
        stat, value = "rms", rms
    if fits:
        raise DataError(_slip_message(source, column, rng, stat, value, fits))
    bound = (f"at least {rng.peak_min:g}" if too_small else
             f"at most {rng.rms_max:g} rms" if stat == "rms" else f"at most {rng.peak_max:g}")
    raise DataError(f"{source}: {rng.what} in {column} reach {stat} {value:.3g} {rng.unit}, "
                    f"outside what a seat or muscle test gives ({bound} {rng.unit}); check "
                    f"the units (--unit {_stem(column)}=...)")


def check_table(frame, source: str = "table") -> None:
    """:func:`check_column` for every known column of a loaded table.

    Parameters
    ----------
    frame : pandas.DataFrame
        A table from :func:`pamident.io.recordings.load_table`; ``attrs["declared"]``
        and ``attrs["conversions"]`` name the columns whose unit is known.
    source : str
        Named in messages.
    """
    known = known_units(frame)
    for col in frame.columns:
        col = str(col)
        if col == "time_s" or frame[col].dtype.kind not in "fiub":
            continue
        check_column(frame[col].to_numpy(dtype=float), col, source, declared=col in known)


def known_units(frame) -> set:
    """Columns of a loaded table whose unit the user declared or the file stated.

    Parameters
    ----------
    frame : pandas.DataFrame
        A table from :func:`pamident.io.recordings.load_table`.
    """
    attrs = getattr(frame, "attrs", {})
    known = set(attrs.get("declared", ()))
    known.update(c.split(":", 1)[0] for c in attrs.get("conversions", ()))
    sources = attrs.get("sources", {})
    units = attrs.get("units", {})
    for col in getattr(frame, "columns", ()):
        if units.get(sources.get(str(col), str(col))):
            known.add(str(col))
    return known


def check_rate(fs_Hz: float, duration_s: float, source: str = "time series", *,
               min_rate: float = 10.0, declared: bool = False, what: str = "seat vibration") -> None:
    """Refuse a time axis that is almost surely in milliseconds.

    Parameters
    ----------
    fs_Hz : float
        Sampling rate the time column gives [Hz].
    duration_s : float
        Its span [s].
    source : str
        Named in the message.
    min_rate : float
        Lowest rate the analysis can use [Hz].
    declared : bool
        The time unit was declared: only the rate floor is applied, without naming ms.
    what : str
        What the record is for, in the message.
    """
    slow = fs_Hz < min_rate
    long = duration_s > MAX_TEST_DURATION_S and fs_Hz * 1e3 <= 1e6
    if not (slow or long):
        return
    if declared:
        if slow:
            raise DataError(f"{source}: sampling rate {fs_Hz:.3g} Hz is too low for {what} "
                            f"(at least {min_rate:g} Hz)")
        return
    stat = (f"sampling rate {fs_Hz:.3g} Hz" if slow else
            f"{duration_s:.4g} s long ({duration_s / 3600:.3g} h)")
    raise DataError(f"{source}: time_s looks like ms: {stat} is implausible for {what} "
                    f"(at least {min_rate:g} Hz, at most {MAX_TEST_DURATION_S / 3600:g} h); "
                    "pass --unit time=ms, or divide it by 1000")


def check_force_test(pressure_bar, force_N, d_m: float, source: str = "force table", *,
                     declared=(), default_diameter: bool = False) -> None:
    """Refuse a muscle force test whose forces do not fit its pressures and diameter.

    A muscle of diameter d at gauge pressure p pulls at most about 40·p·πd²/4 (Chou & Hannaford, the module's
    reference [1]) and, over
    a test across its stroke, reaches a good fraction of p·πd²/4. Forces far below that
    look like kN, far above like pressures in MPa.

    Parameters
    ----------
    pressure_bar : array_like
        Gauge pressures [bar].
    force_N : array_like
        Forces [N].
    d_m : float
        Muscle diameter [m].
    source : str
        Named in the message.
    declared : iterable of str
        Columns (``force_N``, ``pressure_bar``) whose unit is known: not second-guessed.
    default_diameter : bool
        The diameter is the default, not from the file (the message says so).
    """
    p = np.asarray(pressure_bar, dtype=float).reshape(-1)
    f = np.asarray(force_N, dtype=float).reshape(-1)
    _overflow(p, "pressure_bar", source)
    _overflow(f, "force_N", source)
    ok = np.isfinite(p) & np.isfinite(f)
    if not ok.any():
        return
    p_max, f_max = float(np.max(p[ok])), float(np.max(np.abs(f[ok])))
    if p_max <= 0 or f_max == 0 or p_max > 12.0:
        return  # no pressure, no force, or pressures in Pa/kPa: the force table names those
    piston = p_max * 1e5 * math.pi * d_m ** 2 / 4.0
    ratio = f_max / piston
    declared = set(declared)
    dia = f"{d_m * 1e3:g} mm muscle" + (" (the default: no d_m_mm in the header)"
                                        if default_diameter else "")
    if ratio < MIN_FORCE_RATIO and "force_N" not in declared and \
            MIN_FORCE_RATIO <= ratio * 1e3 <= MAX_FORCE_RATIO:
        raise DataError(f"{source}: forces look like kN: max {f_max:.3g}, far below what a "
                        f"{dia} at {p_max:.3g} bar pulls (piston force p·πd²/4 = "
                        f"{piston:.3g} N); pass --unit force=kN or convert")
    if ratio > MAX_FORCE_RATIO:
        if "pressure_bar" not in declared and MIN_FORCE_RATIO <= ratio / 10 <= MAX_FORCE_RATIO \
                and p_max <= 1.2:
            raise DataError(f"{source}: pressures look like MPa: max {p_max:.3g} with forces "
                            f"up to {f_max:.3g} N; pass --unit pressure=MPa or convert")
        if "force_N" in declared and "pressure_bar" in declared and not default_diameter:
            return
        raise DataError(f"{source}: forces up to {f_max:.3g} N are more than a {dia} at "
                        f"{p_max:.3g} bar can pull (about {MAX_FORCE_RATIO * piston:.3g} N at "
                        "most); check the diameter (header d_m_mm) and the units of force_N "
                        "and pressure_bar")


def check_passive_table(frame, source: str = "passive data") -> None:
    """Unit slips of a passive force–displacement test: time in ms, velocity in mm/s, ...

    The time axis need not be uniform here (its rate is the median step). Forces,
    displacements and velocities are refused here only when they overflow: the passive
    reader (:func:`~pamident.seat.passive_data.check_passive_frame`) names their
    slips (metres, kN, mm/s) itself.

    Parameters
    ----------
    frame : pandas.DataFrame
        The loaded table (``time_s``, ``displacement_mm``, ``force_N``, ``velocity_mps``,
        those present).
    source : str
        Named in messages.
    """
    known = known_units(frame)
    cols = {str(c) for c in frame.columns}
    for col in ("force_N", "displacement_mm", "velocity_mps"):
        if col in cols and frame[col].dtype.kind in "fiub":
            check_column(frame[col].to_numpy(dtype=float), col, source, declared=True)
    if "time_s" in cols and frame["time_s"].dtype.kind in "fiub":
        t = frame["time_s"].to_numpy(dtype=float)
        t = t[np.isfinite(t)]
        dt = np.diff(t)
        dt = dt[dt > 0]
        if dt.size:
            check_rate(1.0 / float(np.median(dt)), float(t.max() - t.min()), source,
                       min_rate=MIN_PASSIVE_RATE, declared="time_s" in known,
                       what="a passive test")

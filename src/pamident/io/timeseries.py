"""Recorded or simulated time series (docs/formats.md#time-series).

Columns (engineering units in the name): ``time_s``, ``platform_acc_mps2``,
``body_acc_mps2``, ``displacement_mm`` (z = body − platform) and, when present,
``body_vel_mps``, ``platform_vel_mps``, ``platform_disp_mm``, ``p1_bar``, ``p2_bar``,
``u1_V``, ``u2_V``, ``force_demand_N``, ``force_achieved_N``, ``air_power_W``.
An excitation file (``pamident excite``) holds only the platform columns.

The reader checks what every analysis needs: a uniformly sampled, increasing time axis,
numeric finite columns, and the columns the caller asks for.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

from pamident.errors import DataError
from pamident.io import csvio

__all__ = ["COLUMNS", "MIN_RATE", "sampling_rate", "validate_timeseries", "read_timeseries",
           "write_timeseries"]

#: Known columns and their meaning (unit in the name).
COLUMNS = {
    "time_s": "time [s]",
    "platform_acc_mps2": "platform (floor) acceleration [m/s²]",
    "platform_vel_mps": "platform velocity [m/s]",
    "platform_disp_mm": "platform displacement [mm]",
    "body_acc_mps2": "body (seat) acceleration [m/s²]",
    "body_vel_mps": "absolute body velocity [m/s]",
    "displacement_mm": "suspension displacement z = body − platform [mm]",
    "p1_bar": "muscle 1 gauge pressure [bar]",
    "p2_bar": "muscle 2 gauge pressure [bar]",
    "u1_V": "valve 1 control voltage [V]",
    "u2_V": "valve 2 control voltage [V]",
    "force_demand_N": "demanded active force F* [N]",
    "force_achieved_N": "achieved active force Fax1 − Fax2 [N]",
    "air_power_W": "air power drawn by the muscles [W]",
}

#: Lowest sampling rate accepted [Hz]: seat vibration of interest reaches 20 Hz (ISO 7096) and
#: the ISO 2631 weightings 80 Hz; a lower rate is almost always a time axis in milliseconds.
MIN_RATE = 10.0

#: Relative tolerance on the spread of sampling intervals.
_UNIFORM_RTOL = 1e-3


def sampling_rate(time_s, source: str = "time series") -> float:
    """Sampling rate [Hz] of a uniformly sampled, increasing time axis [s].

    Parameters
    ----------
    time_s : array_like
        Time stamps [s].
    source : str
        Name used in error messages (e.g. the file path).

    Returns
    -------
    float
        1 / (median sampling interval) [Hz].

    Raises
    ------
    DataError
        The axis is too short, not increasing, or not uniform.

    Examples
    --------
    >>> sampling_rate([0.0, 0.002, 0.004, 0.006])
    500.0
    """
    t = np.asarray(time_s, dtype=float)
    if t.size < 2:
        raise DataError(f"{source}: needs at least 2 samples, got {t.size}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise DataError(f"{source}: time_s must increase; it does not at sample {i + 1}")
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > _UNIFORM_RTOL * step + 1e-12:
        raise DataError(
            f"{source}: time_s is not uniformly sampled (steps from {dt.min():.3g} to "
            f"{dt.max():.3g} s); resample it to a constant rate first"
        )
    return 1.0 / step


def validate_timeseries(frame, source: str = "time series",
                        require: Iterable[str] = ("time_s",)) -> float:
    """Check a loaded time-series table; return its sampling rate [Hz].

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (known columns already numeric, e.g. from :func:`read_timeseries` or
        :func:`pamident.io.recordings.load_table`).
    source : str
        Name used in error messages (e.g. the file path).
    require : iterable of str
        Columns that must be present (``time_s`` is always required).

    Raises
    ------
    DataError
        A required column is missing, a known column holds NaN/inf, or the time axis is
        not increasing and uniform.
    """
    require = list(dict.fromkeys(["time_s", *require]))
    missing = [c for c in require if c not in frame.columns]
    if missing:
        have = ", ".join(map(str, frame.columns[:8]))
        raise DataError(f"{source}: missing column(s) {', '.join(missing)} (has: {have})")
    for col in frame.columns:
        if col in COLUMNS:
            values = frame[col].to_numpy(dtype=float)
            bad = ~np.isfinite(values)
            if bad.any():
                raise DataError(
                    f"{source}: column {col} has {int(bad.sum())} missing/non-finite value(s), "
                    f"first at data row {int(np.argmax(bad)) + 1}; fill or drop them first"
                )
    fs = sampling_rate(frame["time_s"].to_numpy(), source)
    if fs < MIN_RATE:
        raise DataError(
            f"{source}: sampling rate {fs:.3g} Hz is too low for seat vibration (at least "
            f"{MIN_RATE:g} Hz); if time_s holds milliseconds, divide it by 1000")
    return fs


def read_timeseries(path: str | os.PathLike, require: Iterable[str] = ("time_s",)):
    """Read a §5.1 time series from CSV, MATLAB .mat, NI .tdms or LabVIEW .lvm.

    Parameters
    ----------
    path : path-like
        The file (for CSV a ``# key: value`` header is allowed; other formats load through
        :func:`pamident.io.recordings.load_table` onto the same columns).
    require : iterable of str
        Columns that must be present (``time_s`` is always required).

    Returns
    -------
    meta : dict of str
        Header metadata.
    frame : pandas.DataFrame
        The table; all known columns are float and finite. ``frame.attrs['fs']`` holds the
        sampling rate [Hz].
    """
    from pamident.io.recordings import load_table

    path = Path(path)
    meta, frame = load_table(path, numeric=list(COLUMNS))
    frame.attrs["fs"] = validate_timeseries(frame, str(path), require)
    return meta, frame


def write_timeseries(path: str | os.PathLike, frame, meta: Mapping[str, object] = ()) -> Path:
    """Write a §5.1 time series atomically (8 significant digits, header first).

    Parameters
    ----------
    path : path-like
        Destination CSV file.
    frame : pandas.DataFrame
        Columns as in :data:`COLUMNS`, ``time_s`` required.
    meta : mapping, optional
        Header entries (parameters that produced the series).
    """
    if "time_s" not in frame.columns:
        raise DataError("a time series needs a time_s column")
    return csvio.write_commented_csv(path, frame, meta, float_format="%.8g")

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
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from pamident.errors import DataError
from pamident.io import csvio

__all__ = ["COLUMNS", "MIN_RATE", "TIMESERIES_FLOAT_FORMAT", "sampling_rate",
           "validate_timeseries", "read_timeseries", "write_timeseries", "csv_text"]

#: Format of every value of a written time series: 8 significant digits
#: (docs/formats.md#time-series).
TIMESERIES_FLOAT_FORMAT = "%.8g"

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
    "air_power_W": "flow power of the air charged into the muscles, sum of max(mdot, 0)*R*T [W]",
}

#: Lowest sampling rate accepted [Hz]: seat vibration of interest reaches 20 Hz (ISO 7096) and
#: the ISO 2631 weightings 80 Hz; a lower rate is almost always a time axis in milliseconds.
MIN_RATE = 10.0

def sampling_rate(time_s, source: str = "time series") -> float:
    """Sampling rate [Hz] of a uniformly sampled, increasing time axis [s].

    Uniformity is judged against the resolution the stamps were written with (see
    :func:`pamident.io.sampling.clock`): a 400 Hz log printed to 1 ms, a float32 time vector
    or a ``%.8g`` column is uniform, a gap or a drifting clock is not.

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
    from pamident.io.sampling import clock

    return clock(time_s, source).fs_Hz


def _restart_message(frame, source: str):
    """A segmented LVM table whose time starts again: say which segment to read."""
    starts = frame.attrs.get("segments") if hasattr(frame, "attrs") else None
    if not starts:
        return None
    t = frame["time_s"].to_numpy(dtype=float)
    for k, row in enumerate(starts[1:], start=2):
        if 0 < row < t.size and t[row] <= t[row - 1]:
            return (f"{source}: the file holds {len(starts)} segments and time_s starts again "
                    f"in segment {k} (data row {row + 1}); read one segment (group={k})")
    return None


def validate_timeseries(frame, source: str = "time series",
                        require: Iterable[str] = ("time_s",)) -> float:
    """Check a loaded time-series table; return its sampling rate [Hz].

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (known columns already numeric, e.g. from :func:`read_timeseries` or
        :func:`pamident.io.recordings.load_table`). ``frame.attrs["clock"]`` receives the
        fitted clock (rate, jitter rms and max, resolution; see
        :class:`pamident.io.sampling.Clock`).
    source : str
        Name used in error messages (e.g. the file path).
    require : iterable of str
        Columns that must be present (``time_s`` is always required).

    Raises
    ------
    DataError
        A required column is missing, a known column holds NaN/inf, the time axis is not
        increasing and uniform, or values are implausible for their unit (a time axis in
        ms, accelerations in mm/s², pressures in kPa: see :mod:`pamident.io.plausibility`).
    """
    from pamident.io import plausibility
    from pamident.io.sampling import clock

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
    restart = _restart_message(frame, source)
    if restart:
        raise DataError(restart)
    t = frame["time_s"].to_numpy(dtype=float)
    clk = clock(t, source)
    frame.attrs["clock"] = clk.to_dict()
    declared = "time_s" in plausibility.known_units(frame)
    plausibility.check_rate(clk.fs_Hz, float(t[-1] - t[0]), source, min_rate=MIN_RATE,
                            declared=declared)
    plausibility.check_table(frame, source)
    return clk.fs_Hz


def read_timeseries(path: str | os.PathLike, require: Iterable[str] = ("time_s",), *,
                    usecols: Iterable[str] | None = None, map=None,
                    units: Mapping[str, str] | None = None, group=None, variable=None,
                    columns=None, resample: bool = False):
    """Read a §5.1 time series from CSV, MATLAB .mat, NI .tdms or LabVIEW .lvm.

    Parameters
    ----------
    path : path-like
        The file (for CSV a ``# key: value`` header is allowed; other formats load through
        :func:`pamident.io.recordings.load_table` onto the same columns).
    require : iterable of str
        Columns that must be present (``time_s`` is always required).
    usecols : iterable of str, optional
        Read only these columns besides ``time_s`` and ``require`` (CSV: the other columns
        are not parsed, which is most of the time of a long record); default all.
    map : mapping or ChannelMap, optional
        ``{COLUMN: CHANNEL}`` naming the file's channels (see
        :func:`pamident.io.recordings.load_table`).
    units : mapping, optional
        ``{NAME: unit}`` units of the values (``{"platform_acc": "g"}``).
    group, variable, columns, resample : optional
        Passed to :func:`pamident.io.recordings.load_table` (TDMS group or LVM segment,
        MAT variable, names of a 2-D array's columns, resampling of slower TDMS channels).

    Returns
    -------
    meta : dict of str
        Header metadata.
    frame : pandas.DataFrame
        The table; all known columns are float and finite. ``frame.attrs['fs']`` holds the
        sampling rate [Hz], ``frame.attrs['clock']`` the fitted clock (jitter rms/max).

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "run.csv")
    >>> rows = "".join(f"{k / 400:.4f},{0.1 * k % 1:.3f}\\n" for k in range(800))
    >>> with open(path, "w") as fh:
    ...     _ = fh.write("time_s,platform_acc_mps2\\n" + rows)
    >>> meta, frame = read_timeseries(path, require=["platform_acc_mps2"])
    >>> len(frame), frame.attrs["fs"]
    (800, 400.0)
    """
    from pamident.io.recordings import load_table

    path = Path(path)
    require = list(require)
    keep = None if usecols is None else list(dict.fromkeys(["time_s", *require, *usecols]))
    meta, frame = load_table(path, numeric=list(COLUMNS), map=map, units=units, group=group,
                             variable=variable, columns=columns, usecols=keep,
                             resample=resample)
    frame.attrs["fs"] = validate_timeseries(frame, str(path), require)
    return meta, frame


def write_timeseries(path: str | os.PathLike, frame,
                     meta: Mapping[str, object] | Iterable[tuple[str, object]] = ()) -> Path:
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
    from pamident.io import outputs

    return outputs.write_text(path, csvio.format_header(dict(meta)) + csv_text(frame))


#: Rows formatted by one ``%`` operation in :func:`csv_text` (bounds the temporary tuple).
_ROWS_PER_BLOCK = 20_000


def csv_text(frame, float_format: str = TIMESERIES_FLOAT_FORMAT) -> str:
    """The CSV text of a table of floats: a header row, then one line per row.

    The text ``frame.to_csv(index=False, float_format=float_format, lineterminator="\\n")``
    gives, byte for byte, several times faster: a block of rows is formatted by one
    printf-style ``%`` over a row template (the per-value work stays in C; pandas formats
    value by value in Python). Tables that are not all finite floats, or whose column
    names need quoting, are written by pandas itself.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (written without its index).
    float_format : str
        printf-style format of every value (default ``%.8g``, 8 significant digits).

    Examples
    --------
    >>> import pandas as pd
    >>> print(csv_text(pd.DataFrame({"time_s": [0.0, 0.001], "x": [1 / 3, -2e-9]})), end="")
    time_s,x
    0,0.33333333
    0.001,-2e-09
    """
    import numpy as np

    names = [str(c) for c in frame.columns]
    values = frame.to_numpy()
    plain = (values.dtype.kind == "f" and values.ndim == 2 and len(names) > 0
             and not any(ch in name for name in names for ch in ',"\n\r')
             and bool(np.all(np.isfinite(values))))
    if not plain:   # NaN (written empty), integers, strings, quoted names: pandas' rules
        return frame.to_csv(index=False, float_format=float_format, lineterminator="\n")
    row = ",".join([float_format] * len(names)) + "\n"
    parts = [",".join(names) + "\n"]
    for start in range(0, len(values), _ROWS_PER_BLOCK):
        block = values[start:start + _ROWS_PER_BLOCK]
        parts.append((row * len(block)) % tuple(block.ravel().tolist()))
    return "".join(parts)

"""Read a table of measurements from CSV, MATLAB, NI TDMS or LabVIEW LVM files.

Every reader of pamident (the muscle force tests of docs/formats.md#pam-forces-csv, the
passive loop, time series) asks for a table — named columns of equal length plus a
metadata dict — and :func:`load_table` delivers one whatever the file format, so that real
recordings load through the same validation as the shipped CSV files. The formats and
what real files of each look like are described in ``docs/formats-recordings.md``:

``.csv``, ``.txt``
    Comma-separated text with a ``# key: value`` comment header
    (:func:`pamident.io.csvio.read_commented_csv`).
``.mat``
    MATLAB v4–v7 (SciPy) and v7.3 (HDF5, h5py) files: vectors, 2-D arrays, structs,
    a rate scalar (:func:`pamident.io.mat.read_mat`).
``.tdms``
    NI TDMS files: one group, waveform timing or a time channel
    (:func:`pamident.io.tdms.read_tdms`).
``.lvm``
    LabVIEW Measurement files: every ``X_Columns`` layout, decimal comma, appended
    segments (:func:`pamident.io.lvm.read_lvm`).

A file's own channel names become pamident's columns through ``map={COLUMN: CHANNEL}``,
and values are converted to the column's unit from the unit the file gives
(``unit_string``, ``Y_Unit_Label``, a ``_kN`` name suffix) or the user declares with
``units={NAME: unit}`` (:mod:`pamident.io.channels`). :func:`describe` lists a file's
channels with units and rates and proposes a mapping.

The frame returned carries ``frame.attrs["format"]`` (``"csv"``, ``"mat"``, ``"tdms"``,
``"lvm"``) and, for text formats whose data rows are contiguous lines,
``frame.attrs["first_line"]``: the file line number of the first data row, so that
callers can name the offending line of a bad value (see :func:`pamident.io.csvio.row_location`).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path

from pamident.errors import DataError, PamidentError
from pamident.io import csvio
from pamident.io.channels import (
    ChannelInfo,
    ChannelMap,
    apply_channel_map,
    column_stem,
    propose_mapping,
    split_unit_suffix,
    warn_conversions,
)
from pamident.io.csvio import coerce_numeric, row_location  # re-exported: callers name file lines
from pamident.io.lvm import END_OF_HEADER as LVM_END_OF_HEADER

__all__ = ["FORMATS", "LVM_END_OF_HEADER", "supported_suffixes", "load_table", "describe",
           "coerce_numeric", "row_location"]

#: Suffix → format name understood by :func:`load_table`.
FORMATS = {".csv": "csv", ".txt": "csv", ".mat": "mat", ".tdms": "tdms", ".lvm": "lvm"}


def supported_suffixes() -> str:
    """Human list of the suffixes :func:`load_table` reads (for error messages)."""
    return ", ".join(FORMATS)


def _format(path: Path) -> str:
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise DataError(f"{path}: unknown file type {path.suffix or '(no suffix)'!r}; "
                        f"pamident reads {supported_suffixes()}")
    try:
        with open(path, "rb"):
            pass
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise DataError(f"{path}: is a folder, expected a {fmt.upper()} file") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    if fmt != "csv" and path.stat().st_size == 0:
        raise DataError(f"{path}: the file is empty")
    return fmt


def _channel_map(map, units) -> ChannelMap:
    if isinstance(map, ChannelMap):
        if units:
            return ChannelMap(map.columns, {**map.units, **dict(units)})
        return map
    return ChannelMap(dict(map or {}), dict(units or {}))


def _read(path: Path, fmt: str, wanted: list[str], usecols, *, group, variable, columns,
          resample):
    """(meta, frame) in the file's own channel names, from the format's reader."""
    if fmt == "csv":
        return csvio.read_commented_csv(path, usecols=usecols)
    try:
        if fmt == "mat":
            from pamident.io.mat import read_mat

            return read_mat(path, variable=variable, columns=columns, wanted=wanted)
        if fmt == "tdms":
            from pamident.io.tdms import read_tdms

            return read_tdms(path, group=group, wanted=wanted, resample=resample)
        from pamident.io.lvm import read_lvm

        return read_lvm(path, group=group, wanted=wanted)
    except PamidentError:
        raise
    except MemoryError:
        raise DataError(f"{path}: the {fmt.upper()} file claims more data than fits in "
                        "memory; it is damaged or truncated") from None
    except Exception as exc:  # a reader met bytes it did not expect: say so in one line
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataError(f"{path}: not a readable {fmt.upper()} file ({first})") from None


def _csv_usecols(path: Path, usecols, cmap: ChannelMap):
    """File columns to parse for the pamident columns ``usecols`` (None: all)."""
    if usecols is None:
        return None
    wanted = set(usecols)
    names = set(wanted)
    names.update(ch for col, ch in cmap.columns.items() if col in wanted)
    stems = {column_stem(c) for c in wanted}
    # "<stem>_<unit>" variants (time_ms for time_s) become the column when read
    with open(path, "rb") as fh:
        for raw in fh:
            line = raw.decode("latin-1")
            if line.startswith("#") or not line.strip():
                continue
            for cell in line.rstrip("\r\n").split(","):
                stem, unit = split_unit_suffix(cell.strip())
                if unit is not None and stem in stems:
                    names.add(cell.strip())
            break
    return names


def load_table(path: str | os.PathLike, numeric: Iterable[str] = (), *,
               group: str | int | None = None, variable: str | None = None,
               columns: Iterable[str] | None = None,
               map: Mapping[str, str] | ChannelMap | None = None,
               units: Mapping[str, str] | None = None,
               usecols: Iterable[str] | None = None, resample: bool = False):
    """Load a table from a CSV, MATLAB, TDMS or LVM file (chosen by the suffix).

    Parameters
    ----------
    path : path-like
        The file.
    numeric : iterable of str
        Columns that must hold numbers; text in one of them raises :class:`~pamident.errors.DataError`
        naming the column and the line (or row). Missing values stay NaN for the caller
        to judge. Columns not present are ignored here (the caller checks presence).
    group : str or int, optional
        TDMS: the group whose channels become columns (default: the first holding the
        channels needed, else the first with data). LVM: the segment (1-based).
    variable : str, optional
        MATLAB: the variable (struct, 2-D array) to read where a file holds several.
    columns : iterable of str, optional
        MATLAB: names of the columns of a 2-D array, in order.
    map : mapping or ChannelMap, optional
        ``{COLUMN: CHANNEL}``: the file channel each pamident column is read from.
    units : mapping, optional
        ``{NAME: unit}``: units of the values (NAME a column, its stem such as
        ``force``, or a file channel), overriding what the file says.
    usecols : iterable of str, optional
        CSV: read only these pamident columns (faster on long records).
    resample : bool
        TDMS: bring channels of slower rates onto the fastest clock instead of leaving
        them out.

    Returns
    -------
    meta : dict of str
        Header metadata (CSV ``# key: value`` lines, MAT scalars/strings, TDMS
        properties, LVM header tags), values as text.
    frame : pandas.DataFrame
        The columns, ``numeric`` ones as float, mapped channels under pamident's names in
        the column's unit. ``attrs``: ``format``, ``first_line``, ``fs_Hz`` (when the file
        gives a rate), ``channels`` (:class:`~pamident.io.channels.ChannelInfo`),
        ``units``, ``conversions``, ``declared``, ``sources``. Each conversion is also
        announced as a :class:`~pamident.errors.DataWarning`.

    Raises
    ------
    DataError
        Unknown suffix, unreadable or empty file, duplicated columns, text in a numeric
        column, a mapped channel missing, a unit of the wrong quantity.
    UsageError
        A malformed map or unit declaration.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "rec.csv")
    >>> with open(path, "w") as fh:
    ...     _ = fh.write("# source: bench test\\ntime_s,acc_g\\n0,0.1\\n0.01,0.2\\n0.02,0.1\\n")
    >>> meta, frame = load_table(path)
    >>> meta["source"], frame.columns.tolist()
    ('bench test', ['time_s', 'acc_g'])
    """
    path = Path(path)
    numeric = list(numeric)
    cmap = _channel_map(map, units)
    fmt = _format(path)
    wanted = list(dict.fromkeys([*cmap.wanted_channels(), *numeric]))
    meta, frame = _read(path, fmt, wanted, _csv_usecols(path, usecols, cmap) if fmt == "csv"
                        else None, group=group, variable=variable,
                        columns=list(columns) if columns is not None else None,
                        resample=resample)
    if frame.empty or len(frame.columns) == 0:
        raise DataError(f"{path}: holds no table (no columns of equal length found)")
    if not frame.attrs.get("channels"):
        frame.attrs["channels"] = [ChannelInfo(str(c), frame.attrs.get("units", {}).get(str(c)),
                                               None, int(len(frame))) for c in frame.columns]
    frame = apply_channel_map(frame, cmap, str(path))
    warn_conversions(frame, str(path))
    coerce_numeric(frame, numeric, path)
    frame.attrs["format"] = fmt
    return meta, frame


def describe(path: str | os.PathLike, *, group: str | int | None = None,
             variable: str | None = None, columns: Iterable[str] | None = None,
             map: Mapping[str, str] | ChannelMap | None = None,
             units: Mapping[str, str] | None = None) -> dict:
    """What a recording holds, and how its channels could become pamident's columns.

    Parameters
    ----------
    path : path-like
        The file.
    group, variable, columns : optional
        As for :func:`load_table`.
    map, units : optional
        As for :func:`load_table`; the proposal keeps what they name.

    Returns
    -------
    dict
        ``format``; ``fs_Hz`` (the file's rate, or the time column's, None when neither);
        ``samples``; ``channels``: the file's own channels, each with ``name``, ``unit``,
        ``fs_Hz``, ``samples``, ``group``; ``proposal``: ``map`` (``{COLUMN: CHANNEL}``),
        ``units``, ``unassigned`` channels and ``notes``; ``groups`` (TDMS groups, when
        there are several); ``meta`` (the header, as text).
    """
    from pamident.io.sampling import clock

    path = Path(path)
    cmap = _channel_map(map, units)
    fmt = _format(path)
    meta, frame = _read(path, fmt, cmap.wanted_channels(), None, group=group,
                        variable=variable, columns=list(columns) if columns is not None
                        else None, resample=False)
    infos = list(frame.attrs.get("channels") or [])
    file_units = frame.attrs.get("units", {})
    if not infos:
        infos = [ChannelInfo(str(c), file_units.get(str(c)), None, int(len(frame)))
                 for c in frame.columns]
    fs = frame.attrs.get("fs_Hz")
    time_col = "time_s" if "time_s" in frame.columns else None
    if fs is None and time_col is not None:
        try:
            import numpy as np

            fs = clock(np.asarray(frame[time_col], dtype=float), str(path)).fs_Hz
        except (DataError, ValueError, TypeError):
            fs = None
    listed = [i for i in infos if i.name != "time_s" or fmt == "csv"]
    proposal = propose_mapping(listed, have_time=time_col is not None and fmt != "csv")
    for col, ch in cmap.columns.items():
        proposal["map"][col] = ch
        if ch in proposal["unassigned"]:
            proposal["unassigned"].remove(ch)
    proposal["units"].update({k: v for k, v in cmap.units.items()})
    if time_col is not None and fmt != "csv":
        proposal["map"].setdefault("time_s", "time_s")
    out = {"format": fmt, "fs_Hz": float(fs) if fs else None, "samples": int(len(frame)),
           "channels": [i.to_dict() for i in infos], "proposal": proposal,
           "meta": {str(k): str(v) for k, v in meta.items()}}
    if frame.attrs.get("groups") and len(frame.attrs["groups"]) > 1:
        out["groups"] = list(frame.attrs["groups"])
    return out

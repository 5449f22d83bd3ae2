"""Read a table of measurements from CSV, MATLAB, NI TDMS or LabVIEW LVM files.

Every reader of pamident (the muscle force tests of docs/formats.md#pam-forces-csv, the
passive loop, time series) asks for a table — named columns of equal length plus a metadata dict — and
:func:`load_table` delivers one whatever the file format, so that real recordings load
through the same validation as the shipped CSV files:

``.csv``, ``.txt``
    Comma-separated text with a ``# key: value`` comment header
    (:func:`pamident.io.csvio.read_commented_csv`).
``.mat``
    MATLAB v5/v7 files (:func:`scipy.io.loadmat`) [1]_. Variables that are 1-D vectors
    of one common length become columns; scalars and strings go into the metadata.
    v7.3 files are HDF5 containers that SciPy cannot read: they are refused with a
    message to re-save them with ``save(..., '-v7')``.
``.tdms``
    NI TDMS files (npTDMS, ``TdmsFile.read``) [2]_. The channels of one group become
    columns; file, group and channel properties go into the metadata
    (channel properties as ``"<channel>.<property>"``).
``.lvm``
    LabVIEW Measurement files [3]_: a file header and segment headers, each closed by
    an ``***End_of_Header***`` line, then a row of channel names and the data. The
    ``X_Value`` column (the x axis LabVIEW writes first) becomes ``time_s``.

The frame returned carries ``frame.attrs["format"]`` (``"csv"``, ``"mat"``, ``"tdms"``,
``"lvm"``) and, for text formats whose data rows are contiguous lines,
``frame.attrs["first_line"]``: the file line number of the first data row, so that
callers can name the offending line of a bad value (see :func:`pamident.io.csvio.row_location`).

References
----------
.. [1] SciPy, ``scipy.io.loadmat``, https://docs.scipy.org/doc/scipy/reference/generated/scipy.io.loadmat.html
.. [2] npTDMS documentation, https://nptdms.readthedocs.io
.. [3] National Instruments, "Specification for the LabVIEW Measurement File (.lvm)",
   NI tutorial 4139.
"""

from __future__ import annotations

import os
from collections import Counter
from pathlib import Path
from typing import Iterable

import numpy as np

from pamident.errors import DataError, RunError
from pamident.io import csvio
from pamident.io.csvio import coerce_numeric, row_location  # re-exported: callers name file lines

__all__ = ["FORMATS", "LVM_END_OF_HEADER", "supported_suffixes", "load_table"]

#: Suffix → format name understood by :func:`load_table`.
FORMATS = {".csv": "csv", ".txt": "csv", ".mat": "mat", ".tdms": "tdms", ".lvm": "lvm"}

#: The line that closes every header block of a LabVIEW Measurement file.
LVM_END_OF_HEADER = "***End_of_Header***"


def supported_suffixes() -> str:
    """Human list of the suffixes :func:`load_table` reads (for error messages)."""
    return ", ".join(FORMATS)


def load_table(path: str | os.PathLike, numeric: Iterable[str] = (), *, group: str | None = None):
    """Load a table from a CSV, MATLAB, TDMS or LVM file (chosen by the suffix).

    Parameters
    ----------
    path : path-like
        The file.
    numeric : iterable of str
        Columns that must hold numbers; text in one of them raises :class:`~pamident.errors.DataError`
        naming the column and the line (or row). Missing values stay NaN for the caller
        to judge. Columns not present are ignored here (the caller checks presence).
    group : str, optional
        TDMS only: the group whose channels become columns (default: the first group
        that has channels).

    Returns
    -------
    meta : dict of str
        Header metadata (CSV ``# key: value`` lines, MAT scalars/strings, TDMS
        properties, LVM header tags), values as text.
    frame : pandas.DataFrame
        The columns, ``numeric`` ones as float.

    Raises
    ------
    DataError
        Unknown suffix, unreadable or empty file, duplicated columns, text in a numeric
        column, MATLAB v7.3 file.
    """
    path = Path(path)
    numeric = list(numeric)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise DataError(
            f"{path}: unknown file type {path.suffix or '(no suffix)'!r}; "
            f"pamident reads {supported_suffixes()}"
        )
    if fmt == "csv":
        meta, frame = csvio.read_commented_csv(path, numeric=numeric)
    else:
        if not path.exists():
            raise DataError(f"{path}: no such file")
        if path.is_dir():
            raise DataError(f"{path}: is a folder, expected a {fmt.upper()} file")
        if path.stat().st_size == 0:
            raise DataError(f"{path}: the file is empty")
        reader = {"mat": _load_mat, "tdms": _load_tdms, "lvm": _load_lvm}[fmt]
        meta, frame = reader(path, numeric=numeric, group=group)
        if frame.empty or len(frame.columns) == 0:
            raise DataError(f"{path}: holds no table (no columns of equal length found)")
        coerce_numeric(frame, numeric, path)
    frame.attrs["format"] = fmt
    return meta, frame


# -- shared helpers ----------------------------------------------------------------------
def _text(value) -> str:
    """A metadata value as one line of text."""
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            value = value.item()
        elif value.dtype.kind in "US":
            value = " ".join(str(v).strip() for v in value.ravel())
        else:
            value = " ".join(str(v) for v in value.ravel().tolist())
    if isinstance(value, np.generic):
        value = value.item()
    return " ".join(str(value).split())


def _columns_of_one_length(path: Path, vectors: dict[str, np.ndarray], numeric, what: str):
    """Pick the vectors sharing one length as columns; describe the others for the metadata.

    The length is that of the requested ``numeric`` columns when any are present,
    otherwise the length most vectors share (ties: the longer), so that a long data
    record wins over short auxiliary vectors.
    """
    import pandas as pd

    lengths = {name: len(v) for name, v in vectors.items()}
    wanted = [lengths[c] for c in numeric if c in lengths]
    pool = wanted if wanted else list(lengths.values())
    if not pool:
        return pd.DataFrame(), {}
    counts = Counter(pool)
    n = max(counts, key=lambda k: (counts[k], k))
    columns = {name: v for name, v in vectors.items() if len(v) == n}
    others = {name: f"{what} of {len(v)} values (not a column: the table has {n} rows)"
              for name, v in vectors.items() if len(v) != n}
    frame = pd.DataFrame({name: _plain_column(v) for name, v in columns.items()})
    return frame, others


def _plain_column(v: np.ndarray) -> np.ndarray:
    """Strings stripped (MATLAB pads char matrices), numbers left as they are."""
    if v.dtype.kind in "USO":
        return np.array([x.strip() if isinstance(x, str) else x for x in v.tolist()], dtype=object)
    return v


# -- MATLAB ------------------------------------------------------------------------------
def _load_mat(path: Path, numeric, group=None):
    import scipy.io

    try:
        data = scipy.io.loadmat(path, squeeze_me=True, chars_as_strings=True)
    except NotImplementedError:
        raise DataError(
            f"{path}: is a MATLAB v7.3 (HDF5) file, which SciPy cannot read; "
            "re-save it in MATLAB with save(FILE, VARS..., '-v7')"
        ) from None
    except Exception as exc:  # scipy raises ValueError/TypeError/OSError on foreign bytes
        first = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise DataError(f"{path}: not a readable MATLAB .mat file ({first})") from None
    meta: dict[str, str] = {}
    vectors: dict[str, np.ndarray] = {}
    skipped: dict[str, str] = {}
    for name, value in data.items():
        if name.startswith("__"):
            continue
        if isinstance(value, np.ndarray) and value.dtype.names is None and value.ndim == 1:
            vectors[name] = value
        elif isinstance(value, np.ndarray) and value.ndim >= 2:
            skipped[name] = f"{'x'.join(map(str, value.shape))} array (not a column)"
        elif isinstance(value, np.ndarray) and value.dtype.names is not None:
            skipped[name] = "struct (not a column; store its fields as separate variables)"
        else:
            meta[name] = _text(value)
    frame, others = _columns_of_one_length(path, vectors, numeric, "vector")
    meta.update(others)
    meta.update(skipped)
    return meta, frame


# -- NI TDMS -----------------------------------------------------------------------------
def _load_tdms(path: Path, numeric, group=None):
    try:
        from nptdms import TdmsFile
    except ImportError:  # pragma: no cover - npTDMS is in the pinned environment
        raise RunError(
            f"{path}: reading .tdms files needs the npTDMS package (pip install npTDMS)"
        ) from None
    try:
        tdms = TdmsFile.read(path)
    except Exception as exc:  # npTDMS raises ValueError/KeyError/struct.error on bad bytes
        first = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise DataError(f"{path}: not a readable TDMS file ({first})") from None
    groups = tdms.groups()
    if group is not None:
        chosen = [g for g in groups if g.name == group]
        if not chosen:
            names = ", ".join(repr(g.name) for g in groups) or "none"
            raise DataError(f"{path}: has no TDMS group {group!r} (groups: {names})")
        grp = chosen[0]
    else:
        with_channels = [g for g in groups if g.channels()]
        if not with_channels:
            raise DataError(f"{path}: the TDMS file has no channels")
        grp = with_channels[0]
    meta = {str(k): _text(v) for k, v in tdms.properties.items()}
    meta.update({str(k): _text(v) for k, v in grp.properties.items()})
    meta["tdms_group"] = grp.name
    vectors: dict[str, np.ndarray] = {}
    for ch in grp.channels():
        vectors[ch.name] = np.asarray(ch[:])
        for k, v in ch.properties.items():
            meta[f"{ch.name}.{k}"] = _text(v)
    frame, others = _columns_of_one_length(path, vectors, numeric, "channel")
    meta.update(others)
    # A waveform record carries its sampling step as a property rather than a time
    # channel; give it the time axis the time-series readers expect.
    if "time_s" not in frame.columns and len(frame.columns):
        increments = {ch.properties.get("wf_increment") for ch in grp.channels()
                      if ch.name in frame.columns}
        if len(increments) == 1 and None not in increments:
            first = next(ch for ch in grp.channels() if ch.name in frame.columns)
            frame.insert(0, "time_s", np.asarray(first.time_track(), dtype=float))
    return meta, frame


# -- LabVIEW LVM -------------------------------------------------------------------------
def _load_lvm(path: Path, numeric, group=None):
    import pandas as pd

    raw = path.read_bytes()
    if b"\x00" in raw[:8192]:
        raise DataError(f"{path}: looks like a binary file, expected a LabVIEW .lvm text file")
    text = raw.decode("utf-8-sig", errors="replace") if raw.strip() else ""
    if not text.strip():
        raise DataError(f"{path}: the file is empty")
    lines = text.splitlines()
    ends = [i for i, line in enumerate(lines) if line.strip().startswith(LVM_END_OF_HEADER)]
    if not ends:
        raise DataError(
            f"{path}: no {LVM_END_OF_HEADER} line; not a LabVIEW Measurement (.lvm) file"
        )
    # The Separator tag is written with the separator itself: "Separator<TAB>Tab".
    tag = next((line for line in lines[: ends[0]] if line.startswith("Separator")), "Separator\t")
    sep = "," if tag[len("Separator"):len("Separator") + 1] == "," else "\t"
    header = _lvm_tags([[c.strip() for c in line.split(sep)] for line in lines[: ends[0]]])
    decimal = header.get("Decimal_Separator", ".").strip() or "."
    if sep == "," and decimal == ",":
        raise DataError(f"{path}: comma used both as separator and decimal mark; cannot parse")
    meta = {k: v for k, v in header.items()}

    # Segments: after every End_of_Header comes either a segment header (tags, closed by
    # the next End_of_Header) or a row of channel names followed by data lines (which
    # may run into the next segment's header).
    tables = []
    first_line = None
    bounds = ends + [len(lines)]
    for k, start in enumerate(ends):
        block = [[c.strip() for c in row.split(sep)] for row in lines[start + 1: bounds[k + 1]]]
        head = next((j for j in range(len(block) - 1)
                     if any(block[j]) and not _lvm_is_data(block[j], decimal)
                     and _lvm_is_data(block[j + 1], decimal)), None)
        if head is None:
            for key, value in _lvm_tags(block).items():
                meta.setdefault(f"segment.{key}", value)
            continue
        rows = []
        for cells in block[head + 1:]:
            if not any(cells):
                continue
            if not _lvm_is_data(cells, decimal):
                break
            rows.append(cells)
        if first_line is None:
            first_line = start + 1 + head + 2
        tables.append((block[head], rows))
    if not tables:
        raise DataError(f"{path}: the LabVIEW file has a header but no data")
    names = tables[0][0]
    if any(t[0] != names for t in tables[1:]):
        raise DataError(f"{path}: the LabVIEW segments have different channels; export one segment")
    rows = [r for t in tables for r in t[1]]
    if not rows:
        raise DataError(f"{path}: the LabVIEW file has a header but no data rows")
    while names and names[-1] == "":
        names = names[:-1]  # LabVIEW ends lines with a separator
    width = len(names)
    for i, r in enumerate(rows):
        if any(r[width:]):
            raise DataError(
                f"{path}: data row {i + 1} has more values than the {width} channel names"
            )
    cells = [(r + [""] * width)[:width] for r in rows]
    frame = pd.DataFrame(cells, columns=[f"_{i}" for i in range(width)])
    if decimal != ".":
        frame = frame.apply(lambda s: s.str.replace(decimal, ".", regex=False))
    frame = frame.replace("", np.nan)
    for col in frame.columns:
        # LabVIEW channels are numbers: convert every column that parses completely.
        converted = pd.to_numeric(frame[col], errors="coerce")
        if (converted.notna() == frame[col].notna()).all():
            frame[col] = converted.astype(float)
    frame, names = _lvm_x_columns(path, frame, names)
    if "Comment" in names and frame[frame.columns[names.index("Comment")]].isna().all():
        frame = frame.drop(columns=frame.columns[names.index("Comment")])
        names.remove("Comment")
    seen: set[str] = set()
    dups = sorted({c for c in names if c in seen or seen.add(c)})
    if dups:
        raise DataError(f"{path}: duplicated column(s) {', '.join(dups)}; keep one of each")
    frame.columns = names
    frame.attrs["first_line"] = first_line if len(tables) == 1 else None
    return meta, frame


def _lvm_tags(rows) -> dict[str, str]:
    """Header rows split into cells, ``[tag, value, value, ...]`` → {tag: "value value ..."}."""
    tags: dict[str, str] = {}
    for cells in rows:
        if cells and cells[0] and cells[0] != LVM_END_OF_HEADER:
            tags[cells[0]] = " ".join(c for c in cells[1:] if c)
    return tags


def _lvm_is_data(cells, decimal: str) -> bool:
    """A data line: its first cell is a number (LabVIEW writes the x value or channel 0 first)."""
    if not cells or not cells[0]:
        return False
    try:
        float(cells[0].replace(decimal, "."))
    except ValueError:
        return False
    return True


def _lvm_x_columns(path: Path, frame, names):
    """``X_Value`` → ``time_s``; repeated x columns (X_Columns = Multi) must agree and go."""
    names = list(names)
    xs = [i for i, n in enumerate(names) if n == "X_Value"]
    if not xs:
        return frame, names
    first = frame.iloc[:, xs[0]]
    for i in xs[1:]:
        if not frame.iloc[:, i].equals(first):
            raise DataError(
                f"{path}: the LabVIEW channels have different X_Value axes; export them with one x column"
            )
    keep = [i for i in range(len(names)) if i not in xs[1:]]
    frame = frame.iloc[:, keep]
    names = [names[i] for i in keep]
    names[names.index("X_Value")] = "time_s"
    return frame, names

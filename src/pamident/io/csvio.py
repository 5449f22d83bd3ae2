"""CSV files with a ``# key: value`` comment header (docs/formats.md#commented-csv).

Both the muscle force measurements and the time series use this layout::

    # source: synthetic, pamident synth --seed 1
    # d_m_mm: 10
    pressure_bar,displacement_mm,force_N
    1.0,-18.0,-40.2
    ...

This module reads and writes such files and checks what every reader needs checked
(empty or binary file, duplicated columns, text in numeric columns). What a particular
file must contain is checked by the reader of that file.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable, Mapping
from pathlib import Path

from pamident.errors import DataError
from pamident.io import outputs

__all__ = ["parse_header", "read_commented_csv", "row_location", "coerce_numeric",
           "format_header", "write_commented_csv"]

#: Bytes of a file inspected to tell text from binary.
_SNIFF_BYTES = 8192


def _check_file(path: Path) -> None:
    """Refuse a missing path, a folder, an empty or binary file (reading 8 KiB at most)."""
    if not path.exists():
        raise DataError(f"{path}: no such file")
    if path.is_dir():
        raise DataError(f"{path}: is a folder, expected a CSV file")
    with open(path, "rb") as fh:
        head = fh.read(_SNIFF_BYTES)
        if not head.strip():
            rest = head + fh.read()
            if not rest.strip():
                raise DataError(f"{path}: the file is empty")
            head = rest[:_SNIFF_BYTES]
    if b"\x00" in head:
        raise DataError(f"{path}: looks like a binary file, expected a CSV text file")


def _pandas_encoding(path: Path, encoding: str) -> str:
    """The codec to hand pandas: plain UTF-8 unless the file starts with a byte-order mark."""
    if encoding != "utf-8-sig":
        return encoding
    with open(path, "rb") as fh:
        return "utf-8-sig" if fh.read(3) == b"\xef\xbb\xbf" else "utf-8"


def _head(path: Path, encoding: str):
    """(comment lines, number of leading comment/blank lines, the column-heading line)."""
    comments, n = [], 0
    with open(path, encoding=encoding, newline="") as fh:
        for line in fh:
            if line.startswith("#") or not line.strip():
                if line.startswith("#"):
                    comments.append(line.rstrip("\r\n"))
                n += 1
                continue
            return comments, n, line.rstrip("\r\n")
    return comments, n, None


def parse_header(lines: Iterable[str]) -> dict[str, str]:
    """Parse ``# key: value`` comment lines into a dict (other comments are ignored).

    Parameters
    ----------
    lines : iterable of str
        Comment lines, with or without the leading ``#``.

    Returns
    -------
    dict of str
        Key → value, both stripped; a later line overrides an earlier one.

    Examples
    --------
    >>> parse_header(["# d_m_mm: 10", "# source: rig 2, 2026-03-04", "# a plain comment"])
    {'d_m_mm': '10', 'source': 'rig 2, 2026-03-04'}
    """
    meta: dict[str, str] = {}
    for line in lines:
        body = line.lstrip("#").strip()
        if ":" in body:
            key, value = body.split(":", 1)
            key = key.strip()
            if key:
                meta[key] = value.strip()
    return meta


def read_commented_csv(path: str | os.PathLike, numeric: Iterable[str] = (), *,
                       usecols: Iterable[str] | None = None):
    """Read a CSV file with an optional ``# key: value`` header.

    Parameters
    ----------
    path : path-like
        The file.
    numeric : iterable of str
        Columns that must be numeric; text in any of them raises :class:`~pamident.errors.DataError`
        naming the column and the first offending line. NaN/empty cells are kept
        (as NaN) for the caller to judge.
    usecols : iterable of str, optional
        Read only these columns (those present; default all). Parsing fewer columns is
        what makes a long record quick to load.

    Returns
    -------
    meta : dict of str
        The header's key/value pairs.
    frame : pandas.DataFrame
        The table, with column names stripped of surrounding white space.
    """
    import pandas as pd

    path = Path(path)
    _check_file(path)
    encoding = "utf-8-sig"
    for attempt in ("utf-8-sig", "latin-1"):
        try:
            encoding = attempt
            comments, n_comment, heading = _head(path, encoding)
            break
        except UnicodeDecodeError:
            continue
    meta = parse_header(comments)
    if heading is None:
        raise DataError(f"{path}: has a header but no table")
    header_cells = [c.strip() for c in heading.split(",")]
    dups = sorted(c for c, n in Counter(header_cells).items() if n > 1)
    if dups:
        raise DataError(f"{path}: duplicated column(s) {', '.join(dups)}; keep one of each")
    keep = None
    if usecols is not None:
        wanted = set(usecols)
        if wanted & set(header_cells):
            keep = lambda name: str(name).strip() in wanted  # noqa: E731 - pandas takes a callable
        # nothing asked for is here: read all, the caller names what is missing
    # Comment lines are skipped by the parser itself ("#"), blank lines too: no skiprows,
    # which would take pandas off its fast path.
    options = dict(comment="#", usecols=keep, skipinitialspace=", " in heading)
    for attempt in (encoding, "latin-1"):
        try:
            frame = pd.read_csv(path, **options, encoding=_pandas_encoding(path, attempt))
            break
        except UnicodeDecodeError:
            if attempt == "latin-1":  # pragma: no cover - latin-1 decodes any bytes
                raise DataError(f"{path}: not a text file") from None
        except pd.errors.ParserError as exc:
            first = str(exc).splitlines()[0]
            raise DataError(f"{path}: not a well-formed CSV table ({first})") from None
        except pd.errors.EmptyDataError:
            raise DataError(f"{path}: has a header but no table") from None
    frame.columns = [str(c).strip() for c in frame.columns]
    if frame.empty:
        raise DataError(f"{path}: the table has a header row but no data rows")
    frame.attrs["first_line"] = n_comment + 2
    coerce_numeric(frame, numeric, path)
    return meta, frame


def row_location(frame, i: int) -> str:
    """Where data row ``i`` of a loaded table is, in words: ``"line 17"`` or ``"data row 5"``.

    Parameters
    ----------
    frame : pandas.DataFrame
        A loaded table; ``frame.attrs["first_line"]``, when the loader knew the file line
        of the first row, turns the row into a file line.
    i : int
        Row position (0-based).
    """
    first = frame.attrs.get("first_line") if hasattr(frame, "attrs") else None
    if first is not None:
        return f"line {int(first) + int(i)}"
    return f"data row {int(i) + 1}"


def coerce_numeric(frame, numeric: Iterable[str], source) -> None:
    """Make the ``numeric`` columns of ``frame`` float, in place.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (columns not present are skipped).
    numeric : iterable of str
        Columns that must hold numbers; empty cells and ``nan`` become NaN.
    source : str or path-like
        Named in the message.

    Raises
    ------
    DataError
        Text in a numeric column, naming the column and the line (:func:`row_location`).
    """
    import pandas as pd

    for col in numeric:
        if col not in frame.columns:
            continue
        values = frame[col]
        if pd.api.types.is_numeric_dtype(values):  # already numbers: nothing to check
            if values.dtype != float:
                frame[col] = values.astype(float)
            continue
        converted = pd.to_numeric(values, errors="coerce")
        text = values.astype(str).str.strip()
        bad = converted.isna() & values.notna() & (text != "") & (text.str.lower() != "nan")
        if bad.any():
            i = int(bad.to_numpy().nonzero()[0][0])
            raise DataError(
                f"{source}: column {col!r} has text {str(values.iloc[i])!r} on "
                f"{row_location(frame, i)}; it must hold numbers only"
            )
        frame[col] = converted.astype(float)


def format_header(meta: Mapping[str, object]) -> str:
    """The ``# key: value`` lines for ``meta`` (values made single-line).

    Parameters
    ----------
    meta : mapping
        Header entries; values are converted with ``str``.
    """
    out = []
    for key, value in meta.items():
        text = " ".join(str(value).split())
        out.append(f"# {key}: {text}\n")
    return "".join(out)


def write_commented_csv(path: str | os.PathLike, frame,
                        meta: Mapping[str, object] | Iterable[tuple[str, object]] = (),
                        float_format: str = "%.6g") -> Path:
    """Write ``frame`` with a ``# key: value`` header to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        Destination file.
    frame : pandas.DataFrame
        The table (written without its index).
    meta : mapping, optional
        Header entries (see :func:`format_header`).
    float_format : str
        printf-style format of floats.

    The output is byte-for-byte reproducible for the same inputs (fixed float format,
    ``\\n`` line endings, no index).
    """
    body = frame.to_csv(index=False, float_format=float_format, lineterminator="\n")
    return outputs.write_text(path, format_header(dict(meta)) + body)

"""LabVIEW Measurement files (``.lvm``), as LabVIEW's *Write To Measurement File* writes them.

An LVM file is text [1]_: a file header (``LabVIEW Measurement``, ``Separator``,
``Decimal_Separator``, ``X_Columns``, ...) closed by an ``***End_of_Header***`` line, then
one or more segments, each a segment header (``Channels``, ``Samples``, ``Y_Unit_Label``,
``X_Dimension``, ``X0``, ``Delta_X`` — one cell per channel) closed the same way, a row of
column headings and the data rows. What real files do, and this reader handles:

* ``X_Columns`` ``No``: no x values — every data row starts with an empty cell under the
  ``X_Value`` heading, and the time axis is ``X0 + k·Delta_X``;
  ``One``: one ``X_Value`` column; ``Multi``: an ``X_Value`` column before every channel
  (the per-channel header cells then sit under the x columns).
* ``Decimal_Separator`` ``,`` (or the tag missing: ``.``); header text in UTF-8,
  cp1252 or Latin-1 (``°C``, ``Pressão``).
* Several segments appended to one file, each with its own header: segments with the same
  channels are joined (``attrs["segments"]`` holds the first row of each), others are
  chosen with ``group=`` (``2`` or ``"segment 2"``) or by the channels asked for.
* A ``Samples`` count that disagrees with the rows that follow (the rows win; the
  metadata says so), channels with no values (dropped, listed in the metadata), and the
  ``Comment`` column (kept as text when it holds any, dropped when empty).

The rate is taken from ``Delta_X`` as printed (``0.000977`` is read as 1024 Hz, see
:func:`pamident.io.sampling.rate_from_step`); units from ``Y_Unit_Label``.

References
----------
.. [1] National Instruments, "Specification for the LabVIEW Measurement File (.lvm)",
   NI tutorial 4139.
"""

from __future__ import annotations

import io
from collections import Counter
from pathlib import Path

import numpy as np

from pamident.errors import DataError
from pamident.io.channels import ChannelInfo
from pamident.io.sampling import rate_from_step

__all__ = ["END_OF_HEADER", "read_lvm", "decode_text"]

#: The line that closes every header block of a LabVIEW Measurement file.
END_OF_HEADER = "***End_of_Header***"

#: Tags of a segment header whose cells are one per channel.
_PER_CHANNEL = ("Samples", "Date", "Time", "Y_Unit_Label", "X_Dimension", "X0", "Delta_X")


def decode_text(raw: bytes, path) -> tuple[str, str]:
    """Text of a file and the encoding it was in: UTF-8, else cp1252, else Latin-1.

    Parameters
    ----------
    raw : bytes
        The file's bytes.
    path : path-like
        Named in messages.
    """
    if b"\x00" in raw[:8192]:
        raise DataError(f"{path}: looks like a binary file, expected a text file")
    for encoding in ("utf-8-sig", "cp1252", "latin-1"):
        try:
            return raw.decode(encoding), encoding.replace("-sig", "")
        except UnicodeDecodeError:
            continue
    raise DataError(f"{path}: not a text file")  # pragma: no cover - latin-1 decodes any bytes


def _is_number(cell: str, decimal: str) -> bool:
    try:
        float(cell.replace(decimal, ".") if decimal != "." else cell)
    except ValueError:
        return False
    return True


def _is_data(line: str, sep: str, decimal: str) -> bool:
    """A data row: its first cell is a number, or empty (X_Columns = No) before a number."""
    cells = line.split(sep, 2)
    first = cells[0].strip()
    if first:
        return _is_number(first, decimal)
    return len(cells) > 1 and bool(cells[1].strip()) and _is_number(cells[1].strip(), decimal)


def _tags(lines, sep: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for line in lines:
        cells = [c.strip() for c in line.split(sep)]
        if cells and cells[0] and not cells[0].startswith(END_OF_HEADER):
            out.setdefault(cells[0], cells[1:])
    return out


def _blocks(lines, sep, decimal):
    """Header blocks and the data sections after them: [(header lines, body start, body end)]."""
    ends = [i for i, line in enumerate(lines) if line.startswith(END_OF_HEADER)]
    blocks: list[list] = []  # [header lines, body start, body end]
    prev = 0
    for e in ends:
        start = e
        while start > prev and lines[start - 1].strip() and not _is_data(lines[start - 1], sep, decimal):
            start -= 1
        if blocks:  # the previous block's data end where this header starts
            blocks[-1][2] = start
        blocks.append([lines[start:e], e + 1, len(lines)])
        prev = e + 1
    return blocks


def read_lvm(path, *, group=None, wanted=()):
    """Read a LabVIEW Measurement file into a table of its channels.

    Parameters
    ----------
    path : path-like
        The ``.lvm`` file.
    group : int or str, optional
        The segment to read (``2`` or ``"segment 2"``, 1-based); default: all segments
        with the same channels joined, or the first segment holding ``wanted``.
    wanted : iterable of str
        Channel names the caller needs (to choose a segment).

    Returns
    -------
    meta : dict of str
        File header tags, ``segment.*`` tags, ``encoding``, notes on empty channels and
        header counts that disagree with the rows.
    frame : pandas.DataFrame
        One column per channel (the file's headings; ``time_s`` for the x axis when it is
        time), numbers as float, a ``Comment`` column as text when it holds any.
        ``attrs``: ``units`` (``Y_Unit_Label`` per channel), ``channels``
        (:class:`~pamident.io.channels.ChannelInfo` list), ``fs_Hz`` (from ``Delta_X``),
        ``first_line`` (file line of the first row, single-segment files), ``segments``.
    """
    path = Path(path)
    text, encoding = decode_text(path.read_bytes(), path)
    if not text.strip():
        raise DataError(f"{path}: the file is empty")
    lines = text.splitlines()
    if not any(line.startswith(END_OF_HEADER) for line in lines[:400]) and \
            not any(line.startswith(END_OF_HEADER) for line in lines):
        raise DataError(f"{path}: no {END_OF_HEADER} line; not a LabVIEW Measurement (.lvm) file")
    head_end = next(i for i, line in enumerate(lines) if line.startswith(END_OF_HEADER))
    tag = next((ln for ln in lines[:head_end] if ln.startswith("Separator")), "Separator\tTab")
    sep = "," if tag[len("Separator"):len("Separator") + 1] == "," else "\t"
    header = {k: " ".join(c for c in v if c) for k, v in _tags(lines[:head_end], sep).items()}
    decimal = header.get("Decimal_Separator", ".").strip() or "."
    if sep == "," and decimal == ",":
        raise DataError(f"{path}: comma used both as separator and decimal mark; cannot parse")
    meta = {**header, "encoding": encoding}

    segments: list[dict] = []
    for hlines, b0, b1 in _blocks(lines, sep, decimal):
        tags = _tags(hlines, sep)
        if hlines and hlines[0].startswith("LabVIEW Measurement"):
            continue  # a file header (also one repeated where a file was appended to)
        body = [i for i in range(b0, b1) if lines[i].strip()]
        seg = _segment(path, lines, body, tags, sep, decimal, len(segments) + 1)
        if seg is None:
            for key, cells in tags.items():
                meta.setdefault(f"segment.{key}", " ".join(c for c in cells if c))
            continue
        segments.append(seg)
    if not segments:
        raise DataError(f"{path}: the LabVIEW file has a header but no data rows")
    chosen = _choose(path, segments, group, list(wanted))
    return _assemble(path, meta, chosen, len(segments))


def _segment(path, lines, body, tags, sep, decimal, number):
    """One segment's table, or None when the block holds no data rows."""
    import pandas as pd

    if not body:
        return None
    first = body[0]
    names_given = not _is_data(lines[first], sep, decimal)
    rows = body[1:] if names_given else body
    if not rows:
        return None
    bad = next((i for i in rows if not _is_data(lines[i], sep, decimal)), None)
    if bad is not None:
        raise DataError(f"{path}: line {bad + 1} of the LabVIEW data is neither a data row "
                        f"nor a header: {lines[bad][:60]!r}")
    names = [c.strip() for c in lines[first].split(sep)] if names_given else []
    while names and names[-1] == "":
        names.pop()
    n_channels = int(float(tags.get("Channels", ["0"])[0] or 0)) if tags.get("Channels") else 0
    if not names:
        width = lines[rows[0]].count(sep) + 1
        # no headings row: LabVIEW's own default names, after the x column
        names = ["X_Value"] + ["Untitled" if j == 0 else f"Untitled {j}"
                               for j in range(max(n_channels, width - 1))]
    width = len(names)
    block = "\n".join(lines[i] for i in rows)
    try:
        frame = pd.read_csv(io.StringIO(block), sep=sep, header=None, names=range(width + 2),
                            decimal=decimal, quoting=3, skip_blank_lines=True, engine="c",
                            low_memory=False)
    except (pd.errors.ParserError, ValueError) as exc:
        first_err = str(exc).splitlines()[0]
        raise DataError(f"{path}: LabVIEW segment {number} has a row with more values than "
                        f"its {width} column headings ({first_err})") from None
    extra = frame.iloc[:, width:]
    if extra.notna().any().any():
        i = int(np.argmax(extra.notna().any(axis=1).to_numpy()))
        raise DataError(f"{path}: line {rows[i] + 1} has more values than the {width} column "
                        "headings of its segment")
    frame = frame.iloc[:, :width]
    frame.columns = range(width)
    first_line = rows[0] + 1 if rows[-1] - rows[0] == len(rows) - 1 else None
    return {"number": number, "names": names, "frame": frame, "tags": tags,
            "first_line": first_line, "rows": len(rows)}


def _choose(path, segments, group, wanted):
    """The segments to read: asked for, holding the wanted channels, or all alike."""
    labels = ", ".join(f"segment {s['number']} ({_describe(s)})" for s in segments)
    if group is not None:
        text = str(group).strip().lower().removeprefix("segment").strip()
        try:
            k = int(text)
        except ValueError:
            raise DataError(f"{path}: group {group!r} of an LVM file must be a segment "
                            f"number; the file holds {labels}") from None
        if not 1 <= k <= len(segments):
            raise DataError(f"{path}: no segment {k}; the file holds {labels}")
        return [segments[k - 1]]
    same = [s for s in segments if s["names"] == segments[0]["names"]]
    if len(same) == len(segments):
        return segments
    if wanted:
        holding = [s for s in segments if all(w in s["names"] for w in wanted)]
        if holding:
            return [s for s in holding if s["names"] == holding[0]["names"]]
    raise DataError(f"{path}: the segments have different channels ({labels}); choose one "
                    "with group=N (--group N)")


def _describe(seg) -> str:
    names = [n for n in seg["names"] if n not in ("X_Value", "Comment")]
    shown = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    return f"{seg['rows']} rows: {shown}"


def _per_channel(tags, key, m, multi):
    cells = tags.get(key, [])
    j = 2 * m if multi else m
    return cells[j].strip() if j < len(cells) else ""


def _assemble(path, meta, segments, n_segments):
    """Join the chosen segments into one table with a time axis and channel units."""
    import pandas as pd

    names = segments[0]["names"]
    multi = names.count("X_Value") > 1
    x_at = [j for j, n in enumerate(names) if n == "X_Value"]
    channel_at = [j for j, n in enumerate(names) if n not in ("X_Value", "Comment")]
    frame = pd.concat([s["frame"] for s in segments], ignore_index=True) \
        if len(segments) > 1 else segments[0]["frame"]
    starts = np.cumsum([0] + [s["rows"] for s in segments])[:-1]
    tags = segments[0]["tags"]
    units, channels, empty, notes, rates = {}, [], [], [], []
    for m, j in enumerate(channel_at):
        name = names[j]
        col = frame[j]
        if col.isna().all():
            empty.append(name)
            continue
        unit = _per_channel(tags, "Y_Unit_Label", m, multi)
        dx = _per_channel(tags, "Delta_X", m, multi)
        try:
            fs = rate_from_step(dx) if dx else None
        except (DataError, ValueError):
            fs = None
        n_rows = int(col.notna().sum())
        said = _per_channel(tags, "Samples", m, multi)
        total = sum(int(float(_per_channel(s["tags"], "Samples", m, multi) or 0) or 0)
                    for s in segments) if said else None
        if total is not None and total != n_rows:
            notes.append(f"{name}: header says {total} samples, the file holds {n_rows}")
        units[name] = unit or None
        rates.append((name, fs))
        channels.append(ChannelInfo(name, unit or None, fs, n_rows,
                                    f"segment {segments[0]['number']}" if n_segments > 1 else None))
    # x axis: one column (One), one per channel (Multi) or none (No: from X0 and Delta_X)
    x_dim = _per_channel(tags, "X_Dimension", 0, multi) or "Time"
    time_name = "time_s" if x_dim.lower() == "time" else "X_Value"
    keep = {j: names[j] for j in channel_at if names[j] not in empty}
    out = pd.DataFrame({name: _numeric_or_text(frame[j]) for j, name in keep.items()})
    xs = [frame[j] for j in x_at]
    have_x = bool(xs) and xs[0].notna().any()
    fs_known = [fs for _, fs in rates if fs]
    fs = fs_known[0] if fs_known and all(abs(f - fs_known[0]) <= 1e-9 * f for f in fs_known) else None
    if multi and have_x:
        ref = pd.to_numeric(xs[0], errors="coerce")
        for m, x in enumerate(xs[1:], start=1):
            xv = pd.to_numeric(x, errors="coerce")
            both = ref.notna() & xv.notna()
            if not np.allclose(ref[both], xv[both], rtol=1e-9, atol=0):
                name = names[x_at[m] + 1] if x_at[m] + 1 < len(names) else f"channel {m + 1}"
                raise DataError(f"{path}: the LabVIEW channels have different X_Value axes "
                                f"({name} differs from {names[x_at[0] + 1]}); export them with "
                                "one x column or read the channels separately")
    if have_x:
        out.insert(0, time_name, pd.to_numeric(xs[0], errors="coerce").to_numpy(dtype=float))
    elif fs is not None:
        t = np.empty(len(frame))
        for s, start in zip(segments, starts):
            x0 = _per_channel(s["tags"], "X0", 0, multi) or "0"
            try:
                x0v = float(x0.replace(",", "."))
            except ValueError:
                x0v = 0.0
            t[start:start + s["rows"]] = x0v + np.arange(s["rows"]) / fs
        out.insert(0, time_name, t)
    if "Comment" in names:
        comment = frame[names.index("Comment")]
        if comment.notna().any():
            out["Comment"] = comment.fillna("").astype(str).to_numpy(dtype=object)
    if empty:
        meta["lvm.empty_channels"] = ", ".join(empty) + " (no values; not columns)"
    if notes:
        meta["lvm.samples"] = "; ".join(notes)
    if n_segments > 1:
        meta["lvm.segments"] = (f"{n_segments} segments"
                                + (f"; read segment {segments[0]['number']}" if len(segments) == 1
                                   else f"; {len(segments)} joined"))
    dups = sorted(c for c, n in Counter(out.columns).items() if n > 1)
    if dups:
        raise DataError(f"{path}: duplicated column(s) {', '.join(dups)}; keep one of each")
    out.attrs.update({
        "units": {k: v for k, v in units.items() if v},
        "channels": channels,
        "fs_Hz": fs,
        "first_line": segments[0]["first_line"] if len(segments) == 1 else None,
        "segments": [int(s) for s in starts] if len(segments) > 1 else None,
    })
    return meta, out


def _numeric_or_text(col):
    """A channel as float when every value parses, else as it is (text is named later)."""
    import pandas as pd

    if col.dtype.kind == "f":
        return col.to_numpy()
    converted = pd.to_numeric(col, errors="coerce")
    if (converted.notna() == col.notna()).all():
        return converted.to_numpy(dtype=float)
    return col.to_numpy(dtype=object)

"""``pamident check FILE``: is this file usable, and what is in it?

Reads a muscle force table (docs/formats.md#pam-forces-csv: ``pressure_bar``, ``displacement_mm``,
``force_N``), a passive force–displacement loop (``passive_forces.csv``) or a time series
(``time_s`` and the §5.1 signal columns) — the kind is told by the columns — from CSV,
MAT, TDMS or LVM, runs the same validation as the commands
that use it, and prints what it found. Exit 0 when the file is usable, 2 with the one-line
reason when it is not.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from pamident.errors import DataError

from ._common import (
    add_json_option,
    add_recording_options,
    check_outputs,
    emit,
    existing_file,
    recording_options,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "check",
        help="validate a muscle force table, passive loop or time series and say what it holds",
        description=("Validate a muscle force table (pressure_bar, displacement_mm, force_N, "
                     "optional muscle, branch), a passive loop (displacement_mm, force_N, "
                     "velocity_mps or time_s) or a time series (time_s, ...) in CSV, MATLAB "
                     ".mat, NI .tdms or LabVIEW .lvm format. Exit 0 if usable, 2 otherwise."),
    )
    p.add_argument("file", type=existing_file, metavar="FILE", help="the file to check")
    add_recording_options(p)
    add_json_option(p)
    p.set_defaults(func=run)


def _kind(columns) -> str:
    """``"pam_forces"``, ``"passive"`` or ``"timeseries"`` from the column names.

    A pressure column makes a muscle force table; a force without pressure but with a
    velocity or time axis is a passive loop; any other table with ``time_s`` is a time
    series. A force without pressure or time is taken as a pam_forces table, so that the
    reader names the missing ``pressure_bar``.
    """
    from pamident.muscle.forcedata import REQUIRED_COLUMNS

    cols = set(map(str, columns))
    if "pressure_bar" in cols:
        return "pam_forces"
    if "force_N" in cols:
        return "passive" if {"velocity_mps", "time_s"} & cols else "pam_forces"
    if "time_s" in cols:
        return "timeseries"
    have = ", ".join(map(str, list(columns)[:10])) or "none"
    raise DataError(
        f"neither a pam_forces table (needs {', '.join(REQUIRED_COLUMNS)}), a passive loop "
        f"(displacement_mm, force_N, velocity_mps or time_s) nor a time series (time_s, ...); "
        f"the columns are: {have}"
    )


def _check_passive(path: Path, rec: dict):
    """Validate a passive force-displacement loop; return (summary lines, JSON dict)."""
    from pamident.seat.passive_data import read_passive_forces

    frame = read_passive_forces(path, **rec)
    z = frame["displacement_mm"].to_numpy(dtype=float)
    f = frame["force_N"].to_numpy(dtype=float)
    v = frame["velocity_mps"].to_numpy(dtype=float)
    lines = [f"passive loop {path}: {len(frame)} rows; z {z.min():.4g} to {z.max():.4g} mm; "
             f"force {f.min():.4g} to {f.max():.4g} N; |velocity| up to {abs(v).max() * 1e3:.4g} mm/s",
             f"  velocity: {frame.attrs.get('velocity_source', 'measured')}"]
    info = {"kind": "passive", "source": str(path), "rows": int(len(frame)),
            "displacement_mm": [float(z.min()), float(z.max())],
            "force_N": [float(f.min()), float(f.max())],
            "velocity_source": frame.attrs.get("velocity_source")}
    return lines, info


def _check_timeseries(path: Path, meta, frame):
    """Validate a time series; return (summary lines, JSON dict)."""
    import numpy as np

    from pamident.io.timeseries import COLUMNS, validate_timeseries

    fs = validate_timeseries(frame, str(path))
    t = frame["time_s"].to_numpy(dtype=float)
    known = [c for c in frame.columns if c in COLUMNS]
    other = [c for c in frame.columns if c not in COLUMNS]
    lines = [f"time series {path}: {len(frame)} samples at {fs:.6g} Hz, "
             f"{t[-1] - t[0]:.6g} s from {t[0]:.6g} s"]
    ranges = {}
    for c in known:
        if c == "time_s":
            continue
        v = frame[c].to_numpy(dtype=float)
        ranges[c] = {"min": float(v.min()), "max": float(v.max()),
                     "rms": float(np.sqrt(np.mean(v**2)))}
        lines.append(f"  {c:<18} {v.min():>11.4g} to {v.max():<11.4g} rms {ranges[c]['rms']:.4g}"
                     f"   {COLUMNS[c]}")
    if other:
        lines.append(f"  not a §5.1 column (ignored): {', '.join(map(str, other))}")
    info = {"kind": "timeseries", "source": str(path), "samples": int(len(frame)),
            "fs_Hz": float(fs), "duration_s": float(t[-1] - t[0]), "columns": ranges,
            "ignored_columns": [str(c) for c in other]}
    return lines, info


#: Which commands can take a time series, and the columns each needs.
#: Least demanding first: when none can use the file, the first one's refusal is the reason.
_SERIES_USES = {
    "simulate --excitation": ("platform_acc_mps2",),
    "analyze": ("platform_acc_mps2", "body_acc_mps2"),
}


def _channel_lines(described: dict) -> list[str]:
    """The file's own channels (name, unit, rate, samples) and the proposed mapping."""
    lines = [f"{described['format']} file: {described['samples']} rows"
             + (f" at {described['fs_Hz']:.6g} Hz" if described.get("fs_Hz") else "")]
    if described.get("groups"):
        lines.append(f"  groups: {', '.join(map(str, described['groups']))}")
    lines.append("  channels:")
    for ch in described["channels"]:
        rate = f"{ch['fs_Hz']:.6g} Hz" if ch.get("fs_Hz") else ""
        lines.append(f"    {ch['name']!s:<28} {ch.get('unit') or '':<10} {rate:<12} "
                     f"{ch.get('samples', '')}")
    proposal = described.get("proposal", {})
    mapped = {c: ch for c, ch in proposal.get("map", {}).items() if c != ch}
    if mapped:
        flags = " ".join(f"--map {c}={ch}" for c, ch in mapped.items())
        units = " ".join(f"--unit {k}={u}" for k, u in proposal.get("units", {}).items())
        lines.append(f"  proposed: {flags}" + (f" {units}" if units else ""))
    for note in proposal.get("notes", []):
        lines.append(f"  note: {note}")
    return lines


def _validate(path: Path, kind: str, meta, frame, rec: dict):
    """The validation of the commands that use a file of this kind; (lines, info)."""
    from pamident.io.timeseries import read_timeseries
    from pamident.muscle.forcedata import read_pam_forces

    if kind == "pam_forces":
        data = read_pam_forces(path, **rec)
        return data.report().splitlines(), data.to_dict()
    if kind == "passive":
        return _check_passive(path, rec)
    uses, refused = [], {}
    for command, needs in _SERIES_USES.items():
        try:
            read_timeseries(path, require=list(needs), **rec)
            uses.append(command)
        except DataError as exc:
            refused[command] = str(exc)
    if not uses:
        raise DataError(next(iter(refused.values())))
    lines, info = _check_timeseries(path, meta, frame)
    lines.append(f"  usable by: {', '.join(uses)}")
    lines += [f"  not by {c}: {why}" for c, why in refused.items()]
    info.update(usable_by=uses, refused_by=refused)
    return lines, info


def run(args) -> int:
    from pamident.errors import DataWarning
    from pamident.io.recordings import describe, load_table
    from pamident.io.timeseries import COLUMNS
    from pamident.muscle.forcedata import REQUIRED_COLUMNS

    path = Path(args.file)
    check_outputs([path], [args.json])
    rec = recording_options(args)
    described = describe(path, **rec)        # not readable at all: one line, no JSON
    lines = _channel_lines(described)
    info = {"source": str(path), **{k: described[k] for k in
                                    ("format", "fs_Hz", "samples", "channels", "proposal")}}
    kind, reason = None, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        try:
            meta, frame = load_table(path, numeric=[*REQUIRED_COLUMNS, *COLUMNS], **rec)
            kind = _kind(frame.columns)
            more, found = _validate(path, kind, meta, frame, rec)
            lines += more
            info.update(found)
        except DataError as exc:
            reason = str(exc) if str(exc).startswith(str(path)) else f"{path}: {exc}"
    for w in caught:
        # data warnings join the summary; anything else is passed on
        if not issubclass(w.category, DataWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        elif kind != "pam_forces":
            lines.append(f"  note: {w.message}")
    what = {"pam_forces": "muscle force table", "passive": "passive loop",
            "timeseries": "time series", None: "no command"}[kind]
    info.update(kind=kind, usable=reason is None, reason=reason)
    lines.append(f"usable: yes ({what})" if reason is None else f"usable: no — {reason}")
    emit(args, "\n".join(lines), document=info)
    if reason is not None:
        # the one line on stderr, after the listing of what the file holds
        raise DataError(reason)
    return 0

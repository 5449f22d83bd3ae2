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
from ._common import add_json_option, check_outputs, existing_file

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


def _check_passive(path: Path):
    """Validate a passive force-displacement loop; return (summary lines, JSON dict)."""
    from pamident.seat.passive_data import read_passive_forces

    frame = read_passive_forces(path)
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


def run(args) -> int:
    from pamident.io.outputs import write_json
    from pamident.errors import DataWarning
    from pamident.muscle.forcedata import REQUIRED_COLUMNS, read_pam_forces
    from pamident.io.recordings import load_table
    from pamident.io.timeseries import COLUMNS

    path = Path(args.file)
    check_outputs([path], [args.json])
    meta, frame = load_table(path, numeric=[*REQUIRED_COLUMNS, *COLUMNS])
    try:
        kind = _kind(frame.columns)
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DataWarning)
        if kind == "pam_forces":
            data = read_pam_forces(path)
            lines, info = data.report().splitlines(), data.to_dict()
        elif kind == "passive":
            lines, info = _check_passive(path)
        else:
            lines, info = _check_timeseries(path, meta, frame)
    for w in caught:
        # Data warnings are in the notes of the summary; anything else is passed on.
        if not issubclass(w.category, DataWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        elif kind != "pam_forces":
            lines.append(f"  note: {w.message}")
    print("\n".join(lines))
    what = {"pam_forces": "muscle force table", "passive": "passive loop",
            "timeseries": "time series"}[kind]
    print(f"usable: yes ({what})")
    if args.json is not None:
        info["usable"] = True
        write_json(args.json, info)
        print(f"result written to {args.json}")
    return 0

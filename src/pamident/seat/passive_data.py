"""Passive force–displacement tests: the ``passive_forces.csv`` reader.

A passive test (the data behind paper Fig. 2 [1]_) holds the body of the seat in a test
machine that moves it slowly through a displacement cycle, while a load cell measures the
force needed to hold it (the load-cell force, ``−F_p`` of :mod:`pamident.seat.passive`).
A table holds

``displacement_mm``
    Suspension displacement z [mm].
``force_N``
    Load-cell force [N].
``velocity_mps`` and/or ``time_s``
    The velocity ż [m/s], measured, or derived from the time axis [s]
    (:func:`derive_velocity`).
``branch`` (optional)
    ``loading`` or ``unloading``.

:func:`read_passive_forces` reads such a file (CSV with a ``# key: value`` header, or any
format :mod:`pamident.io.recordings` reads) and :func:`check_passive_frame` validates a
table from anywhere; :func:`pamident.identification.passive.fit_passive` fits it. The
muscle tests have their reader beside this one, :mod:`pamident.muscle.forcedata`.

References
----------
.. [1] I. Maciejewski et al., "Controller of Pneumatic Muscles Implemented in Active Seat
   Suspension", Appl. Sci. 14(14), 6385, 2024 (Fig. 2: force characteristics of the
   passive sub-system).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from pamident.errors import DataError
from pamident.io.plausibility import check_passive_table

__all__ = ["REQUIRED_COLUMNS", "OPTIONAL_COLUMNS", "derive_velocity", "check_passive_frame",
           "read_passive_forces"]

#: Columns a passive force file must have (with ``velocity_mps`` or ``time_s``).
REQUIRED_COLUMNS = ("displacement_mm", "force_N")
#: Optional columns of a passive force file.
OPTIONAL_COLUMNS = ("time_s", "velocity_mps", "branch")


def _load_table(path: Path, **options):
    from pamident.io.recordings import load_table

    return load_table(path, numeric=[*REQUIRED_COLUMNS, "time_s", "velocity_mps"], **options)


def derive_velocity(time_s, displacement_m, *, smooth_s: float = 0.1) -> np.ndarray:
    """Velocity [m/s] from a displacement record, smoothed.

    A uniformly sampled record is differentiated with a Savitzky–Golay filter (quadratic,
    window ``smooth_s``, at least 5 samples): at the µm noise of a displacement transducer
    that gives a velocity noise well below 0.1 mm/s while smearing a reversal over only
    ``smooth_s``. A non-uniform time axis falls back to second-order finite differences
    (:func:`numpy.gradient`), without smoothing.

    Parameters
    ----------
    time_s : array_like
        Increasing time axis [s].
    displacement_m : array_like
        Displacement [m].
    smooth_s : float
        Length of the smoothing window [s].

    Returns
    -------
    ndarray
        Velocity [m/s].
    """
    from scipy.signal import savgol_filter

    t = np.asarray(time_s, dtype=float)
    z = np.asarray(displacement_m, dtype=float)
    dt = np.diff(t)
    if t.size < 3 or not np.all(dt > 0):
        raise DataError("time_s must increase strictly (≥ 3 samples) to derive the velocity")
    step = float(np.median(dt))
    if np.max(np.abs(dt - step)) > 1e-3 * step:
        return np.gradient(z, t)
    window = max(5, int(round(smooth_s / step)) | 1)
    if window > t.size:
        window = t.size if t.size % 2 else t.size - 1
    if window < 3:
        return np.gradient(z, t)
    return savgol_filter(z, window, min(2, window - 1), deriv=1, delta=step, mode="interp")


def check_passive_frame(frame, source: str = "passive data", *, smooth_s: float = 0.1):
    """Check a passive-test table and complete its velocity column.

    Parameters
    ----------
    frame : pandas.DataFrame
        Columns ``displacement_mm``, ``force_N`` and ``velocity_mps`` or ``time_s``
        (or both), optional ``branch``.
    source : str
        Name used in error messages (the file name).
    smooth_s : float
        Smoothing window [s] when the velocity has to be derived (:func:`derive_velocity`).

    Returns
    -------
    pandas.DataFrame
        A copy with float columns and ``velocity_mps`` present;
        ``attrs['velocity_source']`` says whether it was measured or derived.

    Raises
    ------
    DataError
        Missing columns, non-finite values, too few rows, or a unit slip (metres under
        ``displacement_mm``, mm/s under ``velocity_mps``, kN under ``force_N``).
    """
    import pandas as pd

    from pamident.io.recordings import row_location

    missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if missing or not ({"velocity_mps", "time_s"} & set(frame.columns)):
        need = list(missing) + ([] if {"velocity_mps", "time_s"} & set(frame.columns)
                                else ["velocity_mps or time_s"])
        have = ", ".join(map(str, list(frame.columns)[:8])) or "none"
        raise DataError(f"{source}: missing column(s) {', '.join(need)} (has: {have})")
    out = frame.copy()
    for col in (*REQUIRED_COLUMNS, "time_s", "velocity_mps"):
        if col not in out.columns:
            continue
        values = pd.to_numeric(out[col], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(values)
        if bad.any():
            where = row_location(frame, int(np.argmax(bad)))
            raise DataError(f"{source}: column {col} has {int(bad.sum())} missing/non-finite "
                            f"value(s), first at {where}; fill or drop them first")
        out[col] = values
    if len(out) < 20:
        raise DataError(f"{source}: only {len(out)} rows; a passive loop needs at least 20")
    z_mm = out["displacement_mm"].to_numpy()
    span = float(np.ptp(z_mm))
    if span < 0.5:
        raise DataError(f"{source}: displacement_mm spans only {span:.3g}; the values look like "
                        "metres — convert them to mm")
    f_span = float(np.ptp(out["force_N"].to_numpy()))
    if f_span < 0.5:
        raise DataError(f"{source}: force_N spans only {f_span:.3g}; the values look like kN — "
                        "convert them to N")
    derived = None
    if "time_s" in out.columns:
        derived = derive_velocity(out["time_s"].to_numpy(), z_mm * 1e-3, smooth_s=smooth_s)
    if "velocity_mps" in out.columns:
        v = out["velocity_mps"].to_numpy()
        if derived is not None:
            scale = np.dot(v, derived) / max(np.dot(derived, derived), 1e-300)
            if 300 < scale < 3000:
                raise DataError(f"{source}: velocity_mps is ~1000× the derivative of "
                                "displacement_mm; the values look like mm/s — convert to m/s")
        elif np.max(np.abs(v)) > 5.0:
            raise DataError(f"{source}: velocity_mps reaches {np.max(np.abs(v)):.3g} m/s, "
                            "implausible for a slow test; are the values in mm/s?")
        out.attrs["velocity_source"] = "measured (velocity_mps column)"
    else:
        out["velocity_mps"] = derived
        out.attrs["velocity_source"] = (f"derived from time_s and displacement_mm "
                                        f"(Savitzky-Golay, {smooth_s:g} s window)")
    return out


def read_passive_forces(path: str | os.PathLike, *, smooth_s: float = 0.1, **options):
    """Read a passive force–displacement test (``passive_forces.csv`` layout).

    Parameters
    ----------
    path : path-like
        CSV with a ``# key: value`` header (or any format :mod:`pamident.io.recordings`
        reads) holding ``displacement_mm``, ``force_N`` and ``velocity_mps`` and/or
        ``time_s``; optional ``branch``.
    smooth_s : float
        Smoothing window [s] used when the velocity is derived from the displacement.
    **options
        A recording's channel names and units (``map``, ``units``, ``group``,
        ``variable``, ``columns``), as :func:`pamident.io.recordings.load_table` takes them.

    Returns
    -------
    pandas.DataFrame
        The checked table (see :func:`check_passive_frame`); ``attrs['meta']`` holds the
        header, ``attrs['source']`` the path.

    Examples
    --------
    >>> loop = read_passive_forces("data/passive_forces.csv")   # the shipped synthetic loop
    >>> loop.columns.tolist()
    ['time_s', 'displacement_mm', 'velocity_mps', 'force_N', 'branch']
    """
    path = Path(path)
    meta, frame = _load_table(path, **options)
    # unit slips (time in ms, velocity in mm/s, forces beyond any rig) named before the fit
    check_passive_table(frame, str(path))
    out = check_passive_frame(frame, str(path), smooth_s=smooth_s)
    out.attrs["meta"] = dict(meta)
    out.attrs["source"] = str(path)
    return out

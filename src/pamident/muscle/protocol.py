"""Test protocols of muscle force tests: what a curve is, and continuous sweeps binned into curves.

Muscle characterisation rigs run one of two protocols (docs/formats.md#protocols):

``isobaric``
    Each curve at one held pressure, the length (the displacement z) stepped or swept —
    the paper's Fig. 3 pair tests and the single-muscle isobars.
``isometric``
    Each curve at one held length, the pressure stepped or swept (inflating, then
    venting) — most muscle characterisation rigs.

A *curve* is all rows of one kind (pair, muscle 1, muscle 2) at one pressure level
(isobaric) or at one length (isometric), both branches and every repeat together; the
relative fit error is normalised by that curve's force range. A curve needs 3 or more
distinct points (displacements, or pressure levels).

The protocol is the header's ``protocol`` key when present, otherwise recognised from the
data (:func:`recognise`): the variable that is *held* clusters into a few tight groups,
the *swept* one does not; where both are held (step tests) the order of the rows tells —
within a curve the swept variable changes from row to row, the held one only between
curves.

A **continuous sweep recording** (a ``time_s`` column, the swept variable changing
continuously at hundreds of Hz) is binned into points before fitting
(:func:`bin_sweep`): per curve, branch and cycle, samples are averaged in bins of the
swept variable of width :data:`DEFAULT_BIN_WIDTH` (0.1 bar or 0.5 mm; overridable). The
branch of each sample is the ``phase`` column (``inflate``/``vent``, ``up``/``down``,
``loading``/``unloading`` ...) or, without one, the sign of the smoothed rate of the swept
variable (dp/dt for isometric sweeps). Repeats stay separate points, so that their scatter
measures the noise (:mod:`pamident.identification.adequacy`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["PROTOCOLS", "LENGTH_TOLERANCE_MM", "LENGTH_SPREAD_MM", "DEFAULT_BIN_WIDTH",
           "PHASE_WORDS", "Curve", "clusters", "recognise", "group_curves", "sweep_branch",
           "bin_sweep", "SweepBins"]

#: The protocols, by name (header key ``protocol``).
PROTOCOLS = ("isobaric", "isometric")
#: Sorted displacements further apart than this start a new held length [mm].
LENGTH_TOLERANCE_MM = 0.5
#: A held length whose rows spread over more than this was not held [mm].
LENGTH_SPREAD_MM = 2.0
#: Default bin width of a continuous sweep, per protocol, in the swept variable's unit
#: (pressure in bar for isometric sweeps, displacement in mm for isobaric ones).
DEFAULT_BIN_WIDTH = {"isometric": 0.1, "isobaric": 0.5}
#: Words of a ``phase`` column for each branch ("loading" raises the measured force:
#: inflating at a held length, stretching at a held pressure).
PHASE_WORDS = {
    "loading": ("loading", "load", "inflate", "inflating", "inflation", "fill", "up", "rise",
                "rising", "increasing", "stretch", "stretching", "+", "+1", "1"),
    "unloading": ("unloading", "unload", "vent", "venting", "deflate", "deflating",
                  "exhaust", "down", "fall", "falling", "decreasing", "release",
                  "releasing", "-", "-1"),
}


class Curve(NamedTuple):
    """One measured curve.

    Attributes
    ----------
    muscle : int
        0 pair, 1 or 2.
    held : float
        The held quantity, SI: gauge pressure [Pa] (isobaric) or displacement z [m]
        (isometric).
    mask : ndarray of bool
        The curve's rows.
    """

    muscle: int
    held: float
    mask: np.ndarray


def clusters(values, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Group values: sorted values more than ``tol`` apart start a new group.

    Parameters
    ----------
    values : array_like
        Values (any unit).
    tol : float
        Largest gap inside one group (same unit).

    Returns
    -------
    centres : ndarray
        Median of each group, ascending.
    index : ndarray of int
        Group of each value.

    Examples
    --------
    >>> centres, index = clusters([10.1, 0.0, 9.9, 0.2, 20.0], tol=0.5)
    >>> centres.tolist(), index.tolist()
    ([0.1, 10.0, 20.0], [1, 0, 1, 0, 2])
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return np.empty(0), np.empty(0, dtype=int)
    order = np.argsort(v, kind="stable")
    starts = np.concatenate([[0], np.nonzero(np.diff(v[order]) > tol)[0] + 1])
    sorted_index = np.zeros(v.size, dtype=int)
    sorted_index[starts[1:]] = 1
    sorted_index = np.cumsum(sorted_index)
    index = np.empty(v.size, dtype=int)
    index[order] = sorted_index
    ends = np.concatenate([starts[1:], [v.size]])
    centres = np.array([np.median(v[order][a:b]) for a, b in zip(starts, ends)])
    return centres, index


def _spread(values, index) -> float:
    """Largest range of ``values`` within one group of ``index``."""
    if values.size == 0:
        return 0.0
    return float(max(np.ptp(values[index == k]) for k in np.unique(index)))


def _changes(index, muscle) -> int:
    """How often consecutive rows of the same kind change group."""
    same = muscle[1:] == muscle[:-1]
    return int(np.sum((index[1:] != index[:-1]) & same))


def _distinct_per_group(p_index, z_index, muscle, by_length: bool) -> int:
    """Fewest distinct swept values in any curve (by length: pressure levels per length)."""
    fewest = math.inf
    held, swept = (z_index, p_index) if by_length else (p_index, z_index)
    for m in np.unique(muscle):
        for h in np.unique(held[muscle == m]):
            sel = (muscle == m) & (held == h)
            fewest = min(fewest, np.unique(swept[sel]).size)
    return int(fewest) if fewest < math.inf else 0


def recognise(p_bar, z_mm, muscle, level_tol_bar: float, level_spread_bar: float
              ) -> tuple[str, str]:
    """The protocol of force tests from their data, and why.

    Parameters
    ----------
    p_bar : array_like
        Gauge pressure of each row [bar].
    z_mm : array_like
        Displacement of each row [mm].
    muscle : array_like of int
        0 pair, 1, 2.
    level_tol_bar : float
        Gap that separates pressure levels [bar].
    level_spread_bar : float
        Spread of a level beyond which the pressure was not held [bar].

    Returns
    -------
    protocol : str
        ``"isobaric"`` or ``"isometric"``.
    reason : str
        The evidence, in words.

    Examples
    --------
    Four held lengths, the pressure stepped up and down at each:

    >>> p = np.tile(np.r_[0:6.5:0.5, 6:-0.5:-0.5], 4)
    >>> z = np.repeat([0.0, 10.0, 20.0, 30.0], 26)
    >>> recognise(p, z, np.ones(104, int), 0.05, 0.25)[0]
    'isometric'
    """
    p = np.asarray(p_bar, dtype=float)
    z = np.asarray(z_mm, dtype=float)
    m = np.asarray(muscle, dtype=int)
    _, p_index = clusters(p, level_tol_bar)
    _, z_index = clusters(z, LENGTH_TOLERANCE_MM)
    # pressure "levels" of a swept curve, at a finer grain, for counting distinct points
    fine = np.round(p / level_tol_bar).astype(np.int64)
    pressure_held = _spread(p, p_index) <= level_spread_bar
    length_held = _spread(z, z_index) <= LENGTH_SPREAD_MM
    usable = _distinct_per_group(fine if not pressure_held else p_index, z_index, m, True) >= 3
    if not usable or (pressure_held and not length_held):
        return "isobaric", "each curve at one pressure level"
    if length_held and not pressure_held:
        return "isometric", "the pressure is swept at a few held lengths"
    if not (pressure_held and length_held):
        return "isobaric", "neither the pressure nor the length was held; read as isobaric"
    if _changes(z_index, m) < _changes(p_index, m):
        return "isometric", ("the rows step the pressure at each of a few held lengths "
                             "(the length changes less often than the pressure)")
    return "isobaric", "each curve at one pressure level"


def group_curves(p_bar, z_mm, muscle, protocol: str, level_tol_bar: float
                 ) -> list[tuple[int, float, np.ndarray]]:
    """The curves of a protocol: ``(muscle, held value, mask)``, pair first, held ascending.

    Parameters
    ----------
    p_bar : array_like
        Gauge pressure of each row [bar].
    z_mm : array_like
        Displacement of each row [mm].
    muscle : array_like of int
        0 pair, 1, 2.
    protocol : {"isobaric", "isometric"}
    level_tol_bar : float
        Gap that separates pressure levels [bar].

    Returns
    -------
    list of (int, float, ndarray of bool)
        The held value in the file's units: pressure [bar] or displacement [mm].
    """
    m = np.asarray(muscle, dtype=int)
    values, tol = (z_mm, LENGTH_TOLERANCE_MM) if protocol == "isometric" else (p_bar, level_tol_bar)
    centres, index = clusters(values, tol)
    out = []
    for code in sorted(set(m.tolist())):
        for k, centre in enumerate(centres):
            mask = (m == code) & (index == k)
            if mask.any():
                out.append((int(code), float(centre), mask))
    return out


def _phase_branch(words) -> np.ndarray:
    """Branch of each sample from a ``phase`` column (``""`` where the word is unknown)."""
    lookup = {w: b for b, ws in PHASE_WORDS.items() for w in ws}
    out = np.empty(len(words), dtype=object)
    for i, w in enumerate(words):
        if w is None or (isinstance(w, float) and math.isnan(w)):
            out[i] = ""
            continue
        text = str(w).strip().lower()
        if isinstance(w, (int, float, np.integer, np.floating)):
            text = "+1" if float(w) > 0 else "-1" if float(w) < 0 else ""
        out[i] = lookup.get(text, "")
    return out


def sweep_branch(time, swept, rising_loads, window_s: float = 0.1) -> np.ndarray:
    """Branch of each sample of one curve from the sign of the smoothed rate d(swept)/dt.

    Parameters
    ----------
    time : array_like
        Sample times [s], in recording order.
    swept : array_like
        The swept variable (pressure or displacement).
    rising_loads : bool
        Whether a rising swept variable raises the force (loading).
    window_s : float
        Width of the moving average applied before differentiating [s].

    Returns
    -------
    ndarray of str
        ``"loading"``, ``"unloading"`` or ``""`` (turning points and holds).
    """
    t = np.asarray(time, dtype=float)
    x = np.asarray(swept, dtype=float)
    if x.size < 3:
        return np.full(x.size, "", dtype=object)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    k = int(max(3, round(window_s / dt))) if dt > 0 else 3
    k = min(k | 1, x.size - (1 - x.size % 2))          # odd, at most the samples
    kernel = np.ones(k) / k
    padded = np.concatenate([np.full(k // 2, x[0]), x, np.full(k // 2, x[-1])])
    smooth = np.convolve(padded, kernel, mode="valid")
    rate = np.gradient(smooth, t) if dt > 0 else np.gradient(smooth)
    scale = float(np.median(np.abs(rate))) if rate.size else 0.0
    still = np.abs(rate) <= 0.05 * scale
    up = rate > 0 if rising_loads else rate < 0
    return np.where(still, "", np.where(up, "loading", "unloading")).astype(object)


class SweepBins(NamedTuple):
    """A continuous sweep binned into points (:func:`bin_sweep`).

    Attributes
    ----------
    p_bar, z_mm, force : ndarray
        Mean gauge pressure [bar], displacement [mm] and force [N] of each bin.
    muscle : ndarray of int
        Kind of row of each bin.
    branch : ndarray of str
        Branch of each bin.
    first : ndarray of int
        First sample of each bin (to cite the file's line).
    samples : ndarray of int
        Samples averaged in each bin.
    info : dict
        ``swept``, ``width``, ``unit``, ``samples``, ``points``, ``branch_from``,
        ``cycles`` (most cycles of any curve).
    """

    p_bar: np.ndarray
    z_mm: np.ndarray
    force: np.ndarray
    muscle: np.ndarray
    branch: np.ndarray
    first: np.ndarray
    samples: np.ndarray
    info: dict


def bin_sweep(p_bar, z_mm, force, muscle, protocol: str, *, time=None, phase=None,
              branch=None, width: float | None = None, level_tol_bar: float = 0.05
              ) -> SweepBins:
    """Average a continuous sweep in bins of the swept variable, per curve, branch and cycle.

    Parameters
    ----------
    p_bar, z_mm, force : array_like
        Gauge pressure [bar], displacement [mm], force [N] of every sample.
    muscle : array_like of int
        0 pair, 1, 2.
    protocol : {"isobaric", "isometric"}
        Which variable is swept (displacement, or pressure).
    time : array_like, optional
        Sample times [s] (default: the row order at unit spacing).
    phase : array_like, optional
        ``phase`` column (:data:`PHASE_WORDS`); with ``branch`` the branch is read, not
        derived.
    branch : array_like of str, optional
        ``branch`` column (``loading``/``unloading``/``""``).
    width : float, optional
        Bin width in the swept variable's unit (bar or mm; :data:`DEFAULT_BIN_WIDTH`).
    level_tol_bar : float
        Gap that separates pressure levels of an isobaric sweep [bar].

    Returns
    -------
    SweepBins

    Examples
    --------
    One inflate-vent cycle at 100 Hz, binned in 0.5 bar steps: 13 points inflating, 13
    venting, and the turning point, which belongs to neither branch:

    >>> t = np.arange(0, 12, 0.01)
    >>> p = 6 * (1 - np.abs(t - 6) / 6)
    >>> b = bin_sweep(p, np.zeros_like(p), 50 * p, np.ones(p.size, int), "isometric",
    ...               time=t, width=0.5)
    >>> b.info["points"], sorted(set(b.branch))
    (27, ['', 'loading', 'unloading'])
    """
    p = np.asarray(p_bar, dtype=float)
    z = np.asarray(z_mm, dtype=float)
    f = np.asarray(force, dtype=float)
    m = np.asarray(muscle, dtype=int)
    n = p.size
    t = np.arange(n, dtype=float) if time is None else np.asarray(time, dtype=float)
    width = float(DEFAULT_BIN_WIDTH[protocol] if width is None else width)
    iso = protocol == "isometric"
    swept, unit = (p, "bar") if iso else (z, "mm")
    if phase is not None:
        br, source = _phase_branch(list(phase)), "phase column"
    elif branch is not None and np.any(np.asarray(branch, dtype=object) != ""):
        br, source = np.asarray(branch, dtype=object), "branch column"
    else:
        br, source = None, "sign of d(pressure)/dt" if iso else "sign of d(displacement)/dt"
    groups = group_curves(p, z, m, protocol, level_tol_bar)
    rows, most_cycles = [], 0
    for code, _, mask in groups:
        idx = np.flatnonzero(mask)
        idx = idx[np.argsort(t[idx], kind="stable")]
        if br is None:
            rising_loads = iso or code != 1     # stretching muscle 1 means z falling
            b = sweep_branch(t[idx], swept[idx], rising_loads)
        else:
            b = br[idx]
        # a new cycle starts where the loading branch begins again
        restart = np.r_[False, (b[1:] == "loading") & (b[:-1] != "loading")]
        first_loading = np.argmax(b == "loading") if np.any(b == "loading") else 0
        restart[:first_loading + 1] = False
        cycle = np.cumsum(restart)
        most_cycles = max(most_cycles, int(cycle.max()) + 1 if cycle.size else 0)
        key_bin = np.floor(swept[idx] / width + 0.5).astype(np.int64)
        keys = np.rec.fromarrays([cycle, np.asarray(b, dtype=str), key_bin])
        _, first_pos, inverse, counts = np.unique(keys, return_index=True,
                                                  return_inverse=True, return_counts=True)
        for k in range(counts.size):
            sel = idx[inverse.ravel() == k]
            rows.append((float(p[sel].mean()), float(z[sel].mean()), float(f[sel].mean()),
                         code, str(b[first_pos[k]]), int(sel.min()), int(counts[k])))
    rows.sort(key=lambda r: r[5])
    cols: list = list(zip(*rows)) if rows else [[] for _ in range(7)]
    info = {"swept": "pressure_bar" if iso else "displacement_mm", "width": width,
            "unit": unit, "samples": int(n), "points": len(rows), "branch_from": source,
            "cycles": most_cycles}
    return SweepBins(np.array(cols[0], dtype=float), np.array(cols[1], dtype=float),
                     np.array(cols[2], dtype=float), np.array(cols[3], dtype=int),
                     np.array(cols[4], dtype=object), np.array(cols[5], dtype=int),
                     np.array(cols[6], dtype=int), info)

"""Validation of muscle force-test rows (the checks behind ``pamident.muscle.forcedata``).

:func:`assemble` takes the columns in engineering units (bar, mm, N) and runs the checks in
order — missing values, pressure, displacement, force, the protocol (and the binning of a
continuous sweep), single-muscle tensions, the curves, the sign convention of pair rows —
each a function of its own. Problems that make the data unusable raise
:class:`~pamident.errors.DataError` with one line naming the file, the column and the
line; what the reader can live with becomes a note (and usually a
:class:`~pamident.errors.DataWarning`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pamident.errors import DataError, DataWarning
from pamident.muscle import protocol as _protocol

__all__: list[str] = []

_COLUMNS = ("pressure_bar", "displacement_mm", "force_N")


@dataclass(frozen=True)
class Context:
    """Where the rows come from: names in messages and how to cite a row.

    Parameters
    ----------
    source : str
        The file (or ``"arrays"``), named in every message.
    where : callable
        ``where(i)`` → the place of row ``i`` in words (``"line 17"``).
    file : bool
        True: engineering column names (a file); False: SI arrays.
    """

    source: str
    where: Callable[[int], str]
    file: bool  # True: engineering column names (a file); False: SI arrays

    def name(self, column: str) -> str:
        if self.file:
            return column
        return {"pressure_bar": "pressure", "displacement_mm": "z", "force_N": "force"}.get(
            column, column)


class Checked(NamedTuple):
    """Validated rows in engineering units, with what the checks found."""

    p_bar: np.ndarray
    z_mm: np.ndarray
    force: np.ndarray
    muscle: np.ndarray
    branch: np.ndarray
    protocol: str
    binning: dict | None
    notes: list


class _Notes:
    """Collects notes; most are also warned about."""

    def __init__(self, ctx: Context, notes):
        self.ctx = ctx
        self.items = list(notes or [])

    def __call__(self, text: str, warn: bool = True) -> None:
        self.items.append(text)
        if warn:
            warnings.warn(f"{self.ctx.source}: {text}", DataWarning, stacklevel=6)


def as_1d(values, name: str) -> np.ndarray:
    """Values as a flat float array (a :class:`DataError` for anything else).

    Parameters
    ----------
    values : array_like
        The values.
    name : str
        Named in the message.
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be an array of numbers") from None
    return arr.reshape(-1)


def parse_muscle(ctx: Context, raw, n: int) -> np.ndarray:
    """The ``muscle`` column as codes 0 (pair), 1, 2.

    Parameters
    ----------
    ctx : Context
        Where the rows come from.
    raw : array_like or None
        The column (None: every row a pair row).
    n : int
        Number of rows.
    """
    if raw is None:
        return np.zeros(n, dtype=int)
    raw = np.asarray(raw, dtype=object).reshape(-1)
    if raw.size != n:
        raise DataError(f"{ctx.source}: muscle has {raw.size} values for {n} rows")
    out = np.empty(n, dtype=int)
    for i, v in enumerate(raw.tolist()):
        code = _muscle_code(v)
        if code is None:
            raise DataError(f"{ctx.source}: column muscle has {v!r} at {ctx.where(i)}; "
                            "use pair, 1 or 2 (empty means pair)")
        out[i] = code
    return out


def _muscle_code(v) -> int | None:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 0
    if isinstance(v, (bool, np.bool_)):
        return None
    if isinstance(v, (int, float, np.integer, np.floating)):
        return int(v) if float(v) in (0.0, 1.0, 2.0) else None
    text = str(v).strip().lower()
    if text in ("", "pair", "0", "nan"):
        return 0
    try:
        number = float(text)
    except ValueError:
        return None
    return int(number) if number in (1.0, 2.0, 0.0) else None


def parse_branch(ctx: Context, raw, n: int, branches) -> np.ndarray:
    """The ``branch`` column: ``loading``, ``unloading`` or ``""``.

    Parameters
    ----------
    ctx : Context
        Where the rows come from.
    raw : array_like or None
        The column (None: no branch).
    n : int
        Number of rows.
    branches : sequence of str
        The accepted words.
    """
    if raw is None:
        return np.full(n, "", dtype=object)
    raw = np.asarray(raw, dtype=object).reshape(-1)
    if raw.size != n:
        raise DataError(f"{ctx.source}: branch has {raw.size} values for {n} rows")
    out = np.empty(n, dtype=object)
    for i, v in enumerate(raw.tolist()):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            out[i] = ""
            continue
        text = str(v).strip().lower()
        if text not in ("", *branches):
            raise DataError(f"{ctx.source}: column branch has {v!r} at {ctx.where(i)}; "
                            "use loading, unloading or leave it empty")
        out[i] = text
    return out


# -- the checks, in order ---------------------------------------------------------------
def _drop_missing(ctx, cols, extra, max_nan_fraction, note):
    """Drop the rows with a missing value (a few), refuse a broken file (many)."""
    p_bar, z_mm, force = cols
    n = p_bar.size
    finite = np.isfinite(p_bar) & np.isfinite(z_mm) & np.isfinite(force)
    if "time" in extra and extra["time"] is not None:
        finite &= np.isfinite(extra["time"])
    if finite.all():
        return cols, extra
    n_bad = int((~finite).sum())
    names = [ctx.name(c) for c, v in zip(_COLUMNS, cols) if not np.isfinite(v).all()]
    first = ctx.where(int(np.argmax(~finite)))
    frac = n_bad / n
    if frac > max_nan_fraction:
        raise DataError(
            f"{ctx.source}: {n_bad} of {n} rows ({frac:.1%}) have missing or non-finite "
            f"values in {', '.join(names)} (first at {first}); more than "
            f"{max_nan_fraction:.0%} — fix the file rather than drop them"
        )
    note(f"dropped {n_bad} of {n} rows with missing values in {', '.join(names)} "
         f"(first at {first})")
    return tuple(c[finite] for c in cols), {k: (None if v is None else v[finite])
                                            for k, v in extra.items()}


def _check_pressure(ctx, p_bar, at, geometry, fd, note) -> None:
    """Gauge, in bar, within what a muscle is rated for."""
    pname = ctx.name("pressure_bar")
    p_max = float(np.max(p_bar))
    if p_max > fd.PA_THRESHOLD_BAR:
        i = int(np.argmax(p_bar))
        if not ctx.file:
            raise DataError(f"{ctx.source}: gauge pressure up to {p_max * fd.BAR:g} Pa "
                            f"({p_max:g} bar, at {at(i)}) is no muscle test pressure; check units")
        unit, factor = ("Pa", "1e5") if p_max > 100 * fd.PA_THRESHOLD_BAR else ("kPa", "100")
        raise DataError(f"{ctx.source}: {pname} values up to {p_max:g} (at {at(i)}) look like "
                        f"{unit}, not bar; divide the column by {factor}")
    p_min = float(np.min(p_bar))
    if p_min < -fd.NEGATIVE_PRESSURE_TOL_BAR:
        i = int(np.argmin(p_bar))
        raise DataError(f"{ctx.source}: negative gauge pressure {p_min:g} bar in {pname} at "
                        f"{at(i)}; pressures are gauge (0 = atmospheric) — a vacuum cannot "
                        "drive a muscle, check the sign or the zero of the sensor")
    if p_max <= fd.LEVEL_TOLERANCE_BAR:
        raise DataError(f"{ctx.source}: every gauge pressure in {pname} is within "
                        f"{fd.LEVEL_TOLERANCE_BAR * 1e3:g} mbar of 0 (largest {p_max:g} bar); a "
                        "muscle at atmospheric pressure pulls no force, so there is nothing to "
                        "fit — check that the column holds gauge pressure in bar")
    rated = geometry.p_max_gauge / fd.BAR
    if p_max > rated + fd.LEVEL_TOLERANCE_BAR:
        note(f"pressures up to {p_max:g} bar exceed the muscle's rated {rated:g} bar gauge")


def _check_displacement(ctx, z_mm, at, geometry, fd) -> None:
    """Millimetres, within what a muscle of this length can travel."""
    zname = ctx.name("displacement_mm")
    z_abs = np.abs(z_mm)
    if ctx.file and z_abs.max() < 0.1 and np.ptp(z_mm) > 0:
        raise DataError(f"{ctx.source}: all {zname} values are within ±0.1 (largest "
                        f"|z| = {z_abs.max():g}); they look like metres — multiply by 1000")
    z_limit = fd.MAX_STROKE_FRACTION * geometry.l_m0 * 1e3
    if z_abs.max() >= z_limit:
        i = int(np.argmax(z_abs))
        raise DataError(
            f"{ctx.source}: |{zname}| = {z_abs[i]:g} mm at {at(i)} is beyond the range of a "
            f"muscle of l_m0 = {geometry.l_m0 * 1e3:g} mm (a McKibben muscle travels at most "
            f"{fd.MAX_STROKE_FRACTION:.0%} of its length, {z_limit:.0f} mm); check the units or "
            "the l_m0_mm header"
        )


def _check_force(ctx, force, at, fd) -> None:
    """Newtons, of a size a muscle test can have, and actually measured."""
    fname = ctx.name("force_N")
    f_abs = np.abs(force)
    if f_abs.max() > fd.MAX_FORCE_N:
        i = int(np.argmax(f_abs))
        raise DataError(f"{ctx.source}: |{fname}| = {f_abs[i]:g} N at {at(i)} is beyond any "
                        f"pneumatic muscle (over {fd.MAX_FORCE_N:g} N); check the units of "
                        f"{fname} (newtons)")
    if np.ptp(force) == 0:
        raise DataError(f"{ctx.source}: {fname} is {force[0]:g} N in every row; the load cell "
                        "recorded no force change, so there is nothing to fit")


def _choose_protocol(ctx, p_bar, z_mm, muscle, requested, fd, note) -> str:
    """The caller's or the header's protocol, else the one the data show."""
    if requested is not None:
        text = str(requested).strip().lower()
        if text not in _protocol.PROTOCOLS:
            raise DataError(f"{ctx.source}: protocol {requested!r} is not one of "
                            f"{', '.join(_protocol.PROTOCOLS)}")
        return text
    found, reason = _protocol.recognise(p_bar, z_mm, muscle, fd.LEVEL_TOLERANCE_BAR,
                                        fd.LEVEL_SPREAD_WARN_BAR)
    if found != "isobaric":
        note(f"protocol {found} recognised from the data ({reason}); say so with a "
             f"'# protocol: {found}' header line", warn=False)
    return found


def _is_sweep(p_bar, z_mm, protocol, fd) -> bool:
    """Whether the swept variable changes continuously (no steps to group points by)."""
    if protocol == "isometric":
        _, index = _protocol.clusters(p_bar, fd.LEVEL_TOLERANCE_BAR)
        values, limit = p_bar, fd.LEVEL_SPREAD_WARN_BAR
    else:
        _, index = _protocol.clusters(z_mm, _protocol.LENGTH_TOLERANCE_MM)
        values, limit = z_mm, _protocol.LENGTH_SPREAD_MM
    return bool(_protocol._spread(values, index) > limit)


def _bin(ctx, cols, muscle, branch, extra, protocol, bin_width, fd, note):
    """Bin a continuous sweep into points; the rows then are the bins."""
    p_bar, z_mm, force = cols
    bins = _protocol.bin_sweep(p_bar, z_mm, force, muscle, protocol, time=extra.get("time"),
                               phase=extra.get("phase"), branch=branch, width=bin_width,
                               level_tol_bar=fd.LEVEL_TOLERANCE_BAR)
    info = bins.info
    note(f"continuous sweep: {info['samples']} samples binned into {info['points']} points "
         f"({info['width']:g} {info['unit']} bins of {info['swept']} per curve, branch and "
         f"cycle; branches from the {info['branch_from']}); change the width with "
         "bin_width= or --bin-width", warn=False)
    return (bins.p_bar, bins.z_mm, bins.force), bins.muscle, bins.branch, bins.first, info


def _check_tensions(ctx, force, muscle, at, fd, note) -> None:
    """Single-muscle rows carry a tension: a muscle can only pull."""
    fname = ctx.name("force_N")
    for m in (1, 2):
        sel = muscle == m
        if not sel.any():
            continue
        tol = fd.NEGATIVE_TENSION_TOL * max(float(np.max(force[sel])), 0.0)
        low = sel & (force < -tol)
        if low.any():
            i = int(np.argmax(low))
            raise DataError(
                f"{ctx.source}: muscle {m} tension {force[i]:g} N at {at(i)} is negative; "
                f"{fname} of single-muscle rows is that muscle's tension (≥ 0) — "
                "check its sign or the load-cell zero"
            )
        slightly = sel & (force < 0)
        if slightly.any():
            note(f"{int(slightly.sum())} muscle {m} tension(s) slightly below zero "
                 f"(≥ {-tol:.3g} N, load-cell offset) kept as measured", warn=False)


def _held_notes(p_bar, z_mm, protocol, fd, note) -> None:
    """The held variable must have been held; one level or length tells little."""
    if protocol == "isometric":
        centres, index = _protocol.clusters(z_mm, _protocol.LENGTH_TOLERANCE_MM)
        for k, centre in enumerate(centres):
            spread = float(np.ptp(z_mm[index == k]))
            if spread > _protocol.LENGTH_SPREAD_MM:
                note(f"the length of the {centre:.4g} mm curve spreads over {spread:.3g} mm; "
                     "it was not held")
        if len(centres) < 2:
            note(f"only one length ({centres[0]:.4g} mm): the length dependence of the "
                 "model cannot be checked")
        return
    levels, index = _protocol.clusters(p_bar, fd.LEVEL_TOLERANCE_BAR)
    for k, level in enumerate(levels):
        spread = float(np.ptp(p_bar[index == k]))
        if spread > fd.LEVEL_SPREAD_WARN_BAR:
            note(f"the pressure of the {level:.3g} bar level spreads over {spread:.3g} bar; "
                 "it was not held constant (levels are split at gaps over "
                 f"{fd.LEVEL_TOLERANCE_BAR * 1e3:g} mbar)")
    if len(levels) < 2:
        note(f"only one pressure level ({levels[0]:.3g} bar): the pressure dependence of the "
             "model cannot be checked")


def _check_curves(ctx, p_bar, z_mm, muscle, protocol, at, fd) -> None:
    """Every curve has the rows and distinct points a fit needs."""
    iso = protocol == "isometric"
    for m, held, mask in _protocol.group_curves(p_bar, z_mm, muscle, protocol,
                                                fd.LEVEL_TOLERANCE_BAR):
        count = int(mask.sum())
        swept = (np.round(p_bar[mask] / fd.LEVEL_TOLERANCE_BAR) if iso else z_mm[mask])
        distinct = np.unique(swept).size
        if count >= fd.MIN_ROWS_PER_CURVE and distinct >= 3:
            continue
        what = "pair" if m == 0 else f"muscle {m}"
        i = int(np.argmax(mask))
        name, points = ((f"{held:.4g} mm", "pressure level(s)") if iso
                        else (f"{held:.3g} bar", "displacement(s)"))
        column = ctx.name("displacement_mm" if iso else "pressure_bar")
        raise DataError(
            f"{ctx.source}: the {name} curve ({what}, from {at(i)}) has only {count} row(s) "
            f"at {distinct} {points}; a curve needs at least {fd.MIN_ROWS_PER_CURVE} rows at 3 "
            f"or more distinct points — check {column} for a stray value or drop those rows"
        )


def _check_pair_sign(ctx, p_bar, z_mm, force, muscle, protocol, fd, note) -> None:
    """Pair rows follow the load-cell convention: force rising with z."""
    pair = muscle == 0
    if not pair.any():
        return
    if protocol == "isometric":   # compare the held lengths at each (coarse) pressure
        index = np.round(p_bar / 0.5).astype(int)
        levels = np.unique(index) * 0.5
        index = np.searchsorted(np.unique(index), index)
    else:
        levels, index = _protocol.clusters(p_bar, fd.LEVEL_TOLERANCE_BAR)
    slopes = []
    for k, level in enumerate(levels):
        sel = pair & (index == k)
        if sel.sum() >= 3 and np.ptp(z_mm[sel]) > 0 and level > fd.LEVEL_TOLERANCE_BAR:
            slopes.append((level, np.polyfit(z_mm[sel], force[sel], 1)[0]))
    falling = [lv for lv, s in slopes if s < 0]
    fname, zname = ctx.name("force_N"), ctx.name("displacement_mm")
    if slopes and len(falling) == len(slopes):
        raise DataError(
            f"{ctx.source}: pair {fname} falls as {zname} grows at every pressure; pair rows "
            "hold the force the load cell applies, which rises with z like a spring "
            "(docs/formats.md#pam-forces-csv) — negate the pair forces"
        )
    if falling:
        note("pair force falls with z at " + ", ".join(f"{lv:.3g}" for lv in falling)
             + " bar, unlike the other levels")


def assemble(ctx: Context, p_bar, z_mm, force, muscle_raw, branch_raw, geometry,
             max_nan_fraction, notes=None, *, time=None, phase=None, protocol=None,
             bin_width=None) -> Checked:
    """Validate engineering-unit columns (see the module docstring).

    Parameters
    ----------
    ctx : Context
        Where the rows come from.
    p_bar, z_mm, force : array_like
        Gauge pressure [bar], displacement [mm], force [N].
    muscle_raw, branch_raw : array_like or None
        The ``muscle`` and ``branch`` columns.
    geometry : MuscleGeometry
        The muscle (its length bounds the stroke, its rating the pressure).
    max_nan_fraction : float
        Largest share of rows with missing values that are dropped.
    notes : list of str, optional
        Notes made before (header, geometry).
    time : array_like, optional
        Sample times [s] of a continuous sweep.
    phase : array_like, optional
        Its ``phase`` column.
    protocol : str, optional
        ``isobaric`` or ``isometric`` (default: recognised from the data).
    bin_width : float, optional
        Bin width of a sweep, in the swept variable's unit.

    Returns
    -------
    Checked
    """
    from pamident.muscle import forcedata as fd

    note = _Notes(ctx, notes)
    cols = tuple(np.asarray(c, dtype=float) for c in (p_bar, z_mm, force))
    n = cols[0].size
    if n == 0:
        raise DataError(f"{ctx.source}: no data rows")
    muscle = parse_muscle(ctx, muscle_raw, n)
    branch = parse_branch(ctx, branch_raw, n, fd.BRANCHES)
    extra = {"muscle": muscle, "branch": branch, "rows": np.arange(n),
             "time": None if time is None else as_1d(time, "time"),
             "phase": None if phase is None else np.asarray(phase, dtype=object).reshape(-1)}
    cols, extra = _drop_missing(ctx, cols, extra, max_nan_fraction, note)
    muscle, branch, rows = extra["muscle"], extra["branch"], extra["rows"]

    def at(i: int) -> str:
        return ctx.where(int(rows[i]))

    _check_pressure(ctx, cols[0], at, geometry, fd, note)
    _check_displacement(ctx, cols[1], at, geometry, fd)
    _check_force(ctx, cols[2], at, fd)
    chosen = _choose_protocol(ctx, cols[0], cols[1], muscle, protocol, fd, note)
    binning = None
    if (extra["time"] is not None or bin_width is not None) and _is_sweep(cols[0], cols[1], chosen, fd):
        cols, muscle, branch, first, binning = _bin(ctx, cols, muscle, branch, extra, chosen,
                                                    bin_width, fd, note)
        rows = rows[first]
    _check_tensions(ctx, cols[2], muscle, at, fd, note)
    _held_notes(cols[0], cols[1], chosen, fd, note)
    _check_curves(ctx, cols[0], cols[1], muscle, chosen, at, fd)
    _check_pair_sign(ctx, cols[0], cols[1], cols[2], muscle, chosen, fd, note)
    return Checked(cols[0], cols[1], cols[2], muscle, branch, chosen, binning, note.items)

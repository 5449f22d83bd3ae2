"""Muscle force measurements: the ``pam_forces.csv`` reader (docs/formats.md#pam-forces-csv).

A pam_forces table holds quasi-static force tests of the active sub-system:

``pressure_bar``
    Gauge pressure as set on the valves [bar] (both muscles for pair rows).
``displacement_mm``
    Suspension displacement z [mm].
``force_N``
    Pair rows: the force the load cell applies to hold the body at z, F2(p, lm0 + z) −
    F1(p, lm0 − z), which rises with z like a spring. Single-muscle rows: that muscle's
    tension (≥ 0), muscle 1 at length lm0 − z, muscle 2 at lm0 + z.
``muscle`` (optional)
    ``pair`` (default; also an empty cell or ``0``), ``1`` or ``2``.
``branch`` (optional)
    ``loading`` or ``unloading`` (or empty). In this project *loading* means the measured
    force is being increased — the pair pushed forward (z rising) or the single muscle
    stretched — and *unloading* the return stroke, so a friction-like hysteresis puts the
    loading branch above the unloading one for every kind of row.

A ``# key: value`` header may carry the geometry (``d_m_mm``, ``l_m0_mm``, ``p0_bar``,
``p_max_bar`` for the rated gauge pressure) and provenance (``source``). MATLAB, TDMS and
LabVIEW files with the same columns load too (:func:`pamident.io.recordings.load_table`).

Pressure levels
---------------
A recording's set pressure wanders by a few mbar, so rows are grouped into levels by
clustering, not by equality: sorted pressures separated by more than
:data:`LEVEL_TOLERANCE_BAR` (50 mbar) start a new level, and a level's pressure is the
median of its rows. Test levels are normally ≥ 0.5 bar apart; a level whose rows spread
over more than :data:`LEVEL_SPREAD_WARN_BAR` is reported (the pressure was not held).

Validation
----------
Problems that make the data unusable raise :class:`~pamident.errors.DataError` with one
line that names the file, the column and the line. Problems the reader can live with are
repaired or accepted with a :class:`~pamident.errors.DataWarning` and an entry in
the ``notes`` of the :class:`ForceData`.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError
from pamident.muscle.models import MuscleGeometry
from pamident.units import BAR

__all__ = ["REQUIRED_COLUMNS", "OPTIONAL_COLUMNS", "LEVEL_TOLERANCE_BAR",
           "LEVEL_SPREAD_WARN_BAR", "MIN_ROWS_PER_CURVE", "PA_THRESHOLD_BAR",
           "NEGATIVE_PRESSURE_TOL_BAR", "MAX_FORCE_N", "NEGATIVE_TENSION_TOL",
           "MAX_STROKE_FRACTION", "MUSCLE_NAMES", "BRANCHES", "pressure_levels",
           "ForceData", "read_pam_forces", "geometry_from_meta", "geometry_to_meta"]

#: Columns a pam_forces table must have.
REQUIRED_COLUMNS = ("pressure_bar", "displacement_mm", "force_N")
#: Optional columns.
OPTIONAL_COLUMNS = ("muscle", "branch")
#: Sorted gauge pressures further apart than this start a new level [bar].
LEVEL_TOLERANCE_BAR = 0.05
#: A level whose rows spread over more than this is reported as not held constant [bar].
LEVEL_SPREAD_WARN_BAR = 0.25
#: Fewest rows (and distinct displacements, 3) a pressure curve must have.
MIN_ROWS_PER_CURVE = 5
#: Gauge pressures above this cannot be bar: they are Pa or kPa [bar].
PA_THRESHOLD_BAR = 50.0
#: Slightly negative gauge pressures (sensor offset on a vented muscle) are accepted [bar].
NEGATIVE_PRESSURE_TOL_BAR = 0.02
#: Largest |force| a muscle test can hold [N]: the biggest commercial fluidic muscles pull
#: about 6 kN, so anything beyond 1 MN is a unit or data error (and would overflow the
#: squared residuals of the fit).
MAX_FORCE_N = 1e6
#: Negative single-muscle tension accepted as load-cell offset, fraction of the largest.
NEGATIVE_TENSION_TOL = 0.05
#: Largest contraction of any McKibben muscle: the braid locks at 54.7°, where an ideal
#: muscle has shortened by 1 − 1/√3 ≈ 42 % (Chou & Hannaford 1996); a displacement this
#: large (in either direction) cannot be a muscle test of a muscle of length lm0.
MAX_STROKE_FRACTION = 1.0 - 1.0 / math.sqrt(3.0)

#: Integer code ↔ text of the ``muscle`` column.
MUSCLE_NAMES = {0: "pair", 1: "1", 2: "2"}
#: Values of the ``branch`` column (besides empty).
BRANCHES = ("loading", "unloading")


def pressure_levels(pressure, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Group pressures into levels: sorted values more than ``tol`` apart start a new level.

    Parameters
    ----------
    pressure : array_like
        Pressures (any unit).
    tol : float
        Largest gap inside one level (same unit).

    Returns
    -------
    levels : ndarray
        Median pressure of each level, ascending.
    index : ndarray of int
        Level of each input value.

    Examples
    --------
    A regulator holds its set levels within a few mbar:

    >>> levels, index = pressure_levels([1.003, 0.998, 2.001, 1.0, 1.999], tol=0.05)
    >>> levels.tolist(), index.tolist()
    ([1.0, 2.0], [0, 0, 1, 0, 1])
    """
    p = np.asarray(pressure, dtype=float)
    if p.size == 0:
        return np.empty(0), np.empty(0, dtype=int)
    order = np.argsort(p, kind="stable")
    starts = np.concatenate([[0], np.nonzero(np.diff(p[order]) > tol)[0] + 1])
    sorted_index = np.zeros(p.size, dtype=int)
    sorted_index[starts[1:]] = 1
    sorted_index = np.cumsum(sorted_index)
    index = np.empty(p.size, dtype=int)
    index[order] = sorted_index
    levels = np.array([np.median(p[index == k]) for k in range(len(starts))])
    return levels, index


@dataclass(frozen=True, eq=False)
class ForceData:
    """Validated muscle force tests (rows of a pam_forces table), SI units.

    Parameters
    ----------
    pressure : ndarray
        Gauge pressure of each row [Pa].
    z : ndarray
        Suspension displacement [m].
    force : ndarray
        Force [N]: pair rows in the load-cell convention of docs/formats.md#pam-forces-csv, single rows
        the tension of that muscle.
    muscle : ndarray of int
        0 = pair, 1 or 2 = single-muscle isobar of that muscle.
    branch : ndarray of str
        ``"loading"``, ``"unloading"`` or ``""``.
    geometry : MuscleGeometry
        From the header keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar`` (``p_max_bar``) when
        present, else the defaults.
    meta : dict
        The file header.
    source : str
        File path or ``"arrays"``.
    notes : tuple of str
        What the reader repaired or could not check, in words.
    """

    pressure: np.ndarray
    z: np.ndarray
    force: np.ndarray
    muscle: np.ndarray
    branch: np.ndarray
    geometry: MuscleGeometry = field(default_factory=MuscleGeometry)
    meta: dict = field(default_factory=dict)
    source: str = "arrays"
    notes: tuple[str, ...] = ()

    # -- structure ---------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.pressure.size)

    def levels(self) -> tuple[np.ndarray, np.ndarray]:
        """Pressure levels [Pa] and the level index of every row (see :func:`pressure_levels`)."""
        return pressure_levels(self.pressure, LEVEL_TOLERANCE_BAR * BAR)

    @property
    def pressure_levels_bar(self) -> np.ndarray:
        """Sorted gauge pressure levels [bar]."""
        return self.levels()[0] / BAR

    def curves(self) -> list[tuple[int, float, np.ndarray]]:
        """One entry per measured curve, sorted by muscle (pair first) then pressure.

        Returns
        -------
        list of (muscle, pressure_Pa, mask)
            ``muscle`` 0 (pair), 1 or 2; ``pressure_Pa`` the level's gauge pressure [Pa];
            ``mask`` a boolean array selecting the curve's rows (both branches).
        """
        levels, index = self.levels()
        out = []
        for m in sorted(set(self.muscle.tolist())):
            for k, level in enumerate(levels):
                mask = (self.muscle == m) & (index == k)
                if mask.any():
                    out.append((int(m), float(level), mask))
        return out

    def subset(self, mask) -> ForceData:
        """The rows selected by ``mask`` (boolean array or indices), not re-validated."""
        mask = np.asarray(mask)
        return replace(self, pressure=self.pressure[mask], z=self.z[mask],
                       force=self.force[mask], muscle=self.muscle[mask],
                       branch=self.branch[mask])

    @property
    def has_single_muscle(self) -> bool:
        """True when the data hold single-muscle isobars (rows with muscle 1 or 2)."""
        return bool(np.any(self.muscle != 0))

    # -- construction ------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, pressure, z, force, muscle=None, branch=None, geometry=None,
                    meta=None, source="arrays", *, max_nan_fraction=0.05) -> ForceData:
        """Build from SI arrays, validated like :func:`read_pam_forces`.

        Parameters
        ----------
        pressure : array_like
            Gauge pressure [Pa].
        z : array_like
            Displacement [m].
        force : array_like
            Force [N] (see the class docstring).
        muscle : array_like, optional
            0/``"pair"``, 1 or 2 per row (default: all pair).
        branch : array_like, optional
            ``"loading"``, ``"unloading"`` or ``""`` per row.
        geometry : MuscleGeometry, optional
        meta : dict, optional
        source : str
        max_nan_fraction : float
            Rows with NaN are dropped (with a warning) when they are at most this
            fraction of all rows; more is a :class:`~pamident.errors.DataError`.
        """
        p = _as_1d(pressure, "pressure")
        zz = _as_1d(z, "z")
        f = _as_1d(force, "force")
        if not (p.size == zz.size == f.size):
            raise DataError(f"{source}: pressure, z and force have different lengths "
                            f"({p.size}, {zz.size}, {f.size})")
        finite_p = p[np.isfinite(p)]
        if finite_p.size and 0 < np.max(np.abs(finite_p)) <= 20.0:
            raise DataError(f"{source}: pressures up to {np.max(finite_p):g} look like bar; "
                            "from_arrays takes Pa (multiply by 1e5)")
        finite_z = zz[np.isfinite(zz)]
        if finite_z.size and np.max(np.abs(finite_z)) > 1.0:
            raise DataError(f"{source}: displacements up to {np.max(np.abs(finite_z)):g} look "
                            "like mm; from_arrays takes metres (divide by 1000)")
        ctx = _Context(source=str(source), where=lambda i: f"row {i + 1}", file=False)
        return _assemble(ctx, p / BAR, zz * 1e3, f, muscle, branch, geometry,
                         dict(meta or {}), max_nan_fraction)

    @classmethod
    def from_frame(cls, frame, meta=None, *, geometry=None, source="frame",
                   max_nan_fraction=0.05) -> ForceData:
        """Build from a table with the §5.1 columns (engineering units), validated.

        This is what :func:`read_pam_forces` does after loading the file; ``frame``
        may come from anywhere (e.g. :meth:`to_frame`).

        Parameters
        ----------
        frame : pandas.DataFrame
            Columns ``pressure_bar``, ``displacement_mm``, ``force_N``, optional
            ``muscle`` and ``branch``; ``frame.attrs["first_line"]`` (set by
            :func:`pamident.io.recordings.load_table`) lets messages cite file lines.
        meta : dict, optional
            Header; geometry keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar``, ``p_max_bar``.
        geometry : MuscleGeometry, optional
            Overrides the header's geometry.
        source : str
            Named in messages and kept as ``source``.
        max_nan_fraction : float
            See :func:`read_pam_forces`.
        """
        from pamident.io.csvio import coerce_numeric, row_location

        meta = dict(meta or {})
        missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
        if missing:
            have = ", ".join(map(str, frame.columns[:10])) or "none"
            raise DataError(
                f"{source}: missing column(s) {', '.join(missing)} (has: {have}); a pam_forces "
                f"table needs {', '.join(REQUIRED_COLUMNS)} and optionally muscle, branch"
            )
        frame = frame.copy()
        coerce_numeric(frame, REQUIRED_COLUMNS, source)
        ctx = _Context(source=str(source), where=lambda i: row_location(frame, i), file=True)
        cols = {c: frame[c].to_numpy(dtype=float) for c in REQUIRED_COLUMNS}
        notes = []
        if geometry is None:
            geometry = geometry_from_meta(meta, source)
            if "d_m_mm" not in meta or "l_m0_mm" not in meta:
                notes.append(f"no d_m_mm/l_m0_mm in the header: geometry assumed d_m = "
                             f"{geometry.d_m * 1e3:g} mm, l_m0 = {geometry.l_m0 * 1e3:g} mm")
        elif _geometry_keys(meta) and geometry_from_meta(meta, source) != geometry:
            notes.append("the geometry given by the caller overrides the one in the header")
        muscle = frame["muscle"].to_numpy() if "muscle" in frame.columns else None
        branch = frame["branch"].to_numpy() if "branch" in frame.columns else None
        return _assemble(ctx, cols["pressure_bar"], cols["displacement_mm"], cols["force_N"],
                         muscle, branch, geometry, meta, max_nan_fraction, notes)

    def to_frame(self):
        """The rows as a §5.1 table: pressure_bar, displacement_mm, force_N, muscle[, branch]."""
        import pandas as pd

        data = {
            "pressure_bar": self.pressure / BAR,
            "displacement_mm": self.z * 1e3,
            "force_N": self.force,
            "muscle": [MUSCLE_NAMES[int(m)] for m in self.muscle],
        }
        if np.any(self.branch != ""):
            data["branch"] = self.branch.astype(object)
        return pd.DataFrame(data)

    def geometry_meta(self) -> dict[str, float]:
        """Header keys that carry the ``geometry`` in a pam_forces file."""
        return geometry_to_meta(self.geometry)

    # -- reporting ---------------------------------------------------------------------
    def to_dict(self) -> dict:
        """What the data hold, for JSON (curves, ranges, geometry, notes)."""
        curves = []
        for m, level, mask in self.curves():
            curves.append({
                "muscle": MUSCLE_NAMES[m],
                "pressure_bar": level / BAR,
                "rows": int(mask.sum()),
                "branches": sorted(set(self.branch[mask].tolist()) - {""}),
                "displacement_mm": [float(self.z[mask].min() * 1e3), float(self.z[mask].max() * 1e3)],
                "force_N": [float(self.force[mask].min()), float(self.force[mask].max())],
            })
        return {
            "kind": "pam_forces",
            "source": self.source,
            "rows": len(self),
            "pressure_levels_bar": self.pressure_levels_bar.tolist(),
            "single_muscle": self.has_single_muscle,
            "geometry": geometry_to_meta(self.geometry),
            "curves": curves,
            "notes": list(self.notes),
        }

    def report(self) -> str:
        """Human summary: rows, curves per muscle, ranges, geometry, notes."""
        lines = [f"pam_forces {self.source}: {len(self)} rows"]
        for m in sorted(set(self.muscle.tolist())):
            sel = self.muscle == m
            levels = pressure_levels(self.pressure[sel], LEVEL_TOLERANCE_BAR * BAR)[0] / BAR
            what = "pair tests" if m == 0 else f"muscle {m} isobars"
            branches = sorted(set(self.branch[sel].tolist()) - {""})
            lines.append(
                f"  {what}: {int(sel.sum())} rows at {len(levels)} level(s) "
                f"{', '.join(f'{v:.3g}' for v in levels)} bar; "
                f"z {self.z[sel].min() * 1e3:.4g} to {self.z[sel].max() * 1e3:.4g} mm; "
                f"force {self.force[sel].min():.4g} to {self.force[sel].max():.4g} N"
                + (f"; branches {', '.join(branches)}" if branches else "")
            )
        g = self.geometry
        lines.append(f"  geometry: d_m = {g.d_m * 1e3:g} mm, l_m0 = {g.l_m0 * 1e3:g} mm, "
                     f"p0 = {g.p0 / BAR:g} bar, rated {g.p_max_gauge / BAR:g} bar gauge")
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def plot(self, ax=None, **style):
        """Force against displacement, one colour per pressure, one panel per row kind.

        Parameters
        ----------
        ax : matplotlib.axes.Axes or sequence of Axes, optional
            One axes for everything, or one per kind of row (a new figure otherwise).
        **style
            Passed to :func:`pamident.plotting.fitplot.force_data_plot`.

        Returns
        -------
        PamPlot
        """
        from pamident.plotting.fitplot import force_data_plot

        return force_data_plot(self, ax=ax, **style)


def read_pam_forces(path: str | os.PathLike, *, geometry: MuscleGeometry | None = None,
                    max_nan_fraction: float = 0.05, map=None, units=None, group=None,
                    variable=None, columns=None) -> ForceData:
    """Read and validate a pam_forces table (CSV, MAT, TDMS or LVM; docs/formats.md#pam-forces-csv).

    Parameters
    ----------
    path : path-like
        The file.
    geometry : MuscleGeometry, optional
        Muscle geometry; overrides the header keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar``.
    max_nan_fraction : float
        Rows with missing values are dropped with a :class:`~pamident.errors.DataWarning`
        when they are at most this fraction of the rows; more is a
        :class:`~pamident.errors.DataError`.
    map : mapping, optional
        ``{COLUMN: CHANNEL}``: the file's channels holding ``pressure_bar``,
        ``displacement_mm``, ``force_N`` (see :func:`pamident.io.recordings.load_table`).
    units : mapping, optional
        ``{NAME: unit}``, e.g. ``{"force": "kN"}``: the values are converted.
    group, variable, columns : optional
        TDMS group or LVM segment, MAT variable, names of a MAT 2-D array's columns.

    Returns
    -------
    ForceData

    Raises
    ------
    DataError
        With one line saying what is wrong (see the module docstring), including unit
        slips the forces give away against pressure and diameter (forces in kN, pressures
        in MPa; :func:`pamident.io.plausibility.check_force_test`).

    Examples
    --------
    >>> data = read_pam_forces("data/pam_forces.csv")     # the shipped synthetic tests
    >>> len(data.force), data.has_single_muscle
    (1616, True)
    """
    from pamident.io.recordings import load_table

    if not (0.0 <= max_nan_fraction <= 1.0):
        raise UsageError(f"max_nan_fraction must be within [0, 1], got {max_nan_fraction!r}")
    meta, frame = load_table(path, numeric=REQUIRED_COLUMNS, map=map, units=units, group=group,
                             variable=variable, columns=columns)
    data = ForceData.from_frame(frame, meta, geometry=geometry, source=str(path),
                                max_nan_fraction=max_nan_fraction)
    _check_units(data, frame, meta, geometry)
    return data


def _check_units(data: ForceData, frame, meta, geometry) -> None:
    """Forces that do not fit pressure and diameter name their unit slip (io.plausibility).

    Run after the table's own checks, which name the more specific faults first.
    """
    from pamident.io import plausibility

    plausibility.check_force_test(
        data.pressure / BAR, data.force, data.geometry.d_m, data.source,
        declared=plausibility.known_units(frame),
        default_diameter=geometry is None and "d_m_mm" not in meta)


# -- geometry in the header ----------------------------------------------------------------
#: Header key → (MuscleGeometry field, scale from the header unit to SI).
_GEOMETRY_KEYS = {
    "d_m_mm": ("d_m", 1e-3),
    "l_m0_mm": ("l_m0", 1e-3),
    "p0_bar": ("p0", BAR),
    "p_max_bar": ("p_max_gauge", BAR),
}


def _geometry_keys(meta: Mapping) -> list[str]:
    return [k for k in _GEOMETRY_KEYS if k in meta]


def geometry_from_meta(meta: Mapping, source: str = "header") -> MuscleGeometry:
    """Muscle geometry from header keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar``, ``p_max_bar``.

    Parameters
    ----------
    meta : mapping
        Header metadata; missing keys take the :class:`~pamident.muscle.models.MuscleGeometry`
        defaults.
    source : str
        Named in error messages.

    Returns
    -------
    MuscleGeometry
    """
    kw = {}
    for key, (name, scale) in _GEOMETRY_KEYS.items():
        if key not in meta:
            continue
        text = str(meta[key]).strip()
        try:
            value = float(text)
        except ValueError:
            raise DataError(f"{source}: header {key}: {text!r} is not a number") from None
        kw[name] = value * scale
    try:
        return MuscleGeometry(**kw)
    except UsageError as exc:
        raise DataError(f"{source}: header gives a bad muscle geometry ({exc})") from None


def geometry_to_meta(geometry: MuscleGeometry) -> dict[str, float]:
    """Header keys (engineering units) for ``geometry``; inverse of :func:`geometry_from_meta`.

    Parameters
    ----------
    geometry : MuscleGeometry

    Returns
    -------
    dict
        ``d_m_mm``, ``l_m0_mm``, ``p0_bar``, ``p_max_bar``.
    """
    return {key: float(f"{getattr(geometry, name) / scale:.12g}")
            for key, (name, scale) in _GEOMETRY_KEYS.items()}


# -- validation ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Context:
    """Where the rows come from: names in messages and how to cite a row."""

    source: str
    where: Callable[[int], str]
    file: bool  # True: engineering column names (a file); False: SI arrays

    def name(self, column: str) -> str:
        if self.file:
            return column
        return {"pressure_bar": "pressure", "displacement_mm": "z", "force_N": "force"}.get(
            column, column)


def _as_1d(values, name: str) -> np.ndarray:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise DataError(f"{name} must be an array of numbers") from None
    return arr.reshape(-1)


def _parse_muscle(ctx: _Context, raw, n: int) -> np.ndarray:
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


def _parse_branch(ctx: _Context, raw, n: int) -> np.ndarray:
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
        if text not in ("", *BRANCHES):
            raise DataError(f"{ctx.source}: column branch has {v!r} at {ctx.where(i)}; "
                            "use loading, unloading or leave it empty")
        out[i] = text
    return out


def _assemble(ctx: _Context, p_bar, z_mm, force, muscle_raw, branch_raw, geometry, meta,
              max_nan_fraction, notes: list[str] | None = None) -> ForceData:
    """Validate engineering-unit columns and build a :class:`ForceData` (SI)."""
    notes = list(notes or [])

    def note(text: str, warn: bool = True) -> None:
        notes.append(text)
        if warn:
            warnings.warn(f"{ctx.source}: {text}", DataWarning, stacklevel=4)

    geometry = geometry if geometry is not None else MuscleGeometry()
    p_bar = np.asarray(p_bar, dtype=float)
    z_mm = np.asarray(z_mm, dtype=float)
    force = np.asarray(force, dtype=float)
    n = p_bar.size
    if n == 0:
        raise DataError(f"{ctx.source}: no data rows")
    muscle = _parse_muscle(ctx, muscle_raw, n)
    branch = _parse_branch(ctx, branch_raw, n)
    rows = np.arange(n)  # original row of every kept row, to cite lines after dropping

    # Missing values: a few are dropped, many mean the file is broken.
    finite = np.isfinite(p_bar) & np.isfinite(z_mm) & np.isfinite(force)
    if not finite.all():
        n_bad = int((~finite).sum())
        cols = [ctx.name(c) for c, v in zip(REQUIRED_COLUMNS, (p_bar, z_mm, force))
                if not np.isfinite(v).all()]
        first = ctx.where(int(np.argmax(~finite)))
        frac = n_bad / n
        if frac > max_nan_fraction:
            raise DataError(
                f"{ctx.source}: {n_bad} of {n} rows ({frac:.1%}) have missing or non-finite "
                f"values in {', '.join(cols)} (first at {first}); more than "
                f"{max_nan_fraction:.0%} — fix the file rather than drop them"
            )
        note(f"dropped {n_bad} of {n} rows with missing values in {', '.join(cols)} "
             f"(first at {first})")
        p_bar, z_mm, force = p_bar[finite], z_mm[finite], force[finite]
        muscle, branch, rows = muscle[finite], branch[finite], rows[finite]

    def at(i: int) -> str:
        return ctx.where(int(rows[i]))

    pname, zname, fname = (ctx.name(c) for c in REQUIRED_COLUMNS)

    # Pressure: gauge, in bar, within what a muscle is rated for.
    p_max = float(np.max(p_bar))
    if p_max > PA_THRESHOLD_BAR:
        i = int(np.argmax(p_bar))
        if not ctx.file:
            raise DataError(f"{ctx.source}: gauge pressure up to {p_max * BAR:g} Pa "
                            f"({p_max:g} bar, at {at(i)}) is no muscle test pressure; check units")
        unit, factor = ("Pa", "1e5") if p_max > 100 * PA_THRESHOLD_BAR else ("kPa", "100")
        raise DataError(f"{ctx.source}: {pname} values up to {p_max:g} (at {at(i)}) look like "
                        f"{unit}, not bar; divide the column by {factor}")
    p_min = float(np.min(p_bar))
    if p_min < -NEGATIVE_PRESSURE_TOL_BAR:
        i = int(np.argmin(p_bar))
        raise DataError(f"{ctx.source}: negative gauge pressure {p_min:g} bar in {pname} at "
                        f"{at(i)}; pressures are gauge (0 = atmospheric) — a vacuum cannot "
                        "drive a muscle, check the sign or the zero of the sensor")
    if p_max <= LEVEL_TOLERANCE_BAR:
        raise DataError(f"{ctx.source}: every gauge pressure in {pname} is within "
                        f"{LEVEL_TOLERANCE_BAR * 1e3:g} mbar of 0 (largest {p_max:g} bar); a "
                        "muscle at atmospheric pressure pulls no force, so there is nothing to "
                        "fit — check that the column holds gauge pressure in bar")
    rated = geometry.p_max_gauge / BAR
    if p_max > rated + LEVEL_TOLERANCE_BAR:
        note(f"pressures up to {p_max:g} bar exceed the muscle's rated {rated:g} bar gauge")

    # Displacement: millimetres, within what a muscle of this length can travel.
    z_abs = np.abs(z_mm)
    if ctx.file and z_abs.max() < 0.1 and np.ptp(z_mm) > 0:
        raise DataError(f"{ctx.source}: all {zname} values are within ±0.1 (largest "
                        f"|z| = {z_abs.max():g}); they look like metres — multiply by 1000")
    z_limit = MAX_STROKE_FRACTION * geometry.l_m0 * 1e3
    if z_abs.max() >= z_limit:
        i = int(np.argmax(z_abs))
        raise DataError(
            f"{ctx.source}: |{zname}| = {z_abs[i]:g} mm at {at(i)} is beyond the range of a "
            f"muscle of l_m0 = {geometry.l_m0 * 1e3:g} mm (a McKibben muscle travels at most "
            f"{MAX_STROKE_FRACTION:.0%} of its length, {z_limit:.0f} mm); check the units or "
            "the l_m0_mm header"
        )

    # Force: newtons, of a size a muscle test can have, and actually measured.
    f_abs = np.abs(force)
    if f_abs.max() > MAX_FORCE_N:
        i = int(np.argmax(f_abs))
        raise DataError(f"{ctx.source}: |{fname}| = {f_abs[i]:g} N at {at(i)} is beyond any "
                        f"pneumatic muscle (over {MAX_FORCE_N:g} N); check the units of "
                        f"{fname} (newtons)")
    if np.ptp(force) == 0:
        raise DataError(f"{ctx.source}: {fname} is {force[0]:g} N in every row; the load cell "
                        "recorded no force change, so there is nothing to fit")

    # Single-muscle rows carry a tension: a muscle can only pull.
    single = muscle != 0
    if single.any():
        for m in (1, 2):
            sel = muscle == m
            if not sel.any():
                continue
            tol = NEGATIVE_TENSION_TOL * max(float(np.max(force[sel])), 0.0)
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

    # Pressure levels and curves.
    levels, index = pressure_levels(p_bar, LEVEL_TOLERANCE_BAR)
    for k, level in enumerate(levels):
        spread = float(np.ptp(p_bar[index == k]))
        if spread > LEVEL_SPREAD_WARN_BAR:
            note(f"the pressure of the {level:.3g} bar level spreads over {spread:.3g} bar; "
                 "it was not held constant (levels are split at gaps over "
                 f"{LEVEL_TOLERANCE_BAR * 1e3:g} mbar)")
    for m in sorted(set(muscle.tolist())):
        for k, level in enumerate(levels):
            sel = (muscle == m) & (index == k)
            count = int(sel.sum())
            if count == 0:
                continue
            distinct = np.unique(z_mm[sel]).size
            if count < MIN_ROWS_PER_CURVE or distinct < 3:
                what = "pair" if m == 0 else f"muscle {m}"
                i = int(np.argmax(sel))
                raise DataError(
                    f"{ctx.source}: the {level:.3g} bar curve ({what}, from {at(i)}) has only "
                    f"{count} row(s) at {distinct} displacement(s); a curve needs at least "
                    f"{MIN_ROWS_PER_CURVE} rows at 3 or more displacements — check {pname} "
                    "for a stray value or drop those rows"
                )
    if len(levels) < 2:
        note(f"only one pressure level ({levels[0]:.3g} bar): the pressure dependence of the "
             "model cannot be checked")

    # Pair rows must follow the load-cell convention (force rising with z).
    pair = muscle == 0
    if pair.any():
        slopes = []
        for k, level in enumerate(levels):
            sel = pair & (index == k)
            if sel.sum() >= 3 and np.ptp(z_mm[sel]) > 0 and level > LEVEL_TOLERANCE_BAR:
                slopes.append((level, np.polyfit(z_mm[sel], force[sel], 1)[0]))
        falling = [lv for lv, s in slopes if s < 0]
        if slopes and len(falling) == len(slopes):
            raise DataError(
                f"{ctx.source}: pair {fname} falls as {zname} grows at every pressure; pair rows "
                "hold the force the load cell applies, which rises with z like a spring "
                "(docs/formats.md#pam-forces-csv) — negate the pair forces"
            )
        if falling:
            note("pair force falls with z at " + ", ".join(f"{lv:.3g}" for lv in falling)
                 + " bar, unlike the other levels")

    return ForceData(
        pressure=p_bar * BAR,
        z=z_mm / 1e3,
        force=force,
        muscle=muscle,
        branch=branch,
        geometry=geometry,
        meta=meta,
        source=ctx.source,
        notes=tuple(notes),
    )

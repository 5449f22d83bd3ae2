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
    force is being increased — the pair pushed forward (z rising), the single muscle
    stretched, or the muscle inflated at a held length — and *unloading* the return
    stroke (venting).
``time_s``, ``phase`` (optional)
    A continuous sweep recording: sample time [s] and the phase (``inflate``/``vent``,
    ``up``/``down`` ...); the samples are binned into points
    (:func:`pamident.muscle.protocol.bin_sweep`).

A curve is all rows at one pressure level (``isobaric`` tests) or at one length
(``isometric`` tests: the pressure swept at a held length), both branches and every
repeat together (:mod:`pamident.muscle.protocol`); the header's ``protocol`` key says
which, or the data show it.

A ``# key: value`` header may carry the geometry (``d_m_mm``, ``l_m0_mm``, ``p0_bar``,
``p_max_bar`` for the rated gauge pressure — or ``d_m``, ``l_m0`` in metres and ``p0``,
``p_max_gauge`` in bar, the ``constants`` of a fit JSON), the ``protocol`` and provenance
(``source``); keys it does not know are reported (:data:`KNOWN_HEADER_KEYS`). MATLAB, TDMS
and LabVIEW files with the same columns load too (:func:`pamident.io.recordings.load_table`).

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
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError
from pamident.muscle import _forcecheck
from pamident.muscle.models import MuscleGeometry
from pamident.muscle.protocol import PROTOCOLS, Curve, clusters, group_curves
from pamident.units import BAR

__all__ = ["REQUIRED_COLUMNS", "OPTIONAL_COLUMNS", "LEVEL_TOLERANCE_BAR",
           "LEVEL_SPREAD_WARN_BAR", "MIN_ROWS_PER_CURVE", "PA_THRESHOLD_BAR",
           "NEGATIVE_PRESSURE_TOL_BAR", "MAX_FORCE_N", "NEGATIVE_TENSION_TOL",
           "MAX_STROKE_FRACTION", "MUSCLE_NAMES", "BRANCHES", "KNOWN_HEADER_KEYS",
           "pressure_levels", "ForceData", "read_pam_forces", "geometry_from_meta",
           "geometry_to_meta"]

#: Columns a pam_forces table must have.
REQUIRED_COLUMNS = ("pressure_bar", "displacement_mm", "force_N")
#: Optional columns (``time_s`` and ``phase`` mark a continuous sweep recording).
OPTIONAL_COLUMNS = ("muscle", "branch", "time_s", "phase")
#: Sorted gauge pressures further apart than this start a new level [bar].
LEVEL_TOLERANCE_BAR = 0.05
#: A level whose rows spread over more than this is reported as not held constant [bar].
LEVEL_SPREAD_WARN_BAR = 0.25
#: Fewest rows a curve must have, at as many distinct points (displacements of an
#: isobaric curve, pressure levels of an isometric one).
MIN_ROWS_PER_CURVE = 3
#: Gauge pressures above this cannot be bar: they are Pa or kPa [bar].
PA_THRESHOLD_BAR = 50.0
#: Slightly negative gauge pressures (sensor offset on a vented muscle) are accepted [bar]:
#: the zero of a 10 bar transducer of 1 % full-scale accuracy; a sign slip is far beyond.
NEGATIVE_PRESSURE_TOL_BAR = 0.1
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
    return clusters(pressure, tol)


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
        0 = pair, 1 or 2 = single-muscle test of that muscle.
    branch : ndarray of str
        ``"loading"``, ``"unloading"`` or ``""``.
    geometry : MuscleGeometry
        From the header keys ``d_m_mm``/``d_m``, ``l_m0_mm``/``l_m0``, ``p0_bar``/``p0``
        (``p_max_bar``/``p_max_gauge``) when present, else the defaults.
    meta : dict
        The file header.
    source : str
        File path or ``"arrays"``.
    notes : tuple of str
        What the reader repaired or could not check, in words.
    protocol : {"isobaric", "isometric"}
        Whether each curve is at one pressure level or at one length
        (:mod:`pamident.muscle.protocol`).
    binning : dict or None
        How a continuous sweep was binned into these rows (``swept``, ``width``, ``unit``,
        ``samples``, ``points``, ``branch_from``, ``cycles``); ``None`` for step tests.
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
    protocol: str = "isobaric"
    binning: dict | None = None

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

    @property
    def isometric(self) -> bool:
        """True when each curve is at one length (the pressure swept)."""
        return self.protocol == "isometric"

    def curves(self) -> list[Curve]:
        """One entry per measured curve, sorted by muscle (pair first), then held value.

        Returns
        -------
        list of Curve
            ``(muscle, held, mask)``: ``muscle`` 0 (pair), 1 or 2; ``held`` the curve's
            gauge pressure [Pa] (isobaric) or displacement z [m] (isometric); ``mask`` a
            boolean array selecting the curve's rows (both branches, every repeat).
        """
        scale = 1e-3 if self.isometric else BAR
        return [Curve(m, held * scale, mask) for m, held, mask in
                group_curves(self.pressure / BAR, self.z * 1e3, self.muscle, self.protocol,
                             LEVEL_TOLERANCE_BAR)]

    def subset(self, mask) -> ForceData:
        """The rows selected by ``mask`` (boolean array or indices), not re-validated.

        Parameters
        ----------
        mask : array_like
            Boolean array or row indices.
        """
        mask = np.asarray(mask)
        return replace(self, pressure=self.pressure[mask], z=self.z[mask],
                       force=self.force[mask], muscle=self.muscle[mask],
                       branch=self.branch[mask])

    @property
    def has_single_muscle(self) -> bool:
        """True when the data hold single-muscle tests (rows with muscle 1 or 2)."""
        return bool(np.any(self.muscle != 0))

    @property
    def has_branches(self) -> bool:
        """True when the rows carry both a loading and an unloading branch."""
        return bool(np.any(self.branch == "loading") and np.any(self.branch == "unloading"))

    @property
    def has_pair(self) -> bool:
        """True when the data hold pair tests (rows with muscle ``pair``)."""
        return bool(np.any(self.muscle == 0))

    # -- construction ------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, pressure, z, force, muscle=None, branch=None, geometry=None,
                    meta=None, source="arrays", *, max_nan_fraction=0.05, protocol=None,
                    time=None, phase=None, bin_width=None) -> ForceData:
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
        protocol : {"isobaric", "isometric"}, optional
            What a curve is (default: the ``protocol`` of ``meta``, else recognised).
        time : array_like, optional
            Sample times [s] of a continuous sweep (binned into points).
        phase : array_like, optional
            Phase words of a continuous sweep (:data:`pamident.muscle.protocol.PHASE_WORDS`).
        bin_width : float, optional
            Bin width of a continuous sweep [bar or mm, the swept variable's unit].
        """
        p = _forcecheck.as_1d(pressure, "pressure")
        zz = _forcecheck.as_1d(z, "z")
        f = _forcecheck.as_1d(force, "force")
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
        ctx = _forcecheck.Context(source=str(source), where=lambda i: f"row {i + 1}", file=False)
        meta = dict(meta or {})
        return cls._build(ctx, (p / BAR, zz * 1e3, f), muscle, branch, geometry, meta,
                          max_nan_fraction, [], time=time, phase=phase, bin_width=bin_width,
                          protocol=protocol if protocol is not None else meta.get("protocol"))

    @classmethod
    def _build(cls, ctx, cols, muscle, branch, geometry, meta, max_nan_fraction, notes,
               **kw) -> ForceData:
        geometry = geometry if geometry is not None else MuscleGeometry()
        p_bar, z_mm, force = cols
        c = _forcecheck.assemble(ctx, p_bar, z_mm, force, muscle, branch, geometry,
                                 max_nan_fraction, notes, **kw)
        return cls(pressure=c.p_bar * BAR, z=c.z_mm / 1e3, force=c.force, muscle=c.muscle,
                   branch=c.branch, geometry=geometry, meta=meta, source=ctx.source,
                   notes=tuple(c.notes), protocol=c.protocol, binning=c.binning)

    @classmethod
    def from_frame(cls, frame, meta=None, *, geometry=None, source="frame",
                   max_nan_fraction=0.05, protocol=None, bin_width=None, d_m=None,
                   l_m0=None) -> ForceData:
        """Build from a table with the §5.1 columns (engineering units), validated.

        This is what :func:`read_pam_forces` does after loading the file; ``frame``
        may come from anywhere (e.g. :meth:`to_frame`).

        Parameters
        ----------
        frame : pandas.DataFrame
            Columns ``pressure_bar``, ``displacement_mm``, ``force_N``, optional
            ``muscle``, ``branch``, ``time_s`` and ``phase``; ``frame.attrs["first_line"]``
            (set by :func:`pamident.io.recordings.load_table`) lets messages cite file lines.
        meta : dict, optional
            Header; geometry keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar``, ``p_max_bar`` (or
            ``d_m``, ``l_m0`` in metres, ``p0``, ``p_max_gauge`` in bar), ``protocol``.
        geometry : MuscleGeometry, optional
            Overrides the header's geometry.
        source : str
            Named in messages and kept as ``source``.
        max_nan_fraction : float
            See :func:`read_pam_forces`.
        protocol : {"isobaric", "isometric"}, optional
            Overrides the header's ``protocol``.
        bin_width : float, optional
            Bin width of a continuous sweep (:func:`read_pam_forces`).
        d_m, l_m0 : float, optional
            Diameter and rest length [m] overriding the header's.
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
        coerce_numeric(frame, (*REQUIRED_COLUMNS, "time_s"), source)
        ctx = _forcecheck.Context(source=str(source), where=lambda i: row_location(frame, i),
                                  file=True)
        notes = _header_notes(meta, frame, source)
        geometry = _geometry_of(meta, geometry, d_m, l_m0, source, notes)

        def column(name):
            return frame[name].to_numpy() if name in frame.columns else None

        time = column("time_s")
        return cls._build(ctx, tuple(frame[c].to_numpy(dtype=float) for c in REQUIRED_COLUMNS),
                          column("muscle"), column("branch"), geometry, meta, max_nan_fraction,
                          notes, time=None if time is None else time.astype(float),
                          phase=column("phase"), bin_width=bin_width,
                          protocol=protocol if protocol is not None else meta.get("protocol"))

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

    def header_meta(self) -> dict:
        """Header keys that let a file of :meth:`to_frame` read back the same:
        the geometry and the ``protocol``."""
        return {**self.geometry_meta(), "protocol": self.protocol}

    # -- reporting ---------------------------------------------------------------------
    def _curve_entry(self, m: int, held: float, mask) -> dict:
        entry = {"muscle": MUSCLE_NAMES[m], "protocol": self.protocol,
                 "pressure_bar": None if self.isometric else held / BAR,
                 "displacement_mm_held": held * 1e3 if self.isometric else None,
                 "rows": int(mask.sum()),
                 "branches": sorted(set(self.branch[mask].tolist()) - {""}),
                 "displacement_mm": [float(self.z[mask].min() * 1e3),
                                     float(self.z[mask].max() * 1e3)],
                 "pressure_range_bar": [float(self.pressure[mask].min() / BAR),
                                        float(self.pressure[mask].max() / BAR)],
                 "force_N": [float(self.force[mask].min()), float(self.force[mask].max())]}
        return entry

    def to_dict(self) -> dict:
        """What the data hold, for JSON (protocol, curves, ranges, geometry, notes)."""
        return {
            "kind": "pam_forces",
            "source": self.source,
            "rows": len(self),
            "protocol": self.protocol,
            "binning": self.binning,
            "pressure_levels_bar": self.pressure_levels_bar.tolist(),
            "single_muscle": self.has_single_muscle,
            "geometry": geometry_to_meta(self.geometry),
            "curves": [self._curve_entry(*c) for c in self.curves()],
            "notes": list(self.notes),
        }

    def report(self) -> str:
        """Human summary: rows, curves per muscle, ranges, geometry, notes."""
        lines = [f"pam_forces {self.source}: {len(self)} rows, {self.protocol} tests"
                 + (f" (a sweep of {self.binning['samples']} samples binned into "
                    f"{self.binning['width']:g} {self.binning['unit']} bins)"
                    if self.binning else "")]
        for m in sorted(set(self.muscle.tolist())):
            sel = self.muscle == m
            branches = sorted(set(self.branch[sel].tolist()) - {""})
            if self.isometric:
                held = clusters(self.z[sel] * 1e3, 0.5)[0]
                what = "pair, pressure swept" if m == 0 else f"muscle {m} isometric"
                count = (f"{len(held)} length(s) z = {', '.join(f'{v:.4g}' for v in held)} mm; "
                         f"pressure {self.pressure[sel].min() / BAR:.3g} to "
                         f"{self.pressure[sel].max() / BAR:.3g} bar")
            else:
                levels = pressure_levels(self.pressure[sel], LEVEL_TOLERANCE_BAR * BAR)[0] / BAR
                what = "pair tests" if m == 0 else f"muscle {m} isobars"
                count = (f"{len(levels)} level(s) {', '.join(f'{v:.3g}' for v in levels)} bar; "
                         f"z {self.z[sel].min() * 1e3:.4g} to {self.z[sel].max() * 1e3:.4g} mm")
            lines.append(f"  {what}: {int(sel.sum())} rows at {count}; "
                         f"force {self.force[sel].min():.4g} to {self.force[sel].max():.4g} N"
                         + (f"; branches {', '.join(branches)}" if branches else ""))
        g = self.geometry
        lines.append(f"  geometry: d_m = {g.d_m * 1e3:g} mm, l_m0 = {g.l_m0 * 1e3:g} mm, "
                     f"p0 = {g.p0 / BAR:g} bar, rated {g.p_max_gauge / BAR:g} bar gauge")
        for note in self.notes:
            lines.append(f"  note: {note}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()

    def plot(self, ax=None, **style):
        """Force against displacement (isobaric) or pressure (isometric), one colour per
        curve, one panel per row kind.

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
                    variable=None, columns=None, protocol: str | None = None,
                    bin_width: float | None = None, d_m: float | None = None,
                    l_m0: float | None = None) -> ForceData:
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
    protocol : {"isobaric", "isometric"}, optional
        What a curve is; overrides the header's ``protocol`` (default: recognised from
        the data, :func:`pamident.muscle.protocol.recognise`).
    bin_width : float, optional
        Bin width of a continuous sweep recording, in the swept variable's unit (bar for
        an isometric sweep, mm for an isobaric one; default
        :data:`pamident.muscle.protocol.DEFAULT_BIN_WIDTH`).
    d_m, l_m0 : float, optional
        Muscle diameter and rest length [m], overriding the header's (``--diameter-mm``,
        ``--length-mm`` of ``pamident fit``).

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
    >>> len(data.force), data.has_single_muscle, data.protocol
    (1616, True, 'isobaric')
    """
    from pamident.io.recordings import load_table

    if not (0.0 <= max_nan_fraction <= 1.0):
        raise UsageError(f"max_nan_fraction must be within [0, 1], got {max_nan_fraction!r}")
    if bin_width is not None and not (isinstance(bin_width, (int, float)) and bin_width > 0
                                      and math.isfinite(bin_width)):
        raise UsageError(f"bin_width must be a positive number, got {bin_width!r}")
    meta, frame = load_table(path, numeric=REQUIRED_COLUMNS, map=map, units=units, group=group,
                             variable=variable, columns=columns)
    data = ForceData.from_frame(frame, meta, geometry=geometry, source=str(path),
                                max_nan_fraction=max_nan_fraction, protocol=protocol,
                                bin_width=bin_width, d_m=d_m, l_m0=l_m0)
    _check_units(data, frame, meta, geometry is None and d_m is None)
    return data


def _check_units(data: ForceData, frame, meta, default_diameter: bool) -> None:
    """Forces that do not fit pressure and diameter name their unit slip (io.plausibility).

    Run after the table's own checks, which name the more specific faults first.
    """
    from pamident.io import plausibility

    plausibility.check_force_test(
        data.pressure / BAR, data.force, data.geometry.d_m, data.source,
        declared=plausibility.known_units(frame),
        default_diameter=default_diameter and not _given(meta, "d_m"))


# -- the header ----------------------------------------------------------------------------
#: Header key → (MuscleGeometry field, scale from the header unit to SI). Engineering
#: keys first (what pamident writes), then the ``constants`` of a fit JSON.
_GEOMETRY_KEYS = {
    "d_m_mm": ("d_m", 1e-3),
    "l_m0_mm": ("l_m0", 1e-3),
    "p0_bar": ("p0", BAR),
    "p_max_bar": ("p_max_gauge", BAR),
    "d_m": ("d_m", 1.0),
    "l_m0": ("l_m0", 1.0),
    "p0": ("p0", BAR),
    "p_max_gauge": ("p_max_gauge", BAR),
}
#: Header keys a pam_forces file may carry: the geometry (both spellings), the protocol
#: and provenance. Any other key is reported (a note and a warning), never silently used.
KNOWN_HEADER_KEYS = (*_GEOMETRY_KEYS, "protocol", "source", "command", "truth", "noise",
                     "hysteresis", "columns", "description", "note", "notes", "date",
                     "repeats", "rig", "muscle_type")


def _given(meta: Mapping, field_name: str) -> bool:
    """Whether the header gives the geometry field ``field_name`` in either spelling."""
    return any(k in meta for k, (name, _) in _GEOMETRY_KEYS.items() if name == field_name)


def _header_notes(meta: Mapping, frame, source: str) -> list[str]:
    """Notes (and warnings) for ``# key: value`` keys the reader does not know."""
    if getattr(frame, "attrs", {}).get("format", "csv") != "csv":
        return []   # TDMS, LVM and MAT properties are the instrument's, not a header
    unknown = [k for k in meta if k not in KNOWN_HEADER_KEYS]
    if not unknown:
        return []
    text = (f"header key(s) {', '.join(unknown)} not known to pamident and not used "
            f"(geometry: d_m_mm, l_m0_mm, p0_bar, p_max_bar or d_m, l_m0 in metres; "
            f"protocol: {' or '.join(PROTOCOLS)})")
    warnings.warn(f"{source}: {text}", DataWarning, stacklevel=4)
    return [text]


def _geometry_of(meta, geometry, d_m, l_m0, source, notes) -> MuscleGeometry:
    """The geometry: the caller's, else the header's with the caller's d_m and l_m0."""
    if geometry is not None:
        if _geometry_keys(meta) and geometry_from_meta(meta, source) != geometry:
            notes.append("the geometry given by the caller overrides the one in the header")
        return geometry
    geometry = geometry_from_meta(meta, source)
    given = {k: v for k, v in (("d_m", d_m), ("l_m0", l_m0)) if v is not None}
    for name, value in given.items():
        if _given(meta, name) and not math.isclose(getattr(geometry, name), value, rel_tol=1e-9):
            notes.append(f"{name} = {value * 1e3:g} mm given by the caller overrides the "
                         f"header's {getattr(geometry, name) * 1e3:g} mm")
    if given:
        try:
            geometry = geometry.replace(**given)
        except UsageError as exc:
            raise UsageError(f"bad muscle geometry: {exc}") from None
    missing = [f"{k}_mm" for k in ("d_m", "l_m0") if not _given(meta, k) and k not in given]
    if missing:
        notes.append(f"no {'/'.join(missing)} in the header: geometry assumed d_m = "
                     f"{geometry.d_m * 1e3:g} mm, l_m0 = {geometry.l_m0 * 1e3:g} mm")
    return geometry


def _geometry_keys(meta: Mapping) -> list[str]:
    return [k for k in _GEOMETRY_KEYS if k in meta]


def geometry_from_meta(meta: Mapping, source: str = "header") -> MuscleGeometry:
    """Muscle geometry from header keys ``d_m_mm``, ``l_m0_mm``, ``p0_bar``, ``p_max_bar``
    (or ``d_m``, ``l_m0`` in metres and ``p0``, ``p_max_gauge`` in bar, as the
    ``constants`` of a fit JSON).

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

    Raises
    ------
    DataError
        A value that is not a number, a bad geometry, or one quantity given twice with two
        values.

    Examples
    --------
    >>> g = geometry_from_meta({"d_m_mm": "10", "l_m0": "0.26"})
    >>> round(g.d_m, 6), round(g.l_m0, 6)
    (0.01, 0.26)
    """
    kw: dict[str, float] = {}
    seen: dict[str, str] = {}
    for key, (name, scale) in _GEOMETRY_KEYS.items():
        if key not in meta:
            continue
        text = str(meta[key]).strip()
        try:
            value = float(text) * scale
        except ValueError:
            raise DataError(f"{source}: header {key}: {text!r} is not a number") from None
        if name in kw and not math.isclose(kw[name], value, rel_tol=1e-6):
            raise DataError(f"{source}: header gives {name} twice with different values "
                            f"({seen[name]}: {meta[seen[name]]}, {key}: {text}); keep one")
        kw[name], seen[name] = value, key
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
            for key, (name, scale) in list(_GEOMETRY_KEYS.items())[:4]}

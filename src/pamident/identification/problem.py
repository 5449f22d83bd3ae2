"""The least-squares problems of the fits: residuals stacked over curves, their errors, losses.

A fit minimises one residual vector (lmfit has no multi-dataset API, so every measured
curve goes into one :class:`lmfit.Minimizer` [1]_). Two problems are defined here:

:class:`MuscleProblem`
    All curves of a :class:`~pamident.muscle.forcedata.ForceData` for one muscle model —
    equal-pressure pair tests and single-muscle tests, isobaric or isometric — with one set
    of parameters. With ``error="relative"`` (the paper's criterion [2]_) each residual is
    divided by the force range of its curve (all rows at one pressure level, or at one
    length, both branches and every repeat): the pair force vanishes at z = 0, so a
    pointwise relative error would be unbounded there (``docs/identification.md``);
    ``error="absolute"`` keeps newtons. A model with the hysteresis term
    (:class:`~pamident.identification.hysteresis.HystereticModel`) adds the signed band to
    the loading and unloading rows.
:class:`PassiveProblem`
    One slow force–displacement loop of the passive sub-system, in newtons, with the
    parameters in fitting units (mm, mm/s, N) so that they are all of order 1–100.

Both give the residual groups whose scatter :func:`pamident.identification.uncertainty.curve_covariance`
estimates separately (one per curve), and :func:`cost` is the loss of
:func:`scipy.optimize.least_squares` for every robust loss.

References
----------
.. [1] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", Zenodo, doi:10.5281/zenodo.11813.
.. [2] I. Maciejewski et al., "Controller of Pneumatic Muscles Implemented in Active Seat
   Suspension", Appl. Sci. 14(14), 6385, 2024 (Fig. 3: relative error below 10 %).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from pamident._payload import as_float
from pamident.identification.hysteresis import HystereticModel, branch_signs
from pamident.muscle.models import MuscleGeometry, MuscleModel
from pamident.seat.passive import PassiveParams, load_cell_force
from pamident.units import BAR

__all__ = ["ERRORS", "LOSSES", "PRESSURE_BAND_BAR", "cost", "CurveError", "MuscleProblem",
           "PassiveProblem", "design_matrix"]

#: Residual normalisations of the muscle fit.
ERRORS = ("relative", "absolute")
#: Losses of :func:`scipy.optimize.least_squares` (robust ones resist outliers).
LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
#: Width of the pressure bands of ``per_pressure`` for isometric tests [bar] (their
#: pressures are swept, so rows are grouped in bands rather than levels).
PRESSURE_BAND_BAR = 0.5


def cost(r: np.ndarray, loss: str = "linear", f_scale: float = 1.0) -> float:
    """0.5·Σ f_scale²·ρ((r/f_scale)²), the cost :func:`scipy.optimize.least_squares` minimises.

    Parameters
    ----------
    r : ndarray
        Residuals.
    loss : str
        One of :data:`LOSSES`.
    f_scale : float
        Residual size where a robust loss starts to down-weight (residual units).
    """
    z = (r / f_scale) ** 2
    if loss == "linear":
        rho = z
    elif loss == "soft_l1":
        rho = 2.0 * (np.sqrt(1.0 + z) - 1.0)
    elif loss == "huber":
        rho = np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0)
    elif loss == "cauchy":
        rho = np.log1p(z)
    else:  # arctan
        rho = np.arctan(z)
    return float(0.5 * f_scale**2 * np.sum(rho))


@dataclass(frozen=True)
class CurveError:
    """Fit error of one measured curve.

    Parameters
    ----------
    muscle : int
        0 for the pair, 1 or 2 for a single-muscle curve.
    pressure_bar : float
        Gauge pressure of an isobaric curve [bar] (NaN for an isometric one).
    n : int
        Number of points.
    force_range_N : float
        Range of the measured force, the normaliser of the relative error [N].
    max_relative_error : float
        max |fit − measured| / force range [-].
    rms_error_N : float
        Root-mean-square of fit − measured [N].
    protocol : str
        ``"isobaric"`` or ``"isometric"``.
    displacement_mm : float or None
        Held displacement z of an isometric curve [mm] (``None`` for an isobaric one).
    """

    muscle: int
    pressure_bar: float
    n: int
    force_range_N: float
    max_relative_error: float
    rms_error_N: float
    protocol: str = "isobaric"
    displacement_mm: float | None = None

    def label(self) -> str:
        """The curve in words: ``"4 bar"`` or ``"z = 10 mm"``."""
        if self.protocol == "isometric":
            return f"z = {self.displacement_mm:.4g} mm"
        return f"{self.pressure_bar:.3g} bar"

    def to_dict(self) -> dict:
        """The curve's entry of the JSON ``per_curve`` list."""
        iso = self.protocol == "isometric"
        return {"muscle": "pair" if self.muscle == 0 else self.muscle,
                "protocol": self.protocol,
                "pressure_bar": None if iso else self.pressure_bar,
                "displacement_mm": self.displacement_mm if iso else None,
                "n": self.n,
                "force_range_N": self.force_range_N,
                "max_relative_error": self.max_relative_error,
                "rms_error_N": self.rms_error_N}

    @classmethod
    def from_dict(cls, data: Mapping) -> CurveError:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        data : mapping
            A ``per_curve`` entry.
        """
        z = data.get("displacement_mm")
        return cls(0 if data["muscle"] == "pair" else int(data["muscle"]),
                   as_float(data.get("pressure_bar")), int(data["n"]),
                   float(data["force_range_N"]), as_float(data["max_relative_error"]),
                   as_float(data["rms_error_N"]), str(data.get("protocol", "isobaric")),
                   None if z is None else float(z))


class MuscleProblem:
    """Stacked residual of all curves for one muscle model (SI values in, residuals out).

    Parameters
    ----------
    data : ForceData
        Arrays ``pressure`` (gauge) [Pa], ``z`` [m], ``force`` [N], ``muscle`` (0, 1, 2),
        optionally ``branch`` and ``protocol``, and ``curves()``.
    model : MuscleModel
        The force model (a :class:`~pamident.identification.hysteresis.HystereticModel`
        fits the loading/unloading band too).
    geometry : MuscleGeometry
        Muscle geometry.
    error : {"relative", "absolute"}
        Residual normalised by each curve's force range, or in newtons.
    """

    def __init__(self, data, model: MuscleModel, geometry: MuscleGeometry, error: str):
        self.data = data
        self.model = model
        self.geometry = geometry
        self.error = error
        self.protocol = getattr(data, "protocol", "isobaric")
        self.hysteretic = isinstance(model, HystereticModel)
        self.base = model.base if isinstance(model, HystereticModel) else model
        self._names = self.base.param_names
        pressure = np.asarray(data.pressure, dtype=float)
        z = np.asarray(data.z, dtype=float)
        self.pressure = pressure
        self.z = z
        self.force = np.asarray(data.force, dtype=float)
        muscle = np.asarray(data.muscle, dtype=int)
        self.muscle = muscle
        self.n = self.force.size
        self.p_abs = pressure + geometry.p0
        branch = getattr(data, "branch", None)
        self.branch = (np.asarray(branch, dtype=object) if branch is not None
                       else np.full(self.n, "", dtype=object))
        self.sign = branch_signs(self.branch)
        # Muscle 1 pulls forward and is at lm0 − z, muscle 2 at lm0 + z
        # (docs/identification.md: the orientation of the printed Eq. 4 is corrected).
        self.i1 = np.flatnonzero((muscle == 0) | (muscle == 1))
        self.i2 = np.flatnonzero((muscle == 0) | (muscle == 2))
        self.sign1 = np.where(muscle[self.i1] == 0, -1.0, 1.0)
        self.l1 = geometry.l_m0 - z[self.i1]
        self.l2 = geometry.l_m0 + z[self.i2]
        # both muscles' rows in one model call (half the per-call overhead of the fit)
        self._p_both = np.concatenate([self.p_abs[self.i1], self.p_abs[self.i2]])
        self._l_both = np.concatenate([self.l1, self.l2])
        self._rows_both = np.concatenate([self.i1, self.i2])
        self._sign_both = np.concatenate([self.sign1, np.ones(self.i2.size)])
        # Tests hold few distinct lengths (a grid of displacements, a few isometric holds):
        # an affine model's g(l) and e(l) are computed once per distinct length, then
        # F = max(gauge·g − e, 0) per row — the same numbers, a fraction of the work.
        self._gauge_both = np.maximum(self._p_both - geometry.p0, 0.0)
        self._by_length = None
        if (self.base.pressure_affine and type(self.base).force is MuscleModel.force
                and self._l_both.size):
            lengths, inverse = np.unique(self._l_both, return_inverse=True)
            if lengths.size <= self._l_both.size // 2:
                self._by_length = (lengths, inverse.ravel())
        self.curves = []
        scale = np.ones(self.n)
        for m, held, mask in data.curves():
            idx = np.flatnonzero(mask)
            f = self.force[idx]
            rng = float(np.ptp(f)) if idx.size else 0.0
            if not rng > 0:
                rng = max(float(np.max(np.abs(f))) if idx.size else 0.0, 1.0)
            self.curves.append((int(m), float(held), idx, rng))
            if error == "relative":
                scale[idx] = rng
        self.scale = scale

    @property
    def groups(self) -> list[np.ndarray]:
        """Row indices of each curve (the curves have their own scatter)."""
        return [idx for _, _, idx, _ in self.curves]

    def tensions(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Modelled tension of muscle 1 (rows ``i1``) and muscle 2 (rows ``i2``) [N].

        Parameters
        ----------
        values : mapping
            All model parameters [SI].
        """
        both = self._both(values)
        return both[:self.i1.size], both[self.i1.size:]

    def predict(self, values: Mapping[str, float]) -> np.ndarray:
        """Model force of every row [N] (pair: load-cell convention F2 − F1).

        Parameters
        ----------
        values : mapping
            All model parameters [SI].
        """
        both = self._both(values)
        out: np.ndarray = np.bincount(self._rows_both, weights=self._sign_both * both, minlength=self.n)
        if self.hysteretic:
            # the band of each muscle rubs the same way: loading raises both tensions' reading
            total = np.bincount(self._rows_both, weights=both, minlength=self.n)
            out = out + self.sign * values["hysteresis"] * total
        return out

    def _both(self, values: Mapping[str, float]) -> np.ndarray:
        """Tension of muscle 1 at rows ``i1``, then of muscle 2 at rows ``i2`` [N]."""
        v = {k: values[k] for k in self._names}
        if self._by_length is None:
            return self.base.force(self._p_both, self._l_both, self.geometry, **v)
        lengths, inverse = self._by_length
        if self.base.pressure_linear:
            return self._gauge_both * np.asarray(self.base.gain(lengths, self.geometry, **v),
                                                dtype=float)[inverse]
        g, e = self.base.affine(lengths, self.geometry, **v)
        out = self._gauge_both * np.asarray(g, dtype=float)[inverse]
        out -= np.asarray(e, dtype=float)[inverse]
        return np.maximum(out, 0.0, out=out)

    def total_tension(self, values: Mapping[str, float]) -> np.ndarray:
        """F1 + F2 of pair rows, the muscle's tension of single rows [N] (what the band scales).

        Parameters
        ----------
        values : mapping
            All model parameters [SI].
        """
        return np.bincount(self._rows_both, weights=self._both(values), minlength=self.n)

    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        """(model − measured) / scale of every row.

        Parameters
        ----------
        values : mapping
            All model parameters [SI].
        """
        return (self.predict(values) - self.force) / self.scale

    def _curve_error(self, m, held, idx, rng, fitted) -> CurveError:
        d = fitted[idx] - self.force[idx]
        rel = float(np.max(np.abs(d)) / rng) if idx.size else float("nan")
        rms = float(np.sqrt(np.mean(d**2))) if idx.size else float("nan")
        if self.protocol == "isometric":
            return CurveError(m, float("nan"), int(idx.size), rng, rel, rms, "isometric",
                              held * 1e3)
        return CurveError(m, held / BAR, int(idx.size), rng, rel, rms)

    def curve_errors(self, fitted: np.ndarray) -> list[CurveError]:
        """Error of every curve.

        Parameters
        ----------
        fitted : ndarray
            Model force of every row [N].
        """
        return [self._curve_error(m, held, idx, rng, fitted) for m, held, idx, rng in self.curves]

    def per_pressure(self, fitted: np.ndarray) -> list[dict]:
        """``pressure_bar``, ``max_relative_error`` [-] and ``rms_error_N`` [N] per pressure.

        Isobaric tests: per pressure level (the curves at that level). Isometric tests:
        per band of :data:`PRESSURE_BAND_BAR` across the curves, each row's error relative
        to the force range of its own curve.

        Parameters
        ----------
        fitted : ndarray
            Model force of every row [N].
        """
        rel_row = np.zeros(self.n)
        key = np.zeros(self.n)
        for _m, held, idx, rng in self.curves:
            rel_row[idx] = np.abs(fitted[idx] - self.force[idx]) / rng
            key[idx] = round(held / BAR, 9) if self.protocol != "isometric" else 0.0
        if self.protocol == "isometric":
            key = np.round(self.pressure / BAR / PRESSURE_BAND_BAR) * PRESSURE_BAND_BAR
        out = []
        for k in np.unique(key):
            sel = key == k
            d = fitted[sel] - self.force[sel]
            out.append({"pressure_bar": float(k), "max_relative_error": float(np.max(rel_row[sel])),
                        "rms_error_N": float(np.sqrt(np.mean(d**2)))})
        return out

    def rich(self, values: Mapping[str, float]) -> MuscleProblem:
        """The model's own forces on a rich design, as if measured (structural check).

        Pair curves and both isobars at 1–8 bar over the data's stroke (both branches
        when the model has the hysteresis term), with the forces of the model at
        ``values``: directions still undetermined there are a property of the model, not
        of the data design.

        Parameters
        ----------
        values : mapping
            All model parameters [SI].
        """
        z_data = np.asarray(self.data.z, dtype=float)
        z = np.linspace(z_data.min(), z_data.max(), 25)
        pressures = np.linspace(1.0, 8.0, 8) * BAR
        P, M, Z = (a.ravel() for a in np.meshgrid(pressures, [0, 1, 2], z, indexing="ij"))
        B = np.full(P.size, "", dtype=object)
        if self.hysteretic:
            P, M, Z = (np.concatenate([a, a]) for a in (P, M, Z))
            B = np.repeat(np.array(["loading", "unloading"], dtype=object), B.size)
        blank = MuscleProblem(_Design(P, Z, np.zeros_like(P), M, B), self.model, self.geometry,
                              "absolute")
        return MuscleProblem(_Design(P, Z, blank.predict(values), M, B), self.model,
                             self.geometry, "relative")

    def describe(self) -> str:
        """The data in words: how many pair curves and single-muscle curves, at which
        pressures or lengths."""
        n_pair = sum(1 for c in self.curves if c[0] == 0)
        n_single = len(self.curves) - n_pair
        if self.protocol == "isometric":
            p = self.pressure / BAR
            return (f"{n_pair} pair and {n_single} single-muscle isometric curve(s), "
                    f"pressure swept {p.min():.3g}–{p.max():.3g} bar, {self.n} points")
        pressures = sorted({round(c[1] / BAR, 6) for c in self.curves})
        p_txt = (f"{pressures[0]:.3g} bar" if len(pressures) == 1
                 else f"{pressures[0]:.3g}–{pressures[-1]:.3g} bar")
        return (f"{n_pair} equal-pressure pair curve(s) and {n_single} single-muscle isobar(s) "
                f"at {p_txt}, {self.n} points")


class _Design:
    """Minimal force-data stand-in for a designed (not measured) set of rows."""

    def __init__(self, pressure, z, force, muscle, branch=None):
        self.pressure, self.z, self.force, self.muscle = pressure, z, force, muscle
        self.branch = np.full(pressure.size, "", dtype=object) if branch is None else branch

    def curves(self):
        keys = np.stack([self.muscle, self.pressure])
        for m, p in np.unique(keys, axis=1).T:
            yield int(m), float(p), (self.muscle == m) & (self.pressure == p)


def _metre_power(unit: str) -> int:
    """Power of metres in an SI unit string such as ``N*s/m`` or ``N/m^3``."""
    num, _, den = unit.partition("/")

    def power(part: str) -> int:
        out = 0
        for token in part.split("*"):
            base, _, exp = token.partition("^")
            if base == "m":
                out += int(exp or 1)
        return out

    return power(num) - power(den)


class PassiveProblem:
    """Residual of one passive force–displacement loop, in fitting units.

    The fit runs in mm, mm/s and N, so that every passive parameter is of order 1–100
    (kb3 would be ~1e8 in SI and ruin the conditioning of the Jacobian); :attr:`to_si`
    gives the factor of each parameter from fitting units to SI, derived from the SI unit
    of its :class:`~pamident.params.ParamSpec` (one metre is 1000 mm).

    Parameters
    ----------
    z_mm : array_like
        Displacement [mm].
    v_mmps : array_like
        Velocity [mm/s].
    force_N : array_like
        Measured load-cell force [N].
    """

    #: Fitting units → SI, per parameter of the load-cell law.
    to_si: ClassVar[dict[str, float]] = {
        s.name: 1000.0 ** -_metre_power(s.unit) for s in PassiveParams.specs() if s.name != "m1"}

    def __init__(self, z_mm, v_mmps, force_N):
        self.z = np.asarray(z_mm, dtype=float)
        self.v = np.asarray(v_mmps, dtype=float)
        self.force = np.asarray(force_N, dtype=float)
        self.n = self.force.size

    @property
    def groups(self) -> list[np.ndarray]:
        """Row indices of the one loop (one scatter for all residuals)."""
        return [np.arange(self.n)]

    @classmethod
    def si(cls, values: Mapping[str, float]) -> dict[str, float]:
        """Parameter values from fitting units to SI.

        Parameters
        ----------
        values : mapping
            Values in fitting units.
        """
        return {k: float(v) * cls.to_si[k] for k, v in values.items()}

    @classmethod
    def eng(cls, values: Mapping[str, float]) -> dict[str, float]:
        """Parameter values from SI to fitting units (others are left out).

        Parameters
        ----------
        values : mapping
            Values in SI units.
        """
        return {k: float(v) / cls.to_si[k] for k, v in values.items() if k in cls.to_si}

    def predict(self, values: Mapping[str, float]) -> np.ndarray:
        """Load-cell force [N] through the library law (one definition of the physics).

        Parameters
        ----------
        values : mapping
            All load-cell parameters in fitting units.
        """
        p = PassiveParams(**self.si(values))
        return load_cell_force(self.z * 1e-3, self.v * 1e-3, p)

    def residual(self, values: Mapping[str, float]) -> np.ndarray:
        """Model minus measured load-cell force [N].

        Parameters
        ----------
        values : mapping
            All load-cell parameters in fitting units.
        """
        return self.predict(values) - self.force


def design_matrix(z_mm, v_mmps, zb_mm: float, v0_mmps: float) -> np.ndarray:
    """Columns of the load-cell force that multiply (kc, kb, kb3, cb, fd0, c).

    In fitting units (force in N, z in mm, ż in mm/s; parameters in N/mm, N/mm³,
    N·s/mm, N). ``design_matrix(...) @ theta`` equals
    :func:`pamident.seat.passive.load_cell_force` for the same parameters.

    Parameters
    ----------
    z_mm : array_like
        Displacement [mm].
    v_mmps : array_like
        Velocity [mm/s].
    zb_mm : float
        Free stroke [mm].
    v0_mmps : float
        Friction velocity scale [mm/s].

    Returns
    -------
    ndarray, shape (n, 6)
    """
    z = np.asarray(z_mm, dtype=float)
    v = np.asarray(v_mmps, dtype=float)
    pen = np.maximum(np.abs(z) - zb_mm, 0.0)
    contact = pen > 0
    s = np.sign(z)
    return np.column_stack([z, s * pen, s * pen**3, np.where(contact, v, 0.0),
                            np.tanh(v / v0_mmps), v])

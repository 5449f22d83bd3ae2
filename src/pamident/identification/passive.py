"""Identification of the passive sub-system from a slow force–displacement loop (paper Fig. 2).

The passive parts of the seat (springs, end-stop bumpers, friction of the mechanism; DESIGN
§3.1, :mod:`pamident.seat.passive`) are identified from a quasi-static test: a test machine moves
the body through a displacement cycle that goes into the bumpers while a load cell measures
the force needed to hold it,

    F_lc(z, ż) = −F_p(z, ż) = kc·z + sign(z)·[kb·(|z|−zb) + kb3·(|z|−zb)³]·[|z|>zb]
                 + cb·ż·[|z|>zb] + Fd0·tanh(ż/v0) + c·ż.

For fixed (zb, v0) the load-cell force is *linear* in (kc, kb, kb3, cb, Fd0, c), all ≥ 0.
:func:`fit_passive` uses that: a first stage scans a grid of (zb, v0) and solves a
non-negative linear least-squares problem at each node (variable projection [1]_, so no
starting values are needed); the best nodes start a bounded lmfit refinement of all
parameters together [2]_, whose covariance gives the standard errors and correlations.
Whether the bumpers were reached at all is decided from the data by comparing the fit with a
model without bumpers (Akaike information criterion); when they were not, the bumper
parameters are reported as not determined and kept at the prior, never "fitted".

The body mass m1 does not enter a quasi-static test (the inertial force m1·z̈ is far below
the friction), so it cannot be identified here: it is taken from the user (``mass``) or the
prior and the report says so.

References
----------
.. [1] G. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection
   method and its applications", Inverse Problems 19(2), R1–R26, 2003.
.. [2] M. Newville et al., "LMFIT: Non-Linear Least-Square Minimization and Curve-Fitting
   for Python", doi:10.5281/zenodo.11813.
.. [3] I. Maciejewski et al., "Controller of Pneumatic Muscles Implemented in Active Seat
   Suspension", Appl. Sci. 14(14), 6385, 2024 (Fig. 2: force characteristics of the
   passive sub-system).
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from pamident.errors import DataError, RunError, UsageError, positive_number
from pamident.seat.passive import PassiveParams, friction_force, load_cell_force
from pamident.seat.passive_data import check_passive_frame, derive_velocity, read_passive_forces

#: Fitted parameters in the order of the linear design matrix, then the nonlinear ones.
LINEAR = ("kc", "kb", "kb3", "cb", "fd0", "c")
NONLINEAR = ("zb", "v0")
PARAMS = ("kc", "zb", "kb", "kb3", "cb", "fd0", "v0", "c")
BUMPER = ("zb", "kb", "kb3", "cb")

#: Internal fitting units → SI. The fit runs in mm, mm/s and N so that all parameters are
#: of order 1–100 (kb3 would be ~1e8 in SI and ruin the conditioning of the Jacobian).
_TO_SI = {"kc": 1e3, "zb": 1e-3, "kb": 1e3, "kb3": 1e9, "cb": 1e3, "fd0": 1.0,
          "v0": 1e-3, "c": 1e3}
#: SI units of the parameters (also the units of ``--fix`` and of the JSON).
UNITS = {"m1": "kg", "kc": "N/m", "zb": "m", "kb": "N/m", "kb3": "N/m^3", "cb": "N*s/m",
         "fd0": "N", "v0": "m/s", "c": "N*s/m"}
#: Units and scale used in the human report.
_REPORT_UNITS = {"kc": ("kN/m", 1e-3), "zb": ("mm", 1e3), "kb": ("kN/m", 1e-3),
                 "kb3": ("N/mm^3", 1e-9), "cb": ("N*s/m", 1.0), "fd0": ("N", 1.0),
                 "v0": ("mm/s", 1e3), "c": ("N*s/m", 1.0)}
DESCRIPTIONS = {
    "m1": "mass of the isolated body",
    "kc": "spring stiffness",
    "zb": "free stroke (bumper contact beyond)",
    "kb": "bumper stiffness (linear)",
    "kb3": "bumper stiffness (cubic)",
    "cb": "bumper damping",
    "fd0": "dry friction level",
    "v0": "friction velocity scale",
    "c": "viscous friction",
}

#: Minimum number of samples in bumper contact before the bumpers count as reached.
_MIN_CONTACT = 10
#: ΔAIC by which the bumper model must beat the no-bumper model to count as detected.
_AIC_BUMPER = 10.0


# --------------------------------------------------------------------------------------
# fitting
# --------------------------------------------------------------------------------------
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


def _si(eng: Mapping[str, float]) -> dict[str, float]:
    return {k: float(v) * _TO_SI[k] for k, v in eng.items()}


def _eng(si: Mapping[str, float]) -> dict[str, float]:
    return {k: float(v) / _TO_SI[k] for k, v in si.items() if k in _TO_SI}


def _model_eng(values: Mapping[str, float], z_mm, v_mmps) -> np.ndarray:
    """Load-cell force [N] through the library law (one definition of the physics)."""
    p = PassiveParams(**_si(values))
    return load_cell_force(np.asarray(z_mm) * 1e-3, np.asarray(v_mmps) * 1e-3, p)


def _linear_stage(z, v, y, zb_grid, v0_grid, fixed: Mapping[str, float], use_bumpers: bool,
                  keep: int = 3):
    """Scan (zb, v0); solve the non-negative linear problem at each node; best ``keep``."""
    from scipy.optimize import nnls

    free = [k for k in LINEAR if k not in fixed and (use_bumpers or k not in BUMPER)]
    results = []
    for zb in zb_grid:
        for v0 in v0_grid:
            A = design_matrix(z, v, zb, v0)
            rhs = y.copy()
            for i, k in enumerate(LINEAR):
                if k in fixed:
                    rhs -= A[:, i] * fixed[k]
            cols = [LINEAR.index(k) for k in free]
            M = A[:, cols]
            scale = np.linalg.norm(M, axis=0)
            scale[scale == 0] = 1.0
            # The same least-squares problem on a square root of the normal matrix (six
            # columns at most): nnls on the tall matrix costs O(rows) per iteration, which
            # made a 500 Hz loop take a minute. This stage only ranks starting points for
            # the refinement, so the squared conditioning of the normal matrix is harmless.
            Ms = M / scale
            lam, vec = np.linalg.eigh(Ms.T @ Ms)
            pos = lam > 1e-12 * max(float(lam[-1]), 1e-300)
            root = np.sqrt(lam[pos])
            coef, _ = nnls(root[:, None] * vec[:, pos].T, (vec[:, pos].T @ (Ms.T @ rhs)) / root,
                           maxiter=50 * len(cols))
            rnorm = float(np.linalg.norm(Ms @ coef - rhs))
            theta = {k: c / s for k, c, s in zip(free, coef, scale)}
            results.append((rnorm, zb, v0, theta))
    results.sort(key=lambda r: r[0])
    return results[:keep]


@dataclass
class _Candidate:
    values: dict
    stderr: dict
    correl: dict
    residual: np.ndarray
    nvary: int
    success: bool
    message: str

    @property
    def chisqr(self) -> float:
        return float(np.sum(self.residual**2))

    def aic(self, n: int) -> float:
        return n * math.log(max(self.chisqr / n, 1e-300)) + 2 * self.nvary

    def bic(self, n: int) -> float:
        return n * math.log(max(self.chisqr / n, 1e-300)) + math.log(n) * self.nvary


def _refine(z, v, y, start: Mapping[str, float], vary: Mapping[str, bool],
            bounds: Mapping[str, tuple[float, float]]) -> _Candidate:
    import lmfit

    pars = lmfit.Parameters()
    for k in PARAMS:
        lo, hi = bounds[k]
        val = float(np.clip(start[k], lo, hi))
        pars.add(k, value=val, vary=bool(vary[k]), min=lo, max=hi)

    def residual(p):
        return _model_eng(p.valuesdict(), z, v) - y

    mini = lmfit.Minimizer(residual, pars)
    res = mini.minimize(method="least_squares")
    values = {k: float(res.params[k].value) for k in PARAMS}
    stderr = {k: (float(res.params[k].stderr) if res.params[k].stderr is not None
                  and np.isfinite(res.params[k].stderr) else None) for k in PARAMS}
    correl = {}
    for k in PARAMS:
        for other, r in (res.params[k].correl or {}).items():
            key = tuple(sorted((k, other)))
            correl[key] = float(r)
    return _Candidate(values, stderr, correl, residual(res.params), int(res.nvarys),
                      bool(res.success), str(res.message))


def _fit_model(z, v, y, fixed: Mapping[str, float], use_bumpers: bool,
               prior_eng: Mapping[str, float]) -> _Candidate:
    zmax = float(np.max(np.abs(z)))
    vabs = np.abs(v[v != 0])
    vmax = float(np.max(np.abs(v)))
    if use_bumpers:
        if "zb" in fixed:
            zb_grid = [fixed["zb"]]
        else:
            zb_hi = float(np.sort(np.abs(z))[-_MIN_CONTACT])
            zb_grid = np.linspace(0.2 * zmax, zb_hi, 36)
    else:
        zb_grid = [fixed.get("zb", max(prior_eng["zb"], 1.001 * zmax))]
    if "v0" in fixed:
        v0_grid = [fixed["v0"]]
    else:
        v_lo = max(float(np.min(vabs)) if vabs.size else vmax, 1e-4 * vmax) * 0.1
        v0_grid = np.geomspace(v_lo, vmax, 24)
    starts = _linear_stage(z, v, y, zb_grid, v0_grid, fixed, use_bumpers)
    bounds = {
        "kc": (0.0, np.inf), "kb": (0.0, np.inf), "kb3": (0.0, np.inf), "cb": (0.0, np.inf),
        "fd0": (0.0, np.inf), "c": (0.0, np.inf),
        "zb": (1e-3 * zmax, zmax) if use_bumpers else (1e-3 * zmax, np.inf),
        "v0": (1e-6 * vmax, 10.0 * vmax),
    }
    vary = {k: k not in fixed for k in PARAMS}
    if not use_bumpers:
        for k in BUMPER:
            vary[k] = False
    best = None
    for _, zb, v0, theta in starts:
        start = {**prior_eng, **{k: 0.0 for k in BUMPER if not use_bumpers},
                 **fixed, **theta, "zb": zb, "v0": v0}
        if not use_bumpers:
            start.update({"kb": 0.0, "kb3": 0.0, "cb": 0.0})
        for k in BUMPER + ("v0",):
            lo, hi = bounds[k]
            if not (lo <= start[k] <= hi):
                bounds[k] = (min(lo, start[k]), max(hi, start[k]))
        cand = _refine(z, v, y, start, vary, bounds)
        if best is None or cand.chisqr < best.chisqr:
            best = cand
    return best


def _parse_fix(fix: Mapping[str, float] | None, prior: PassiveParams):
    fix = dict(fix or {})
    mass = None
    out = {}
    for k, val in fix.items():
        if k == "m1":
            mass = float(val)
            continue
        if k not in PARAMS:
            raise UsageError(f"cannot fix {k!r}; passive parameters are m1, {', '.join(PARAMS)}")
        val = float(val)
        if not (math.isfinite(val) and val >= 0):
            raise UsageError(f"fixed value of {k} must be a finite number ≥ 0, got {val!r}")
        if k in ("zb", "v0") and val <= 0:
            raise UsageError(f"fixed value of {k} must be > 0")
        out[k] = val / _TO_SI[k]
    return out, mass


@dataclass
class PassiveFit:
    """Result of :func:`fit_passive`: the identified passive sub-system.

    Parameters
    ----------
    values : dict
        Parameter values [SI] (the prior for parameters the data do not determine).
    stderr : dict
        Standard errors [SI] (None where not defined: fixed or not determined).
    vary : dict
        Whether each parameter was fitted.
    status : dict
        Identifiability verdict per parameter (``determined``, ``consistent with zero``,
        ``poorly determined``, ``not determined``, ``fixed``, ``prior``).
    notes : list of str
        Identifiability and protocol statements in words.
    correlations : dict
        Correlation coefficients of fitted parameter pairs (``"a,b" → r``).
    rms_error : float
        Root-mean-square residual [N].
    max_error : float
        Largest absolute residual [N].
    aic : float
        Akaike information criterion of the chosen model.
    bic : float
        Bayesian information criterion of the chosen model.
    bumpers_reached : bool
        Whether the data show bumper contact (decided from the data, see :func:`fit_passive`).
    delta_aic_bumpers : float or None
        AIC of the no-bumper model minus that of the bumper model.
    data : pandas.DataFrame
        The data fitted (checked, with velocity).
    fitted : ndarray
        Model load-cell force at the data points [N].
    prior : PassiveParams
        Prior (values used for what the data do not determine).
    fixed : dict
        Parameters fixed by the user [SI].
    source : str
        Where the data came from.
    success : bool
        Whether the optimiser reported convergence.
    message : str
        Optimiser message.
    """

    values: dict
    stderr: dict
    vary: dict
    status: dict
    notes: list
    correlations: dict
    rms_error: float
    max_error: float
    aic: float
    bic: float
    bumpers_reached: bool
    delta_aic_bumpers: float | None
    data: object = field(repr=False)
    fitted: np.ndarray = field(repr=False)
    prior: PassiveParams = field(default_factory=PassiveParams)
    fixed: dict = field(default_factory=dict)
    source: str = ""
    success: bool = True
    message: str = ""

    @property
    def passive(self) -> PassiveParams:
        """The identified sub-system as :class:`PassiveParams`, ready for the simulator."""
        return PassiveParams(**{k: self.values[k] for k in ("m1", *PARAMS)})

    @property
    def residuals(self) -> np.ndarray:
        """Model minus measurement at the data points [N]."""
        return self.fitted - self.data["force_N"].to_numpy()

    def report(self) -> str:
        """A human summary: values ± standard errors, verdicts, fit quality, notes."""
        lines = [f"Passive sub-system fit ({self.source or 'data'}, {len(self.data)} points)"]
        lines.append(f"  {'param':<5} {'value':>11} {'± stderr':>10}  {'unit':<7} status")
        for k in ("m1", *PARAMS):
            unit, scale = _REPORT_UNITS.get(k, ("kg", 1.0))
            val = self.values[k] * scale
            se = self.stderr.get(k)
            se_txt = f"{se * scale:.3g}" if se is not None else "-"
            lines.append(f"  {k:<5} {val:>11.4g} {se_txt:>10}  {unit:<7} {self.status[k]}")
        lines.append(f"  rms error {self.rms_error:.3g} N, max error {self.max_error:.3g} N, "
                     f"AIC {self.aic:.1f}")
        strong = {k: r for k, r in self.correlations.items() if abs(r) > 0.9}
        if strong:
            lines.append("  strong correlations: " + ", ".join(
                f"{k} {r:+.2f}" for k, r in sorted(strong.items())))
        lines += [f"  - {n}" for n in self.notes]
        return "\n".join(lines)

    __str__ = report

    def to_dict(self) -> dict:
        """JSON-ready result (SI values; see :data:`UNITS`)."""
        return {
            "kind": "passive",
            "source": self.source,
            "n_points": int(len(self.data)),
            "params": {k: {"value": self.values[k], "stderr": self.stderr.get(k),
                           "vary": bool(self.vary.get(k, False)), "unit": UNITS[k],
                           "status": self.status[k], "description": DESCRIPTIONS[k]}
                       for k in ("m1", *PARAMS)},
            "passive": self.passive.as_dict(),
            "rms_error_N": self.rms_error,
            "max_error_N": self.max_error,
            "aic": self.aic,
            "bic": self.bic,
            "correlations": dict(self.correlations),
            "identifiability": {
                "bumpers_reached": self.bumpers_reached,
                "delta_aic_bumpers": self.delta_aic_bumpers,
                "not_determined": [k for k, s in self.status.items()
                                   if s in ("not determined", "prior")],
                "notes": list(self.notes),
            },
            "fixed": dict(self.fixed),
            "prior": self.prior.as_dict(),
            "velocity_source": self.data.attrs.get("velocity_source", ""),
            "success": self.success,
            "message": self.message,
        }

    def plot(self):
        """Measured loop and fitted model, residuals and the friction curve (paper Fig. 2).

        Returns
        -------
        matplotlib.figure.Figure
            Top: load-cell force against displacement, measured (coloured by speed) and
            fitted; bottom left: residuals; bottom right: the friction part of the
            measurement (force minus the fitted spring and bumper stiffness) against
            velocity, with the fitted friction law.
        """
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8.0, 6.5), layout="constrained")
        grid = fig.add_gridspec(2, 2, height_ratios=[3, 2])
        ax0 = fig.add_subplot(grid[0, :])
        ax1 = fig.add_subplot(grid[1, 0], sharex=ax0)
        ax2 = fig.add_subplot(grid[1, 1])
        z = self.data["displacement_mm"].to_numpy()
        y = self.data["force_N"].to_numpy()
        vel = self.data["velocity_mps"].to_numpy()
        speed = np.abs(vel) * 1e3
        sc = ax0.scatter(z, y, c=speed, s=4, cmap="viridis", alpha=0.5, label="measured")
        # The model in time order traces the loops themselves.
        ax0.plot(z, self.fitted, color="C3", lw=0.8, label="fitted model")
        if self.bumpers_reached:
            zb = self.values["zb"] * 1e3
            for s in (-zb, zb):
                ax0.axvline(s, color="0.5", ls=":", lw=0.8)
        ax0.set_ylabel("load-cell force [N]")
        ax0.set_title("Passive sub-system: force–displacement loop")
        ax0.legend(loc="upper left")
        fig.colorbar(sc, ax=ax0, label="|speed| [mm/s]")
        ax1.scatter(z, self.residuals, c=speed, s=3, cmap="viridis", alpha=0.5)
        ax1.axhline(0.0, color="k", lw=0.6)
        ax1.set_xlabel("displacement z [mm]")
        ax1.set_ylabel("model − measured [N]")
        p = self.passive
        stiff_only = replace(p, fd0=0.0, c=0.0, cb=0.0)
        elastic = load_cell_force(z * 1e-3, np.zeros_like(z), stiff_only)
        ax2.scatter(vel * 1e3, y - elastic, c=speed, s=3, cmap="viridis", alpha=0.5)
        v_grid = np.linspace(-1.05, 1.05, 401) * float(np.max(np.abs(vel)))
        ax2.plot(v_grid * 1e3, friction_force(v_grid, p), color="C3", lw=1.0,
                 label="fitted friction (free stroke)")
        ax2.legend(loc="upper left", fontsize="small")
        ax2.set_xlabel("velocity ż [mm/s]")
        ax2.set_ylabel("friction + damping [N]")
        return fig


def fit_passive(data, *, fix: Mapping[str, float] | None = None, mass: float | None = None,
                prior: PassiveParams | None = None, smooth_s: float = 0.1) -> PassiveFit:
    """Identify springs, bumpers and friction from a slow force–displacement loop.

    Parameters
    ----------
    data : pandas.DataFrame or path-like
        A passive test (see :func:`read_passive_forces`); a path is read first.
    fix : mapping of str to float, optional
        Parameters held at given values [SI, :data:`UNITS`], e.g. ``{"zb": 0.018}``;
        ``m1`` here sets the mass like ``mass``.
    mass : float, optional
        Body mass m1 [kg] for the returned :class:`PassiveParams` (not identifiable from a
        quasi-static test); the prior's when omitted.
    prior : PassiveParams, optional
        Values for what the data do not determine (DESIGN §3.1 defaults when omitted).
    smooth_s : float
        Smoothing window [s] if the velocity has to be derived.

    Returns
    -------
    PassiveFit

    Notes
    -----
    Stage 1 scans 36 × 24 nodes of (zb, v0) with a non-negative least-squares solve of the
    six linear parameters at each; stage 2 refines the three best nodes with lmfit
    (``least_squares``, bounds ≥ 0) and keeps the best. The same is done for a model
    without bumpers; the bumpers count as reached only if at least 10 samples lie beyond
    the fitted zb, the bumper model lowers the AIC by more than 10 and its elastic force
    at the deepest penetration exceeds 3× the rms residual (a bumper must stiffen; a
    damping-only one is what a fit makes of reversals smeared by a derived velocity). Verdicts per
    parameter: *determined* when 2·stderr < half the parameter's scale (its value; for kb3
    the value that would double the bumper force at the deepest penetration, for c the
    value that would double the friction at the highest speed), *consistent with zero*
    when the value is within 2·stderr of its bound 0, else *poorly determined*.
    """
    prior = PassiveParams() if prior is None else prior
    if isinstance(data, (str, os.PathLike)):
        data = read_passive_forces(data, smooth_s=smooth_s)
        source = data.attrs.get("source", "")
    else:
        attrs = dict(getattr(data, "attrs", {}))
        source = attrs.get("source", "")
        if "velocity_source" not in attrs:
            data = check_passive_frame(data, source or "passive data", smooth_s=smooth_s)
            data.attrs.update({k: v for k, v in attrs.items() if k not in data.attrs})
    fixed_eng, fix_mass = _parse_fix(fix, prior)
    m1 = positive_number(mass if mass is not None else fix_mass if fix_mass is not None
                         else prior.m1, "mass [kg]")
    z = data["displacement_mm"].to_numpy(dtype=float)
    v = data["velocity_mps"].to_numpy(dtype=float) * 1e3
    y = data["force_N"].to_numpy(dtype=float)
    n = y.size
    if not np.any(v != 0):
        raise DataError(f"{source or 'passive data'}: the body never moves (velocity is zero "
                        "everywhere); friction cannot be identified")
    prior_eng = _eng(prior.as_dict())
    zmax = float(np.max(np.abs(z)))

    with warnings.catch_warnings():
        # lmfit warns about uncertainties at bounds; the verdicts below handle that case.
        warnings.simplefilter("ignore", category=RuntimeWarning)
        warnings.simplefilter("ignore", category=UserWarning)
        bumper_fixed = all(k in fixed_eng for k in BUMPER)
        enough_stroke = np.sum(np.abs(z) > 0.2 * zmax) > 2 * _MIN_CONTACT
        free_fit = _fit_model(z, v, y, fixed_eng, False, prior_eng)
        bump_fit = (_fit_model(z, v, y, fixed_eng, True, prior_eng)
                    if (enough_stroke or bumper_fixed) else None)
    delta = None
    reached = False
    if bump_fit is not None:
        delta = free_fit.aic(n) - bump_fit.aic(n)
        n_contact = int(np.sum(np.abs(z) > bump_fit.values["zb"]))
        # An end stop must stiffen: its elastic force at the deepest penetration has to
        # stand out of the noise. A damping-only "bumper" is no end stop; it is what a fit
        # makes of the reversals when a derived velocity is smoothed across them.
        pen = max(zmax - bump_fit.values["zb"], 0.0)
        elastic = bump_fit.values["kb"] * pen + bump_fit.values["kb3"] * pen**3
        stiff = elastic > 3.0 * math.sqrt(bump_fit.chisqr / n)
        reached = bumper_fixed or (delta > _AIC_BUMPER and n_contact >= _MIN_CONTACT and stiff)
    best = bump_fit if reached else free_fit
    if not (best.success and np.all(np.isfinite(best.residual))):
        raise RunError(f"passive fit did not converge: {best.message}")

    values_eng = dict(best.values)
    notes: list[str] = []
    status: dict[str, str] = {}
    stderr_eng = dict(best.stderr)
    vary = {k: k not in fixed_eng for k in PARAMS}
    vmax = float(np.max(np.abs(v)))
    if not reached:
        for k in BUMPER:
            vary[k] = False
            if k not in fixed_eng:
                status[k] = "not determined"
                stderr_eng[k] = None
                values_eng[k] = prior_eng[k]
        zb_lower = zmax
        if "zb" not in fixed_eng and values_eng["zb"] <= zb_lower:
            values_eng["zb"] = zb_lower
            zb_text = f"set to the largest |z| reached, {zb_lower:.3g} mm"
        else:
            zb_text = f"kept at {values_eng['zb']:.3g} mm"
        if delta is None:
            why = "too few samples at large |z|"
        elif delta <= _AIC_BUMPER:
            why = f"ΔAIC = {delta:.1f} ≤ {_AIC_BUMPER:g}"
        else:
            why = (f"ΔAIC = {delta:.1f}, but no end stop with {_MIN_CONTACT} or more samples "
                   "beyond it whose elastic force stands out of the noise")
        notes.append(
            f"The loop never reaches the bumpers (max |z| = {zmax:.3g} mm; no stiffening "
            f"beyond the linear spring, {why}): zb, kb, kb3 and cb are not determined by "
            f"these data and are taken from the prior (zb {zb_text}; the data only say "
            f"zb ≥ {zmax:.3g} mm). Run the test beyond the free stroke to identify them.")
    else:
        pen_max = zmax - values_eng["zb"]
        n_contact = int(np.sum(np.abs(z) > values_eng["zb"]))
        notes.append(f"Bumper contact detected: {n_contact} samples beyond zb, up to "
                     f"{pen_max:.3g} mm penetration (ΔAIC {delta:.1f} against a model "
                     "without bumpers)." if delta is not None else
                     "Bumper parameters fixed by the user.")
    for k in PARAMS:
        if k in status:
            continue
        if k in fixed_eng:
            status[k] = "fixed"
            stderr_eng[k] = None
            continue
        val, se = values_eng[k], stderr_eng[k]
        if k == "kb3":
            pen = max(zmax - values_eng["zb"], 1e-9)
            ref = values_eng["kb"] / pen**2 if values_eng["kb"] > 0 else abs(val)
        elif k == "c":
            ref = values_eng["fd0"] / vmax if values_eng["fd0"] > 0 else abs(val)
        else:
            ref = abs(val)
        if se is None:
            status[k] = "poorly determined"
        elif val - 2 * se <= 0 and k in LINEAR:
            status[k] = "consistent with zero"
        elif 2 * se < 0.5 * ref:
            status[k] = "determined"
        else:
            status[k] = "poorly determined"
    # Data-design statements about the friction curve.
    speeds = np.abs(v[v != 0])
    v0 = values_eng["v0"]
    if "v0" not in fixed_eng and np.quantile(speeds, 0.05) > 3 * v0:
        status["v0"] = "poorly determined"
        notes.append(f"Friction is saturated at every speed tested (slowest ≈ "
                     f"{np.quantile(speeds, 0.05):.3g} mm/s ≫ v0): v0 has only an upper bound; "
                     "add a slower run to resolve it.")
    if "c" not in fixed_eng and vmax < 3 * v0:
        notes.append("No speed well above v0 was tested, so viscous friction c cannot be "
                     "told apart from the dry level Fd0.")
    values_si = _si(values_eng)
    # Fixed values exactly as given (not through the mm/N fitting units and back).
    values_si.update({k: float(v) for k, v in (fix or {}).items() if k in PARAMS})
    values_si["m1"] = m1
    stderr_si = {k: (None if stderr_eng.get(k) is None else stderr_eng[k] * _TO_SI[k])
                 for k in PARAMS}
    stderr_si["m1"] = None
    status["m1"] = "prior"
    vary["m1"] = False
    src_m = "given by the user" if (mass is not None or fix_mass is not None) else "the prior"
    notes.append(f"m1 = {m1:g} kg is {src_m}: a quasi-static test does not excite inertia, so "
                 "the body mass cannot be identified from it.")
    if "time_s" in data.columns:
        # For information only: an ideal test machine leaves inertia out of the load-cell
        # force, a real one does not, and the reversals are where it would show.
        acc = derive_velocity(data["time_s"].to_numpy(), data["velocity_mps"].to_numpy(),
                              smooth_s=smooth_s)
        f_inertia = m1 * float(np.sqrt(np.mean(acc**2)))
        notes.append(f"Inertial force m1·z̈ of this record ≈ {f_inertia:.3g} N rms; the "
                     "quasi-static model leaves it out (compare it with the rms error).")
    fitted = _model_eng(best.values, z, v)
    corr = {f"{a},{b}": r for (a, b), r in best.correl.items()}
    return PassiveFit(
        values=values_si, stderr=stderr_si, vary=vary, status=status, notes=notes,
        correlations=corr, rms_error=float(np.sqrt(np.mean((fitted - y) ** 2))),
        max_error=float(np.max(np.abs(fitted - y))), aic=float(best.aic(n)),
        bic=float(best.bic(n)), bumpers_reached=bool(reached),
        delta_aic_bumpers=None if delta is None else float(delta), data=data, fitted=fitted,
        prior=prior, fixed={k: values_si[k] for k in fixed_eng},
        source=str(source), success=best.success, message=best.message)

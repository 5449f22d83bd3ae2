"""Equation-error stages: the load-cell law fitted by variable projection, and the force
balance of a vibration test.

The passive forces of the seat (:mod:`pamident.seat.passive`) are linear in
(kc, kb, kb3, cb, Fd0, c) once the bumper onset zb and the friction velocity v0 are fixed.
Two fits use that (``docs/identification.md``):

* :func:`pamident.identification.passive.fit_passive` on a quasi-static loop, where a load
  cell measures the passive force directly;
* :func:`pamident.identification.dynamic.identify_seat` on a shaker test, where the body's
  force balance gives it: with the load mass m1 known, the measured body acceleration a1,
  the displacement z and its smoothed derivative ż, and the muscle force F_m (zero with
  vented muscles, from the measured or the commanded pressures otherwise),

      F_lc(z, ż) = −F_p(z, ż) = F_m − m1·a1                                  (equation error)

  is a load-cell force that was never measured, and the same machinery fits it. Its
  regressors carry noise (ż is estimated), so the estimate is biased a little [3]_; it is the
  fast, robust start of the output-error refinement (:mod:`pamident.identification.output_error`).

The stages: :func:`linear_stage` scans a (zb, v0) grid with a non-negative linear solve at
each node (variable projection [1]_, no starting values needed); :func:`fit_law` polishes
the best nodes with ``pamident.identification.multistart.local_fits``;
:func:`choose_bumper_model` decides from the data whether the bumpers were reached (AIC,
contact samples, a stiffening above the noise). For the vibration test,
:func:`relative_state` estimates z and ż (a Rauch–Tung–Striebel smoother of the kinematics
z̈ = a1 − a_p [2]_, which fuses the displacement with the measured relative acceleration),
:func:`white_noise_std` the sensor noise of a channel, :func:`muscle_force` the muscle
force from pressures, :func:`commanded_pressures` what an ideal controller would command,
and :func:`fit_lag` a first-order lag with dead time between two channels (the valve from
its voltage to its pressure, the controller's latency from the state to its voltage).

References
----------
.. [1] G. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection
   method and its applications", Inverse Problems 19(2), R1–R26, 2003.
.. [2] H. E. Rauch, F. Tung, C. T. Striebel, "Maximum likelihood estimates of linear
   dynamic systems", AIAA Journal 3(8), 1445–1450, 1965.
.. [3] L. Ljung, *System Identification: Theory for the User*, 2nd ed., Prentice Hall,
   1999 (equation error and output error, ch. 7).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pamident.errors import DataError, RunError
from pamident.identification.multistart import local_fits
from pamident.identification.problem import PassiveProblem, cost, design_matrix
from pamident.identification.uncertainty import correlations, curve_covariance, parameter_stderr
from pamident.seat.passive import PassiveParams

__all__ = ["LINEAR", "NONLINEAR", "PARAMS", "BUMPER", "MIN_CONTACT", "AIC_BUMPER", "Candidate",
           "linear_stage", "law_parameters", "scan_grids", "fit_law", "choose_bumper_model",
           "white_noise_std", "relative_state", "muscle_force", "commanded_pressures",
           "NOISE_BAND", "first_order_lag", "LagFit", "fit_lag"]

#: Fitted parameters in the order of the linear design matrix, then the nonlinear ones.
LINEAR = ("kc", "kb", "kb3", "cb", "fd0", "c")
NONLINEAR = ("zb", "v0")
#: The load-cell law's parameters (every passive parameter but the mass).
PARAMS = tuple(name for name in PassiveParams.names() if name != "m1")
BUMPER = ("zb", "kb", "kb3", "cb")
#: Minimum number of samples in bumper contact before the bumpers count as reached.
MIN_CONTACT = 10
#: ΔAIC by which the bumper model must beat the no-bumper model to count as detected.
AIC_BUMPER = 10.0


# --------------------------------------------------------------------------------------
# The load-cell law by variable projection (quasi-static loops and force balances alike)
# --------------------------------------------------------------------------------------
@dataclass
class Candidate:
    """The best local fit of one model of the load-cell law (with or without bumpers).

    Values in fitting units (mm, mm/s, N: :class:`~pamident.identification.problem.PassiveProblem`).

    Parameters
    ----------
    values : dict
        All load-cell parameters [fitting units].
    stderr : dict
        Standard errors [fitting units] (``None`` where not defined).
    correl : dict
        Correlations of the varied parameters (``{a: {b: r}}``).
    residual : ndarray
        Model minus measured force [N].
    nvary : int
        Number of varied parameters.
    success : bool
        Whether the optimiser converged.
    message : str
        The optimiser's message.
    result : lmfit.minimizer.MinimizerResult, optional
        The fit.
    minimizer : lmfit.Minimizer, optional
        Its minimizer.
    """

    values: dict
    stderr: dict
    correl: dict
    residual: np.ndarray
    nvary: int
    success: bool
    message: str
    result: object = None
    minimizer: object = None

    @property
    def chisqr(self) -> float:
        return float(np.sum(self.residual**2))

    def aic(self, n: int) -> float:
        return n * math.log(max(self.chisqr / n, 1e-300)) + 2 * self.nvary

    def bic(self, n: int) -> float:
        return n * math.log(max(self.chisqr / n, 1e-300)) + math.log(n) * self.nvary

    def statistics(self, n: int) -> dict:
        """Statistics in the layout of every fit."""
        return {"chisqr": self.chisqr, "redchi": self.chisqr / max(n - self.nvary, 1),
                "aic": float(self.aic(n)), "bic": float(self.bic(n)), "ndata": int(n),
                "nvarys": int(self.nvary), "nfev": int(getattr(self.result, "nfev", 0)),
                "success": bool(self.success), "message": str(self.message)}



def linear_stage(z, v, y, zb_grid, v0_grid, fixed: Mapping[str, float], use_bumpers: bool,
                  keep: int = 3):
    """Scan (zb, v0); solve the non-negative linear problem at each node; the best ``keep``.

    Parameters
    ----------
    z, v, y : ndarray
        Displacement [mm], velocity [mm/s] and load-cell force [N].
    zb_grid, v0_grid : sequence of float
        Nodes of the bumper onset [mm] and of the friction velocity scale [mm/s].
    fixed : mapping
        Parameters held [fitting units].
    use_bumpers : bool
        Fit the bumper terms (else kb, kb3, cb are left out).
    keep : int
        Nodes returned.

    Returns
    -------
    list of (float, float, float, dict)
        (residual norm, zb, v0, linear parameters) of the best nodes, best first.
    """
    from scipy.optimize import nnls

    free = [k for k in LINEAR if k not in fixed and (use_bumpers or k not in BUMPER)]
    cols = [LINEAR.index(k) for k in free]
    held = [LINEAR.index(k) for k in LINEAR if k in fixed]
    theta_held = np.array([fixed[LINEAR[i]] for i in held])
    z, v, y = (np.asarray(a, dtype=float) for a in (z, v, y))
    # Every node's normal equations from dot products computed once: the columns of the
    # design matrix (docs: design_matrix) are z, three bumper columns that depend on zb
    # only, tanh(ż/v0) that depends on v0 only, and ż. Building the tall matrix per node
    # made a 500 Hz loop or a minute of vibration take seconds per scan.
    X = np.column_stack([z, v, y])                       # design columns 0, 5 and the data
    T = np.tanh(v[:, None] / np.asarray(v0_grid, dtype=float)[None, :])
    XX, XT, TT = X.T @ X, X.T @ T, np.einsum("ij,ij->j", T, T)
    xi, bi, ti, yi = [0, 5, 6], [1, 2, 3], 4, 6
    results = []
    for zb in zb_grid:
        B = design_matrix(z, v, zb, 1.0)[:, 1:4]
        XB, BB, BT = X.T @ B, B.T @ B, B.T @ T
        for j, v0 in enumerate(v0_grid):
            W = np.empty((7, 7))                          # Gram of [design | y]
            W[np.ix_(xi, xi)] = XX
            W[np.ix_(xi, bi)] = XB
            W[np.ix_(bi, xi)] = XB.T
            W[np.ix_(bi, bi)] = BB
            W[xi, ti] = W[ti, xi] = XT[:, j]
            W[bi, ti] = W[ti, bi] = BT[:, j]
            W[ti, ti] = TT[j]
            G = W[np.ix_(cols, cols)]
            Mty = W[cols, yi] - W[np.ix_(cols, held)] @ theta_held
            yty = (W[yi, yi] - 2.0 * theta_held @ W[held, yi]
                   + theta_held @ W[np.ix_(held, held)] @ theta_held)
            scale = np.sqrt(np.maximum(np.diag(G), 0.0))
            scale[scale == 0] = 1.0
            # The least-squares problem on a square root of the normal matrix (six columns
            # at most): nnls on the tall matrix costs O(rows) per iteration. This stage
            # only ranks starting points for the refinement, so the squared conditioning of
            # the normal matrix is harmless.
            Gs = G / np.outer(scale, scale)
            bs = Mty / scale
            lam, vec = np.linalg.eigh(Gs)
            pos = lam > 1e-12 * max(float(lam[-1]), 1e-300)
            root = np.sqrt(lam[pos])
            coef, _ = nnls(root[:, None] * vec[:, pos].T, (vec[:, pos].T @ bs) / root,
                           maxiter=50 * len(cols))
            rnorm = float(math.sqrt(max(coef @ Gs @ coef - 2.0 * coef @ bs + yty, 0.0)))
            theta = {k: c / s for k, c, s in zip(free, coef, scale)}
            results.append((rnorm, zb, v0, theta))
    results.sort(key=lambda r: r[0])
    return results[:keep]


def law_parameters(start: Mapping[str, float], vary: Mapping[str, bool],
                bounds: Mapping[str, tuple[float, float]]):
    """lmfit Parameters of the load-cell law (fitting units), starts clipped into bounds.

    Parameters
    ----------
    start : mapping
        Start value of every load-cell parameter.
    vary : mapping
        Whether each is varied.
    bounds : mapping
        (min, max) of each.
    """
    import lmfit

    pars = lmfit.Parameters()
    for k in PARAMS:
        lo, hi = bounds[k]
        pars.add(k, value=float(np.clip(start[k], lo, hi)), vary=bool(vary[k]), min=lo, max=hi)
    return pars


def scan_grids(problem: PassiveProblem, fixed, use_bumpers: bool, prior_eng):
    """The (zb, v0) nodes of the linear stage [mm, mm/s].

    Parameters
    ----------
    problem : PassiveProblem
        The data.
    fixed : mapping
        Parameters held [fitting units].
    use_bumpers : bool
        Whether the bumper model is scanned.
    prior_eng : mapping
        Prior values [fitting units] (zb of the model without bumpers).
    """
    z, v = problem.z, problem.v
    zb_grid: Any
    v0_grid: Any
    zmax = float(np.max(np.abs(z)))
    vabs = np.abs(v[v != 0])
    vmax = float(np.max(np.abs(v)))
    if use_bumpers:
        if "zb" in fixed:
            zb_grid = [fixed["zb"]]
        else:
            zb_hi = float(np.sort(np.abs(z))[-MIN_CONTACT])
            zb_grid = np.linspace(0.2 * zmax, zb_hi, 36)
    else:
        zb_grid = [fixed.get("zb", max(prior_eng["zb"], 1.001 * zmax))]
    if "v0" in fixed:
        v0_grid = [fixed["v0"]]
    else:
        v_lo = max(float(np.min(vabs)) if vabs.size else vmax, 1e-4 * vmax) * 0.1
        v0_grid = np.geomspace(v_lo, vmax, 24)
    return zb_grid, v0_grid


def fit_law(problem: PassiveProblem, fixed: Mapping[str, float], use_bumpers: bool,
            prior_eng: Mapping[str, float], starts: int = 3, what: str = "passive fit"
            ) -> Candidate:
    """Best fit of one model: the linear stage's nodes polished by ``local_fits``.

    Parameters
    ----------
    problem : PassiveProblem
        The data.
    fixed : mapping
        Parameters held [fitting units].
    use_bumpers : bool
        With bumpers, or without (kb = kb3 = cb = 0).
    prior_eng : mapping
        Prior values [fitting units].
    starts : int
        Best nodes of the linear stage polished.
    what : str
        The fit's name in messages.

    Returns
    -------
    Candidate
    """
    zmax = float(np.max(np.abs(problem.z)))
    vmax = float(np.max(np.abs(problem.v)))
    zb_grid, v0_grid = scan_grids(problem, fixed, use_bumpers, prior_eng)
    nodes = linear_stage(problem.z, problem.v, problem.force, zb_grid, v0_grid, fixed,
                         use_bumpers, keep=starts)
    bounds = {k: (0.0, np.inf) for k in LINEAR}
    bounds["zb"] = (1e-3 * zmax, zmax) if use_bumpers else (1e-3 * zmax, np.inf)
    bounds["v0"] = (1e-6 * vmax, 10.0 * vmax)
    vary = {k: k not in fixed and (use_bumpers or k not in BUMPER) for k in PARAMS}
    start_params = []
    for _, zb, v0, theta in nodes:
        start = {**prior_eng, **{k: 0.0 for k in BUMPER if not use_bumpers},
                 **fixed, **theta, "zb": zb, "v0": v0}
        if not use_bumpers:
            start.update({"kb": 0.0, "kb3": 0.0, "cb": 0.0})
        for k in (*BUMPER, "v0"):  # a start outside the bounds widens them (for later ones too)
            lo, hi = bounds[k]
            if not (lo <= start[k] <= hi):
                bounds[k] = (min(lo, start[k]), max(hi, start[k]))
        start_params.append(law_parameters(start, vary, bounds))
    runs = local_fits(problem.residual, start_params, cost)
    if not runs:
        raise RunError(f"{what}: no start produced a finite fit; check the data units")
    res = runs[0].result
    curve_covariance(res, problem.groups, robust=False)
    varied = [k for k in PARAMS if res.params[k].vary]
    values = {k: float(res.params[k].value) for k in PARAMS}
    return Candidate(values, parameter_stderr(res.params, PARAMS),
                     correlations(res.params, varied), problem.residual(values),
                     int(res.nvarys), bool(res.success), str(res.message), res,
                     runs[0].minimizer)


def choose_bumper_model(problem: PassiveProblem, fixed_eng, prior_eng, starts: int = 3,
                        what: str = "passive fit"):
    """Fit with and without bumpers; the bumpers count only if the data show them.

    Parameters
    ----------
    problem : PassiveProblem
        The data (a quasi-static loop, or the force balance of a vibration test).
    fixed_eng : mapping
        Parameters held [fitting units].
    prior_eng : mapping
        Prior values [fitting units].
    starts : int
        Best nodes of each model's linear stage polished (:func:`fit_law`).
    what : str
        The fit's name in messages.

    Returns
    -------
    best : Candidate
        The chosen model's fit.
    reached : bool
        Whether the bumpers were reached.
    delta_aic : float or None
        AIC without bumpers minus AIC with them (None when the data have too few samples
        at large |z| to try the bumper model).
    """
    z, n = problem.z, problem.n
    zmax = float(np.max(np.abs(z)))
    with warnings.catch_warnings():
        # lmfit warns about uncertainties at bounds; the verdicts handle that case.
        warnings.simplefilter("ignore", category=RuntimeWarning)
        warnings.simplefilter("ignore", category=UserWarning)
        bumper_fixed = all(k in fixed_eng for k in BUMPER)
        enough_stroke = np.sum(np.abs(z) > 0.2 * zmax) > 2 * MIN_CONTACT
        free_fit = fit_law(problem, fixed_eng, False, prior_eng, starts, what)
        bump_fit = (fit_law(problem, fixed_eng, True, prior_eng, starts, what)
                    if (enough_stroke or bumper_fixed) else None)
    delta, reached = None, False
    if bump_fit is not None:
        delta = free_fit.aic(n) - bump_fit.aic(n)
        n_contact = int(np.sum(np.abs(z) > bump_fit.values["zb"]))
        # An end stop must stiffen: its elastic force at the deepest penetration has to
        # stand out of the noise. A damping-only "bumper" is no end stop; it is what a fit
        # makes of the reversals when a derived velocity is smoothed across them.
        pen = max(zmax - bump_fit.values["zb"], 0.0)
        elastic = bump_fit.values["kb"] * pen + bump_fit.values["kb3"] * pen**3
        stiff = elastic > 3.0 * math.sqrt(bump_fit.chisqr / n)
        reached = bumper_fixed or (delta > AIC_BUMPER and n_contact >= MIN_CONTACT and stiff)
    best = bump_fit if reached else free_fit
    if best is None:
        raise RunError(f"{what} did not converge: no start succeeded")
    if not (best.success and np.all(np.isfinite(best.residual))):
        raise RunError(f"{what} did not converge: {best.message}")
    return best, bool(reached), delta


# --------------------------------------------------------------------------------------
# The force balance of a vibration test
# --------------------------------------------------------------------------------------
#: Band (fractions of the sampling rate) where a vibration record is expected to hold only
#: sensor noise: above the seat's response and the ISO 7096 bands, below the anti-alias
#: filter's edge.
NOISE_BAND = (0.3, 0.4)


def white_noise_std(x, fs: float, band: Sequence[float] = NOISE_BAND) -> float:
    """Standard deviation of the white sensor noise of a record, from its PSD floor.

    The median Welch density in ``band`` (fractions of ``fs``) is taken as a flat noise
    floor over the whole band up to the Nyquist frequency. A record with real content in
    that band gives an upper bound.

    Parameters
    ----------
    x : array_like
        The record.
    fs : float
        Sampling rate [Hz].
    band : sequence of float
        (lo, hi) fractions of ``fs`` where only noise is expected.

    Returns
    -------
    float
        Noise standard deviation [unit of x].
    """
    from scipy.signal import welch

    x = np.asarray(x, dtype=float)
    nper = int(min(x.size, max(64, 2 ** int(math.log2(max(x.size // 16, 64))))))
    f, p = welch(x, fs=fs, nperseg=nper)
    inside = (f >= band[0] * fs) & (f <= band[1] * fs)
    if not inside.any():
        return 0.0
    return float(math.sqrt(np.median(p[inside]) * fs / 2.0))


def relative_state(z, rel_acc, fs: float, sigma_z: float, sigma_a: float):
    """Smoothed suspension displacement and velocity from z and the relative acceleration.

    The kinematics z̈ = a1 − a_p hold exactly (and commute with the anti-alias filter the
    channels share), so a steady-state Kalman filter and a Rauch–Tung–Striebel smoother of
    the double integrator with input z̈ and measurement z give ż without differentiating
    the noisy displacement and without the drift of integrating the accelerations.

    Parameters
    ----------
    z : array_like
        Measured displacement [m].
    rel_acc : array_like
        Measured relative acceleration a1 − a_p [m/s²].
    fs : float
        Sampling rate [Hz].
    sigma_z : float
        Displacement noise [m] (floored at 1e-6 of the record's scatter).
    sigma_a : float
        Noise of the relative acceleration [m/s²] (floored likewise).

    Returns
    -------
    z_s, v_s : ndarray
        Smoothed displacement [m] and velocity [m/s].
    """
    from scipy.linalg import solve_discrete_are

    z = np.asarray(z, dtype=float)
    a = np.asarray(rel_acc, dtype=float)
    h = 1.0 / fs
    sz = max(float(sigma_z), 1e-6 * float(np.std(z)), 1e-12)
    sa = max(float(sigma_a), 1e-6 * float(np.std(a)), 1e-12)
    F = np.array([[1.0, h], [0.0, 1.0]])
    G = np.array([0.5 * h * h, h])
    Q = sa**2 * np.outer(G, G) + 1e-12 * sz**2 * np.eye(2)
    H = np.array([[1.0, 0.0]])
    P = solve_discrete_are(F.T, H.T, Q, np.array([[sz**2]]))       # prior covariance
    K = (P @ H.T / (P[0, 0] + sz**2)).ravel()
    Pf = (np.eye(2) - np.outer(K, H)) @ P
    C = Pf @ F.T @ np.linalg.inv(P)
    k0, k1 = float(K[0]), float(K[1])
    c00, c01, c10, c11 = (float(v) for v in C.ravel())
    g0, g1 = float(G[0]), float(G[1])
    n = z.size
    zl, al = z.tolist(), a.tolist()
    pz, pv = [0.0] * n, [0.0] * n           # predictions
    fz, fv = [0.0] * n, [0.0] * n           # filtered
    xz, xv = zl[0], 0.0
    for k in range(n):
        pz[k], pv[k] = xz, xv
        innov = zl[k] - xz
        xz += k0 * innov
        xv += k1 * innov
        fz[k], fv[k] = xz, xv
        xz, xv = xz + h * xv + g0 * al[k], xv + g1 * al[k]
    sz_, sv_ = fz[:], fv[:]
    for k in range(n - 2, -1, -1):
        dz = sz_[k + 1] - pz[k + 1]
        dv = sv_[k + 1] - pv[k + 1]
        sz_[k] = fz[k] + c00 * dz + c01 * dv
        sv_[k] = fv[k] + c10 * dz + c11 * dv
    return np.asarray(sz_), np.asarray(sv_)


def muscle_force(seat, z, p1, p2) -> np.ndarray:
    """Net muscle force on the body F1 − F2 [N] from gauge pressures [Pa].

    Every muscle model the simulator takes is linear in pressure, F = (p − p0)·g(l), with
    muscle 1 at lm0 − z pulling forward and muscle 2 at lm0 + z (``docs/model/muscle.md``).

    Parameters
    ----------
    seat : Seat
        The seat (its muscle and mounting).
    z : array_like
        Displacement [m].
    p1, p2 : array_like or float
        Gauge pressures of muscle 1 and 2 [Pa] (negative values count as vented).
    """
    l1, l2 = seat.lengths(z)
    return (np.maximum(p1, 0.0) * seat.muscle.gain(l1)
            - np.maximum(p2, 0.0) * seat.muscle.gain(l2))


def commanded_pressures(seat, z, body_velocity):
    """Gauge pressures the valves would deliver in steady state for the controller's
    command at each instant: control law, inverse muscle model, Eq. 6, valve clip.

    No delay and no lag: :func:`fit_lag` finds those between this and a measured channel.

    Parameters
    ----------
    seat : Seat
        The seat (gains, muscle, valve).
    z : array_like
        Displacement [m].
    body_velocity : array_like
        Absolute body velocity [m/s].

    Returns
    -------
    u1, u2 : ndarray
        Valve voltages [V].
    p1, p2 : ndarray
        Steady-state gauge pressures [Pa].
    """
    from pamident.seat.control_law import command_pressures, desired_force, split_force
    from pamident.seat.valves import pressure_to_voltage, valve_target

    split = split_force(desired_force(body_velocity, z, seat.gains))
    cmd = command_pressures(split.fax1, split.fax2, z, seat.muscle, seat.mounting)
    u1 = pressure_to_voltage(cmd.p1, seat.valve)
    u2 = pressure_to_voltage(cmd.p2, seat.valve)
    return u1, u2, valve_target(u1, seat.valve), valve_target(u2, seat.valve)


def first_order_lag(x, fs: float, tau: float, delay: float) -> np.ndarray:
    """x delayed by ``delay`` and passed through the lag τ·ẏ + y = x, sample by sample.

    A recorded channel is band-limited (anti-alias filtered), so it is taken as linear
    between samples (first-order hold): the lag is discretised exactly for that, and the
    delay is resolved below a sample by linear interpolation. (The valve's own law,
    :func:`pamident.seat.valves.valve_response`, is exact for a command held between
    samples, the zero-order hold of the controller; on a record at a few hundred hertz that
    would bias the dead time by half a sample.)

    Parameters
    ----------
    x : array_like
        Input [any unit].
    fs : float
        Sampling rate [Hz].
    tau : float
        Time constant [s] (0: no lag).
    delay : float
        Dead time [s] (≥ 0); the first value is held before the record starts.

    Returns
    -------
    ndarray
        Output, starting from the steady state of the first (delayed) input.
    """
    from scipy.signal import lfilter

    x = np.asarray(x, dtype=float)
    shift = max(float(delay), 0.0) * fs
    if shift > 0:
        t = np.arange(x.size) - shift
        x = np.interp(t, np.arange(x.size), x, left=x[0])
    if not tau > 0:
        return x
    h = 1.0 / fs
    a = math.exp(-h / tau)
    b1 = 1.0 - tau / h * (1.0 - a)
    b0 = tau / h * (1.0 - a) - a
    y, _ = lfilter([b1, b0], [1.0, -a], x, zi=[(1.0 - b1) * x[0]])
    return y


@dataclass(frozen=True)
class LagFit:
    """A lag with dead time fitted between two channels (:func:`fit_lag`).

    Parameters
    ----------
    tau : float
        Time constant [s] (0 when not fitted).
    delay : float
        Dead time [s].
    tau_stderr, delay_stderr : float or None
        Standard errors [s] from the Jacobian of the fit (None where not defined).
    rms : float
        Rms residual [unit of the output].
    gain : float
        Fitted gain between input and output [-].
    """

    tau: float
    delay: float
    tau_stderr: float | None
    delay_stderr: float | None
    rms: float
    gain: float = 1.0


def fit_lag(inputs: Sequence[np.ndarray], outputs: Sequence[np.ndarray], fs: float, *,
            lag: bool = True, max_delay: float = 0.05, fit_gain: bool = False) -> LagFit:
    """Fit y ≈ lag(x) (or a pure delay) over several channel pairs at once.

    A grid of delays (quarter samples up to ``max_delay``) gives the start; a bounded
    least-squares fit of (τ, delay) polishes it. The offsets of the channels' variations
    are removed before fitting (a pressure's set level is not the valve's business here).

    Parameters
    ----------
    inputs, outputs : sequence of ndarray
        Pairs of channels (e.g. the two valves' targets and measured pressures).
    fs : float
        Sampling rate [Hz].
    lag : bool
        Fit the time constant τ too (else only the delay).
    max_delay : float
        Largest delay considered [s].
    fit_gain : bool
        Also fit one gain on the variations (the controller's view of the muscle).

    Returns
    -------
    LagFit
    """
    from scipy.optimize import least_squares

    xs = [np.asarray(x, dtype=float) for x in inputs]
    ys = [np.asarray(y, dtype=float) for y in outputs]
    if not xs or any(x.shape != y.shape for x, y in zip(xs, ys)):
        raise DataError("fit_lag needs pairs of channels of equal length")
    scale = max(float(np.std(np.concatenate(ys))), 1e-300)

    def resid(theta):
        tau, delay = (theta[0], theta[1]) if lag else (0.0, theta[0])
        gain = theta[-1] if fit_gain else 1.0
        out = []
        for x, y in zip(xs, ys):
            m = first_order_lag(x, fs, tau, delay)
            out.append((gain * (m - m.mean()) - (y - y.mean())) / scale)
        return np.concatenate(out)

    delays = np.arange(0.0, max_delay + 0.25 / fs, 0.25 / fs)
    taus = np.geomspace(2.0 / fs, 0.2, 12) if lag else [0.0]
    best = None
    for d in delays[:: max(1, len(delays) // 40)]:
        for tau in taus:
            th = [tau, d] if lag else [d]
            th = [*th, 1.0] if fit_gain else th
            c = float(np.sum(resid(np.array(th)) ** 2))
            if best is None or c < best[0]:
                best = (c, th)
    assert best is not None                 # the scan above always runs
    lo = ([0.0, 0.0] if lag else [0.0]) + ([0.0] if fit_gain else [])
    hi = ([1.0, max_delay] if lag else [max_delay]) + ([10.0] if fit_gain else [])
    start = np.clip(best[1], lo, hi)
    sol = least_squares(resid, start, bounds=(lo, hi), x_scale=np.maximum(np.abs(start), 1e-3),
                        diff_step=1e-3)
    r = sol.fun
    n, p = r.size, sol.x.size
    se: list[float | None] = [None] * p
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * float(r @ r) / max(n - p, 1)
        # neighbouring samples of a band-limited record are not independent: count the
        # residual's correlation length as one sample
        cov *= _correlation_length(r)
        se = [float(math.sqrt(c)) if c > 0 and math.isfinite(c) else None for c in np.diag(cov)]
    except np.linalg.LinAlgError:
        pass
    tau, delay = (sol.x[0], sol.x[1]) if lag else (0.0, sol.x[0])
    tau_se, delay_se = (se[0], se[1]) if lag else (None, se[0])
    return LagFit(float(tau), float(delay), tau_se, delay_se,
                  float(math.sqrt(np.mean(r**2))) * scale,
                  float(sol.x[-1]) if fit_gain else 1.0)


def _correlation_length(r: np.ndarray, max_lag: int = 200) -> float:
    """1 + 2·Σ ρ_k over the lags before the autocorrelation first drops below zero."""
    r = np.asarray(r, dtype=float) - np.mean(r)
    var = float(r @ r)
    if var <= 0:
        return 1.0
    total = 1.0
    for k in range(1, min(max_lag, r.size - 1)):
        rho = float(r[k:] @ r[:-k]) / var
        if rho <= 0:
            break
        total += 2.0 * rho
    return total

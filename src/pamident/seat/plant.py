"""Closed-loop simulation of the horizontal seat suspension (DESIGN §3.1–3.4).

The isolated body (mass m1) rides on a platform moving with a given acceleration. In the
relative coordinate z = q1x − qsx (paper Eq. 1, DESIGN §3.1)

    m1·(z̈ + q̈sx) = F_p(z, ż) + F1 − F2,     F_i = max(p_i, 0)·g(l_i),

with the passive force F_p of :mod:`pamident.seat.passive`, muscle 1 at l1 = lm0 − z pulling
forward and muscle 2 at l2 = lm0 + z pulling backward, and the gauge pressures p_i
delivered by the valves (:mod:`pamident.seat.valves`). The controller
(:mod:`pamident.seat.controller`) samples z and the absolute body velocity at its own rate,
computes the desired force (:mod:`pamident.seat.control_law`), inverts the muscle model, maps
pressures to voltages (Eq. 6), and holds its outputs in between (zero-order hold).

Numerics
--------
* Fixed internal step h = 1/``internal_rate`` (default 10 kHz), rounded up to an integer
  multiple of the input rate so that every input sample is an internal instant. The
  platform acceleration and velocity are interpolated linearly between input samples.
* Mechanics: velocity Verlet with a velocity predictor (kick–drift–kick, the force at the
  new position evaluated with the predicted velocity and reused for the next half-kick):
  second order, one evaluation of the force per step. The check that matters: halving h
  changes the body-acceleration rms by far less than 1 % (``tests/test_plant.py``).
* Valve pressures: the first-order lag is integrated exactly for the command held over
  each step, so the pressure at the end of the step is exact and the force at the new
  position uses it.
* Controller instants, latency, jitter and valve dead time are resolved to the internal
  step; the instants and the sensor noise are drawn up front from ``seed``.
* Muscles: the model's pressure gain g(l) (every shipped model is F = (p − p0)·g(l)) is
  tabulated on a uniform grid of z (step :data:`GAIN_TABLE_STEP` = 0.025 mm, covering
  ±(zb + :data:`GAIN_TABLE_MARGIN`)) for both muscles and interpolated linearly, for the
  forward force and for the controller's inverse alike; any model works. The largest
  interpolation error, checked at the grid midpoints, is recorded in
  ``SimulationResult.gain_table`` (3e-7 of g(lm0) for the shipped muscle; 3e-5 for a
  Tondu–Lopez muscle, in the one cell where its gain drops to zero). Outside the
  grid the end values are held and a warning says so.

Engines
-------
One kernel source serves both engines. ``engine="numba"`` compiles it with
``numba.njit(cache=True)`` — the passive law is the same
:func:`pamident.seat.passive.passive_force_scalar`, compiled inside — so compilation (≈ 2–3 s in
a fresh process, numba's own start-up included) is paid once per installation; later
processes load it from the cache (≈ 1 s, mostly importing numba). A warm 60 s run at
10 kHz takes ≈ 35 ms on the reference 2-core machine (≈ 30 ms in the kernel, about 8× a
single ``scipy.signal.sosfilt`` section over the same 600 000 samples: the loop is bound
by the latency of the tanh friction term, which every step must wait for).
``engine="numpy"`` runs the very same kernel in the Python interpreter on plain lists:
no compiler needed, but some 30–100× slower (≈ 1–4 s for the same run).
``engine="auto"`` uses numba when it can be imported. ``benchmarks/bench_simulate.py``
measures all of this.

Outputs are sampled at the input instants (every r-th internal step), the time series of
DESIGN §5.1.
"""

from __future__ import annotations

import functools
import json
import math
import types
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pamident.seat.control_law import ControlGains
from pamident.seat.controller import ControllerProfile, dac_output, get_profile
from pamident.errors import DataError, DataWarning, PamidentError, UsageError
from pamident.units import BAR
from pamident.muscle.models import Muscle
from pamident.seat.passive import PassiveParams, passive_force_scalar
from pamident.seat.valves import ValveParams, pressure_to_voltage, valve_target

#: Grid step of the tabulated muscle gains [m].
GAIN_TABLE_STEP = 2.5e-5
#: The gain grid covers |z| ≤ zb + this margin [m] (bumper penetration included).
GAIN_TABLE_MARGIN = 0.05
#: Lower frequency limit used to integrate a platform velocity from acceleration [Hz].
VELOCITY_F_LO = 0.2
#: Window of the moving average whose peak is the reported air power [s] (DESIGN §3.6).
AIR_POWER_WINDOW = 1.0
ENGINES = ("auto", "numba", "numpy")

# Indices of the parameter vector handed to the kernel (module constants: numba folds them).
_M1, _KC, _ZB, _KB, _KB3, _CB, _FD0, _V0, _C = range(9)
(_DT, _ALAG, _PVMAX, _KM, _UMAX, _P0, _PMAXABS, _KA1, _KA2, _MODE,
 _ZLO, _ZSPAN, _VLO, _VSPAN, _S0, _SSPAN, _S1, _DIV, _ALSB, _AMAX, _DLSB, _DMAX, _AMP,
 _P1I, _P2I, _U1I, _U2I, _TLO, _TINVH) = range(9, 38)
_NPAR = 38
# Output columns of the kernel (flat array, row-major).
(_O_Z, _O_ZD, _O_ACC, _O_P1, _O_P2, _O_U1, _O_U2, _O_FD, _O_FA, _O_ZM, _O_VM) = range(11)
_NOUT = 11
_MODE_CODES = {"sampled": 0, "continuous": 1, "hold": 2}


def _gains_table(z, g1, g2, zlo, inv_h):
    """Interpolated gains (g(lm0 − z), g(lm0 + z)) [N/Pa] and a beyond-the-grid flag."""
    x = (z - zlo) * inv_h
    last = len(g1) - 1
    if x <= 0.0:
        return g1[0], g2[0], 1
    if x >= last:
        return g1[last], g2[last], 1
    i = int(x)
    f = x - i
    a = g1[i]
    b = g2[i]
    return a + f * (g1[i + 1] - a), b + f * (g2[i + 1] - b), 0


# The kernel calls these through module globals; the numba engine rebinds them to compiled
# versions before compiling the kernel, the Python engine binds the plain functions.
_PF = passive_force_scalar
_GAINS = _gains_table


def _kernel(acc, vel, r, g1, g2, ph, samp, appl, applv, noise_z, noise_v,
            pend_u1, pend_u2, pend_f, out):
    """Fixed-step closed-loop simulation; see the module docstring. Returns #beyond-grid."""
    inv_m1 = 1.0 / ph[_M1]
    kc = ph[_KC]
    zb = ph[_ZB]
    kb = ph[_KB]
    kb3 = ph[_KB3]
    cb = ph[_CB]
    fd0 = ph[_FD0]
    v0 = ph[_V0]
    cv = ph[_C]
    dt = ph[_DT]
    alag = ph[_ALAG]
    pvmax = ph[_PVMAX]
    km = ph[_KM]
    umax = ph[_UMAX]
    p0 = ph[_P0]
    pmaxabs = ph[_PMAXABS]
    ka1 = ph[_KA1]
    ka2 = ph[_KA2]
    mode = int(ph[_MODE])
    zlo = ph[_ZLO]
    zspan = ph[_ZSPAN]
    vlo = ph[_VLO]
    vspan = ph[_VSPAN]
    s0 = ph[_S0]
    sspan = ph[_SSPAN]
    s1 = ph[_S1]
    div = ph[_DIV]
    alsb = ph[_ALSB]
    amax = ph[_AMAX]
    dlsb = ph[_DLSB]
    dmax = ph[_DMAX]
    amp = ph[_AMP]
    tlo = ph[_TLO]
    tinvh = ph[_TINVH]

    n_in = len(acc)
    n_samp = len(samp)
    n_steps = (n_in - 1) * r
    inv_r = 1.0 / r
    half = 0.5 * dt

    z = 0.0
    zd = 0.0
    p1 = ph[_P1I]
    p2 = ph[_P2I]
    u1 = ph[_U1I]
    u2 = ph[_U2I]
    fdem = 0.0
    t1 = min(max(km * u1, 0.0), pvmax)
    t2 = min(max(km * u2, 0.0), pvmax)
    zm = 0.0
    vm = vel[0]
    outside = 0

    ga, gb, flag = _GAINS(z, g1, g2, tlo, tinvh)
    acc_rel = (_PF(z, zd, kc, zb, kb, kb3, cb, fd0, v0, cv) + p1 * ga - p2 * gb) * inv_m1 - acc[0]

    i = 0  # input interval
    j = 0  # sub-step within it
    ks = 0  # next controller sample
    ka = 0  # next output to apply to the valve inputs
    kv = 0  # next output to reach the valves (after the dead time)
    never = n_steps + 1
    next_s = samp[0] if n_samp > 0 else never
    next_a = appl[0] if n_samp > 0 else never
    next_v = applv[0] if n_samp > 0 else never
    next_ev = min(next_s, min(next_a, next_v))
    for n in range(n_steps + 1):
        if n == next_ev:
            # -- controller sample at the start of step n (state at t_n) ----------------
            if n == next_s:
                if j == 0:
                    vp = vel[i]
                else:
                    vp = vel[i] + (vel[i + 1] - vel[i]) * (j * inv_r)
                vbody = zd + vp
                if mode == 0:
                    sz = s0 + (z - zlo) * sspan / zspan + noise_z[ks]
                    sv = s0 + (vbody - vlo) * sspan / vspan + noise_v[ks]
                    sz = min(max(sz, s0), s1)
                    sv = min(max(sv, s0), s1)
                    if alsb > 0.0:
                        cz = min(max(math.floor(sz * div / alsb), 0.0), amax)
                        cvv = min(max(math.floor(sv * div / alsb), 0.0), amax)
                        sz = cz * alsb / div
                        sv = cvv * alsb / div
                    zm = zlo + (sz - s0) * zspan / sspan
                    vm = vlo + (sv - s0) * vspan / sspan
                else:
                    zm = z
                    vm = vbody
                fstar = -ka1 * vm - ka2 * zm
                fa1 = max(fstar, 0.0)
                fa2 = max(-fstar, 0.0)
                ca, cb2, flag = _GAINS(zm, g1, g2, tlo, tinvh)
                q1 = p0
                q2 = p0
                if fa1 > 0.0:
                    q1 = p0 + fa1 / ca if ca > 0.0 else pmaxabs
                if fa2 > 0.0:
                    q2 = p0 + fa2 / cb2 if cb2 > 0.0 else pmaxabs
                q1 = min(max(q1, p0), pmaxabs)
                q2 = min(max(q2, p0), pmaxabs)
                w1 = min(max(q1 / km, 0.0), umax)
                w2 = min(max(q2 / km, 0.0), umax)
                if mode == 0 and dlsb > 0.0:
                    w1 = min(max(math.floor(w1 / amp / dlsb + 0.5), 0.0), dmax) * dlsb * amp
                    w2 = min(max(math.floor(w2 / amp / dlsb + 0.5), 0.0), dmax) * dlsb * amp
                pend_u1[ks] = w1
                pend_u2[ks] = w2
                pend_f[ks] = fstar
                ks += 1
                next_s = samp[ks] if ks < n_samp else never
            # -- outputs computed earlier reach the valve inputs, then the valves ------
            while n == next_a:
                u1 = pend_u1[ka]
                u2 = pend_u2[ka]
                fdem = pend_f[ka]
                ka += 1
                next_a = appl[ka] if ka < n_samp else never
            while n == next_v:
                t1 = min(max(km * pend_u1[kv], 0.0), pvmax)
                t2 = min(max(km * pend_u2[kv], 0.0), pvmax)
                kv += 1
                next_v = applv[kv] if kv < n_samp else never
            next_ev = min(next_s, min(next_a, next_v))
        # -- record at the input instants -------------------------------------------------
        if j == 0:
            ga, gb, flag = _GAINS(z, g1, g2, tlo, tinvh)
            fm = p1 * ga - p2 * gb
            o = i * _NOUT
            out[o + _O_Z] = z
            out[o + _O_ZD] = zd
            out[o + _O_ACC] = (_PF(z, zd, kc, zb, kb, kb3, cb, fd0, v0, cv) + fm) * inv_m1
            out[o + _O_P1] = p1
            out[o + _O_P2] = p2
            out[o + _O_U1] = u1
            out[o + _O_U2] = u2
            out[o + _O_FD] = fdem
            out[o + _O_FA] = fm
            out[o + _O_ZM] = zm
            out[o + _O_VM] = vm
        if n == n_steps:
            break
        # -- one step t_n → t_n+1 ---------------------------------------------------------
        p1 = t1 + (p1 - t1) * alag
        p2 = t2 + (p2 - t2) * alag
        j += 1
        if j == r:
            j = 0
            i += 1
            ap = acc[i]
        else:
            ap = acc[i] + (acc[i + 1] - acc[i]) * (j * inv_r)
        vh = zd + half * acc_rel
        z += dt * vh
        vpred = vh + half * acc_rel
        ga, gb, flag = _GAINS(z, g1, g2, tlo, tinvh)
        outside += flag
        acc_rel = (_PF(z, vpred, kc, zb, kb, kb3, cb, fd0, v0, cv) + p1 * ga - p2 * gb) * inv_m1 - ap
        zd = vh + half * acc_rel
    return outside


_NUMBA_KERNEL = None


def numba_available() -> bool:
    """Whether the compiled engine can be used (numba importable)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _numba_kernel():
    global _NUMBA_KERNEL, _PF, _GAINS
    if _NUMBA_KERNEL is None:
        import numba

        _PF = numba.njit(cache=True, error_model="numpy")(passive_force_scalar)
        _GAINS = numba.njit(cache=True, error_model="numpy")(_gains_table)
        _NUMBA_KERNEL = numba.njit(cache=True, error_model="numpy")(_kernel)
    return _NUMBA_KERNEL


def _python_kernel():
    scope = dict(globals(), _PF=passive_force_scalar, _GAINS=_gains_table)
    return types.FunctionType(_kernel.__code__, scope, "_kernel_python")


# -- platform motion -------------------------------------------------------------------

@dataclass(frozen=True)
class PlatformMotion:
    """Uniformly sampled platform (floor) motion, the input of :func:`simulate`.

    Parameters
    ----------
    time : numpy.ndarray
        Time [s].
    acceleration : numpy.ndarray
        Platform acceleration [m/s²].
    velocity : numpy.ndarray
        Platform velocity [m/s].
    fs : float
        Sampling rate [Hz].
    source : dict
        Where the motion came from (class, file, seed, integration limit ...).
    """

    time: np.ndarray
    acceleration: np.ndarray
    velocity: np.ndarray
    fs: float
    source: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Record length [s]."""
        return float(self.time[-1] - self.time[0])


def band_limited_noise(duration: float = 60.0, fs: float = 1000.0, band=(0.5, 20.0),
                       rms: float = 1.0, seed: int = 0) -> PlatformMotion:
    """A seeded, flat-spectrum, band-limited random platform motion (for tests and demos).

    Parameters
    ----------
    duration : float
        Record length [s].
    fs : float
        Sampling rate [Hz].
    band : tuple of float
        (lo, hi) [Hz]: the acceleration has equal power on every FFT bin inside, none outside.
    rms : float
        Acceleration rms [m/s²].
    seed : int
        Seed of the random phases.

    Returns
    -------
    PlatformMotion
        Acceleration and its exact velocity (the same spectrum divided by jω), so the
        motion is periodic and bounded. The ISO classes come from
        :func:`pamident.signals.excitation.synthesize`.
    """
    n = int(round(duration * fs)) + 1
    lo, hi = (float(b) for b in band)
    if not (n >= 4 and 0 < lo < hi <= fs / 2 and rms >= 0):
        raise UsageError(f"band_limited_noise needs duration·fs ≥ 3, 0 < lo < hi ≤ fs/2 and "
                         f"rms ≥ 0; got duration={duration}, fs={fs}, band={band}, rms={rms}")
    f = np.fft.rfftfreq(n, 1.0 / fs)
    inside = (f >= lo) & (f <= hi)
    rng = np.random.default_rng(seed)
    spec = np.zeros(f.size, complex)
    spec[inside] = np.exp(2j * np.pi * rng.random(int(inside.sum())))
    acc = np.fft.irfft(spec, n)
    acc *= rms / max(float(np.sqrt(np.mean(acc**2))), 1e-300)
    a_spec = np.fft.rfft(acc)
    v_spec = np.zeros_like(a_spec)
    v_spec[inside] = a_spec[inside] / (2j * np.pi * f[inside])
    return PlatformMotion(np.arange(n) / fs, acc, np.fft.irfft(v_spec, n), float(fs),
                          {"kind": "band_limited_noise", "band_Hz": [lo, hi], "rms_mps2": rms,
                           "seed": seed})


def platform_motion(platform) -> PlatformMotion:
    """Normalise the input of :func:`simulate` to a :class:`PlatformMotion`.

    Parameters
    ----------
    platform : PlatformMotion, Excitation-like or pandas.DataFrame
        An object with ``time``, ``acceleration`` and ``velocity`` arrays (an
        :class:`pamident.signals.excitation.Excitation`), or a §5.1 time-series frame with
        ``time_s`` and ``platform_acc_mps2`` (``platform_vel_mps`` optional: without it
        the velocity is integrated in the frequency domain above :data:`VELOCITY_F_LO`).

    Returns
    -------
    PlatformMotion
    """
    from pamident.io.timeseries import sampling_rate

    if isinstance(platform, PlatformMotion):
        t, acc, vel = platform.time, platform.acceleration, platform.velocity
        source = dict(platform.source)
    elif hasattr(platform, "columns"):
        if "platform_acc_mps2" not in platform.columns or "time_s" not in platform.columns:
            raise DataError("the time series needs time_s and platform_acc_mps2 columns")
        t = platform["time_s"].to_numpy(dtype=float)
        acc = platform["platform_acc_mps2"].to_numpy(dtype=float)
        vel = (platform["platform_vel_mps"].to_numpy(dtype=float)
               if "platform_vel_mps" in platform.columns else None)
        source = {"kind": "time series", **{k: str(v) for k, v in platform.attrs.items()
                                            if k in ("path", "source")}}
    elif all(hasattr(platform, a) for a in ("time", "acceleration")):
        t = np.asarray(platform.time, dtype=float)
        acc = np.asarray(platform.acceleration, dtype=float)
        vel = getattr(platform, "velocity", None)
        vel = None if vel is None else np.asarray(vel, dtype=float)
        source = {"kind": type(platform).__name__}
        for key in ("name", "seed", "scale", "band", "target_rms"):
            if hasattr(platform, key):
                source[key] = getattr(platform, key)
    else:
        raise UsageError("platform must be an Excitation, a PlatformMotion or a time-series "
                         f"DataFrame, got {type(platform).__name__}")
    t = np.asarray(t, dtype=float)
    acc = np.asarray(acc, dtype=float)
    if t.ndim != 1 or t.size < 2 or acc.shape != t.shape:
        raise DataError(f"platform time and acceleration must be 1-D of equal length ≥ 2, "
                        f"got {t.shape} and {acc.shape}")
    if not (np.all(np.isfinite(acc)) and np.all(np.isfinite(t))):
        raise DataError("platform acceleration has non-finite values; fill or drop them first")
    fs = sampling_rate(t, "platform motion")
    declared = getattr(platform, "fs", None) or getattr(platform, "attrs", {}).get("fs")
    if declared and abs(float(declared) - fs) <= 1e-6 * fs:
        fs = float(declared)  # the exact rate the record was made at, not a median of steps
    if vel is None:
        from pamident.signals.excitation import integrate_acceleration

        vel, _ = integrate_acceleration(acc, fs, VELOCITY_F_LO)
        source["velocity"] = f"integrated in the frequency domain above {VELOCITY_F_LO} Hz"
    vel = np.asarray(vel, dtype=float)
    if vel.shape != t.shape or not np.all(np.isfinite(vel)):
        raise DataError("platform velocity must be finite and as long as the time axis")
    return PlatformMotion(t, acc, vel, fs, source)


# -- the simulator -----------------------------------------------------------------------

def gain_table(muscle: Muscle, zb: float, step: float = GAIN_TABLE_STEP,
               margin: float = GAIN_TABLE_MARGIN):
    """Tabulate both muscles' pressure gains on a uniform grid of z.

    Parameters
    ----------
    muscle : Muscle
        The muscle model (must be linear in pressure, as all shipped models are).
    zb : float
        Free stroke [m]; the grid covers |z| ≤ zb + margin.
    step : float
        Grid step [m].
    margin : float
        Extra stroke covered beyond the bumpers [m].

    Returns
    -------
    z : ndarray
        Grid [m].
    g1, g2 : ndarray
        g(lm0 − z) and g(lm0 + z) [N/Pa].
    info : dict
        Grid description and the largest linear-interpolation error at the midpoints,
        absolute [N/Pa] and relative to g(lm0).
    """
    if not getattr(muscle.model, "pressure_linear", False):
        raise UsageError(f"muscle model {muscle.model.name!r} is not linear in pressure; "
                         "the simulator needs F = (p − p0)·g(l)")
    half = zb + margin
    n = int(math.ceil(2 * half / step)) + 1
    z = np.linspace(-half, half, n)
    l1, l2 = muscle.lengths(z)
    g1 = np.asarray(muscle.gain(l1), dtype=float)
    g2 = np.asarray(muscle.gain(l2), dtype=float)
    zmid = 0.5 * (z[1:] + z[:-1])
    m1, m2 = muscle.lengths(zmid)
    err = max(float(np.max(np.abs(0.5 * (g1[1:] + g1[:-1]) - muscle.gain(m1)))),
              float(np.max(np.abs(0.5 * (g2[1:] + g2[:-1]) - muscle.gain(m2)))))
    g_nom = float(muscle.gain(muscle.geometry.l_m0))
    info = {"z_min_m": -half, "z_max_m": half, "step_m": float(z[1] - z[0]), "points": n,
            "interpolation": "linear", "max_abs_error_N_per_Pa": err,
            "max_error_rel_to_g_lm0": err / g_nom if g_nom > 0 else float("nan")}
    return z, g1, g2, info


#: Most internal steps one simulation may take (≈ 1.4 h of seat motion at 10 kHz); a few
#: arrays of this length are allocated for the controller schedule.
MAX_STEPS = 50_000_000


def _schedule(profile: ControllerProfile, n_steps: int, rate_int: float, valve: ValveParams,
              rng: np.random.Generator):
    """Controller sample instants, output application instants and sensor noise."""
    n_dead = int(round(valve.dead_time * rate_int))
    if profile.mode == "hold":
        empty = np.zeros(0, np.int64)
        return empty, empty, empty, np.zeros(0), np.zeros(0)
    if profile.mode == "continuous":
        samp = np.arange(n_steps + 1, dtype=np.int64)
        latency = 0
    else:
        if profile.rate > rate_int:
            raise UsageError(f"controller rate {profile.rate:g} Hz exceeds the internal rate "
                             f"{rate_int:g} Hz; raise internal_rate")
        period = 1.0 / profile.rate
        k = np.arange(int(math.floor(n_steps / rate_int * profile.rate)) + 1)
        t = k * period
        if profile.jitter > 0:
            jit = rng.standard_normal(k.size)
            jit *= profile.jitter
            t += np.clip(jit, -0.45 * period, 0.45 * period, out=jit)
        samp = np.rint(np.maximum(t, 0.0, out=t) * rate_int).astype(np.int64)
        # strictly increasing instants even if jitter and rounding make two coincide
        idx = np.arange(samp.size, dtype=np.int64)
        samp = np.maximum.accumulate(samp - idx) + idx
        samp = samp[samp <= n_steps]
        latency = profile.latency
    never = n_steps + 1 + n_dead + 1
    appl = np.full(samp.size, never, np.int64)
    if latency < samp.size:
        appl[:samp.size - latency] = samp[latency:]
    applv = np.where(appl < never, appl + n_dead, never)
    if profile.mode == "sampled" and profile.input_noise > 0:
        noise = rng.standard_normal((2, samp.size))
        noise *= profile.input_noise
        noise_z, noise_v = noise
    else:
        noise_z = np.zeros(samp.size)
        noise_v = np.zeros(samp.size)
    return samp, appl, applv, noise_z, noise_v


def initial_command(profile: ControllerProfile, valve: ValveParams, p0: float) -> float:
    """Valve voltage before the simulation starts (the seat at rest) [V].

    Parameters
    ----------
    profile : ControllerProfile
        The controller; ``hold`` profiles command ``hold_pressure``.
    valve : ValveParams
        The valves (Eq. 6 gain and range).
    p0 : float
        Atmospheric pressure [Pa]: a controller at rest demands no force, so Eq. 6 maps
        the inverse model's p0 to the set-level voltage (≈1.013 V).

    Returns
    -------
    float
        Voltage [V] (through the DAC for a sampled controller).
    """
    if profile.mode == "hold":
        return float(pressure_to_voltage(profile.hold_pressure, valve))
    return float(dac_output(pressure_to_voltage(p0, valve), profile, valve.u_max))


def simulate(platform, *, muscle: Muscle | None = None, passive: PassiveParams | None = None,
             controller: str | ControllerProfile = "atmega328p", gains: ControlGains | None = None,
             valve: ValveParams | None = None, internal_rate: float = 10_000.0, seed: int = 0,
             engine: str = "auto") -> "SimulationResult":
    """Simulate the seat suspension driven by a platform motion, in closed loop.

    Parameters
    ----------
    platform : Excitation, PlatformMotion or pandas.DataFrame
        Platform motion (see :func:`platform_motion`).
    muscle : Muscle, optional
        Muscle model of both muscles (default: the shipped synthetic muscle).
    passive : PassiveParams, optional
        Passive sub-system (default: the shipped synthetic seat, m1 = 70 kg).
    controller : str or ControllerProfile
        Controller hardware profile (:data:`pamident.seat.controller.PROFILES` name or a
        profile, e.g. from :func:`pamident.seat.controller.get_profile`).
    gains : ControlGains, optional
        Gains of the desired-force law (default ka1 = 600 N·s/m, ka2 = 900 N/m).
    valve : ValveParams, optional
        Valve map and dynamics (default km = 1 bar/V, τ = 30 ms, no dead time, delivering
        at most the muscle's rated pressure: because Eq. 6 maps the absolute pressure of
        the inverse model to a gauge command, the valve's own clip is what keeps a muscle
        rated below 8 bar within its rating).
    internal_rate : float
        Internal integration rate [Hz]; rounded up to a multiple of the input rate.
    seed : int
        Seed of the controller's timing jitter and sensor noise.
    engine : {"auto", "numba", "numpy"}
        Compiled kernel, or the same kernel interpreted (no numba needed, much slower).

    Returns
    -------
    SimulationResult
        The §5.1 time series at the input instants, with every parameter that produced it.
    """
    motion = platform_motion(platform)
    muscle = muscle or Muscle()
    passive = passive or PassiveParams()
    gains = gains or ControlGains()
    valve = valve or ValveParams(p_max_gauge=min(ValveParams.p_max_gauge,
                                                muscle.geometry.p_max_gauge))
    profile = get_profile(controller)
    if engine not in ENGINES:
        raise UsageError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "auto":
        engine = "numba" if numba_available() else "numpy"
    if engine == "numba" and not numba_available():
        raise UsageError("engine 'numba' requested but numba is not installed; use engine='numpy'")
    if not (isinstance(internal_rate, (int, float)) and math.isfinite(internal_rate)
            and internal_rate > 0):
        raise UsageError(f"internal_rate must be a positive number, got {internal_rate!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"seed must be an integer ≥ 0, got {seed!r}")

    fs = motion.fs
    r = max(1, int(math.ceil(internal_rate / fs - 1e-9)))
    rate_int = r * fs
    dt = 1.0 / rate_int
    n_in = motion.time.size
    n_steps = (n_in - 1) * r
    if n_steps > MAX_STEPS:
        # the controller schedule holds a few int64/float arrays per step (continuous mode:
        # one entry per internal step), so refuse before memory runs out, not after
        raise UsageError(
            f"{n_steps:.3g} internal steps ({motion.time[-1]:g} s at {rate_int:g} Hz) exceed "
            f"the limit of {MAX_STEPS:.0e}; shorten the record or lower internal_rate")

    geom = muscle.geometry
    zgrid, g1, g2, table_info = gain_table(muscle, passive.zb)
    rng = np.random.default_rng(seed)
    samp, appl, applv, noise_z, noise_v = _schedule(profile, n_steps, rate_int, valve, rng)
    u_init = initial_command(profile, valve, geom.p0)
    p_init = float(valve_target(u_init, valve))

    ph = np.zeros(_NPAR)
    ph[[_M1, _KC, _ZB, _KB, _KB3, _CB, _FD0, _V0, _C]] = (passive.m1, *passive.force_args())
    ph[_DT] = dt
    ph[_ALAG] = valve.lag_factor(dt)
    ph[_PVMAX] = valve.p_max_gauge
    ph[_KM] = valve.km
    ph[_UMAX] = valve.u_max
    ph[_P0] = geom.p0
    ph[_PMAXABS] = geom.p_max
    ph[_KA1] = gains.ka1
    ph[_KA2] = gains.ka2
    ph[_MODE] = _MODE_CODES[profile.mode]
    ph[_ZLO] = profile.z_range[0]
    ph[_ZSPAN] = profile.z_range[1] - profile.z_range[0]
    ph[_VLO] = profile.vel_range[0]
    ph[_VSPAN] = profile.vel_range[1] - profile.vel_range[0]
    ph[_S0] = profile.sensor_span[0]
    ph[_SSPAN] = profile.sensor_span[1] - profile.sensor_span[0]
    ph[_S1] = profile.sensor_span[1]
    ph[_DIV] = profile.divider
    ph[_ALSB] = profile.adc_ref / 2**profile.adc_bits if profile.adc_bits else 0.0
    ph[_AMAX] = 2**profile.adc_bits - 1
    ph[_DLSB] = profile.dac_range / 2**profile.dac_bits if profile.dac_bits else 0.0
    ph[_DMAX] = 2**profile.dac_bits - 1
    ph[_AMP] = profile.amp_gain
    ph[[_P1I, _P2I, _U1I, _U2I]] = (p_init, p_init, u_init, u_init)
    ph[_TLO] = zgrid[0]
    ph[_TINVH] = (zgrid.size - 1) / (zgrid[-1] - zgrid[0])

    acc = np.ascontiguousarray(motion.acceleration, dtype=float)
    vel = np.ascontiguousarray(motion.velocity, dtype=float)
    pend = [np.zeros(samp.size) for _ in range(3)]
    if engine == "numba":
        out = np.zeros(n_in * _NOUT)
        outside = _numba_kernel()(acc, vel, r, g1, g2, ph, samp, appl, applv, noise_z, noise_v,
                                  pend[0], pend[1], pend[2], out)
    else:
        # plain lists and Python floats: the interpreter is several times faster on them
        # than on numpy scalars
        out_list = [0.0] * (n_in * _NOUT)
        outside = _python_kernel()(acc.tolist(), vel.tolist(), r, g1.tolist(), g2.tolist(),
                                   ph.tolist(), samp.tolist(), appl.tolist(), applv.tolist(),
                                   noise_z.tolist(), noise_v.tolist(), [0.0] * samp.size,
                                   [0.0] * samp.size, [0.0] * samp.size, out_list)
        out = np.asarray(out_list)
    out = out.reshape(n_in, _NOUT)
    notes = []
    if motion.duration < AIR_POWER_WINDOW * (1 - 1e-9):
        notes.append(f"the record ({motion.duration:.3g} s) is shorter than the "
                     f"{AIR_POWER_WINDOW:g} s air-power window: no peak air power")
    if outside:
        msg = (f"the suspension left the tabulated stroke |z| ≤ {table_info['z_max_m'] * 1e3:.0f} mm "
               f"in {int(outside)} internal steps; muscle gains were held at the grid ends")
        warnings.warn(msg, DataWarning, stacklevel=2)
        notes.append(msg)
    if not np.all(np.isfinite(out)):
        from pamident.errors import RunError

        raise RunError("the simulation diverged (non-finite state); check the parameters")

    return SimulationResult(
        time=motion.time - motion.time[0], platform_acc=motion.acceleration,
        platform_vel=motion.velocity, body_acc=out[:, _O_ACC],
        body_vel=out[:, _O_ZD] + motion.velocity, z=out[:, _O_Z],
        p1=out[:, _O_P1], p2=out[:, _O_P2], u1=out[:, _O_U1], u2=out[:, _O_U2],
        force_demand=out[:, _O_FD], force_achieved=out[:, _O_FA],
        z_measured=out[:, _O_ZM], vel_measured=out[:, _O_VM], fs=fs, muscle=muscle,
        passive=passive, gains=gains, valve=valve, profile=profile,
        internal_rate=rate_int, requested_internal_rate=float(internal_rate), seed=int(seed),
        engine=engine, source=dict(motion.source), gain_table=table_info, notes=notes)


# -- the result --------------------------------------------------------------------------

@dataclass
class SimulationResult:
    """Time series of a simulation (DESIGN §5.1) and every parameter that produced it.

    Parameters
    ----------
    time : numpy.ndarray
        Time [s] from 0, at the input instants.
    platform_acc, platform_vel : numpy.ndarray
        Platform acceleration [m/s²] and velocity [m/s].
    body_acc, body_vel : numpy.ndarray
        Absolute acceleration [m/s²] and velocity [m/s] of the isolated body.
    z : numpy.ndarray
        Suspension displacement, body minus platform [m].
    p1, p2 : numpy.ndarray
        Gauge pressures in muscle 1 (pulls forward) and 2 [Pa].
    u1, u2 : numpy.ndarray
        Valve voltages [V].
    force_demand : numpy.ndarray
        Desired force F* of the command being applied [N].
    force_achieved : numpy.ndarray
        Net muscle force F1 − F2 on the body [N]; it includes the set-level pneumatic
        spring p0·(g(l1) − g(l2)), so it differs from the demand even with ideal valves.
    z_measured, vel_measured : numpy.ndarray
        The controller's latest readings of z [m] and body velocity [m/s] (after noise,
        saturation and ADC quantisation).
    fs : float
        Sampling rate of the series [Hz] (the input rate).
    muscle : Muscle
        Muscle model.
    passive : PassiveParams
        Passive sub-system.
    gains : ControlGains
        Control gains.
    valve : ValveParams
        Valve parameters.
    profile : ControllerProfile
        Controller hardware profile.
    internal_rate : float
        Internal integration rate used [Hz].
    requested_internal_rate : float
        Internal rate asked for [Hz].
    seed : int
        Seed of jitter and noise.
    engine : str
        ``"numba"`` or ``"numpy"``.
    source : dict
        Description of the platform motion.
    gain_table : dict
        Grid and interpolation error of the tabulated muscle gains.
    notes : list of str
        Warnings raised during the run.
    """

    time: np.ndarray
    platform_acc: np.ndarray
    platform_vel: np.ndarray
    body_acc: np.ndarray
    body_vel: np.ndarray
    z: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    u1: np.ndarray
    u2: np.ndarray
    force_demand: np.ndarray
    force_achieved: np.ndarray
    z_measured: np.ndarray
    vel_measured: np.ndarray
    fs: float
    muscle: Muscle
    passive: PassiveParams
    gains: ControlGains
    valve: ValveParams
    profile: ControllerProfile
    internal_rate: float
    requested_internal_rate: float
    seed: int
    engine: str
    source: dict
    gain_table: dict
    notes: list = field(default_factory=list)

    @functools.cached_property
    def air_power(self) -> np.ndarray:
        """Air power drawn by both muscles [W], computed on first use (:mod:`pamident.seat.airpower`).

        Zero for profiles without control (``passive``, ``vented``: the muscles are held,
        DESIGN §3.4); NaN, with a note, when the air-power model rejects the histories.
        """
        if not self.profile.uses_air:
            return np.zeros(self.time.size)
        from pamident.seat.airpower import air_power

        l1, l2 = self.muscle.lengths(self.z)
        try:
            power = air_power(self.time, np.column_stack([self.p1, self.p2]),
                              np.column_stack([l1, l2]), self.muscle)
        except PamidentError as exc:
            self.notes.append(f"air power not computed: {exc}")
            return np.full(self.time.size, np.nan)
        return np.asarray(power, dtype=float)

    @property
    def duration(self) -> float:
        """Length of the record [s]."""
        return float(self.time[-1])

    @property
    def contact(self) -> np.ndarray:
        """Samples with the body on an end-stop bumper (|z| > zb)."""
        return np.abs(self.z) > self.passive.zb

    def summary(self) -> dict[str, Any]:
        """Key figures: weighted rms of platform and body, SEAT, stroke, bumper contacts, air.

        Returns
        -------
        dict
            ``platform_aw_mps2``, ``body_aw_mps2`` (ISO 2631-1 Wd-weighted rms; plain rms
            with ``weighting`` "none" if :mod:`pamident.signals.comfort` is unavailable),
            ``platform_rms_mps2``, ``body_rms_mps2`` (unweighted), ``seat``,
            ``max_abs_z_mm``, ``endstop_contacts`` (entries into |z| > zb),
            ``time_in_contact_s``, ``peak_air_power_W`` (peak of the 1 s moving average),
            ``mean_air_power_W``, ``max_pressure_bar``, plus controller, duration and rates.
        """
        try:
            from pamident.signals.comfort import weighted_rms

            weighting = "Wd"
            aw_p = weighted_rms(self.platform_acc, self.fs, "Wd")
            aw_b = weighted_rms(self.body_acc, self.fs, "Wd")
        except ImportError:
            weighting = "none (plain rms: pamident.signals.comfort unavailable)"
            aw_p = _rms(self.platform_acc)
            aw_b = _rms(self.body_acc)
        contact = self.contact
        entries = int(np.count_nonzero(contact[1:] & ~contact[:-1]) + bool(contact[0]))
        return {
            "controller": self.profile.name,
            "duration_s": self.duration,
            "fs_Hz": self.fs,
            "internal_rate_Hz": self.internal_rate,
            "weighting": weighting,
            "platform_aw_mps2": aw_p,
            "body_aw_mps2": aw_b,
            "seat": aw_b / aw_p if aw_p > 0 else float("nan"),
            "platform_rms_mps2": _rms(self.platform_acc),
            "body_rms_mps2": _rms(self.body_acc),
            "max_abs_z_mm": float(np.max(np.abs(self.z))) * 1e3,
            "endstop_contacts": entries,
            "time_in_contact_s": float(np.count_nonzero(contact)) / self.fs,
            "peak_air_power_W": self._peak_air_power(),
            "mean_air_power_W": float(np.mean(self.air_power)),
            "max_pressure_bar": float(max(self.p1.max(), self.p2.max())) / BAR,
        }

    def _peak_air_power(self) -> float:
        if (self.duration < AIR_POWER_WINDOW * (1 - 1e-9)
                or not np.all(np.isfinite(self.air_power))):
            return float("nan")
        try:
            from pamident.seat.airpower import peak_moving_average
        except ImportError:
            return float("nan")
        return float(peak_moving_average(self.time, self.air_power, window=AIR_POWER_WINDOW))

    def parameters(self) -> dict[str, Any]:
        """Everything that produced the result, JSON-ready (SI; muscle in fit-JSON units)."""
        return {
            "muscle": self.muscle.to_dict(),
            "passive": self.passive.as_dict(),
            "gains": self.gains.to_dict(),
            "valve": self.valve.to_dict(),
            "controller": self.profile.to_dict(),
            "internal_rate_Hz": self.internal_rate,
            "requested_internal_rate_Hz": self.requested_internal_rate,
            "fs_Hz": self.fs,
            "seed": self.seed,
            "engine": self.engine,
            "platform": self.source,
            "gain_table": self.gain_table,
        }

    def to_dict(self) -> dict[str, Any]:
        """Summary, parameters and notes (no time series), for ``--json``."""
        return {"summary": self.summary(), "parameters": self.parameters(), "notes": list(self.notes)}

    def __str__(self) -> str:
        s = self.summary()
        unit = "aw" if s["weighting"] == "Wd" else "rms"
        lines = [
            f"simulation: {self.profile}",
            f"  platform: {_describe_source(self.source)}, {s['duration_s']:.1f} s at {self.fs:g} Hz "
            f"(internal {self.internal_rate:g} Hz, {self.engine})",
            f"  platform {unit} {s['platform_aw_mps2']:.3f} m/s², body {unit} "
            f"{s['body_aw_mps2']:.3f} m/s², SEAT {s['seat']:.3f}",
            f"  max |z| {s['max_abs_z_mm']:.1f} mm, end-stop contacts {s['endstop_contacts']} "
            f"({s['time_in_contact_s']:.2f} s)",
            f"  peak air power (1 s mean) {_fmt(s['peak_air_power_W'], 'W')}, "
            f"max pressure {s['max_pressure_bar']:.2f} bar",
        ]
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_frame(self, measured: bool = False):
        """The §5.1 time series as a DataFrame (engineering units in the column names).

        Parameters
        ----------
        measured : bool
            Also add the controller's readings ``z_measured_mm`` and ``vel_measured_mps``.
        """
        import pandas as pd

        cols = {
            "time_s": self.time,
            "platform_acc_mps2": self.platform_acc,
            "platform_vel_mps": self.platform_vel,
            "body_acc_mps2": self.body_acc,
            "body_vel_mps": self.body_vel,
            "displacement_mm": self.z * 1e3,
            "p1_bar": self.p1 / BAR,
            "p2_bar": self.p2 / BAR,
            "u1_V": self.u1,
            "u2_V": self.u2,
            "force_demand_N": self.force_demand,
            "force_achieved_N": self.force_achieved,
            "air_power_W": self.air_power,
        }
        if measured:
            cols["z_measured_mm"] = self.z_measured * 1e3
            cols["vel_measured_mps"] = self.vel_measured
        frame = pd.DataFrame(cols)
        frame.attrs["fs"] = self.fs
        return frame

    def header(self) -> dict[str, str]:
        """Metadata lines of the CSV header: source and all parameters (compact JSON)."""
        from pamident import __version__

        meta = {"source": f"pamident {__version__} simulate (synthetic)",
                "platform": json.dumps(_plain(self.source), separators=(",", ":"))}
        for key, value in self.parameters().items():
            if key != "platform":
                meta[key] = json.dumps(_plain(value), separators=(",", ":"))
        return meta

    def to_csv(self, path) -> Path:
        """Write the time series with a metadata header (atomically).

        Parameters
        ----------
        path : path-like
            Destination CSV.
        """
        from pamident.io.timeseries import write_timeseries

        return write_timeseries(path, self.to_frame(), self.header())

    def plot(self, ax=None, *, t_range=None, **style):
        """Figure: accelerations, displacement, pressures and voltages against time
        (:func:`pamident.plotting.timeplot.simulation_plot`).

        Parameters
        ----------
        ax : sequence of 4 matplotlib.axes.Axes, optional
            Axes for the four panels (a new figure otherwise).
        t_range : tuple of float, optional
            (start, end) [s] to show (default: all).
        **style
            Passed to the plot function (``lw`` ...).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.timeplot import simulation_plot

        return simulation_plot(self, ax=ax, t_range=t_range, **style)


def _rms(x) -> float:
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x)))


def _fmt(value: float, unit: str) -> str:
    return f"{value:.1f} {unit}" if math.isfinite(value) else "n/a"


def _describe_source(source: dict) -> str:
    name = source.get("name") or source.get("kind", "platform")
    extra = [f"{k} {source[k]}" for k in ("seed", "scale") if k in source]
    return f"{name}" + (f" ({', '.join(extra)})" if extra else "")


def _plain(obj):
    """JSON-ready copy (tuples → lists, numpy scalars → floats)."""
    from pamident.io.outputs import to_json_text

    return json.loads(to_json_text(obj))

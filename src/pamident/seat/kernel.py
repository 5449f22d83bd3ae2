"""The compiled kernel of the seat simulation: one fixed step after another.

:func:`pamident.seat.plant.simulate` prepares everything (platform motion, tabulated
muscle gains, controller schedule, sensor noise) and hands it to ``_kernel``, which
integrates the closed loop (``docs/model/simulation.md``). The kernel's parameters are
one :data:`KernelParams` named tuple whose layout is generated from the parameter specs
of the seat's families — the passive parts and the control gains field by field, in
their declaration order — followed by the quantities the kernel derives from the valves,
the controller profile and the muscle (:data:`DERIVED_FIELDS`); :func:`kernel_params`
fills it from a :class:`pamident.seat.seat.Seat`. No index is kept by hand.

One kernel source serves both engines: ``numba`` compiles it with
``numba.njit(cache=True)`` (the passive law is the same
:func:`pamident.seat.passive.passive_force_scalar`, compiled inside), ``numpy`` runs the
very same code in the interpreter on plain lists.
"""

from __future__ import annotations

import math
import types
from collections import namedtuple

from pamident.seat.control_law import ControlGains
from pamident.seat.passive import PassiveParams, passive_force_scalar

__all__ = ["KernelParams", "DERIVED_FIELDS", "kernel_params", "numba_available",
           "run_kernel", "OUTPUTS", "MODE_CODES"]

#: Quantities the kernel needs beyond the passive and gain specs, derived by
#: :func:`kernel_params` from the valve, the controller, the muscle and the step.
DERIVED_FIELDS = (
    "dt", "alag", "pvmax", "km", "umax", "p0", "pmaxabs", "mode",
    "zlo", "zspan", "vlo", "vspan", "s0", "sspan", "s1", "div", "alsb", "amax",
    "dlsb", "dmax", "amp", "p1i", "p2i", "u1i", "u2i", "tlo", "tinvh",
)

#: The kernel's parameter record: every passive and gain parameter by its spec name,
#: then :data:`DERIVED_FIELDS`.
KernelParams = namedtuple("KernelParams",
                          (*PassiveParams.names(), *ControlGains.names(), *DERIVED_FIELDS))

#: Controller modes as the kernel codes them.
MODE_CODES = {"sampled": 0, "continuous": 1, "hold": 2}
_MODE_CODES = MODE_CODES

#: Output columns of the kernel, in order.
OUTPUTS = ("z", "zd", "acc", "p1", "p2", "u1", "u2", "fd", "fa", "zm", "vm")


# Output columns of the kernel (flat array, row-major); module constants numba folds.
(_O_Z, _O_ZD, _O_ACC, _O_P1, _O_P2, _O_U1, _O_U2, _O_FD, _O_FA, _O_ZM, _O_VM) = range(11)
_NOUT = len(OUTPUTS)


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
            pend_u1, pend_u2, pend_f, out, e1, e2):
    """Fixed-step closed-loop simulation; see the module docstring. Returns #beyond-grid.

    e1, e2 tabulate the muscles' elastic terms on the grid of g1, g2 (empty: e = 0): a
    muscle pulls max(p·g − e, 0) and the controller's inverse asks p = p0 + (F + e)/g.
    """
    inv_m1 = 1.0 / ph.m1
    kc = ph.kc
    zb = ph.zb
    kb = ph.kb
    kb3 = ph.kb3
    cb = ph.cb
    fd0 = ph.fd0
    v0 = ph.v0
    cv = ph.c
    dt = ph.dt
    alag = ph.alag
    pvmax = ph.pvmax
    km = ph.km
    umax = ph.umax
    p0 = ph.p0
    pmaxabs = ph.pmaxabs
    ka1 = ph.ka1
    ka2 = ph.ka2
    mode = int(ph.mode)
    zlo = ph.zlo
    zspan = ph.zspan
    vlo = ph.vlo
    vspan = ph.vspan
    s0 = ph.s0
    sspan = ph.sspan
    s1 = ph.s1
    div = ph.div
    alsb = ph.alsb
    amax = ph.amax
    dlsb = ph.dlsb
    dmax = ph.dmax
    amp = ph.amp
    tlo = ph.tlo
    tinvh = ph.tinvh

    n_in = len(acc)
    n_samp = len(samp)
    n_steps = (n_in - 1) * r
    inv_r = 1.0 / r
    half = 0.5 * dt

    z = 0.0
    zd = 0.0
    p1 = ph.p1i
    p2 = ph.p2i
    u1 = ph.u1i
    u2 = ph.u2i
    fdem = 0.0
    t1 = min(max(km * u1, 0.0), pvmax)
    t2 = min(max(km * u2, 0.0), pvmax)
    zm = 0.0
    vm = vel[0]
    outside = 0
    elastic = len(e1) > 0
    ea = 0.0
    eb = 0.0

    ga, gb, flag = _GAINS(z, g1, g2, tlo, tinvh)
    if elastic:
        ea, eb, flag = _GAINS(z, e1, e2, tlo, tinvh)
    acc_rel = (_PF(z, zd, kc, zb, kb, kb3, cb, fd0, v0, cv)
               + max(p1 * ga - ea, 0.0) - max(p2 * gb - eb, 0.0)) * inv_m1 - acc[0]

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
                cea = 0.0
                ceb = 0.0
                if elastic:
                    cea, ceb, flag = _GAINS(zm, e1, e2, tlo, tinvh)
                q1 = p0
                q2 = p0
                if fa1 > 0.0 and fa1 + cea > 0.0:
                    q1 = p0 + (fa1 + cea) / ca if ca > 0.0 else pmaxabs
                if fa2 > 0.0 and fa2 + ceb > 0.0:
                    q2 = p0 + (fa2 + ceb) / cb2 if cb2 > 0.0 else pmaxabs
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
            if elastic:
                ea, eb, flag = _GAINS(z, e1, e2, tlo, tinvh)
            fm = max(p1 * ga - ea, 0.0) - max(p2 * gb - eb, 0.0)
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
        if elastic:
            ea, eb, _ = _GAINS(z, e1, e2, tlo, tinvh)
        acc_rel = (_PF(z, vpred, kc, zb, kb, kb3, cb, fd0, v0, cv)
                   + max(p1 * ga - ea, 0.0) - max(p2 * gb - eb, 0.0)) * inv_m1 - ap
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


def kernel_params(seat, dt: float, grid_lo: float, grid_inv_step: float, p_init: float,
                  u_init: float) -> KernelParams:
    """The kernel's parameter record for ``seat`` at internal step ``dt``.

    Parameters
    ----------
    seat : pamident.seat.Seat
        The seat (passive parts, gains, valve, controller, muscle geometry).
    dt : float
        Internal step [s].
    grid_lo : float
        First z of the tabulated muscle gains [m].
    grid_inv_step : float
        Inverse grid step of the tabulated gains [1/m].
    p_init : float
        Initial gauge pressure of both muscles [Pa].
    u_init : float
        Initial valve voltage [V].
    """
    profile, valve, geom = seat.controller, seat.valve, seat.muscle.geometry
    derived = dict(
        dt=dt, alag=valve.lag_factor(dt), pvmax=valve.p_max_gauge, km=valve.km,
        umax=valve.u_max, p0=geom.p0, pmaxabs=geom.p_max, mode=float(MODE_CODES[profile.mode]),
        zlo=profile.z_range[0], zspan=profile.z_range[1] - profile.z_range[0],
        vlo=profile.vel_range[0], vspan=profile.vel_range[1] - profile.vel_range[0],
        s0=profile.sensor_span[0], sspan=profile.sensor_span[1] - profile.sensor_span[0],
        s1=profile.sensor_span[1], div=profile.divider,
        alsb=profile.adc_ref / 2**profile.adc_bits if profile.adc_bits else 0.0,
        amax=float(2**profile.adc_bits - 1),
        dlsb=profile.dac_range / 2**profile.dac_bits if profile.dac_bits else 0.0,
        dmax=float(2**profile.dac_bits - 1), amp=profile.amp_gain,
        p1i=p_init, p2i=p_init, u1i=u_init, u2i=u_init, tlo=grid_lo, tinvh=grid_inv_step)
    values = {**seat.passive.values(), **seat.gains.values(), **derived}
    return KernelParams(**{k: float(values[k]) for k in KernelParams._fields})


def run_kernel(engine: str, acc, vel, r: int, g1, g2, ph: KernelParams, samp, appl, applv,
               noise_z, noise_v, e1=None, e2=None):
    """Run the kernel on one engine; returns the outputs (n_in × len(OUTPUTS)) and the
    number of internal steps spent beyond the tabulated stroke.

    Parameters
    ----------
    engine : {"numba", "numpy"}
        Compiled, or interpreted on plain lists.
    acc, vel : ndarray
        Platform acceleration [m/s²] and velocity [m/s] at the input instants.
    r : int
        Internal steps per input interval.
    g1, g2 : ndarray
        Tabulated gains of muscle 1 and 2 [N/Pa].
    ph : KernelParams
        Parameters (:func:`kernel_params`).
    samp, appl, applv : ndarray of int64
        Controller sample instants, output application instants, valve instants
        [internal steps].
    noise_z, noise_v : ndarray
        Sensor-line noise per controller sample [V].
    e1, e2 : ndarray, optional
        Tabulated elastic terms of muscle 1 and 2 on the grid of g1, g2 [N]
        (:func:`pamident.seat.plant.elastic_table`); none (or empty) for e = 0.
    """
    import numpy as np

    e1 = np.zeros(0) if e1 is None else np.ascontiguousarray(e1, dtype=float)
    e2 = np.zeros(0) if e2 is None else np.ascontiguousarray(e2, dtype=float)

    n_in = len(acc)
    if engine == "numba":
        out = np.zeros(n_in * _NOUT)
        pend = [np.zeros(len(samp)) for _ in range(3)]
        outside = _numba_kernel()(acc, vel, r, g1, g2, ph, samp, appl, applv, noise_z,
                                  noise_v, pend[0], pend[1], pend[2], out, e1, e2)
    else:
        # plain lists and Python floats: the interpreter is several times faster on them
        # than on numpy scalars
        out_list = [0.0] * (n_in * _NOUT)
        n = len(samp)
        lists = [np.asarray(a).tolist() for a in (acc, vel, g1, g2, samp, appl, applv,
                                                   noise_z, noise_v, e1, e2)]
        acc_l, vel_l, g1_l, g2_l, samp_l, appl_l, applv_l, nz_l, nv_l, e1_l, e2_l = lists
        outside = _python_kernel()(acc_l, vel_l, r, g1_l, g2_l, ph, samp_l, appl_l, applv_l,
                                   nz_l, nv_l, [0.0] * n, [0.0] * n, [0.0] * n, out_list,
                                   e1_l, e2_l)
        out = np.asarray(out_list)
    return out.reshape(n_in, _NOUT), int(outside)

"""The compiled kernel of the seat simulation: K parameter sets stepped together.

:func:`pamident.seat.plant.simulate` and :func:`pamident.seat.batch.simulate_batch`
prepare everything (platform motion, tabulated muscle gains, controller schedule, sensor
noise) and hand it to ``_kernel``, which integrates the closed loop
(``docs/model/simulation.md``) for K seats at once: one loop over the fixed steps, and
inside it one loop over the K parameter sets, so that the K dependency chains of a step
overlap in the processor instead of each waiting for its own (``docs/design.md``). A
single run is the case K = 1 — there is one source of the physics.

The K seats of one call share the platform motion, the internal step and the controller
schedule (sample instants, latency, valve dead time, jitter and sensor noise: see
:func:`pamident.seat.batch.schedule_key`); everything else — passive parts, gains, valve lag and map, sensor
and converter resolutions, the muscle — may differ. The kernel's parameters are
:data:`KernelParams` named tuples whose layout is generated from the parameter specs of
the seat's families — the passive parts and the control gains field by field, in their
declaration order — followed by the quantities the kernel derives from the valves, the
controller profile and the muscle (:data:`DERIVED_FIELDS`); :func:`kernel_params` fills
one from a :class:`pamident.seat.seat.Seat`, :func:`pack_params` lays K of them out in the
one flat array the kernel reads, field after field, each field's K values contiguous, at
offsets generated from the same layout. No index is kept by hand.

Each step gathers every seat's muscle gains from its table (data-dependent reads, one
seat after another), then does the step's arithmetic for all seats in one branch-free
loop over contiguous rows, which the compiler runs in SIMD lanes: several seats per
instruction (``docs/design.md#the-batched-kernel``). The arithmetic of each seat is the
one it has alone, so K seats give each seat's single run to the last digit.

One kernel source serves both engines: ``numba`` compiles it with
``numba.njit(cache=True, nogil=True)`` (the passive law is the same
:func:`pamident.seat.passive.passive_force_inv`, inlined), ``numpy`` runs the very same
code in the interpreter on plain lists.
"""

from __future__ import annotations

import math
import types
from collections import namedtuple
from typing import Any

from pamident.seat.control_law import ControlGains
from pamident.seat.passive import PassiveParams, passive_force_inv, register_numba

__all__ = ["KernelParams", "DERIVED_FIELDS", "kernel_params", "pack_params", "pad_tables",
           "numba_available", "run_kernel", "run_kernel_batch", "pending_slots", "OUTPUTS",
           "MODE_CODES"]

#: Quantities the kernel needs beyond the passive and gain specs, derived by
#: :func:`kernel_params` from the valve, the controller, the muscle and the step.
DERIVED_FIELDS = (
    "dt", "inv_m1", "alag", "pvmax", "km", "umax", "p0", "pmaxabs", "mode",
    "zlo", "zspan", "vlo", "vspan", "s0", "sspan", "s1", "div", "alsb", "amax",
    "dlsb", "dmax", "amp", "p1i", "p2i", "u1i", "u2i", "tlo", "tinvh", "inv_v0",
)

#: The kernel's parameter record: every passive and gain parameter by its spec name,
#: then :data:`DERIVED_FIELDS` (floats for one seat; arrays of K for a batch).
# (fields generated at import: a static checker sees a record without fields)
_FIELDS: tuple[str, ...] = (*PassiveParams.names(), *ControlGains.names(), *DERIVED_FIELDS)
KernelParams = namedtuple("KernelParams", _FIELDS)  # type: ignore[misc]

#: Controller modes as the kernel codes them.
MODE_CODES = {"sampled": 0, "continuous": 1, "hold": 2}
_MODE_CODES = MODE_CODES

#: Output columns of the kernel, in order.
OUTPUTS = ("z", "zd", "acc", "p1", "p2", "u1", "u2", "fd", "fa", "zm", "vm")

# Output columns of the kernel; module constants numba folds.
(_O_Z, _O_ZD, _O_ACC, _O_P1, _O_P2, _O_U1, _O_U2, _O_FD, _O_FA, _O_ZM, _O_VM) = range(11)
_NOUT = len(OUTPUTS)

# The kernel reads parameter <field> of seat k from P[_F.<field>·K + k]: one flat array,
# field after field, each field's row contiguous over the K seats, the rows generated from
# KernelParams (no index kept by hand). Contiguous rows and plain 1-D indexing (no array
# views, which would cost reference counting) let the compiled loop of the step's
# arithmetic run the seats in SIMD lanes (docs/design.md#the-batched-kernel).
_F: Any = KernelParams(*range(len(_FIELDS)))
_NP = len(_FIELDS)
# Its state, S[_S_*·K + k], a row per quantity; _S_GA … _S_EB hold the muscle gains and
# elastic terms at the current position (gathered before each step's arithmetic, read
# again by the recording), _S_CA … _S_CEB those at the controller's measured position.
(_S_Z, _S_ZD, _S_AR, _S_P1, _S_P2, _S_T1, _S_T2, _S_U1, _S_U2, _S_FD, _S_ZM, _S_VM,
 _S_GA, _S_GB, _S_EA, _S_EB, _S_CA, _S_CB, _S_CEA, _S_CEB) = range(20)
_NS = 20


def _gains_table(z, g1, g2, off, last, zlo, inv_h):
    """Interpolated gains (g(lm0 − z), g(lm0 + z)) [N/Pa] and a beyond-the-grid flag.

    The table of a seat is ``g1[off:off + last + 1]``, followed by a copy of its last
    entry (the tables of a batch are concatenated, :func:`pad_tables`). Beyond the grid
    the end values are held: the clipped position then falls on an end entry with a zero
    fraction, and the padding makes the interpolation return that entry exactly. No
    branch and no select, so that compiled, it is inlined into the loops over the seats.
    """
    x = (z - zlo) * inv_h
    xc = min(max(x, 0.0), float(last))
    i = int(xc)
    f = xc - i
    a = g1[off + i]
    b = g2[off + i]
    ga = a + f * (g1[off + i + 1] - a)
    gb = b + f * (g2[off + i + 1] - b)
    return ga, gb, int((x <= 0.0) | (x >= last))


def pad_tables(goff, glast, *tables):
    """The concatenated tables of a batch with each seat's last entry repeated once after it.

    Parameters
    ----------
    goff, glast : sequence of int
        Per seat: index of its table's first entry, and its length minus one.
    *tables : ndarray
        Tables in that layout (gains, elastic terms; empty ones are passed through).

    Returns
    -------
    goff : ndarray of int64
        The seats' offsets in the padded tables.
    tables : list of ndarray
        The padded tables (the kernel's gain lookup reads one entry past a table's end).
    """
    import numpy as np

    segments = sorted({(int(o), int(n)) for o, n in zip(goff, glast)})
    where, start = {}, 0
    for o, n in segments:
        where[o, n] = start
        start += n + 2
    out = []
    for t in tables:
        t = np.asarray(t, dtype=float)
        if t.size == 0:
            out.append(t)
            continue
        padded = np.empty(start)
        for (o, n), at in where.items():
            padded[at:at + n + 1] = t[o:o + n + 1]
            padded[at + n + 1] = t[o + n]
        out.append(padded)
    return np.array([where[int(o), int(n)] for o, n in zip(goff, glast)], np.int64), out


def _seat_step(z, zd, acc_rel, p1, p2, t1, t2, alag, inv_m1, passive, ga, gb, ea, eb,
               elastic, dt, half, ap):
    """One step t_n → t_n+1 of one seat: its new (z, ż, acceleration, p1, p2).

    The valve lag, the position, the predicted velocity and the new acceleration, from the
    seat's state, its valve targets ``t1``, ``t2`` [Pa], its gains ``ga``, ``gb`` (and
    elastic terms ``ea``, ``eb``, blended in by ``elastic`` = 1 or 0, exactly) at the new
    position, and ``passive`` (the arguments of
    :func:`pamident.seat.passive.passive_force_inv` after z and ż). Scalars in, scalars out,
    branch-free: inlined into a loop over contiguous rows, the seats run in SIMD lanes.
    """
    p1 = t1 + (p1 - t1) * alag
    p2 = t2 + (p2 - t2) * alag
    vh = zd + half * acc_rel
    z = z + dt * vh
    vpred = vh + half * acc_rel
    fa1 = p1 * ga
    fa2 = p2 * gb
    fa1 = elastic * max(fa1 - ea, 0.0) + (1.0 - elastic) * fa1
    fa2 = elastic * max(fa2 - eb, 0.0) + (1.0 - elastic) * fa2
    kc, zb, kb, kb3, cb, fd0, inv_v0, c = passive
    acc_rel = (_PF(z, vpred, kc, zb, kb, kb3, cb, fd0, inv_v0, c) + fa1 - fa2) * inv_m1 - ap
    return z, vh + half * acc_rel, acc_rel, p1, p2


#: Fewer seats than this step in one loop, their gains straight into the step; more fill
#: SIMD lanes (gather loop, then the arithmetic).
_FEW_SEATS = 16


def _nonzero(x):
    """``x``, or 1 where it is 0: a divisor for a branch computed but not selected."""
    return x + (x == 0.0)


# The kernel calls these through module globals: the numba engine registers them to be
# inlined where they are called, the Python engine binds the plain functions.
_PF = passive_force_inv
_GAINS = _gains_table
_STEP = _seat_step


def _kernel(acc, vel, r, g1, g2, goff, glast, P, samp, appl, applv, noise_z, noise_v,
            pend_u1, pend_u2, pend_f, slots, S, out, outside, e1, e2, eon):
    """Fixed-step closed-loop simulation of K seats; see the module docstring.

    ``e1``, ``e2`` tabulate the muscles' elastic terms in the layout of ``g1``, ``g2``
    for the seats with ``eon[k]`` = 1 (the others have e = 0 and skip them): a muscle
    pulls max(p·g − e, 0) and the controller's inverse asks p = p0 + (F + e)/g.

    ``P`` holds the parameters and ``S`` the state, flat, a row of K per quantity
    (``_F``, ``_S_*``), ``pend_*`` (flat, ``slots`` × K) ring buffers of the controller
    outputs on their way to the valves (``slots`` a power of two), ``out`` (flat,
    K × 11 × n_in) the outputs and ``outside`` (K) the steps spent beyond the gain grid.
    """
    K = len(goff)  # seats
    n_in = len(acc)
    n_samp = len(samp)
    n_steps = (n_in - 1) * r
    inv_r = 1.0 / r
    dt = P[_F.dt * K]
    half = 0.5 * dt
    mode = int(P[_F.mode * K])
    mask = slots - 1

    for k in range(K):
        S[_S_Z * K + k] = 0.0
        S[_S_ZD * K + k] = 0.0
        S[_S_P1 * K + k] = P[_F.p1i * K + k]
        S[_S_P2 * K + k] = P[_F.p2i * K + k]
        S[_S_U1 * K + k] = P[_F.u1i * K + k]
        S[_S_U2 * K + k] = P[_F.u2i * K + k]
        S[_S_FD * K + k] = 0.0
        S[_S_T1 * K + k] = min(max(P[_F.km * K + k] * S[_S_U1 * K + k], 0.0), P[_F.pvmax * K + k])
        S[_S_T2 * K + k] = min(max(P[_F.km * K + k] * S[_S_U2 * K + k], 0.0), P[_F.pvmax * K + k])
        S[_S_ZM * K + k] = 0.0
        S[_S_VM * K + k] = vel[0]
        outside[k] = 0
        tlo, tinvh = P[_F.tlo * K + k], P[_F.tinvh * K + k]
        ga, gb, flag = _GAINS(0.0, g1, g2, goff[k], glast[k], tlo, tinvh)
        S[_S_GA * K + k] = ga
        S[_S_GB * K + k] = gb
        f0 = _PF(0.0, 0.0, P[_F.kc * K + k], P[_F.zb * K + k], P[_F.kb * K + k],
                 P[_F.kb3 * K + k], P[_F.cb * K + k], P[_F.fd0 * K + k],
                 P[_F.inv_v0 * K + k], P[_F.c * K + k])
        p1 = S[_S_P1 * K + k]
        p2 = S[_S_P2 * K + k]
        if eon[k]:
            ea, eb, flag = _GAINS(0.0, e1, e2, goff[k], glast[k], tlo, tinvh)
            S[_S_EA * K + k] = ea
            S[_S_EB * K + k] = eb
            S[_S_AR * K + k] = (f0 + max(p1 * ga - ea, 0.0) - max(p2 * gb - eb, 0.0)) \
                * P[_F.inv_m1 * K + k] - acc[0]
        else:
            S[_S_AR * K + k] = (f0 + p1 * ga - p2 * gb) * P[_F.inv_m1 * K + k] - acc[0]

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
                slot = ks & mask
                nz = noise_z[ks]
                nv = noise_v[ks]
                # measurement and force demand (Eq. 2–3), branch-free: SIMD lanes ...
                for k in range(K):
                    z = S[_S_Z * K + k]
                    vbody = S[_S_ZD * K + k] + vp
                    # (every branch is computed, then one selected; a divisor that is zero
                    # where its branch is not taken is replaced by 1, which the
                    # interpreter needs and the selected value does not see)
                    s0 = P[_F.s0 * K + k]
                    zlo = P[_F.zlo * K + k]
                    vlo = P[_F.vlo * K + k]
                    zspan = _nonzero(P[_F.zspan * K + k])
                    vspan = _nonzero(P[_F.vspan * K + k])
                    sspan = _nonzero(P[_F.sspan * K + k])
                    sz = s0 + (z - zlo) * sspan / zspan + nz
                    sv = s0 + (vbody - vlo) * sspan / vspan + nv
                    sz = min(max(sz, s0), P[_F.s1 * K + k])
                    sv = min(max(sv, s0), P[_F.s1 * K + k])
                    alsb = P[_F.alsb * K + k]
                    lsb = _nonzero(alsb)
                    div = _nonzero(P[_F.div * K + k])
                    amax = P[_F.amax * K + k]
                    cz = min(max(math.floor(sz * div / lsb), 0.0), amax)
                    cvv = min(max(math.floor(sv * div / lsb), 0.0), amax)
                    sz = cz * alsb / div if alsb > 0.0 else sz
                    sv = cvv * alsb / div if alsb > 0.0 else sv
                    zm = zlo + (sz - s0) * zspan / sspan if mode == 0 else z
                    vm = vlo + (sv - s0) * vspan / sspan if mode == 0 else vbody
                    S[_S_ZM * K + k] = zm
                    S[_S_VM * K + k] = vm
                    pend_f[slot * K + k] = -P[_F.ka1 * K + k] * vm - P[_F.ka2 * K + k] * zm
                # ... the muscles' gains at the measured position, from the tables ...
                for k in range(K):
                    zm = S[_S_ZM * K + k]
                    tlo, tinvh = P[_F.tlo * K + k], P[_F.tinvh * K + k]
                    ca, cb2, flag = _GAINS(zm, g1, g2, goff[k], glast[k], tlo, tinvh)
                    S[_S_CA * K + k] = ca
                    S[_S_CB * K + k] = cb2
                    if eon[k]:
                        cea, ceb, flag = _GAINS(zm, e1, e2, goff[k], glast[k], tlo, tinvh)
                        S[_S_CEA * K + k] = cea
                        S[_S_CEB * K + k] = ceb
                # ... and the inverse model (Eq. 5), the valve map (Eq. 6), the DAC: lanes
                for k in range(K):
                    fstar = pend_f[slot * K + k]
                    fa1 = max(fstar, 0.0)
                    fa2 = max(-fstar, 0.0)
                    ca = S[_S_CA * K + k]
                    cb2 = S[_S_CB * K + k]
                    p0 = P[_F.p0 * K + k]
                    pmaxabs = P[_F.pmaxabs * K + k]
                    km = P[_F.km * K + k]
                    umax = P[_F.umax * K + k]
                    fe1 = fa1 + S[_S_CEA * K + k] if fa1 > 0.0 else 0.0
                    fe2 = fa2 + S[_S_CEB * K + k] if fa2 > 0.0 else 0.0
                    fa1 = fe1 if eon[k] else fa1
                    fa2 = fe2 if eon[k] else fa2
                    q1 = (p0 + fa1 / ca if ca > 0.0 else pmaxabs) if fa1 > 0.0 else p0
                    q2 = (p0 + fa2 / cb2 if cb2 > 0.0 else pmaxabs) if fa2 > 0.0 else p0
                    q1 = min(max(q1, p0), pmaxabs)
                    q2 = min(max(q2, p0), pmaxabs)
                    w1 = min(max(q1 / km, 0.0), umax)
                    w2 = min(max(q2 / km, 0.0), umax)
                    dlsb = P[_F.dlsb * K + k]
                    quantised = mode == 0 and dlsb > 0.0
                    dlsb = _nonzero(dlsb)
                    amp = _nonzero(P[_F.amp * K + k])
                    dmax = P[_F.dmax * K + k]
                    d1 = min(max(math.floor(w1 / amp / dlsb + 0.5), 0.0), dmax) * dlsb * amp
                    d2 = min(max(math.floor(w2 / amp / dlsb + 0.5), 0.0), dmax) * dlsb * amp
                    pend_u1[slot * K + k] = d1 if quantised else w1
                    pend_u2[slot * K + k] = d2 if quantised else w2
                ks += 1
                next_s = samp[ks] if ks < n_samp else never
            # -- outputs computed earlier reach the valve inputs, then the valves ------
            while n == next_a:
                slot = ka & mask
                for k in range(K):
                    S[_S_U1 * K + k] = pend_u1[slot * K + k]
                    S[_S_U2 * K + k] = pend_u2[slot * K + k]
                    S[_S_FD * K + k] = pend_f[slot * K + k]
                ka += 1
                next_a = appl[ka] if ka < n_samp else never
            while n == next_v:
                slot = kv & mask
                for k in range(K):
                    km = P[_F.km * K + k]
                    pvmax = P[_F.pvmax * K + k]
                    S[_S_T1 * K + k] = min(max(km * pend_u1[slot * K + k], 0.0), pvmax)
                    S[_S_T2 * K + k] = min(max(km * pend_u2[slot * K + k], 0.0), pvmax)
                kv += 1
                next_v = applv[kv] if kv < n_samp else never
            next_ev = min(next_s, min(next_a, next_v))
        # -- record at the input instants -------------------------------------------------
        if j == 0:
            for k in range(K):
                z = S[_S_Z * K + k]
                zd = S[_S_ZD * K + k]
                p1 = S[_S_P1 * K + k]
                p2 = S[_S_P2 * K + k]
                # the gains at z, gathered by the step that reached it (or at the start)
                ga = S[_S_GA * K + k]
                gb = S[_S_GB * K + k]
                fm = p1 * ga - p2 * gb
                if eon[k]:
                    fm = (max(p1 * ga - S[_S_EA * K + k], 0.0)
                          - max(p2 * gb - S[_S_EB * K + k], 0.0))
                o = k * _NOUT * n_in + i   # seat k's column c at o + c·n_in
                out[o + _O_Z * n_in] = z
                out[o + _O_ZD * n_in] = zd
                fp = _PF(z, zd, P[_F.kc * K + k], P[_F.zb * K + k], P[_F.kb * K + k],
                         P[_F.kb3 * K + k], P[_F.cb * K + k], P[_F.fd0 * K + k],
                         P[_F.inv_v0 * K + k], P[_F.c * K + k])
                out[o + _O_ACC * n_in] = (fp + fm) * P[_F.inv_m1 * K + k]
                out[o + _O_P1 * n_in] = p1
                out[o + _O_P2 * n_in] = p2
                out[o + _O_U1 * n_in] = S[_S_U1 * K + k]
                out[o + _O_U2 * n_in] = S[_S_U2 * K + k]
                out[o + _O_FD * n_in] = S[_S_FD * K + k]
                out[o + _O_FA * n_in] = fm
                out[o + _O_ZM * n_in] = S[_S_ZM * K + k]
                out[o + _O_VM * n_in] = S[_S_VM * K + k]
        if n == n_steps:
            break
        # -- one step t_n → t_n+1 ---------------------------------------------------------
        j += 1
        if j == r:
            j = 0
            i += 1
            ap = acc[i]
        else:
            ap = acc[i] + (acc[i + 1] - acc[i]) * (j * inv_r)
        if K < _FEW_SEATS:
            # few seats: one loop, each seat's gains straight into its step (no lanes to
            # fill, and the gains need not wait in memory)
            for k in range(K):
                z = S[_S_Z * K + k] + dt * (S[_S_ZD * K + k] + half * S[_S_AR * K + k])
                tlo, tinvh = P[_F.tlo * K + k], P[_F.tinvh * K + k]
                ga, gb, flag = _GAINS(z, g1, g2, goff[k], glast[k], tlo, tinvh)
                outside[k] += flag
                ea, eb = 0.0, 0.0
                if eon[k]:
                    ea, eb, flag = _GAINS(z, e1, e2, goff[k], glast[k], tlo, tinvh)
                S[_S_GA * K + k] = ga   # for the recording
                S[_S_GB * K + k] = gb
                S[_S_EA * K + k] = ea
                S[_S_EB * K + k] = eb
                (S[_S_Z * K + k], S[_S_ZD * K + k], S[_S_AR * K + k], S[_S_P1 * K + k],
                 S[_S_P2 * K + k]) = _STEP(
                    S[_S_Z * K + k], S[_S_ZD * K + k], S[_S_AR * K + k], S[_S_P1 * K + k],
                    S[_S_P2 * K + k], S[_S_T1 * K + k], S[_S_T2 * K + k],
                    P[_F.alag * K + k], P[_F.inv_m1 * K + k],
                    (P[_F.kc * K + k], P[_F.zb * K + k], P[_F.kb * K + k], P[_F.kb3 * K + k],
                     P[_F.cb * K + k], P[_F.fd0 * K + k], P[_F.inv_v0 * K + k],
                     P[_F.c * K + k]),
                    ga, gb, ea, eb, float(eon[k]), dt, half, ap)
            continue
        # many seats: gather each seat's gains (and elastic terms) at its new position from
        # its table (data-dependent reads, one seat after another) ...
        for k in range(K):
            z = S[_S_Z * K + k] + dt * (S[_S_ZD * K + k] + half * S[_S_AR * K + k])
            tlo, tinvh = P[_F.tlo * K + k], P[_F.tinvh * K + k]
            ga, gb, flag = _GAINS(z, g1, g2, goff[k], glast[k], tlo, tinvh)
            outside[k] += flag
            S[_S_GA * K + k] = ga
            S[_S_GB * K + k] = gb
            if eon[k]:
                ea, eb, flag = _GAINS(z, e1, e2, goff[k], glast[k], tlo, tinvh)
                S[_S_EA * K + k] = ea
                S[_S_EB * K + k] = eb
        # ... then the step's arithmetic, branch-free over contiguous rows: SIMD lanes
        for k in range(K):
            (S[_S_Z * K + k], S[_S_ZD * K + k], S[_S_AR * K + k], S[_S_P1 * K + k],
             S[_S_P2 * K + k]) = _STEP(
                S[_S_Z * K + k], S[_S_ZD * K + k], S[_S_AR * K + k], S[_S_P1 * K + k],
                S[_S_P2 * K + k], S[_S_T1 * K + k], S[_S_T2 * K + k],
                P[_F.alag * K + k], P[_F.inv_m1 * K + k],
                (P[_F.kc * K + k], P[_F.zb * K + k], P[_F.kb * K + k], P[_F.kb3 * K + k],
                 P[_F.cb * K + k], P[_F.fd0 * K + k], P[_F.inv_v0 * K + k], P[_F.c * K + k]),
                S[_S_GA * K + k], S[_S_GB * K + k], S[_S_EA * K + k], S[_S_EB * K + k],
                float(eon[k]), dt, half, ap)
    return 0


_NUMBA_KERNEL = None


def numba_available() -> bool:
    """Whether the compiled engine can be used (numba importable)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _numba_kernel():
    global _NUMBA_KERNEL, _PF, _GAINS, _STEP
    if _NUMBA_KERNEL is None:
        import numba

        register_numba()
        # no fast-math, not even fused multiply-adds (≈ 8 % faster): the firmware
        # co-simulation's interpreted loop reproduces this kernel bit for bit
        opts: dict[str, Any] = dict(cache=True, nogil=True, error_model="numpy")
        # the scalar helpers inlined where they are called (the passive law registered by
        # register_numba), the step's arithmetic compiled on its own: within the whole
        # kernel the vectoriser gives up on its loop over the seats
        # the scalar helpers inlined where they are called (the passive law registered by
        # register_numba): no call inside the loops over the seats
        from numba.extending import register_jitable

        register_jitable(inline="always")(_gains_table)
        register_jitable(inline="always")(_nonzero)
        register_jitable(inline="always")(_seat_step)
        _PF, _GAINS, _STEP = passive_force_inv, _gains_table, _seat_step
        kernel = numba.njit(**opts)(_kernel)
        _drop_stale_cache(kernel)
        _NUMBA_KERNEL = kernel
    return _NUMBA_KERNEL


def _drop_stale_cache(kernel, *helpers) -> None:
    """Forget the cached compiled kernel when the passive law it inlines has changed.

    numba invalidates a cached function when its own source file changes, not when a
    function it compiled in from another module (the passive law, its tanh) does; a
    stamp of those sources beside the cache catches that.
    """
    import hashlib
    from pathlib import Path

    from pamident.seat import passive

    try:
        caches = [d._cache for d in (kernel, *helpers)]
        stamp = Path(caches[0]._cache_path) / "pamident_kernel.stamp"
    except AttributeError:  # a numba without this cache layout: nothing to guard
        return
    digest = hashlib.sha256(Path(passive.__file__).read_bytes()
                            + Path(__file__).read_bytes()).hexdigest()
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for cache in caches:
            cache.flush()
        stamp.write_text(digest)
    except OSError:  # a read-only cache folder: numba will not write there either
        pass


def _python_kernel():
    python = dict(_PF=passive_force_inv, _GAINS=_gains_table)
    step = types.FunctionType(_seat_step.__code__, dict(globals(), **python))
    scope = dict(globals(), **python, _STEP=step)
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
        dt=dt, inv_m1=1.0 / seat.passive.m1, alag=valve.lag_factor(dt),
        pvmax=valve.p_max_gauge, km=valve.km,
        umax=valve.u_max, p0=geom.p0, pmaxabs=geom.p_max, mode=float(MODE_CODES[profile.mode]),
        zlo=profile.z_range[0], zspan=profile.z_range[1] - profile.z_range[0],
        vlo=profile.vel_range[0], vspan=profile.vel_range[1] - profile.vel_range[0],
        s0=profile.sensor_span[0], sspan=profile.sensor_span[1] - profile.sensor_span[0],
        s1=profile.sensor_span[1], div=profile.divider,
        alsb=profile.adc_ref / 2**profile.adc_bits if profile.adc_bits else 0.0,
        amax=float(2**profile.adc_bits - 1),
        dlsb=profile.dac_range / 2**profile.dac_bits if profile.dac_bits else 0.0,
        dmax=float(2**profile.dac_bits - 1), amp=profile.amp_gain,
        p1i=p_init, p2i=p_init, u1i=u_init, u2i=u_init, tlo=grid_lo, tinvh=grid_inv_step,
        inv_v0=1.0 / seat.passive.v0)
    values = {**seat.passive.values(), **seat.gains.values(), **derived}
    return KernelParams(**{k: float(values[k]) for k in _FIELDS})


def pack_params(records):
    """K parameter records as the flat array the kernel reads, field after field.

    Parameters
    ----------
    records : sequence of KernelParams
        One record per seat (:func:`kernel_params`), all of one internal step and mode.

    Returns
    -------
    ndarray, shape (len(KernelParams._fields) · K,)
        Field f of seat k at ``f·K + k``: a row per field, contiguous over the seats.
    """
    import numpy as np

    table = np.array([tuple(r) for r in records], dtype=float).reshape(-1, _NP)
    if not len(table):
        raise ValueError("pack_params needs at least one parameter record")
    for name in ("dt", "mode"):
        if np.any(table[:, getattr(_F, name)] != table[0, getattr(_F, name)]):
            raise ValueError("the seats of one kernel call must share the internal step "
                             "and the controller mode")
    return np.ascontiguousarray(table.T).ravel()


def pending_slots(samp, applv) -> int:
    """Size of the ring buffer of controller outputs on their way to the valves.

    An output computed at sample i is read last when it reaches the valves (``applv[i]``);
    its slot may be reused only by a sample taken after that. The size is the largest
    number of samples taken up to and including ``applv[i]`` since sample i, rounded up to
    a power of two (the kernel indexes with a mask).

    Parameters
    ----------
    samp, applv : ndarray of int64
        Controller sample instants and the instants their outputs reach the valves
        [internal steps].
    """
    import numpy as np

    if len(samp) == 0:
        return 1
    ahead = np.searchsorted(samp, applv, side="right") - np.arange(len(samp))
    need = int(max(int(np.max(ahead)), 1)) + 1
    return 1 << (need - 1).bit_length()


def run_kernel_batch(engine: str, acc, vel, r: int, g1, g2, goff, glast, params, samp,
                     appl, applv, noise_z, noise_v, e1=None, e2=None, eon=None):
    """Run the kernel for K seats that share one platform motion and one schedule.

    Parameters
    ----------
    engine : {"numba", "numpy"}
        Compiled, or interpreted on plain lists.
    acc, vel : ndarray
        Platform acceleration [m/s²] and velocity [m/s] at the input instants.
    r : int
        Internal steps per input interval.
    g1, g2 : ndarray
        Tabulated gains of muscle 1 and 2 of every seat, concatenated [N/Pa].
    goff, glast : ndarray of int64
        Per seat: index of its first table entry, and its table length minus one.
    params : sequence of KernelParams
        One record per seat (:func:`kernel_params`).
    samp, appl, applv : ndarray of int64
        Controller sample instants, output application instants, valve instants
        [internal steps].
    noise_z, noise_v : ndarray
        Sensor-line noise per controller sample [V].
    e1, e2 : ndarray, optional
        Tabulated elastic terms of muscle 1 and 2 in the layout of ``g1``, ``g2`` [N]
        (:func:`pamident.seat.plant.elastic_table`); default none (e = 0 for every seat).
    eon : ndarray of int64, optional
        Per seat: 1 where its model has an elastic term (read from ``e1``, ``e2``), else 0.

    Returns
    -------
    out : ndarray, shape (K, len(OUTPUTS), n_in)
        The outputs of every seat at the input instants (each series contiguous).
    outside : ndarray of int64, shape (K,)
        Internal steps each seat spent beyond its tabulated stroke.
    """
    import numpy as np

    flat = pack_params(params)
    n_sets, n_in = len(params), len(acc)
    slots = pending_slots(samp, applv)
    glast = np.ascontiguousarray(glast, dtype=np.int64)
    eon = np.zeros(n_sets, np.int64) if eon is None else np.ascontiguousarray(eon, np.int64)
    e1 = np.zeros(0) if e1 is None or not eon.any() else np.ascontiguousarray(e1, dtype=float)
    e2 = np.zeros(0) if e2 is None or not eon.any() else np.ascontiguousarray(e2, dtype=float)
    goff, (g1, g2, e1, e2) = pad_tables(goff, glast, g1, g2, e1, e2)
    if engine == "numba":
        out = np.zeros(n_sets * n_in * _NOUT)
        outside = np.zeros(n_sets, np.int64)
        pend = np.zeros((3, n_sets * slots))
        state = np.zeros(_NS * n_sets)
        _numba_kernel()(acc, vel, r, g1, g2, goff, glast, flat, samp, appl, applv, noise_z,
                        noise_v, pend[0], pend[1], pend[2], slots, state, out, outside,
                        e1, e2, eon)
        return out.reshape(n_sets, _NOUT, n_in), outside
    # plain lists and Python floats: the interpreter is several times faster on them
    # than on numpy scalars
    lists = [np.asarray(a).tolist() for a in (acc, vel, g1, g2, goff, glast, samp, appl,
                                               applv, noise_z, noise_v, e1, e2, eon)]
    (acc_l, vel_l, g1_l, g2_l, goff_l, glast_l, samp_l, appl_l, applv_l, nz_l, nv_l,
     e1_l, e2_l, eon_l) = lists
    flat_l = flat.tolist()
    out_l = [0.0] * (n_sets * n_in * _NOUT)
    pend_l = [[0.0] * (n_sets * slots) for _ in range(3)]
    state_l = [0.0] * (_NS * n_sets)
    outside_l = [0] * n_sets
    _python_kernel()(acc_l, vel_l, r, g1_l, g2_l, goff_l, glast_l, flat_l, samp_l, appl_l,
                     applv_l, nz_l, nv_l, pend_l[0], pend_l[1], pend_l[2], slots, state_l, out_l,
                     outside_l, e1_l, e2_l, eon_l)
    return (np.asarray(out_l, dtype=float).reshape(n_sets, _NOUT, n_in),
            np.asarray(outside_l, dtype=np.int64))


def run_kernel(engine: str, acc, vel, r: int, g1, g2, ph: KernelParams, samp, appl, applv,
               noise_z, noise_v, e1=None, e2=None):
    """Run the kernel for one seat; returns the outputs (n_in × len(OUTPUTS)) and the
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
    elastic = e1 is not None and len(e1) > 0
    out, outside = run_kernel_batch(engine, acc, vel, r, g1, g2, [0], [len(g1) - 1], [ph],
                                    samp, appl, applv, noise_z, noise_v, e1, e2,
                                    [1 if elastic else 0])
    return out[0].T, int(outside[0])

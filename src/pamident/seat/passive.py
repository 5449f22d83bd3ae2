"""Passive sub-system of the seat suspension: springs, end-stop bumpers, friction.

Paper Eq. 1 gives the passive forces only by name (2Fcx1, Fbx2, Fdx2) and Fig. 2 shows
their measured characteristic; the forms below are the documented defaults of docs/model/equation-of-motion.md#passive-forces,
each identified from a slow-cycle force–displacement loop (``pamident fit-passive``).

Force on the body (positive forward), z = q1x − qsx:

    F_p(z, ż) = −kc·z + F_b(z, ż) − F_d(ż)
    F_b = −sign(z)·[kb·(|z| − zb) + kb3·(|z| − zb)³] − cb·ż   for |z| > zb, else 0
    F_d = Fd0·tanh(ż/v0) + c·ż

In the simulator's scalar law (:func:`passive_force_scalar`) the tanh of the friction
is evaluated by :func:`tanh_rational`, a bounded rational approximation (odd, monotone,
|tanh_rational| < 1, within :data:`TANH_MAX_ERROR` = 2.5e-11 of tanh everywhere): it
needs no call into the maths library and has no branch, so the simulator's step waits
less for it and batched runs can be computed side by side (``docs/design.md``). The
array functions below, used to identify the passive parts and to make the synthetic
data, keep the exact tanh; the two differ by less than 1e-9 N for Fd0 = 20 N.

The load cell of a passive test holds the body, so it measures ``−F_p`` (a spring-like
characteristic with positive slope, like the muscle data of docs/formats.md#pam-forces-csv).

:func:`passive_force_scalar` is plain scalar arithmetic on purpose: the simulator compiles
the very same function with numba, so the law lives in one place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pamident.params import ParamSet, param

__all__ = ["CALIBRATED_KB3", "PassiveParams", "passive_force_scalar", "passive_force_inv",
           "spring_force", "bumper_force",
           "friction_force", "passive_force", "load_cell_force", "tanh_rational",
           "TANH_CLIP", "TANH_MAX_ERROR"]

#: |x| beyond which :func:`tanh_rational` is held at its value at ±TANH_CLIP (1 − 2.4e-11).
TANH_CLIP = 12.5
#: Bound on |tanh_rational(x) − tanh(x)| for all x (2.4e-11 beyond the clip, 6e-12 inside):
#: times Fd0 = 20 N, under 1e-9 N.
TANH_MAX_ERROR = 2.5e-11
# x·P(x²)/Q(x²), a [13/12] near-minimax fit of tanh on [0, TANH_CLIP] for the absolute
# error (Lawson's iteratively reweighted least squares in a Chebyshev basis of x², then
# converted to powers of x²; checked on a dense grid against tanh in tests/test_batch.py).
_TP0, _TP1, _TP2, _TP3, _TP4, _TP5, _TP6 = (
    0.9999999999784018, 0.1446786536093185, 0.0049369390193040605, 5.7429863895844416e-05,
    2.3796963866413687e-07, 2.890013409066007e-10, 4.50061487158196e-14)
_TQ1, _TQ2, _TQ3, _TQ4, _TQ5, _TQ6 = (
    0.4780119868455812, 0.03094093476974151, 0.0006043970793657322, 4.229511805506428e-06,
    9.917178507902789e-09, 5.260443503446412e-12)


def _tanh_rational_core(x):
    """x·P(x²)/Q(x²) for |x| ≤ TANH_CLIP: arithmetic only (floats, arrays, compiled code).

    Estrin's scheme (powers s, s², s⁴ of s = x²) rather than Horner's: the same
    operations in fewer dependent steps, which is what a simulation step waits for.
    """
    s = x * x
    s2 = s * s
    s4 = s2 * s2
    p = (_TP0 + _TP1 * s) + s2 * (_TP2 + _TP3 * s) + s4 * ((_TP4 + _TP5 * s) + s2 * _TP6)
    q = (1.0 + _TQ1 * s) + s2 * (_TQ2 + _TQ3 * s) + s4 * ((_TQ4 + _TQ5 * s) + s2 * _TQ6)
    return x * p / q


def _tanh_rational_scalar(x):
    """:func:`tanh_rational` of one float (builtin min/max: fast interpreted and compiled)."""
    return _tanh_rational_core(min(max(x, -TANH_CLIP), TANH_CLIP))


def tanh_rational(x):
    """Bounded rational approximation of tanh(x), within :data:`TANH_MAX_ERROR` of it.

    tanh(x) ≈ x·P(x²)/Q(x²) with P and Q of degree 6 in x², x clipped to
    ±:data:`TANH_CLIP`. Exactly odd, monotone, |value| < 1, tanh_rational(0) = 0 with
    slope 1; no call into the maths library and no branch, so compiled code evaluates it
    quickly and side by side for many runs.

    Parameters
    ----------
    x : array_like
        Argument [-].

    Returns
    -------
    ndarray or float
        Approximation of tanh(x) [-].
    """
    return _tanh_rational_core(np.clip(np.asarray(x, dtype=float), -TANH_CLIP, TANH_CLIP))


def register_numba() -> None:
    """Make the scalar helpers of this module callable from numba-compiled code.

    numba calls it through the ``numba_extensions`` entry point before it compiles
    anything (so ``numba.njit(passive_force_scalar)`` works anywhere), and the simulator
    calls it before compiling its kernel; without numba it does nothing. The functions
    stay plain Python when called from Python.
    """
    try:
        from numba.extending import register_jitable
    except ImportError:
        return
    for func in (_tanh_rational_core, _tanh_rational_scalar, passive_force_inv):
        if func not in _REGISTERED:
            register_jitable(inline="always")(func)
            _REGISTERED.append(func)


_REGISTERED: list = []


#: Cubic stiffness of the default seat's end-stop buffers [N/m³], inferred from the paper's
#: text (docs/model/calibration.md; on top of the linear kb = 100 kN/m).
CALIBRATED_KB3 = 1.0e11


@dataclass(frozen=True)
class PassiveParams(ParamSet):
    """Parameters of the passive sub-system (SI).

    Parameters
    ----------
    m1 : float
        Mass of the isolated body (seat and load) [kg].
    kc : float
        Combined stiffness of the preloaded tension springs [N/m].
    zb : float
        Free stroke: bumper contact begins at |z| = zb [m].
    kb : float
        Linear bumper stiffness [N/m].
    kb3 : float
        Cubic bumper stiffness [N/m³].
    cb : float
        Bumper damping while in contact [N·s/m].
    fd0 : float
        Dry (Coulomb-like) friction level of the mechanism [N].
    v0 : float
        Velocity scale of the tanh friction smoothing [m/s].
    c : float
        Viscous friction [N·s/m].

    Defaults are the shipped synthetic seat (``docs/model/equation-of-motion.md#default-seat``): m1 = 70 kg,
    kc = 5 kN/m, zb = 18 mm, kb = 100 kN/m, kb3 = 1e11 N/m³, cb = 500 N·s/m, Fd0 = 20 N,
    v0 = 10 mm/s, c = 0. The progressive buffer term kb3 is *inferred from the paper's text*
    (its "end bumpers, limiting the maximum displacement"; docs/model/calibration.md): a
    linear 100 kN/m buffer alone lets the body sink 7–8 mm into it under EM3.

    Examples
    --------
    >>> p = PassiveParams()
    >>> p.kc, PassiveParams.spec("kc").unit
    (5000.0, 'N/m')
    >>> p.replace(kb3=1e9).kb3
    1000000000.0
    """

    family = "passive"
    what = "passive parameter"

    m1: float = param(70.0, "kg", symbol="m1", min=0.0, strict=True,
                      description="mass of the isolated body (seat and load)")
    kc: float = param(5000.0, "N/m", symbol="kc", min=0.0,
                      description="combined stiffness of the preloaded tension springs")
    zb: float = param(0.018, "m", symbol="zb", min=0.0, strict=True,
                      description="free stroke: bumper contact begins at |z| = zb")
    kb: float = param(1.0e5, "N/m", symbol="kb", min=0.0, description="linear bumper stiffness")
    # inferred from the paper's text (docs/model/calibration.md): the calibration's optimum,
    # on the upper bound of its search, a plausible rubber buffer (6.8 kN at 4 mm)
    kb3: float = param(CALIBRATED_KB3, "N/m^3", symbol="kb3", min=0.0,
                       description="cubic bumper stiffness; inferred from the paper's text "
                                   "(docs/model/calibration.md)")
    cb: float = param(500.0, "N*s/m", symbol="cb", min=0.0,
                      description="bumper damping while in contact")
    fd0: float = param(20.0, "N", symbol="Fd0", min=0.0,
                       description="dry friction level of the mechanism")
    v0: float = param(0.010, "m/s", symbol="v0", min=0.0, strict=True,
                      description="velocity scale of the tanh friction smoothing")
    c: float = param(0.0, "N*s/m", symbol="c", min=0.0, description="viscous friction")

    def force_args(self) -> tuple[float, ...]:
        """Positional arguments of :func:`passive_force_scalar` after (z, zdot)."""
        return (self.kc, self.zb, self.kb, self.kb3, self.cb, self.fd0, self.v0, self.c)


def passive_force_scalar(z, zdot, kc, zb, kb, kb3, cb, fd0, v0, c):
    """Passive force on the body [N] at displacement z [m] and velocity zdot [m/s].

    Scalar arithmetic only and no branch, so that numba can compile it for the simulator.

    Parameters
    ----------
    z : float
        Suspension displacement [m].
    zdot : float
        Suspension velocity [m/s].
    kc, zb, kb, kb3, cb, fd0, v0, c : float
        The fields of :class:`PassiveParams` in that order (``PassiveParams.force_args()``).
    """
    return passive_force_inv(z, zdot, kc, zb, kb, kb3, cb, fd0, 1.0 / v0, c)


def passive_force_inv(z, zdot, kc, zb, kb, kb3, cb, fd0, inv_v0, c):
    """:func:`passive_force_scalar` with the friction's velocity scale given as 1/v0 [s/m].

    The simulator's kernel keeps 1/v0 among a seat's parameters, so that no step waits
    for a division the parameters already decide; the force is the same to the last bit.

    Parameters
    ----------
    z : float
        Suspension displacement [m].
    zdot : float
        Suspension velocity [m/s].
    kc, zb, kb, kb3, cb, fd0 : float
        The fields of :class:`PassiveParams` of those names.
    inv_v0 : float
        1/v0, the inverse velocity scale of the friction smoothing [s/m].
    c : float
        Viscous damping [N·s/m].
    """
    # the contact force is computed whatever the state and counted only in contact (times
    # 1 or 0: exact, and no branch or select, so that compiled, the loop over many seats
    # runs in SIMD lanes; pamident.seat.kernel)
    f = -kc * z - (fd0 * _tanh_rational_scalar(zdot * inv_v0) + c * zdot)
    pen = abs(z) - zb
    return f - (pen > 0.0) * (math.copysign(kb * pen + kb3 * pen * pen * pen, z) + cb * zdot)


def spring_force(z, params: PassiveParams) -> np.ndarray:
    """Spring force on the body −kc·z [N].

    Parameters
    ----------
    z : array_like
        Suspension displacement [m].
    params : PassiveParams
        Parameters of the passive sub-system.
    """
    return -params.kc * np.asarray(z, dtype=float)


def bumper_force(z, zdot, params: PassiveParams) -> np.ndarray:
    """End-stop bumper force on the body [N] (zero inside the free stroke).

    Parameters
    ----------
    z : array_like
        Suspension displacement [m].
    zdot : array_like
        Suspension velocity [m/s].
    params : PassiveParams
        Parameters of the passive sub-system.
    """
    z = np.asarray(z, dtype=float)
    zdot = np.asarray(zdot, dtype=float)
    pen = np.maximum(np.abs(z) - params.zb, 0.0)
    contact = pen > 0
    return np.where(contact,
                    -np.sign(z) * (params.kb * pen + params.kb3 * pen**3) - params.cb * zdot,
                    0.0)


def friction_force(zdot, params: PassiveParams) -> np.ndarray:
    """Friction of the mechanism F_d(ż) [N] (it acts on the body with a minus sign).

    The exact tanh (the identification and the synthetic data use this form); the
    simulator's :func:`passive_force_scalar` takes :func:`tanh_rational`, within
    :data:`TANH_MAX_ERROR` of it (under 1e-9 N for Fd0 = 20 N).

    Parameters
    ----------
    zdot : array_like
        Suspension velocity [m/s].
    params : PassiveParams
        Parameters of the passive sub-system.
    """
    zdot = np.asarray(zdot, dtype=float)
    return params.fd0 * np.tanh(zdot / params.v0) + params.c * zdot


def passive_force(z, zdot, params: PassiveParams) -> np.ndarray:
    """Total passive force on the body F_p(z, ż) [N]; arrays broadcast.

    Parameters
    ----------
    z : array_like
        Suspension displacement [m].
    zdot : array_like
        Suspension velocity [m/s].
    params : PassiveParams
        Parameters of the passive sub-system.
    """
    return (spring_force(z, params) + bumper_force(z, zdot, params)
            - friction_force(zdot, params))


def load_cell_force(z, zdot, params: PassiveParams) -> np.ndarray:
    """Force a load cell applies to hold the body at (z, ż) in a passive test [N] (= −F_p).

    Parameters
    ----------
    z : array_like
        Suspension displacement [m].
    zdot : array_like
        Suspension velocity [m/s].
    params : PassiveParams
        Parameters of the passive sub-system.
    """
    return -passive_force(z, zdot, params)

"""Passive sub-system of the seat suspension: springs, end-stop bumpers, friction.

Paper Eq. 1 gives the passive forces only by name (2Fcx1, Fbx2, Fdx2) and Fig. 2 shows
their measured characteristic; the forms below are the documented defaults of docs/model/equation-of-motion.md#passive-forces,
each identified from a slow-cycle force–displacement loop (``pamident fit-passive``).

Force on the body (positive forward), z = q1x − qsx:

    F_p(z, ż) = −kc·z + F_b(z, ż) − F_d(ż)
    F_b = −sign(z)·[kb·(|z| − zb) + kb3·(|z| − zb)³] − cb·ż   for |z| > zb, else 0
    F_d = Fd0·tanh(ż/v0) + c·ż

The load cell of a passive test holds the body, so it measures ``−F_p`` (a spring-like
characteristic with positive slope, like the muscle data of docs/formats.md#pam-forces-csv).

:func:`passive_force_scalar` is plain scalar arithmetic on purpose: the simulator compiles
the very same function with numba, so the law lives in one place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pamident.errors import UsageError
from pamident.params import ParamSet, param

__all__ = ["CALIBRATED_KB3", "PassiveParams", "passive_force_scalar", "spring_force", "bumper_force",
           "friction_force", "passive_force", "load_cell_force"]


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

    Scalar arithmetic only, so that numba can compile it for the simulator.

    Parameters
    ----------
    z : float
        Suspension displacement [m].
    zdot : float
        Suspension velocity [m/s].
    kc, zb, kb, kb3, cb, fd0, v0, c : float
        The fields of :class:`PassiveParams` in that order (``PassiveParams.force_args()``).
    """
    f = -kc * z - (fd0 * math.tanh(zdot / v0) + c * zdot)
    az = abs(z)
    if az > zb:
        pen = az - zb
        spring = kb * pen + kb3 * pen * pen * pen
        f -= math.copysign(spring, z) + cb * zdot
    return f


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

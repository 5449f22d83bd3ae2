"""Control law of the active seat: desired force (paper Eq. 2–3) and muscle pressures.

The controller of the paper [1]_ computes a desired active force from the absolute velocity
of the isolated body and the relative displacement of the suspension (docs/model/control-law.md),

    F* = −ka1·q̇1x − ka2·z,            ka1 = 600 N·s/m, ka2 = 900 N/m,

and, because a pneumatic muscle can only pull, splits it between the two antagonistic
muscles: muscle 1 pulls forward (Fax1 = F* for F* > 0), muscle 2 backward
(Fax2 = −F* for F* < 0). The inverse muscle model (Eq. 4–5) turns each demand into the
absolute pressure p_i = p0 + Fax_i/g(l_i), with l1 = lc − z and l2 = lc + z at the
mounted length lc = lm0·(1 − ε0) (docs/model/muscle.md#orientation,
:class:`pamident.seat.mounting.Mounting`). Eq. 6 (:mod:`pamident.seat.valves`) then turns pressures into voltages.

Each step is a function of arrays, so the chain can be tested and plotted step by step:
:func:`desired_force` → :func:`split_force` → :func:`command_pressures`.

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pamident.params import ParamSet, param

__all__ = ["ControlGains", "desired_force", "ForceSplit", "split_force", "PressureCommand",
           "command_pressures"]


@dataclass(frozen=True)
class ControlGains(ParamSet):
    """Gains of the desired-force law F* = −ka1·q̇1x − ka2·z (paper Eq. 2–3).

    Parameters
    ----------
    ka1 : float
        Gain on the absolute velocity of the body ("sky-hook" damping) [N·s/m].
    ka2 : float
        Gain on the relative displacement of the suspension (added stiffness) [N/m].

    Defaults are the values of the paper: ka1 = 600 N·s/m, ka2 = 900 N/m.

    Examples
    --------
    >>> ControlGains(ka1=800.0).to_dict()
    {'ka1': 800.0, 'ka2': 900.0}
    """

    family = "gains"
    what = "control gain"

    ka1: float = param(600.0, "N*s/m", symbol="ka1", min=0.0,
                       description="gain on the absolute body velocity (sky-hook damping)")
    ka2: float = param(900.0, "N/m", symbol="ka2", min=0.0,
                       description="gain on the suspension displacement (added stiffness)")


def desired_force(body_velocity, z, gains: ControlGains | None = None) -> np.ndarray:
    """Desired active force F* = −ka1·q̇1x − ka2·z [N] (paper Eq. 2–3).

    Parameters
    ----------
    body_velocity : array_like
        Absolute velocity of the isolated body q̇1x [m/s].
    z : array_like
        Relative displacement of the suspension, body minus platform [m].
    gains : ControlGains, optional
        Control gains (default: the paper's ka1 = 600 N·s/m, ka2 = 900 N/m).

    Returns
    -------
    ndarray
        Desired net force on the body [N], positive forward (arrays broadcast).
    """
    gains = gains or ControlGains()
    return -gains.ka1 * np.asarray(body_velocity, dtype=float) - gains.ka2 * np.asarray(z, dtype=float)


class ForceSplit(NamedTuple):
    """Demanded tensions of the two single-acting muscles.

    Attributes
    ----------
    fax1 : ndarray
        Tension demanded of muscle 1, which pulls forward [N] (≥ 0).
    fax2 : ndarray
        Tension demanded of muscle 2, which pulls backward [N] (≥ 0).
    """

    fax1: np.ndarray
    fax2: np.ndarray


def split_force(force) -> ForceSplit:
    """Split a net force demand between the antagonistic muscles (paper Eq. 2–3).

    Parameters
    ----------
    force : array_like
        Desired net force F* on the body [N], positive forward.

    Returns
    -------
    ForceSplit
        ``fax1 = max(F*, 0)``, ``fax2 = max(−F*, 0)`` [N]; ``fax1 − fax2 == F*``.
    """
    f = np.asarray(force, dtype=float)
    return ForceSplit(np.maximum(f, 0.0), np.maximum(-f, 0.0))


class PressureCommand(NamedTuple):
    """Absolute pressures the controller commands, with the inverse model's flags.

    Attributes
    ----------
    p1, p2 : ndarray
        Absolute pressure for muscle 1 and 2 [Pa], in [p0, p0 + p_max_gauge].
    saturated : ndarray of bool, shape (..., 2)
        The demand of that muscle needed more than the maximum pressure.
    infeasible : ndarray of bool, shape (..., 2)
        A pull was demanded at or below the muscle's maximum contraction.
    """

    p1: np.ndarray
    p2: np.ndarray
    saturated: np.ndarray
    infeasible: np.ndarray


def command_pressures(fax1, fax2, z, muscle=None, mounting=None) -> PressureCommand:
    """Inverse muscle model: absolute pressures that produce the demanded tensions.

    Parameters
    ----------
    fax1, fax2 : array_like
        Demanded tensions of muscle 1 and 2 [N] (see :func:`split_force`).
    z : array_like
        Suspension displacement the controller measured [m]; muscle 1 is at length
        lc − z and muscle 2 at lc + z, lc = lm0·(1 − ε0) (docs/model/muscle.md#orientation).
    muscle : pamident.muscle.models.Muscle, optional
        The muscle model (default: the shipped synthetic muscle).
    mounting : pamident.seat.mounting.Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133, the lengths
        the simulator's forward model uses, so the inverse and the plant agree).

    Returns
    -------
    PressureCommand
        p_i = p0 + Fax_i/g(l_i), clipped to the muscle's maximum pressure (8 bar gauge
        for the shipped muscle); zero demand gives p0, the co-contraction "set level" of
        docs/model/valves.md#set-level.
    """
    from pamident.muscle.models import Muscle
    from pamident.seat.mounting import Mounting

    muscle = muscle or Muscle()
    l1, l2 = (mounting or Mounting()).lengths(muscle, z)
    inv1 = muscle.inverse_pressure(fax1, l1)
    inv2 = muscle.inverse_pressure(fax2, l2)
    return PressureCommand(inv1.pressure, inv2.pressure,
                           np.stack([inv1.saturated, inv2.saturated], axis=-1),
                           np.stack([inv1.infeasible, inv2.infeasible], axis=-1))

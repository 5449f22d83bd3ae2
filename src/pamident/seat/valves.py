"""Proportional pressure valves: voltage map (paper Eq. 6) and pneumatic dynamics.

Eq. 6 of the paper [1]_ is u_i = p_i/km with km = 1 bar/V, 0–10 V ↔ 0–10 bar. The
pressure p_i of the inverse muscle model is absolute, so a zero force demand still
commands u ≈ 1.013 V; the valve delivers *gauge* pressure km·u (docs/model/valves.md#set-level),
which is how both muscles sit at the ≈1 bar co-contraction "set level" that keeps the
seat centred. The valve output is clipped to the muscles' 0–8 bar gauge rating.

The paper assumes the muscle pressure follows the command instantly; here the valve and
hose form a first-order lag (time constant τ ≈ 30 ms, configurable) behind an optional
dead time — a departure from the paper, which has no valve dynamics. For a command held
constant over a step of length h (zero-order hold) the lag is discretised exactly,

    p[n+1] = p*[n] + (p[n] − p*[n])·exp(−h/τ).

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pamident.errors import UsageError, positive_number
from pamident.params import ParamSet, param

__all__ = ["ValveParams", "pressure_to_voltage", "valve_target", "valve_response"]


@dataclass(frozen=True)
class ValveParams(ParamSet):
    """A proportional pressure valve feeding one muscle.

    Parameters
    ----------
    km : float
        Static gain of the valve [Pa/V] (paper: 1 bar/V).
    u_max : float
        Largest control voltage the valve accepts [V] (0–10 V input).
    p_max_gauge : float
        Largest gauge pressure delivered [Pa] (the muscles' 8 bar rating).
    tau : float
        Time constant of the first-order pressure lag of valve and hose [s]
        (assumed ≈ 30 ms; the paper gives none). 0 makes the valve instantaneous.
    dead_time : float
        Pure transport delay between command and pressure response [s]; the simulator
        resolves it to its internal step.

    Examples
    --------
    >>> valve = ValveParams(tau=0.030)
    >>> round(valve.lag_factor(1e-3), 4)          # exp(-1 ms / 30 ms)
    0.9672
    """

    family = "valve"
    what = "valve parameter"

    km: float = param(1.0e5, "Pa/V", symbol="km", min=0.0, strict=True,
                      description="static gain of the valve (Eq. 6)")
    u_max: float = param(10.0, "V", symbol="umax", min=0.0, strict=True,
                         description="largest control voltage the valve accepts")
    p_max_gauge: float = param(8.0e5, "Pa", symbol="pmax", min=0.0, strict=True,
                               description="largest gauge pressure delivered")
    tau: float = param(0.030, "s", symbol="τv", min=0.0,
                       description="time constant of the first-order pressure lag")
    dead_time: float = param(0.0, "s", symbol="Td", min=0.0,
                             description="transport delay between command and pressure")

    def lag_factor(self, step: float) -> float:
        """exp(−step/τ): the exact one-step decay of the pressure lag (0 when τ = 0).

        Parameters
        ----------
        step : float
            Length of the step over which the command is held [s].
        """
        return math.exp(-step / self.tau) if self.tau > 0 else 0.0



def pressure_to_voltage(pressure, valve: ValveParams | None = None) -> np.ndarray:
    """Control voltage for a commanded absolute pressure (paper Eq. 6), u = p/km.

    Parameters
    ----------
    pressure : array_like
        Absolute pressure from the inverse muscle model [Pa].
    valve : ValveParams, optional
        The valve (default: km = 1 bar/V, 0–10 V).

    Returns
    -------
    ndarray
        Voltage [V], clipped to 0–``u_max``.
    """
    valve = valve or ValveParams()
    return np.clip(np.asarray(pressure, dtype=float) / valve.km, 0.0, valve.u_max)


def valve_target(voltage, valve: ValveParams | None = None) -> np.ndarray:
    """Steady-state gauge pressure the valve delivers for a held voltage, km·u.

    Parameters
    ----------
    voltage : array_like
        Control voltage [V].
    valve : ValveParams, optional
        The valve (default parameters).

    Returns
    -------
    ndarray
        Gauge pressure [Pa], clipped to 0–``p_max_gauge``.
    """
    valve = valve or ValveParams()
    return np.clip(valve.km * np.asarray(voltage, dtype=float), 0.0, valve.p_max_gauge)


def valve_response(voltage, fs: float, valve: ValveParams | None = None,
                   p_initial: float | None = None) -> np.ndarray:
    """Gauge pressure behind the valve for a sampled, zero-order-held voltage command.

    Parameters
    ----------
    voltage : array_like, shape (n,)
        Command u[n] [V], held from sample n to n + 1.
    fs : float
        Sampling rate of the command [Hz]; the dead time is rounded to 1/fs.
    valve : ValveParams, optional
        The valve (default parameters).
    p_initial : float, optional
        Gauge pressure at the first sample [Pa] (default: the steady state of the first
        command, i.e. the valve has been at that command for a long time).

    Returns
    -------
    ndarray, shape (n,)
        Gauge pressure at the sample instants [Pa] (exact for a held command).
    """
    from scipy.signal import lfilter

    valve = valve or ValveParams()
    fs = positive_number(fs, "sampling rate")
    target = valve_target(voltage, valve)
    if target.ndim != 1 or target.size == 0:
        raise UsageError("voltage must be a non-empty 1-D array")
    delay = int(round(valve.dead_time * fs))
    if delay:
        target = np.concatenate([np.full(min(delay, target.size), target[0]), target])[:target.size]
    a = valve.lag_factor(1.0 / fs)
    p_start = target[0] if p_initial is None else float(p_initial)
    # p[n+1] = a·p[n] + (1 − a)·p*[n]: a one-pole filter of the held target, delayed by one
    # sample because the pressure at t_n cannot yet respond to the command issued at t_n.
    out = np.empty_like(target)
    out[0] = p_start
    if target.size > 1:
        y, _ = lfilter([1.0 - a], [1.0, -a], target[:-1], zi=[a * p_start])
        out[1:] = y
    return out

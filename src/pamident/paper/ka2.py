"""Does ka2 limit the suspension travel, as the paper says? The linearised seat, and the sweep.

The paper says that ka2 "has the main influence on limiting the suspension travel". On the
simulated seat it does not, and the reason is the valve: the control force reaches the body
through the valve and hose lag L(s) = e^(−sT)/(1 + sτ) (τ = 30 ms, T the controller's mean
delay), so the feedback −L·(ka1·q̇1x + ka2·z) adds, at the angular frequency ω,

    k_eff = (ka2 + ω²τ·ka1)/(1 + ω²τ²),      c_eff = (ka1 − τ·ka2)/(1 + ω²τ²)

(T = 0): the lagged displacement feedback is a *negative damping* −τ·ka2/(1 + ω²τ²), which
at ka2 = ka1/τ = 20 kN/m cancels the sky-hook damping, while the added stiffness moves the
resonance up into the part of the ISO spectra that carries the platform stroke. With an
instantaneous valve ka2 does limit the travel (docs/model/calibration.md#ka2).

:func:`linear_seat` gives the frequency responses of the linearised seat (springs and the
muscles at the set level, :func:`set_level_stiffness`; friction by statistical linearisation
in :func:`linear_travel`; buffers left out), :func:`linear_travel` its rms travel under a
class, and :func:`ka2_sweep` the same on the simulated seat, with the valve lag and without.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["set_level_stiffness", "linear_seat", "linear_travel", "ka2_sweep"]


def set_level_stiffness(seat=None, set_level: float | None = None) -> float:
    """Stiffness the two muscles add at the set level, −d(F1 − F2)/dz at z = 0 [N/m].

    Parameters
    ----------
    seat : pamident.seat.seat.Seat, optional
        Muscle and mounting (default: the default seat).
    set_level : float, optional
        Gauge pressure in both muscles [Pa] (default p0: the set level of Eq. 6).

    Examples
    --------
    >>> from pamident.seat.seat import Seat
    >>> round(set_level_stiffness(Seat().with_(contraction=0.0)))    # 2·G·p0/νm
    5045
    """
    from pamident.seat.seat import Seat

    seat = seat if seat is not None else Seat()
    muscle = seat.muscle
    p = muscle.geometry.p0 if set_level is None else set_level
    h = 1e-5

    def pull(z):
        l1, l2 = seat.lengths(z)
        return p * (float(muscle.gain(l1)) - float(muscle.gain(l2)))

    return -(pull(h) - pull(-h)) / (2 * h)


def linear_seat(f, *, m1: float = 70.0, k: float, ka1: float = 600.0, ka2: float = 900.0,
                tau: float = 0.030, delay: float = 1.5e-3, c: float = 0.0):
    """Frequency responses of the linearised active seat to platform motion.

    m1·z̈ = −k·z − c·ż − m1·ẍs + Fa,  Fa = −L(s)·(ka1·(ż + ẋs) + ka2·z),
    L(s) = e^(−s·delay)/(1 + s·τ) (valve lag behind the controller's delay); buffers and dry
    friction left out.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz].
    m1 : float
        Body mass [kg].
    k : float
        Stiffness of springs and muscles at the set level [N/m].
    ka1, ka2 : float
        Control gains [N·s/m], [N/m].
    tau : float
        Valve time constant [s].
    delay : float
        Mean input-to-output delay of the controller [s].
    c : float
        Passive viscous damping [N·s/m].

    Returns
    -------
    hz : ndarray of complex
        Z/Xs: relative displacement per platform displacement [-].
    ha : ndarray of complex
        Body over platform acceleration [-] (the transmissibility).
    c_eff, k_eff : ndarray
        Damping [N·s/m] and stiffness [N/m] that the lagged feedback adds at each frequency:
        the imaginary part of L(jω)·(jω·ka1 + ka2) over ω, and its real part.
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    lag = np.exp(-s * delay) / (1.0 + s * tau)
    den = m1 * s**2 + c * s + k + lag * (ka1 * s + ka2)
    hz = -(m1 * s**2 + lag * ka1 * s) / den
    fb = lag * (ka1 * s + ka2)
    w = np.where(np.abs(s) > 0, np.abs(s), np.inf)
    return hz, 1.0 + hz, fb.imag / w, fb.real


def linear_travel(cls: str, ka2_values: Sequence[float], *, level: float | None = None,
                  k: float | None = None, tau: float = 0.030, delay: float = 1.5e-3,
                  ka1: float = 600.0, m1: float = 70.0, df: float = 0.005,
                  friction: float | None = None) -> Any:
    """rms travel of the linearised seat under a class, for several ka2 [mm].

    The dry friction of the mechanism is replaced by its statistical linearisation: for a
    Gaussian relative velocity of rms σ, Fd0·sign(ż) and ż have the regression coefficient
    c_eq = Fd0·sqrt(2/π)/σ, iterated with σ from the linear model itself (the buffers are
    left out, so travels beyond the free stroke are overestimated).

    Parameters
    ----------
    cls : str
        Excitation class (its PSD at the horizontal ``level`` in its paper band).
    ka2_values : sequence of float
        Displacement gains [N/m].
    level : float, optional
        Factor on the ISO rms target (default :func:`pamident.signals.iso7096.horizontal_level`).
    k : float, optional
        Springs plus muscles at the set level [N/m] (default kc + :func:`set_level_stiffness`
        of the default seat).
    tau, delay : float
        Valve lag and controller delay [s].
    ka1 : float
        Velocity gain [N·s/m].
    m1 : float
        Body mass [kg].
    df : float
        Integration step in frequency [Hz].
    friction : float, optional
        Dry friction level Fd0 [N] (default the default seat's; 0 leaves it out).

    Returns
    -------
    pandas.DataFrame
        Per ka2: ``z_rms_mm``, the friction's equivalent damping ``c_friction`` [N·s/m], the
        frequency of the largest travel density ``f_peak_Hz``, the added damping ``c_eff_2Hz``
        at 2 Hz [N·s/m] and the undamped resonance ``f_n_Hz`` of k + ka2.
    """
    import pandas as pd

    from pamident.seat.passive import PassiveParams
    from pamident.signals.excitation import synthesize
    from pamident.signals.iso7096 import PAPER_BANDS, get_class, horizontal_level

    c = get_class(cls)
    lo, hi = PAPER_BANDS.get(c.name, c.default_band())
    level = horizontal_level(c.name) if level is None else level
    k = PassiveParams().kc + set_level_stiffness() if k is None else k
    fd0 = PassiveParams().fd0 if friction is None else float(friction)
    f = np.arange(lo, hi + df / 2, df)
    # PSD at the synthesis level: the synthesiser's own gain for this class and band
    gain2 = synthesize(c.name, 60.0, seed=0, scale=level).params["psd_gain"] * level ** 2
    gx = c.psd(f) * gain2 / (2 * np.pi * f) ** 4
    w2 = (2 * np.pi * f) ** 2
    rows = []
    for ka2 in ka2_values:
        c_fr = 0.0
        for _ in range(50):    # fixed point of the statistical linearisation of friction
            hz, _, _, _ = linear_seat(f, m1=m1, k=k, ka1=ka1, ka2=ka2, tau=tau, delay=delay,
                                      c=c_fr)
            sigma_v = math.sqrt(float(np.sum(np.abs(hz) ** 2 * gx * w2) * df))
            new = fd0 * math.sqrt(2.0 / math.pi) / sigma_v if fd0 > 0 and sigma_v > 0 else 0.0
            if abs(new - c_fr) <= 1e-6 * max(new, 1.0):
                break
            c_fr = 0.5 * (c_fr + new)
        dens = np.abs(hz) ** 2 * gx
        _, _, c2, _ = linear_seat([2.0], m1=m1, k=k, ka1=ka1, ka2=ka2, tau=tau, delay=delay)
        rows.append({"ka2_N_per_m": ka2, "z_rms_mm": 1e3 * math.sqrt(float(np.sum(dens) * df)),
                     "c_friction": c_fr, "f_peak_Hz": float(f[int(np.argmax(dens))]),
                     "c_eff_2Hz": float(c2[0]),
                     "f_n_Hz": math.sqrt((k + ka2) / m1) / (2 * math.pi)})
    return pd.DataFrame(rows).set_index("ka2_N_per_m")


def ka2_sweep(evidence, ka2_values: Sequence[float], *, classes: Sequence[str] = ("EM3", "EM5"),
              controller: str = "atmega328p", taus: Sequence[float] = (0.030, 0.0)) -> Any:
    """Travel of the simulated seat against ka2, with the valve lag and without it.

    Parameters
    ----------
    evidence : pamident.paper.evidence.Evidence
        The seat and excitations.
    ka2_values : sequence of float
        Displacement gains [N/m] (ka1 stays at the seat's, the paper's 600 N·s/m).
    classes : sequence of str
        Excitation classes.
    controller : str
        Controller profile.
    taus : sequence of float
        Valve time constants [s] (30 ms: the default valve; 0: an instantaneous one).

    Returns
    -------
    pandas.DataFrame
        Index (class, tau_s, ka2_N_per_m); columns ``z_rms_mm``, ``max_abs_z_mm``,
        ``contacts``, ``seat``, ``peak_air_power_W``.
    """
    import pandas as pd

    rows = []
    for cls in classes:
        for tau in taus:
            for ka2 in ka2_values:
                kw = {"ka2": float(ka2), "tau": float(tau)}
                res, s = evidence.run(cls, controller, **kw), evidence.summary(cls, controller, **kw)
                rows.append({"class": cls, "tau_s": tau, "ka2_N_per_m": float(ka2),
                             "z_rms_mm": 1e3 * float(np.sqrt(np.mean(res.z ** 2))),
                             "max_abs_z_mm": s["max_abs_z_mm"], "contacts": s["endstop_contacts"],
                             "seat": s["seat"], "peak_air_power_W": s["peak_air_power_W"]})
    return pd.DataFrame(rows).set_index(["class", "tau_s", "ka2_N_per_m"])

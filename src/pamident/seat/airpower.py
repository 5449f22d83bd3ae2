"""Air power drawn by the pneumatic muscles (docs/model/analysis.md#air-power; paper §4, "maximum power").

The paper reports the peak power of the air supply while the active seat runs (98.1 W for
EM3, 63.5 W for EM5, 31.9 W for EM6) without saying how it was computed. This module
defines it from the simulated (or recorded) pressure and length histories of the muscles:

1. **Volume model.** The ideal McKibben braid [1]_: fibres of fixed length b wound n times
   round the tube; at braid angle θ (from the axis) the muscle is l = b·cosθ long and
   D = b·sinθ/(n·π) wide, so

       V(l) = π/4·D²·l = b³·sin²θ·cosθ/(4π·n²) = l·(b² − l²)/(4π·n²).

   b and n are calibrated so that at the rest length lm0 the braid angle is βm (the muscle
   model's braid angle) and the diameter is dm: b = lm0/cosβm, n = b·sinβm/(π·dm); then
   V(lm0) = π/4·dm²·lm0 exactly. Assumptions: a cylinder (no tapered ends), an
   inextensible braid, a rubber wall of no thickness, and an optional ``dead_volume`` for
   fittings and tubing (zero by default). An ideal braid cannot be longer than its fibres
   (V → 0 as l → b); lengths beyond b·cos 2° are clipped there, so a muscle stretched in
   hard bumper contact keeps ≈ 1 % of its rest volume instead of failing the model. The volume grows as the muscle shortens (for
   θ < 54.7°), which is why a contracting muscle draws air even at constant pressure.
2. **Charging mass flow.** With a pressure-regulating valve the muscle pressure p(t)
   follows the command; the mass flow that realises p(t) in V(t) is, from the energy
   balance of an open volume filled at supply temperature T [2]_,

       ṁ = (V·ṗ/n + p·V̇)/(R·T),

   with polytropic index n. The default is **isothermal** (n = 1, ṁ = d(pV)/dt/(R·T)):
   the thin wall of a muscle with its braid exchanges heat well, the figure of merit is an
   average over 1 s (many pressure cycles), over which an adiabatically heated charge cools
   and is topped up to the isothermal mass, and it is the reference state of the air-power
   definition below. ``polytropic_index=1.4`` gives the adiabatic charging bound (less
   mass, by up to 1/1.4 for a fixed volume).
3. **Air power.** Compressed air at the supply pressure p_s has the isothermal *air power*
   (exergy flow) P = ṁ·R·T·ln(p_s/p_a) [3]_ — the minimum power a compressor needs to
   supply the flow ṁ. Only charging counts (ṁ > 0): exhausting a muscle to the atmosphere
   costs the supply nothing (the exergy of the vented air is lost, not drawn). The result
   is summed over the muscles and reported, as in the paper, as the peak of a 1 s moving
   average (:func:`peak_moving_average`).

The derivatives are central differences of the sampled histories; noisy recorded pressures
should be low-pass filtered first (rectifying noise at ṁ > 0 adds spurious power).

References
----------
.. [1] C.-P. Chou, B. Hannaford, "Measurement and modeling of McKibben pneumatic artificial
   muscles", IEEE Trans. Robotics and Automation 12(1), 90–102, 1996.
.. [2] E. Richer, Y. Hurmuzlu, "A high performance pneumatic force actuator system: Part I —
   nonlinear mathematical model", J. Dyn. Sys., Meas., Control 122(3), 416–425, 2000.
.. [3] M. Cai, T. Kagawa, "Design and application of air power meter in compressed air
   systems", Proc. 36th Intersociety Energy Conversion Engineering Conf., 2001.
"""

from __future__ import annotations

import math

import numpy as np

from pamident.errors import DataError, UsageError, positive_number
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.units import BAR, P_ATM

__all__ = ["R_AIR", "DEFAULT_BRAID_ANGLE", "MIN_BRAID_ANGLE", "DEFAULT_SUPPLY",
           "braid_angle_of", "braid_constants", "muscle_volume", "mass_flow", "air_power",
           "air_energy", "moving_average", "peak_moving_average"]

#: Specific gas constant of dry air [J/(kg·K)].
R_AIR = 287.05
#: Braid angle used when the muscle model has none [rad] (docs/model/muscle.md#defaults).
DEFAULT_BRAID_ANGLE = math.radians(23.0)
#: Smallest braid angle of the volume model [rad]: an ideal braid stretched until its fibres
#: are straight would hold no air, a real muscle's tube keeps some; longer lengths are
#: clipped to b·cos(2°), where V is ≈ 1 % of the rest volume.
MIN_BRAID_ANGLE = math.radians(2.0)
#: Default supply pressure [Pa, absolute]: the valves' 8 bar gauge maximum.
DEFAULT_SUPPLY = P_ATM + 8.0 * BAR


def braid_angle_of(muscle: Muscle) -> float:
    """Braid angle at rest [rad] of a muscle model (``beta_m`` or ``alpha_0``).

    Parameters
    ----------
    muscle : Muscle
        The muscle; models without a braid angle give :data:`DEFAULT_BRAID_ANGLE`.
    """
    for name in ("beta_m", "alpha_0"):
        if name in muscle.params:
            return float(muscle.params[name])
    return DEFAULT_BRAID_ANGLE


def _geometry_and_angle(geometry, braid_angle) -> tuple[MuscleGeometry, float]:
    if isinstance(geometry, Muscle):
        angle = braid_angle_of(geometry) if braid_angle is None else braid_angle
        return geometry.geometry, float(angle)
    if not isinstance(geometry, MuscleGeometry):
        raise UsageError("geometry must be a MuscleGeometry or a Muscle")
    angle = DEFAULT_BRAID_ANGLE if braid_angle is None else float(braid_angle)
    if not (0.0 < angle < math.pi / 2):
        raise UsageError(f"braid angle must be between 0 and 90°, got {math.degrees(angle):g}°")
    return geometry, angle


def braid_constants(geometry: MuscleGeometry | Muscle, braid_angle: float | None = None):
    """Fibre length b [m] and number of turns n [-] of the calibrated ideal braid.

    Parameters
    ----------
    geometry : MuscleGeometry or Muscle
        Diameter dm and rest length lm0 (a Muscle also gives its braid angle).
    braid_angle : float, optional
        Braid angle at lm0 [rad] (the muscle's, else 23°).

    Returns
    -------
    b : float
        Fibre length [m]: the longest the muscle could be (V = 0 there).
    n : float
        Turns of one fibre round the tube.
    """
    geometry, angle = _geometry_and_angle(geometry, braid_angle)
    b = geometry.l_m0 / math.cos(angle)
    n = b * math.sin(angle) / (math.pi * geometry.d_m)
    return b, n


def muscle_volume(length, geometry: MuscleGeometry | Muscle, *, braid_angle: float | None = None,
                  dead_volume: float = 0.0) -> np.ndarray:
    """Inner volume of a muscle [m³] at ``length`` (ideal braid, see the module notes).

    Parameters
    ----------
    length : array_like
        Muscle length [m], > 0; lengths beyond b·cos(2°) (fibres nearly straight, only
        reached in hard bumper contact: z > 21.5 mm for the shipped muscle) are clipped
        there (:data:`MIN_BRAID_ANGLE`).
    geometry : MuscleGeometry or Muscle
        Diameter and rest length (a Muscle also gives its braid angle).
    braid_angle : float, optional
        Braid angle at rest [rad]; the muscle's βm, else 23°.
    dead_volume : float
        Volume of fittings and tubing that is pressurised with the muscle [m³].

    Returns
    -------
    ndarray
        V(l) = l·(b² − l²)/(4π·n²) + dead_volume [m³]; V(lm0) = π/4·dm²·lm0 + dead_volume.
    """
    b, n = braid_constants(geometry, braid_angle)
    length = np.asarray(length, dtype=float)
    if not np.all(np.isfinite(length)):
        raise DataError("muscle length has non-finite values")
    if np.any(length <= 0):
        raise DataError(f"muscle length must be > 0, got {float(np.min(length)):.4g} m")
    if not (math.isfinite(dead_volume) and dead_volume >= 0):
        raise UsageError(f"dead_volume must be ≥ 0 [m³], got {dead_volume!r}")
    length = np.minimum(length, b * math.cos(MIN_BRAID_ANGLE))
    return length * (b * b - length * length) / (4.0 * math.pi * n * n) + dead_volume


def _histories(time, p_gauge, length):
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise DataError("time must be a 1-D array of at least 2 samples")
    if not np.all(np.diff(t) > 0):
        raise DataError("time must increase strictly")
    p = np.asarray(p_gauge, dtype=float)
    l = np.asarray(length, dtype=float)
    try:
        p, l = np.broadcast_arrays(p, l)
    except ValueError:
        raise DataError(f"pressure {p.shape} and length {l.shape} histories do not match") from None
    if p.shape[0] != t.size:
        raise DataError(f"histories have {p.shape[0]} samples, time has {t.size}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t))):
        raise DataError("pressure or time has non-finite values")
    return t, p, l


def mass_flow(time, p_gauge, length, geometry: MuscleGeometry | Muscle, *,
              temperature: float = 293.15, polytropic_index: float = 1.0,
              braid_angle: float | None = None, dead_volume: float = 0.0) -> np.ndarray:
    """Mass flow into each muscle [kg/s] (positive charging, negative exhausting).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p_gauge : array_like, shape (n,) or (n, k)
        Gauge pressure in the muscle(s) [Pa].
    length : array_like, shape like ``p_gauge``
        Muscle length(s) [m].
    geometry : MuscleGeometry or Muscle
        Muscle geometry (a Muscle also gives its braid angle).
    temperature : float
        Air (supply) temperature T [K].
    polytropic_index : float
        n of ṁ = (V·ṗ/n + p·V̇)/(R·T): 1 isothermal (default), 1.4 adiabatic.
    braid_angle : float, optional
        Braid angle at rest [rad] for the volume model.
    dead_volume : float
        Extra pressurised volume per muscle [m³].

    Returns
    -------
    ndarray, shape like ``p_gauge``
        ṁ [kg/s].
    """
    temperature = positive_number(temperature, "temperature [K]")
    if not (1.0 <= polytropic_index <= 1.67):
        raise UsageError(f"polytropic_index must be in [1, 1.67], got {polytropic_index!r}")
    t, p, l = _histories(time, p_gauge, length)
    geom, _ = _geometry_and_angle(geometry, braid_angle)
    p_abs = p + geom.p0
    vol = muscle_volume(l, geometry, braid_angle=braid_angle, dead_volume=dead_volume)
    # Differentiate the change from the first sample: a constant history then gives an
    # exactly zero flow (the non-uniform-step weights of np.gradient do not sum to 0 exactly).
    dp = np.gradient(p_abs - p_abs[:1], t, axis=0)
    dv = np.gradient(vol - vol[:1], t, axis=0)
    return (vol * dp / polytropic_index + p_abs * dv) / (R_AIR * temperature)


def air_power(time, p_gauge, length, geometry: MuscleGeometry | Muscle, *,
              supply_pressure: float = DEFAULT_SUPPLY, temperature: float = 293.15,
              polytropic_index: float = 1.0, braid_angle: float | None = None,
              dead_volume: float = 0.0, per_muscle: bool = False) -> np.ndarray:
    """Isothermal air power drawn from the supply by charging the muscles [W].

    P = Σ_i max(ṁ_i, 0)·R·T·ln(p_s/p_a) (see the module notes for the definition and
    its assumptions).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p_gauge : array_like, shape (n,) or (n, k)
        Gauge pressure in each muscle [Pa] (k = 2 for the seat's pair).
    length : array_like, shape like ``p_gauge``
        Length of each muscle [m] (l1 = lm0 − z, l2 = lm0 + z for the seat).
    geometry : MuscleGeometry or Muscle
        Muscle geometry (a Muscle also gives its braid angle).
    supply_pressure : float
        Absolute supply pressure p_s [Pa] (default 8 bar gauge).
    temperature : float
        Air temperature T [K].
    polytropic_index : float
        Index of the charging process (1 isothermal, 1.4 adiabatic).
    braid_angle : float, optional
        Braid angle at rest [rad] for the volume model.
    dead_volume : float
        Extra pressurised volume per muscle [m³].
    per_muscle : bool
        Return one column per muscle instead of the sum.

    Returns
    -------
    ndarray
        Power [W], shape (n,) (or like ``p_gauge`` with ``per_muscle``).
    """
    geom, _ = _geometry_and_angle(geometry, braid_angle)
    if not (supply_pressure > geom.p0 and math.isfinite(supply_pressure)):
        raise UsageError(f"supply_pressure must be an absolute pressure above "
                         f"{geom.p0:g} Pa, got {supply_pressure!r}")
    mdot = mass_flow(time, p_gauge, length, geometry, temperature=temperature,
                     polytropic_index=polytropic_index, braid_angle=braid_angle,
                     dead_volume=dead_volume)
    power = np.maximum(mdot, 0.0) * R_AIR * temperature * math.log(supply_pressure / geom.p0)
    if per_muscle or power.ndim == 1:
        return power
    return power.reshape(power.shape[0], -1).sum(axis=1)


def air_energy(time, power) -> np.ndarray:
    """Cumulative energy [J] of a power history (trapezoidal rule), starting at 0.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s].
    power : array_like, shape (n,)
        Power [W].
    """
    t = np.asarray(time, dtype=float)
    pw = np.asarray(power, dtype=float)
    if t.shape != pw.shape or t.ndim != 1:
        raise DataError(f"time {t.shape} and power {pw.shape} must be 1-D of one length")
    return np.concatenate([[0.0], np.cumsum(0.5 * (pw[1:] + pw[:-1]) * np.diff(t))])


def moving_average(time, power, window: float = 1.0):
    """Trailing moving average of ``power`` over ``window`` seconds.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing (need not be uniform).
    power : array_like, shape (n,)
        Power [W].
    window : float
        Averaging window [s].

    Returns
    -------
    t_end : ndarray
        End times of the complete windows [s] (t ≥ t0 + window).
    mean : ndarray
        Mean power over [t_end − window, t_end] [W] (trapezoidal; exact for
        piecewise-linear power when t_end − window falls on a sample).
    """
    t = np.asarray(time, dtype=float)
    window = positive_number(window, "window [s]")
    if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
        raise DataError("time must be a strictly increasing 1-D array")
    if not np.all(np.isfinite(np.asarray(power, dtype=float))):
        raise DataError("power has non-finite values")
    if t[-1] - t[0] < window * (1 - 1e-9):
        raise DataError(f"the record ({t[-1] - t[0]:.3g} s) is shorter than the averaging "
                        f"window ({window:g} s)")
    energy = air_energy(t, power)
    ends = t >= t[0] + window * (1 - 1e-12)
    start_energy = np.interp(t[ends] - window, t, energy)
    return t[ends], (energy[ends] - start_energy) / window


def peak_moving_average(time, power, window: float = 1.0) -> float:
    """Peak of the trailing ``window``-second moving average of ``power`` [W].

    The paper's figure of merit for the air supply (docs/model/analysis.md#air-power).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    power : array_like, shape (n,)
        Power [W].
    window : float
        Averaging window [s].
    """
    return float(np.max(moving_average(time, power, window)[1]))

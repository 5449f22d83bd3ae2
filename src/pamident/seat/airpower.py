"""Air drawn by the pneumatic muscles: volume, charging mass flow, flow power and exergy.

The paper reports the "maximum power" of the active seat (98.1 W for EM3, 63.5 W for EM5,
31.9 W for EM6) without saying how it was obtained. This module defines two measures from
the simulated (or recorded) pressure and length histories of the muscles, and the simulator's
summary reports both (``peak_air_power_W`` and ``peak_air_exergy_W``;
docs/model/analysis.md#air-power):

1. **Volume by virtual work.** For a muscle whose force law is F(p, l) = (p − p0)·g(l), the
   work balance of a quasi-static length change at constant pressure, (p − p0)·dV = −F·dl,
   gives

       dV/dl = −F/(p − p0) = −g(l),      V(l) = V(lm0) − ∫_lm0^l g(λ) dλ,

   so the volume follows from the *identified force law* alone — it does not depend on the
   braid angle βm, which force data cannot identify (only the lumped gain). The constant is
   the cylinder at rest, V(lm0) = (π/4)·dm²·lm0, plus an optional ``dead_volume`` (fittings,
   tubing; zero by default). Shortening a muscle adds volume (g > 0), so a contracting muscle
   draws air even at constant pressure. A muscle stretched far beyond its rest length would
   reach V ≤ 0 under this law; the volume is floored at :data:`MIN_VOLUME_FRACTION` of the
   rest volume (and :func:`muscle_volume` can report where it was). Beyond maximum
   contraction (g = 0) the volume stays constant. :func:`ideal_braid_volume` keeps the ideal
   McKibben braid volume [1]_ for comparison (it needs βm).
2. **Charging mass flow.** With a pressure-regulating valve the muscle pressure p(t)
   follows the command; the mass flow that realises p(t) in V(t) is, from the energy
   balance of an open volume filled at supply temperature T [2]_,

       ṁ = (V·ṗ/n + p·V̇)/(R·T),

   with polytropic index n (default 1, isothermal: the thin wall of a muscle with its braid
   exchanges heat well over the 1 s averaging window; 1.4 gives the adiabatic bound).
3. **Flow power** (``peak_air_power_W``): P = Σ_i max(ṁ_i, 0)·R·T, summed over the
   muscles — the absolute pressure times the volume flow at the muscle's own state (p·Q),
   which is what a flow meter and a pressure gauge on the supply line give. Only charging
   counts (ṁ > 0): exhausting to the atmosphere costs the supply nothing.
4. **Exergy** (``peak_air_exergy_W``): P_ex = P·ln(p_s/p0), the isothermal air power
   [3]_, i.e. the least power a compressor needs to supply the flow at the
   supply pressure p_s (8 bar gauge by default: ln(9.013/1.013) = 2.19).

Both are reported, as in the paper, as the peak of a trailing moving average
(:func:`peak_moving_average`; the window is the simulator's
:data:`pamident.seat.metrics.AIR_POWER_WINDOW`, 1 s, and the summary states it as
``air_power_window_s``). On the seat the lengths are the mounted ones,
l = lm0·(1 − ε0) ∓ z (:class:`pamident.seat.mounting.Mounting`). Derivatives are central differences of the sampled
histories; noisy recorded pressures should be low-pass filtered first (rectifying noise at
ṁ > 0 adds spurious power).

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
from pamident.seat._airloops import compiled
from pamident.units import BAR, P_ATM

__all__ = ["R_AIR", "DEFAULT_BRAID_ANGLE", "MIN_BRAID_ANGLE", "MIN_VOLUME_FRACTION",
           "VOLUME_STEP", "DEFAULT_SUPPLY", "braid_angle_of", "rest_volume", "muscle_volume",
           "braid_constants", "ideal_braid_volume", "mass_flow", "air_power", "pair_air_power",
           "exergy_factor",
           "air_exergy", "air_energy", "moving_average", "peak_moving_average", "time_step",
           "UNIFORM_STEP_TOLERANCE"]

#: Specific gas constant of dry air [J/(kg·K)].
R_AIR = 287.05
#: Braid angle used when the muscle model has none [rad] (docs/model/muscle.md#defaults).
DEFAULT_BRAID_ANGLE = math.radians(23.0)
#: Smallest braid angle of the ideal-braid volume model [rad] (:func:`ideal_braid_volume`).
MIN_BRAID_ANGLE = math.radians(2.0)
#: Floor of the virtual-work volume, as a fraction of the rest volume (π/4)·dm²·lm0 [-].
MIN_VOLUME_FRACTION = 0.01
#: Grid step of the tabulated virtual-work volume [m].
VOLUME_STEP = 1.0e-5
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


def _muscle(muscle) -> Muscle:
    if not isinstance(muscle, Muscle):
        raise UsageError("the volume by virtual work needs the muscle's force law: pass a Muscle "
                         f"(got {type(muscle).__name__})")
    if not getattr(muscle.model, "pressure_linear", False):
        raise UsageError(f"muscle model {muscle.model.name!r} is not linear in pressure: "
                         "dV/dl = −F/(p − p0) needs F = (p − p0)·g(l)")
    return muscle


def rest_volume(geometry: MuscleGeometry) -> float:
    """Volume of the muscle at its rest length, the cylinder (π/4)·dm²·lm0 [m³].

    Parameters
    ----------
    geometry : MuscleGeometry
        Diameter and rest length.
    """
    return geometry.area * geometry.l_m0


def muscle_volume(length, muscle: Muscle, *, dead_volume: float = 0.0) -> np.ndarray:
    """Inner volume of a muscle [m³] by virtual work on its force law (module notes, item 1).

    Parameters
    ----------
    length : array_like
        Muscle length [m], > 0.
    muscle : Muscle
        The force law F = (p − p0)·g(l) (any pressure-linear model) and its geometry.
    dead_volume : float
        Volume of fittings and tubing pressurised with the muscle [m³].

    Returns
    -------
    ndarray
        V(l) = (π/4)·dm²·lm0 − ∫_lm0^l g(λ) dλ, floored at :data:`MIN_VOLUME_FRACTION` of
        the rest volume, plus ``dead_volume`` [m³]. The integral is the trapezoidal rule on
        a grid of step :data:`VOLUME_STEP` (within ≈ 2e-8 of the rest volume for the
        shipped muscle), interpolated linearly.
    """
    muscle = _muscle(muscle)
    length = np.asarray(length, dtype=float)
    if not np.all(np.isfinite(length)):
        raise DataError("muscle length has non-finite values")
    if np.any(length <= 0):
        raise DataError(f"muscle length must be > 0, got {float(np.min(length)):.4g} m")
    args = _volume_args(float(np.min(length)), float(np.max(length)), muscle, dead_volume)
    loops = compiled()
    if loops is not None:
        # one compiled pass, the same arithmetic as the numpy expression below (_airloops)
        flat = np.ascontiguousarray(length).reshape(-1)
        vol = np.empty(flat.size)
        loops.volume(flat, *args, vol)
        return vol.reshape(length.shape)
    anchor, _, k_lo, cum, v0, v_min, dead = args
    return np.maximum(v0 - _interp_uniform(length, anchor, k_lo, cum), v_min) + dead


def _volume_args(l_min: float, l_max: float, muscle: Muscle, dead_volume: float) -> tuple:
    """The table and constants of the volume on [l_min, l_max], as ``_airloops.volume_at``
    takes them: (anchor lm0, 1/step, k_lo, ∫_lm0^l g at lm0 + (k_lo + i)·step, rest volume,
    its floor, dead volume).

    The grid is anchored at lm0 (lm0 + k·step) and the integral accumulated outward from
    lm0, so a length's volume does not depend on the other lengths of the call: runs
    computed together or one by one give the same numbers to the last digit.
    """
    if not (math.isfinite(dead_volume) and dead_volume >= 0):
        raise UsageError(f"dead_volume must be ≥ 0 [m³], got {dead_volume!r}")
    geom = muscle.geometry
    k_lo = min(int(math.floor((l_min - geom.l_m0) / VOLUME_STEP)), -1)
    k_hi = max(int(math.ceil((l_max - geom.l_m0) / VOLUME_STEP)), 1)
    grid = geom.l_m0 + VOLUME_STEP * np.arange(k_lo, k_hi + 1)
    g = np.asarray(muscle.gain(grid), dtype=float)
    seg = 0.5 * (g[1:] + g[:-1]) * np.diff(grid)
    i0 = -k_lo                                      # grid[i0] == lm0
    cum = np.zeros(grid.size)
    cum[i0 + 1:] = np.cumsum(seg[i0:])
    cum[:i0] = -np.cumsum(seg[:i0][::-1])[::-1]
    v0 = rest_volume(geom)
    return (geom.l_m0, 1.0 / VOLUME_STEP, k_lo, cum, v0, MIN_VOLUME_FRACTION * v0,
            float(dead_volume))


def _interp_uniform(x, anchor, k_lo, values):
    """Linear interpolation of ``values`` given at ``anchor + VOLUME_STEP·(k_lo + i)``.

    The cell and the fraction come from arithmetic on the uniform grid rather than a
    search (``np.interp`` bisects for every sample: most of the time of a long record);
    the fraction is taken before ``k_lo`` is subtracted, so a length's value does not
    depend on the other lengths of the call. Every ``x`` lies inside the grid.
    """
    u = (x - anchor) * (1.0 / VOLUME_STEP)
    cell = np.floor(u)
    frac = u - cell
    i = np.clip(cell.astype(np.intp) - k_lo, 0, values.size - 2)
    lo = values[i]
    return lo + frac * (values[i + 1] - lo)


def braid_constants(geometry: MuscleGeometry | Muscle, braid_angle: float | None = None):
    """Fibre length b [m] and number of turns n [-] of the ideal braid through (lm0, dm, βm).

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
    if isinstance(geometry, Muscle):
        angle = braid_angle_of(geometry) if braid_angle is None else braid_angle
        geometry = geometry.geometry
    elif isinstance(geometry, MuscleGeometry):
        angle = DEFAULT_BRAID_ANGLE if braid_angle is None else braid_angle
    else:
        raise UsageError("geometry must be a MuscleGeometry or a Muscle")
    angle = float(angle)
    if not (0.0 < angle < math.pi / 2):
        raise UsageError(f"braid angle must be between 0 and 90°, got {math.degrees(angle):g}°")
    b = geometry.l_m0 / math.cos(angle)
    n = b * math.sin(angle) / (math.pi * geometry.d_m)
    return b, n


def ideal_braid_volume(length, geometry: MuscleGeometry | Muscle, *,
                       braid_angle: float | None = None) -> np.ndarray:
    """Volume of the ideal McKibben braid [m³], V(l) = l·(b² − l²)/(4π·n²) (for comparison).

    The braid is calibrated through (lm0, dm, βm) by :func:`braid_constants`, so
    V(lm0) = (π/4)·dm²·lm0 and dV/dl(lm0) = −(π/4)·dm²·(2/tan²βm − 1), the ideal muscle's
    gain: for a force law at the ideal bound the two volumes agree near lm0. Lengths beyond
    b·cos(2°) are clipped there (:data:`MIN_BRAID_ANGLE`).

    Parameters
    ----------
    length : array_like
        Muscle length [m], > 0.
    geometry : MuscleGeometry or Muscle
        Diameter and rest length (a Muscle also gives its braid angle).
    braid_angle : float, optional
        Braid angle at rest [rad]; the muscle's βm, else 23°.
    """
    b, n = braid_constants(geometry, braid_angle)
    length = np.asarray(length, dtype=float)
    if np.any(length <= 0) or not np.all(np.isfinite(length)):
        raise DataError("muscle length must be finite and > 0")
    length = np.minimum(length, b * math.cos(MIN_BRAID_ANGLE))
    return length * (b * b - length * length) / (4.0 * math.pi * n * n)


def _time_axis(time):
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise DataError("time must be a 1-D array of at least 2 samples")
    if not np.all(np.diff(t) > 0):
        raise DataError("time must increase strictly")
    return t


def _histories(time, p_gauge, length, axis=0):
    t = _time_axis(time)
    p = np.asarray(p_gauge, dtype=float)
    l = np.asarray(length, dtype=float)
    try:
        p, l = np.broadcast_arrays(p, l)
    except ValueError:
        raise DataError(f"pressure {p.shape} and length {l.shape} histories do not match") from None
    if p.ndim == 0 or p.ndim > 2 or axis not in (0, -1, p.ndim - 1):
        raise UsageError(f"histories must be 1-D or 2-D with time along axis 0 or -1, got "
                         f"shape {p.shape} and axis {axis!r}")
    if p.shape[axis] != t.size:
        raise DataError(f"histories have {p.shape[axis]} samples, time has {t.size}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(t))):
        raise DataError("pressure or time has non-finite values")
    return t, p, l


def mass_flow(time, p_gauge, length, muscle: Muscle, *, temperature: float = 293.15,
              polytropic_index: float = 1.0, dead_volume: float = 0.0,
              axis: int = 0) -> np.ndarray:
    """Mass flow into each muscle [kg/s] (positive charging, negative exhausting).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p_gauge : array_like, shape (n,), (n, k) or (k, n)
        Gauge pressure in the muscle(s) [Pa].
    length : array_like, shape like ``p_gauge``
        Muscle length(s) [m].
    muscle : Muscle
        Force law and geometry (the volume is by virtual work, :func:`muscle_volume`).
    temperature : float
        Air (supply) temperature T [K].
    polytropic_index : float
        n of ṁ = (V·ṗ/n + p·V̇)/(R·T): 1 isothermal (default), 1.4 adiabatic.
    dead_volume : float
        Extra pressurised volume per muscle [m³].
    axis : {0, -1}
        The axis of ``p_gauge`` along which time runs: 0 for columns (n, k), -1 for rows
        (k, n), as a batch of runs holds them.

    Returns
    -------
    ndarray, shape like ``p_gauge``
        ṁ [kg/s].
    """
    temperature = _flow_options(temperature, polytropic_index)
    muscle = _muscle(muscle)
    t, p, l = _histories(time, p_gauge, length, axis)
    p_abs = p + muscle.geometry.p0
    vol = muscle_volume(l, muscle, dead_volume=dead_volume)
    # Differentiate the change from the first sample: a constant history then gives an
    # exactly zero flow (the non-uniform-step weights of np.gradient do not sum to 0 exactly).
    # On a uniform axis the scalar step: the same central differences without the
    # per-sample weights, in one compiled pass where numba is there (docs/design.md#speed).
    step = time_step(t)
    loops = compiled()
    if loops is not None and isinstance(step, float):
        rows = _as_rows(p_abs, axis)
        flow = np.empty_like(rows)
        loops.mass_flow(rows, _as_rows(vol, axis), step, float(polytropic_index),
                        R_AIR * temperature, flow)
        return flow.reshape(p_abs.shape) if p_abs.ndim == 1 or axis != 0 else flow.T
    first = p_abs[:1] if axis == 0 else p_abs[..., :1]
    dp = np.gradient(p_abs - first, step, axis=axis)
    dv = np.gradient(vol - (vol[:1] if axis == 0 else vol[..., :1]), step, axis=axis)
    return (vol * dp / polytropic_index + p_abs * dv) / (R_AIR * temperature)


def _flow_options(temperature, polytropic_index) -> float:
    """The checked temperature [K] (and polytropic index) of a flow computation."""
    temperature = positive_number(temperature, "temperature [K]")
    if not (1.0 <= polytropic_index <= 1.67):
        raise UsageError(f"polytropic_index must be in [1, 1.67], got {polytropic_index!r}")
    return temperature


def pair_air_power(time, p1, p2, z, muscle: Muscle, centre_length: float, *,
                   temperature: float = 293.15, polytropic_index: float = 1.0,
                   dead_volume: float = 0.0) -> np.ndarray:
    """Flow power of the seat's pair of muscles [W], for one run or K runs at once.

    Muscle 1 at length lc − z and muscle 2 at lc + z: the sum of the two columns of
    :func:`air_power` with ``per_muscle=True``, to the last bit. On a uniform time axis
    with numba installed it is one compiled pass per run, with no temporaries
    (``docs/design.md#speed``).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p1, p2 : array_like, shape (n,) or (K, n)
        Gauge pressures of muscle 1 and 2 [Pa].
    z : array_like, shape like ``p1``
        Suspension displacement [m].
    muscle : Muscle
        Force law and geometry of both muscles.
    centre_length : float
        Length lc of each muscle with the seat centred [m]
        (:meth:`pamident.seat.mounting.Mounting.centre_length`).
    temperature : float
        Air temperature T [K].
    polytropic_index : float
        Index of the charging process (1 isothermal, 1.4 adiabatic).
    dead_volume : float
        Extra pressurised volume per muscle [m³].

    Returns
    -------
    ndarray, shape like ``p1``
        Power [W].
    """
    temperature = _flow_options(temperature, polytropic_index)
    muscle = _muscle(muscle)
    rows = [np.atleast_2d(np.asarray(x, dtype=float)) for x in (p1, p2, z)]
    shape = np.shape(p1)
    if not rows[0].shape == rows[1].shape == rows[2].shape:
        raise DataError(f"pressure {rows[0].shape}, {rows[1].shape} and displacement "
                        f"{rows[2].shape} histories do not match")
    t = _time_axis(time)
    if rows[0].ndim > 2 or rows[0].shape[-1] != t.size:
        raise DataError(f"histories have shape {rows[0].shape}, time has {t.size} samples")
    if not (np.all(np.isfinite(rows[0])) and np.all(np.isfinite(rows[1]))
            and np.all(np.isfinite(t))):
        raise DataError("pressure or time has non-finite values")
    zz = rows[2]
    reach = float(np.max(np.abs(zz))) if np.all(np.isfinite(zz)) else math.nan
    step = time_step(t)
    loops = compiled()
    if loops is None or not isinstance(step, float) or not (reach < centre_length):
        l1, l2 = centre_length - zz, centre_length + zz
        power = air_power(t, np.concatenate(rows[:2]), np.concatenate([l1, l2]), muscle,
                          temperature=temperature, polytropic_index=polytropic_index,
                          dead_volume=dead_volume, per_muscle=True, axis=-1)
        return (power[:len(zz)] + power[len(zz):]).reshape(shape)
    args = _volume_args(centre_length - reach, centre_length + reach, muscle, dead_volume)
    out = np.empty(zz.shape)
    loops.pair_power(np.ascontiguousarray(zz), np.ascontiguousarray(rows[0]),
                     np.ascontiguousarray(rows[1]), float(centre_length), muscle.geometry.p0,
                     *args, step, float(polytropic_index), R_AIR, temperature, out)
    return out.reshape(shape)


def _as_rows(x, axis):
    """``x`` as C-contiguous rows (k, n), time along the rows."""
    if x.ndim == 1:
        return np.ascontiguousarray(x).reshape(1, -1)
    return np.ascontiguousarray(x.T if axis == 0 else x)


#: Largest spread of the sampling intervals, relative to their mean, for which
#: :func:`time_step` takes a time axis as uniform [-]: the rounding of ``k/fs`` or
#: ``t − t0`` in double precision (≈ 1e-12 for an hour at 10 kHz), far below a real clock's
#: jitter.
UNIFORM_STEP_TOLERANCE = 1e-9


def time_step(time):
    """The sampling interval of a uniform time axis [s], else the axis itself.

    What :func:`numpy.gradient` takes as its spacing: the scalar step when every interval
    equals the mean interval within :data:`UNIFORM_STEP_TOLERANCE` (the central
    differences then need no per-sample weights, and agree with those on the axis to
    rounding), the time stamps otherwise.

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing, n ≥ 2.

    Returns
    -------
    float or ndarray
        Step [s], or ``time`` as an array.

    Examples
    --------
    >>> time_step(np.arange(5) / 1000.0)
    0.001
    >>> time_step([0.0, 0.001, 0.003])
    array([0.   , 0.001, 0.003])
    """
    t = np.asarray(time, dtype=float)
    step = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(np.diff(t) - step)) <= UNIFORM_STEP_TOLERANCE * step:
        return float(step)
    return t


def _summed(power, per_muscle, axis=0):
    if per_muscle or power.ndim == 1:
        return power
    return power.sum(axis=1 if axis == 0 else 0)


def air_power(time, p_gauge, length, muscle: Muscle, *, temperature: float = 293.15,
              polytropic_index: float = 1.0, dead_volume: float = 0.0,
              per_muscle: bool = False, axis: int = 0) -> np.ndarray:
    """Flow power of the air charged into the muscles [W]: P = Σ_i max(ṁ_i, 0)·R·T.

    For isothermal charging this is Σ_i max(d(p_i·V_i)/dt, 0): the absolute pressure times
    the volume flow at the muscle's own state (module notes, item 3).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p_gauge : array_like, shape (n,), (n, k) or (k, n)
        Gauge pressure in each muscle [Pa] (k = 2 for the seat's pair).
    length : array_like, shape like ``p_gauge``
        Length of each muscle [m] (l1 = lm0·(1 − ε0) − z, l2 = lm0·(1 − ε0) + z on the seat).
    muscle : Muscle
        Force law and geometry.
    temperature : float
        Air temperature T [K].
    polytropic_index : float
        Index of the charging process (1 isothermal, 1.4 adiabatic).
    dead_volume : float
        Extra pressurised volume per muscle [m³].
    per_muscle : bool
        Return one column per muscle instead of the sum.
    axis : {0, -1}
        The axis of ``p_gauge`` along which time runs (:func:`mass_flow`).

    Returns
    -------
    ndarray
        Power [W], shape (n,) (or like ``p_gauge`` with ``per_muscle``).
    """
    mdot = mass_flow(time, p_gauge, length, muscle, temperature=temperature,
                     polytropic_index=polytropic_index, dead_volume=dead_volume, axis=axis)
    return _summed(np.maximum(mdot, 0.0) * R_AIR * temperature, per_muscle, axis)


def exergy_factor(supply_pressure: float = DEFAULT_SUPPLY, p0: float = P_ATM) -> float:
    """ln(p_s/p0): exergy per unit flow power of isothermal air at the supply pressure [-].

    Parameters
    ----------
    supply_pressure : float
        Absolute supply pressure p_s [Pa].
    p0 : float
        Atmospheric pressure [Pa].
    """
    if not (math.isfinite(supply_pressure) and supply_pressure > p0):
        raise UsageError(f"supply_pressure must be an absolute pressure above {p0:g} Pa, "
                         f"got {supply_pressure!r}")
    return math.log(supply_pressure / p0)


def air_exergy(time, p_gauge, length, muscle: Muscle, *,
               supply_pressure: float = DEFAULT_SUPPLY, temperature: float = 293.15,
               polytropic_index: float = 1.0, dead_volume: float = 0.0,
               per_muscle: bool = False) -> np.ndarray:
    """Isothermal exergy of the air charged into the muscles [W]: :func:`air_power`·ln(p_s/p0).

    Parameters
    ----------
    time : array_like, shape (n,)
        Time [s], increasing.
    p_gauge : array_like, shape (n,) or (n, k)
        Gauge pressure in each muscle [Pa].
    length : array_like, shape like ``p_gauge``
        Length of each muscle [m].
    muscle : Muscle
        Force law and geometry.
    supply_pressure : float
        Absolute supply pressure p_s [Pa] (default 8 bar gauge).
    temperature : float
        Air temperature T [K].
    polytropic_index : float
        Index of the charging process.
    dead_volume : float
        Extra pressurised volume per muscle [m³].
    per_muscle : bool
        Return one column per muscle instead of the sum.

    Returns
    -------
    ndarray
        Exergy flow [W].
    """
    factor = exergy_factor(supply_pressure, _muscle(muscle).geometry.p0)
    return factor * air_power(time, p_gauge, length, muscle, temperature=temperature,
                              polytropic_index=polytropic_index, dead_volume=dead_volume,
                              per_muscle=per_muscle)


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

    The paper's figure of merit for the air supply ("maximum power",
    docs/model/analysis.md#air-power).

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

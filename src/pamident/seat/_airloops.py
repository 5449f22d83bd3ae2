"""Compiled loops of the air-power measures: the numpy expressions of ``seat/airpower.py``
sample by sample.

A sweep summarises thousands of runs, and the air power of a run — volume from the
tabulated virtual-work integral, central differences of p and V, the charging flow — is
a dozen passes of numpy temporaries over long histories: as much time as the compiled
simulation of the run itself. These loops do the same arithmetic in one pass, in the same
order and without fast-math, so they give the numbers of the numpy expressions to the
last bit (``tests/test_airpower.py`` checks it); without numba the numpy expressions run
(``docs/design.md#speed``). The three loops share their scalar arithmetic
(:func:`volume_at`, :func:`flow_at`).
"""

from __future__ import annotations

import math
from collections import namedtuple

# the loops are called through compiled(); their arguments are airpower's, unchecked here
__all__ = ["compiled", "Loops"]


def volume_at(length, anchor, inv_step, k_lo, cum, v0, v_min, dead):
    """Volume [m³] at one length: max(v0 − cum(l), v_min) + dead.

    The cell and the fraction come from arithmetic on the uniform grid, the fraction taken
    before ``k_lo`` is subtracted (``airpower._interp_uniform``).

    Parameters
    ----------
    length : float
        Muscle length [m].
    anchor : float
        Rest length lm0, where the grid is anchored [m].
    inv_step : float
        Inverse grid step [1/m].
    k_lo : int
        Grid index of the table's first entry (``anchor + k_lo/inv_step``).
    cum : ndarray
        ∫_lm0^l g on the grid, linear in each cell [m³].
    v0 : float
        Rest volume [m³].
    v_min : float
        Floor of the volume [m³].
    dead : float
        Dead volume added [m³].
    """
    u = (length - anchor) * inv_step
    cell = math.floor(u)
    frac = u - cell
    i = min(max(int(cell) - k_lo, 0), cum.size - 2)
    lo = cum[i]
    return max(v0 - (lo + frac * (cum[i + 1] - lo)), v_min) + dead


def flow_at(m, n, p, v, pa0, va0, step, n_index, rt):
    """ṁ = (V·ṗ/n + p·V̇)/(R·T) [kg/s] at sample m of the histories ``p``, ``v`` (length n).

    The derivatives are those of ``numpy.gradient`` on the uniform step (central inside,
    one-sided at the ends) of the change from the first samples ``pa0``, ``va0``.

    Parameters
    ----------
    m : int
        Sample index.
    n : int
        Number of samples (≥ 2).
    p, v : ndarray
        Absolute pressure [Pa] and volume [m³] histories.
    pa0, va0 : float
        Their first samples.
    step : float
        Sampling interval [s].
    n_index : float
        Polytropic index [-].
    rt : float
        R·T [J/kg].
    """
    # neighbours clipped to the record: one step at the ends, two inside (no branch, so
    # that the helper inlines cleanly into the loops)
    hi = min(m + 1, n - 1)
    lo = max(m - 1, 0)
    span = (hi - lo) * step
    dp = ((p[hi] - pa0) - (p[lo] - pa0)) / span
    dv = ((v[hi] - va0) - (v[lo] - va0)) / span
    return (v[m] * dp / n_index + p[m] * dv) / rt


def volume_loop(length, anchor, inv_step, k_lo, cum, v0, v_min, dead, out):
    """:func:`volume_at` of every length of the flat array ``length`` into ``out``.

    Parameters
    ----------
    length : ndarray, 1-D
        Muscle lengths [m].
    anchor, inv_step, k_lo, cum, v0, v_min, dead : float, int or ndarray
        The table and constants of :func:`volume_at`.
    out : ndarray, like ``length``
        Receives the volumes [m³].
    """
    for m in range(length.size):
        out[m] = volume_at(length[m], anchor, inv_step, k_lo, cum, v0, v_min, dead)


def mass_flow_loop(p_abs, vol, step, n_index, rt, out):
    """:func:`flow_at` of every sample of each row (K, n) of ``p_abs``, ``vol`` into ``out``.

    Parameters
    ----------
    p_abs, vol : ndarray, shape (K, n)
        Absolute pressures [Pa] and volumes [m³], time along the rows.
    step, n_index, rt : float
        As in :func:`flow_at`.
    out : ndarray, shape (K, n)
        Receives ṁ [kg/s].
    """
    n_rows, n = p_abs.shape
    for k in range(n_rows):
        p, v = p_abs[k], vol[k]
        for m in range(n):
            out[k, m] = flow_at(m, n, p, v, p[0], v[0], step, n_index, rt)


def pair_power_loop(z, p1, p2, centre, p0, anchor, inv_step, k_lo, cum, v0, v_min, dead,
                    step, n_index, r_air, temperature, out):
    """Flow power of the seat's muscle pair [W] for each run (row) of ``z``, ``p1``, ``p2``.

    Muscle 1 at length ``centre − z``, muscle 2 at ``centre + z``, gauge pressures plus
    ``p0``; each muscle's max(ṁ, 0)·R·T, then their sum: what
    ``airpower.air_power(..., per_muscle=True)`` of the two muscles, summed, gives.

    Parameters
    ----------
    z, p1, p2 : ndarray, shape (K, n)
        Displacement [m] and gauge pressures [Pa] of each run.
    centre : float
        Muscle length with the seat centred [m].
    p0 : float
        Atmospheric pressure [Pa].
    anchor, inv_step, k_lo, cum, v0, v_min, dead : float, int or ndarray
        The volume table and constants of :func:`volume_at`.
    step, n_index : float
        As in :func:`flow_at`.
    r_air : float
        Gas constant of air [J/(kg·K)].
    temperature : float
        Air temperature [K].
    out : ndarray, shape (K, n)
        Receives the power [W].
    """
    n_rows, n = z.shape
    rt = r_air * temperature
    for k in range(n_rows):
        pa1 = p1[k] + p0
        pa2 = p2[k] + p0
        v1 = pa1.copy()
        v2 = pa2.copy()
        for m in range(n):
            v1[m] = volume_at(centre - z[k, m], anchor, inv_step, k_lo, cum, v0, v_min, dead)
            v2[m] = volume_at(centre + z[k, m], anchor, inv_step, k_lo, cum, v0, v_min, dead)
        for m in range(n):
            f1 = flow_at(m, n, pa1, v1, pa1[0], v1[0], step, n_index, rt)
            f2 = flow_at(m, n, pa2, v2, pa2[0], v2[0], step, n_index, rt)
            out[k, m] = max(f1, 0.0) * r_air * temperature + max(f2, 0.0) * r_air * temperature


#: The compiled loops, by name.
Loops = namedtuple("Loops", ["volume", "mass_flow", "pair_power"])

_COMPILED: dict = {}


def compiled():
    """The loops compiled by numba (:data:`Loops`); None without numba."""
    if "loops" not in _COMPILED:
        try:
            import numba
            from numba.extending import register_jitable
        except ImportError:
            _COMPILED["loops"] = None
        else:
            for helper in (volume_at, flow_at):     # callable from the compiled loops
                register_jitable(inline="always")(helper)
            jit = numba.njit(cache=True, nogil=True, error_model="numpy")
            _COMPILED["loops"] = Loops(jit(volume_loop), jit(mass_flow_loop),
                                       jit(pair_power_loop))
    return _COMPILED["loops"]

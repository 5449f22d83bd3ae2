"""Air power: volume by virtual work, charging mass flow, flow power and exergy, 1 s moving average."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, UsageError
from pamident.muscle.models import ExponentialModel, Muscle, MuscleGeometry
from pamident.seat.airpower import (
    MIN_VOLUME_FRACTION,
    R_AIR,
    air_energy,
    air_exergy,
    air_power,
    braid_constants,
    exergy_factor,
    ideal_braid_volume,
    mass_flow,
    muscle_volume,
    peak_moving_average,
    rest_volume,
)
from pamident.units import BAR, P_ATM

GEOM = MuscleGeometry()
M = Muscle()
T = 293.15


def _exact_volume(l, m=M):
    """Closed form of V(lm0) − ∫_lm0^l g for the exponential model (l above ηm·lm0)."""
    p, g = m.params, m.geometry
    k = g.area * ExponentialModel.braid_term(p["beta_m"]) / p["mu_m"]
    prim = lambda x: k * (p["nu_m"] * np.exp((x - p["eta_m"] * g.l_m0) / p["nu_m"]) - x)  # noqa: E731
    return rest_volume(g) - (prim(l) - prim(g.l_m0))


def test_volume_by_virtual_work_matches_the_closed_form_and_grows_on_contraction():
    v0 = muscle_volume(GEOM.l_m0, M)
    assert v0 == pytest.approx(math.pi / 4 * GEOM.d_m**2 * GEOM.l_m0, rel=1e-12)
    l = np.linspace(0.19, 0.255, 60)
    v = muscle_volume(l, M)
    np.testing.assert_allclose(v, _exact_volume(l), rtol=0, atol=1e-7 * v0)
    assert np.all(np.diff(v) < 0)                       # shortening adds volume
    # dV/dl = −F/(p − p0) = −g(l): the virtual-work identity, anywhere on the stroke
    h = 1e-5
    for length in (0.2, 0.225, 0.25):
        dvdl = (muscle_volume(length + h, M) - muscle_volume(length - h, M)) / (2 * h)
        assert dvdl == pytest.approx(-float(M.gain(length)), rel=1e-4)
    assert muscle_volume(GEOM.l_m0, M, dead_volume=1e-5) == pytest.approx(v0 + 1e-5)
    # beyond maximum contraction the force law has no gain: the volume stops growing
    lmin = M.min_length
    assert muscle_volume(lmin - 0.01, M) == pytest.approx(muscle_volume(lmin, M), rel=1e-9)
    # far stretched the law would give V ≤ 0: floored, a small positive volume, no error
    assert muscle_volume(0.3, M) == pytest.approx(MIN_VOLUME_FRACTION * v0)
    with pytest.raises(DataError, match="> 0"):
        muscle_volume(0.0, M)
    with pytest.raises(UsageError, match="force law"):
        muscle_volume(0.25, GEOM)


def test_volume_does_not_depend_on_the_braid_angle_for_the_same_force_law():
    # βm and μm enter the force only as (2/tan²βm − 1)/μm: two muscles with equal ratio
    # pull alike, so their volumes by virtual work are the same
    b1, b2 = math.radians(23.0), math.radians(30.0)
    mu2 = 3.8 * ExponentialModel.braid_term(b2) / ExponentialModel.braid_term(b1)
    m2 = Muscle(params={"beta_m": b2, "mu_m": mu2})
    l = np.linspace(0.2, 0.25, 11)
    np.testing.assert_allclose(muscle_volume(l, m2), muscle_volume(l, M), rtol=1e-12)
    # the ideal braid, by contrast, needs the angle
    assert ideal_braid_volume(0.23, m2) != pytest.approx(ideal_braid_volume(0.23, M))


def test_ideal_braid_volume_agrees_with_the_virtual_work_volume_at_rest_length():
    v0 = rest_volume(GEOM)
    b, n = braid_constants(GEOM)
    assert b == pytest.approx(GEOM.l_m0 / math.cos(math.radians(23)))
    assert ideal_braid_volume(GEOM.l_m0, GEOM) == pytest.approx(v0, rel=1e-12)
    # the shipped force law pulls 0.7 % less than the ideal cylinder at rest length
    h = 1e-5
    slope = (ideal_braid_volume(GEOM.l_m0 + h, GEOM) - ideal_braid_volume(GEOM.l_m0 - h, GEOM)) / (2 * h)
    assert slope == pytest.approx(-float(M.gain(GEOM.l_m0)), rel=0.01)


def test_constant_pressure_and_length_draw_no_power():
    t = np.linspace(0, 3, 301)
    p = np.full((t.size, 2), 1.013 * BAR)
    l = np.full((t.size, 2), GEOM.l_m0)
    assert np.all(air_power(t, p, l, M) == 0.0)


@pytest.mark.parametrize("n_poly", [1.0, 1.4])
def test_pressure_ramp_into_fixed_volume_gives_analytic_mass_and_energy(n_poly):
    t = np.linspace(0.0, 2.0, 2001)
    p = np.interp(t, [0, 0.5, 1.5, 2.0], [1e5, 1e5, 5e5, 5e5])        # gauge, 1 → 5 bar
    l = np.full_like(t, GEOM.l_m0)
    vol = math.pi / 4 * GEOM.d_m**2 * GEOM.l_m0
    mdot = mass_flow(t, p, l, M, polytropic_index=n_poly)
    mass = air_energy(t, mdot)[-1]
    assert mass == pytest.approx(4e5 * vol / (n_poly * R_AIR * T), rel=1e-3)
    ps = P_ATM + 8 * BAR
    flow = air_power(t, p, l, M, polytropic_index=n_poly)
    assert air_energy(t, flow)[-1] == pytest.approx(mass * R_AIR * T, rel=1e-3)
    exergy = air_exergy(t, p, l, M, supply_pressure=ps, polytropic_index=n_poly)
    assert air_energy(t, exergy)[-1] == pytest.approx(mass * R_AIR * T * math.log(ps / P_ATM),
                                                      rel=1e-3)
    # during the ramp the flow power is constant, Δp·V/Δt/n; the exergy ln(ps/pa) times that
    mid = (t > 0.7) & (t < 1.3)
    np.testing.assert_allclose(flow[mid], 4e5 * vol / n_poly, rtol=1e-9)
    np.testing.assert_allclose(exergy[mid], flow[mid] * exergy_factor(ps), rtol=1e-12)
    assert exergy_factor(ps) == pytest.approx(math.log(9.01325 / 1.01325))


def test_exhausting_costs_the_supply_nothing():
    t = np.linspace(0, 1, 101)
    p = np.linspace(6e5, 0.0, t.size)
    l = np.full_like(t, GEOM.l_m0)
    assert np.all(mass_flow(t, p, l, M) < 0)
    assert np.all(air_power(t, p, l, M) == 0.0)


def test_contraction_at_constant_pressure_draws_p_dV():
    t = np.linspace(0, 1, 1001)
    l = np.linspace(GEOM.l_m0, GEOM.l_m0 - 0.02, t.size)
    p = np.full_like(t, 3e5)
    dv = muscle_volume(l[-1], M) - muscle_volume(l[0], M)
    for n_poly in (1.0, 1.4):   # no pressure change: the process index does not matter
        mass = air_energy(t, mass_flow(t, p, l, M, polytropic_index=n_poly))[-1]
        assert mass == pytest.approx((3e5 + P_ATM) * dv / (R_AIR * T), rel=1e-6)


def test_pair_sum_and_per_muscle():
    t = np.linspace(0, 2, 401)
    z = 0.01 * np.sin(2 * np.pi * 2 * t)
    p = np.column_stack([2e5 + 1e5 * np.sin(2 * np.pi * 2 * t), 2e5 - 1e5 * np.sin(2 * np.pi * 2 * t)])
    l = np.column_stack([GEOM.l_m0 - z, GEOM.l_m0 + z])
    each = air_power(t, p, l, M, per_muscle=True)
    assert each.shape == (t.size, 2)
    np.testing.assert_allclose(air_power(t, p, l, M), each.sum(axis=1))
    assert np.all(each >= 0) and each.max() > 0


def test_moving_average_of_known_signals():
    t = np.linspace(0, 10, 10001)
    pulse = np.where((t >= 2) & (t <= 4), 100.0, 0.0)
    assert peak_moving_average(t, pulse) == pytest.approx(100.0, rel=1e-3)
    short = np.where((t >= 2) & (t <= 2.5), 100.0, 0.0)
    assert peak_moving_average(t, short) == pytest.approx(50.0, rel=2e-3)
    # a 1 Hz sinusoid averages to its mean over any 1 s window
    wave = 30.0 * (1 + np.sin(2 * np.pi * t))
    assert peak_moving_average(t, wave) == pytest.approx(30.0, rel=1e-5)
    assert peak_moving_average(t, wave, window=0.5) == pytest.approx(30 + 60 / np.pi, rel=1e-4)
    with pytest.raises(DataError, match="shorter than"):
        peak_moving_average(t[:100], wave[:100])
    with pytest.raises(UsageError):
        peak_moving_average(t, wave, window=0)


@given(st.floats(0.2, 3.0), st.floats(1.0, 50.0))
def test_moving_average_never_exceeds_the_peak_and_reaches_the_mean_of_a_constant(w, level):
    t = np.linspace(0, 5, 501)
    sig = level * (1 + 0.5 * np.sin(2 * np.pi * 0.7 * t))
    peak = peak_moving_average(t, sig, window=w)
    assert level * 0.5 - 1e-9 <= peak <= sig.max() + 1e-9
    assert peak_moving_average(t, np.full_like(t, level), window=w) == pytest.approx(level)


def test_bad_inputs():
    t = np.linspace(0, 1, 11)
    with pytest.raises(DataError, match="do not match"):
        air_power(t, np.zeros((11, 2)), np.full((11, 3), 0.25), M)
    with pytest.raises(DataError, match="samples"):
        air_power(t, np.zeros(12), np.full(12, 0.25), M)
    with pytest.raises(UsageError, match="supply_pressure"):
        air_exergy(t, np.zeros(11), np.full(11, 0.25), M, supply_pressure=5e4)
    with pytest.raises(DataError, match="increase"):
        air_power(t[::-1], np.zeros(11), np.full(11, 0.25), M)


def test_uniform_time_step_gives_the_flow_of_the_general_gradient():
    """The scalar step of a uniform axis and np.gradient on the stamps agree to rounding;
    an axis with a real gap keeps the stamps."""
    from pamident.seat.airpower import time_step

    fs = 1000.0
    t = np.arange(20_001) / fs
    assert time_step(t) == pytest.approx(1 / fs, rel=1e-15)
    assert isinstance(time_step(t - 3.7), float)
    jagged = t.copy()
    jagged[100:] += 2e-4                                   # a 0.2 ms gap: not uniform
    assert isinstance(time_step(jagged), np.ndarray)
    rng = np.random.default_rng(3)
    p = 2e5 + 1e5 * np.sin(2 * np.pi * 1.3 * t)[:, None] + 1e3 * rng.standard_normal((t.size, 2))
    z = 0.01 * np.sin(2 * np.pi * 0.7 * t)
    l = np.column_stack([0.22 - z, 0.22 + z])
    fast = mass_flow(t, p, l, M)
    p_abs = p + GEOM.p0
    vol = muscle_volume(l, M)
    dp = np.gradient(p_abs - p_abs[:1], t, axis=0)
    dv = np.gradient(vol - vol[:1], t, axis=0)
    general = (vol * dp + p_abs * dv) / (R_AIR * T)
    scale = np.max(np.abs(general))
    np.testing.assert_allclose(fast, general, rtol=1e-9, atol=1e-11 * scale)


def test_volume_interpolation_equals_np_interp_on_the_anchored_grid():
    """The arithmetic cell lookup gives np.interp's values on the same grid (to rounding),
    and a length's volume does not depend on the other lengths of the call."""
    from pamident.seat.airpower import VOLUME_STEP

    l = np.random.default_rng(1).uniform(0.17, 0.27, 5000)
    k_lo = int(math.floor((l.min() - GEOM.l_m0) / VOLUME_STEP))
    k_hi = int(math.ceil((l.max() - GEOM.l_m0) / VOLUME_STEP))
    grid = GEOM.l_m0 + VOLUME_STEP * np.arange(k_lo, k_hi + 1)
    v_grid = muscle_volume(grid, M)
    np.testing.assert_allclose(muscle_volume(l, M), np.interp(l, grid, v_grid), rtol=1e-12)
    alone = np.array([muscle_volume(x, M) for x in l[:50]])
    np.testing.assert_array_equal(muscle_volume(l[:50], M), alone)


def test_compiled_loops_give_the_numpy_expressions_to_the_last_bit(monkeypatch):
    """The compiled volume and flow (seat/_airloops.py) against the numpy expressions they
    replace, on rows and columns, one and two muscles, with a dead volume and n = 1.4;
    time along axis 0 or -1 gives the same flow."""
    from pamident.seat import _airloops

    if _airloops.compiled() is None:
        pytest.skip("numba is not installed: only the numpy expressions run")
    rng = np.random.default_rng(11)
    t = np.arange(3001) / 500.0
    p = 2e5 + 1e5 * np.sin(2 * np.pi * 0.9 * t)[:, None] + 2e3 * rng.standard_normal((t.size, 3))
    z = 0.012 * np.sin(2 * np.pi * 0.5 * t)[:, None] + 1e-4 * rng.standard_normal((t.size, 3))
    l = 0.22 + z
    cases = [dict(), dict(dead_volume=2e-6, polytropic_index=1.4)]
    compiled = [(muscle_volume(l, M, dead_volume=c.get("dead_volume", 0.0)),
                 mass_flow(t, p, l, M, **c), mass_flow(t, p.T, l.T, M, axis=-1, **c),
                 mass_flow(t, p[:, 0], l[:, 0], M, **c)) for c in cases]
    two = mass_flow(t[:2], p[:2], l[:2], M)       # one-sided differences at both ends
    monkeypatch.setitem(_airloops._COMPILED, "loops", None)
    for c, (vol, cols, rows, one) in zip(cases, compiled):
        np.testing.assert_array_equal(vol, muscle_volume(l, M, dead_volume=c.get("dead_volume", 0.0)))
        np.testing.assert_array_equal(cols, mass_flow(t, p, l, M, **c))
        np.testing.assert_array_equal(rows, mass_flow(t, p.T, l.T, M, axis=-1, **c))
        np.testing.assert_array_equal(rows, cols.T)
        np.testing.assert_array_equal(one, cols[:, 0])
    np.testing.assert_array_equal(two, mass_flow(t[:2], p[:2], l[:2], M))


def test_pair_power_is_the_sum_of_the_two_muscles_to_the_last_bit(monkeypatch):
    """The seat's pair (compiled, one pass per run) against air_power of the two muscles at
    lc ∓ z summed, for K runs and for one; without numba the same numbers."""
    from pamident.seat import _airloops
    from pamident.seat.airpower import pair_air_power

    rng = np.random.default_rng(4)
    t = np.arange(4001) / 1000.0
    z = 0.015 * np.sin(2 * np.pi * rng.uniform(0.5, 3, (3, 1)) * t) + 1e-4 * rng.standard_normal((3, t.size))
    p1 = 3e5 + 2e5 * np.sin(2 * np.pi * 1.1 * t + rng.uniform(0, 6, (3, 1)))
    p2 = 3e5 - 2e5 * np.sin(2 * np.pi * 0.8 * t + rng.uniform(0, 6, (3, 1)))
    lc = 0.19
    both = air_power(t, np.concatenate([p1, p2]), np.concatenate([lc - z, lc + z]), M,
                     per_muscle=True, axis=-1)
    expected = both[:3] + both[3:]
    fast = pair_air_power(t, p1, p2, z, M, lc)
    np.testing.assert_array_equal(fast, expected)
    np.testing.assert_array_equal(pair_air_power(t, p1[1], p2[1], z[1], M, lc), expected[1])
    assert np.all(fast >= 0) and fast.max() > 1.0
    monkeypatch.setitem(_airloops._COMPILED, "loops", None)
    np.testing.assert_array_equal(pair_air_power(t, p1, p2, z, M, lc), expected)
    with pytest.raises(DataError, match="non-finite"):
        pair_air_power(t, np.where(t > 1, np.nan, p1), p2, z, M, lc)

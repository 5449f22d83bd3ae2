"""Air power: volume model, charging mass flow, isothermal air power, 1 s moving average."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, UsageError
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.seat.airpower import (
    R_AIR,
    air_energy,
    air_power,
    braid_constants,
    mass_flow,
    muscle_volume,
    peak_moving_average,
)
from pamident.units import BAR, P_ATM

GEOM = MuscleGeometry()
T = 293.15


def test_volume_matches_the_cylinder_at_rest_and_grows_on_contraction():
    v0 = muscle_volume(GEOM.l_m0, GEOM)
    assert v0 == pytest.approx(math.pi / 4 * GEOM.d_m**2 * GEOM.l_m0, rel=1e-12)
    b, n = braid_constants(GEOM)
    assert b == pytest.approx(GEOM.l_m0 / math.cos(math.radians(23)))
    l = np.linspace(0.2, 0.27, 50)
    v = muscle_volume(l, GEOM)
    # ideal braid: V' = (b² − 3l²)/(4πn²) < 0 above b/√3 (shortening adds volume)
    assert np.all(np.diff(v) < 0)
    assert muscle_volume(b / math.sqrt(3), GEOM) > muscle_volume(b / math.sqrt(3) * 1.01, GEOM)
    assert muscle_volume(GEOM.l_m0, GEOM, dead_volume=1e-5) == pytest.approx(v0 + 1e-5)
    # stretched past the straight-fibre limit: clipped, a small positive volume, no error
    v_long = muscle_volume(np.array([b, 0.3]), GEOM)
    assert np.all(v_long > 0) and v_long[0] == v_long[1] < 0.02 * v0
    with pytest.raises(DataError, match="> 0"):
        muscle_volume(0.0, GEOM)


def test_volume_uses_the_muscle_braid_angle():
    m = Muscle(params={"beta_m": math.radians(30)})
    assert braid_constants(m)[0] == pytest.approx(GEOM.l_m0 / math.cos(math.radians(30)))
    # same volume at rest regardless of angle (calibration), different elsewhere
    assert muscle_volume(GEOM.l_m0, m) == pytest.approx(muscle_volume(GEOM.l_m0, GEOM))
    assert muscle_volume(0.23, m) != pytest.approx(muscle_volume(0.23, GEOM))


def test_constant_pressure_and_length_draw_no_power():
    t = np.linspace(0, 3, 301)
    p = np.full((t.size, 2), 1.013 * BAR)
    l = np.full((t.size, 2), GEOM.l_m0)
    assert np.all(air_power(t, p, l, GEOM) == 0.0)


@pytest.mark.parametrize("n_poly", [1.0, 1.4])
def test_pressure_ramp_into_fixed_volume_gives_analytic_mass_and_energy(n_poly):
    t = np.linspace(0.0, 2.0, 2001)
    p = np.interp(t, [0, 0.5, 1.5, 2.0], [1e5, 1e5, 5e5, 5e5])        # gauge, 1 → 5 bar
    l = np.full_like(t, GEOM.l_m0)
    vol = math.pi / 4 * GEOM.d_m**2 * GEOM.l_m0
    mdot = mass_flow(t, p, l, GEOM, polytropic_index=n_poly)
    mass = air_energy(t, mdot)[-1]
    assert mass == pytest.approx(4e5 * vol / (n_poly * R_AIR * T), rel=1e-3)
    ps = P_ATM + 8 * BAR
    energy = air_energy(t, air_power(t, p, l, GEOM, supply_pressure=ps,
                                     polytropic_index=n_poly))[-1]
    assert energy == pytest.approx(mass * R_AIR * T * math.log(ps / P_ATM), rel=1e-3)
    # during the ramp the isothermal power is constant: Δp·V/Δt·ln(ps/pa)/n
    mid = (t > 0.7) & (t < 1.3)
    power = air_power(t, p, l, GEOM, supply_pressure=ps, polytropic_index=n_poly)
    np.testing.assert_allclose(power[mid], 4e5 * vol * math.log(ps / P_ATM) / n_poly, rtol=1e-9)


def test_exhausting_costs_the_supply_nothing():
    t = np.linspace(0, 1, 101)
    p = np.linspace(6e5, 0.0, t.size)
    l = np.full_like(t, GEOM.l_m0)
    assert np.all(mass_flow(t, p, l, GEOM) < 0)
    assert np.all(air_power(t, p, l, GEOM) == 0.0)


def test_contraction_at_constant_pressure_draws_p_dV():
    t = np.linspace(0, 1, 1001)
    l = np.linspace(GEOM.l_m0, GEOM.l_m0 - 0.02, t.size)
    p = np.full_like(t, 3e5)
    dv = muscle_volume(l[-1], GEOM) - muscle_volume(l[0], GEOM)
    for n_poly in (1.0, 1.4):   # no pressure change: the process index does not matter
        mass = air_energy(t, mass_flow(t, p, l, GEOM, polytropic_index=n_poly))[-1]
        assert mass == pytest.approx((3e5 + P_ATM) * dv / (R_AIR * T), rel=1e-6)


def test_pair_sum_and_per_muscle():
    t = np.linspace(0, 2, 401)
    z = 0.01 * np.sin(2 * np.pi * 2 * t)
    p = np.column_stack([2e5 + 1e5 * np.sin(2 * np.pi * 2 * t), 2e5 - 1e5 * np.sin(2 * np.pi * 2 * t)])
    l = np.column_stack([GEOM.l_m0 - z, GEOM.l_m0 + z])
    each = air_power(t, p, l, GEOM, per_muscle=True)
    assert each.shape == (t.size, 2)
    np.testing.assert_allclose(air_power(t, p, l, GEOM), each.sum(axis=1))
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
        air_power(t, np.zeros((11, 2)), np.full((11, 3), 0.25), GEOM)
    with pytest.raises(DataError, match="samples"):
        air_power(t, np.zeros(12), np.full(12, 0.25), GEOM)
    with pytest.raises(UsageError, match="supply_pressure"):
        air_power(t, np.zeros(11), np.full(11, 0.25), GEOM, supply_pressure=5e4)
    with pytest.raises(DataError, match="increase"):
        air_power(t[::-1], np.zeros(11), np.full(11, 0.25), GEOM)

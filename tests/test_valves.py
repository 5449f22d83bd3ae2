"""Eq. 6 voltage map, valve saturation and the exactly discretised first-order lag."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import UsageError
from pamident.seat.valves import ValveParams, pressure_to_voltage, valve_response, valve_target
from pamident.units import BAR, P_ATM


def test_eq6_set_level_and_limits():
    v = ValveParams()
    # absolute p0 -> 1.01325 V -> the valve delivers 1.01325 bar gauge (the set level)
    assert float(pressure_to_voltage(P_ATM, v)) == pytest.approx(1.01325)
    assert float(valve_target(pressure_to_voltage(P_ATM, v), v)) == pytest.approx(P_ATM)
    np.testing.assert_allclose(pressure_to_voltage([-1e5, 12e5], v), [0.0, 10.0])
    np.testing.assert_allclose(valve_target([-1.0, 9.5], v), [0.0, 8 * BAR])


@given(st.floats(0.0, 7.9e5))
def test_voltage_map_round_trip_inside_the_range(p):
    v = ValveParams()
    assert float(valve_target(pressure_to_voltage(p, v), v)) == pytest.approx(p, rel=1e-12, abs=1e-9)


def test_step_response_is_the_exact_exponential():
    v = ValveParams(tau=0.03)
    fs = 1000.0
    u = np.full(200, 5.0)
    p = valve_response(u, fs, v, p_initial=0.0)
    t = np.arange(200) / fs
    np.testing.assert_allclose(p, 5 * BAR * (1 - np.exp(-t / 0.03)), rtol=1e-12, atol=1e-6)


def test_lag_is_independent_of_the_sampling_rate():
    v = ValveParams(tau=0.02)
    u_slow = np.r_[np.zeros(10), np.full(90, 3.0)]
    p_slow = valve_response(u_slow, 1000.0, v)
    p_fast = valve_response(np.repeat(u_slow, 10), 10_000.0, v)
    np.testing.assert_allclose(p_fast[::10], p_slow, rtol=1e-10, atol=1e-6)


def test_dead_time_shifts_the_response():
    fs = 1000.0
    u = np.r_[np.zeros(20), np.full(80, 2.0)]
    p0 = valve_response(u, fs, ValveParams())
    p_dead = valve_response(u, fs, ValveParams(dead_time=0.012))
    np.testing.assert_allclose(p_dead[12:], p0[:-12])
    assert np.all(p_dead[:32] == 0.0)


def test_instant_valve():
    p = valve_response([0.0, 4.0, 4.0], 100.0, ValveParams(tau=0.0))
    np.testing.assert_allclose(p, [0.0, 0.0, 4 * BAR])


@pytest.mark.parametrize("kw", [{"km": 0.0}, {"tau": -0.01}, {"dead_time": float("inf")}])
def test_bad_params(kw):
    with pytest.raises(UsageError):
        ValveParams(**kw)


def test_bad_rate():
    with pytest.raises(UsageError):
        valve_response([1.0, 2.0], 0.0)

"""Closed-loop plant simulator: numerics, physics, consistency with the chain modules, I/O."""

import json

import numpy as np
import pandas as pd
import pytest
import scipy.signal as ss

from pamident.errors import DataError, DataWarning, UsageError
from pamident.io.timeseries import read_timeseries
from pamident.muscle.models import Muscle
from pamident.seat.control_law import command_pressures, desired_force, split_force
from pamident.seat.controller import dac_output, get_profile
from pamident.seat.mounting import Mounting
from pamident.seat.passive import PassiveParams, passive_force
from pamident.seat.plant import (
    PlatformMotion,
    band_limited_noise,
    gain_table,
    numba_available,
    simulate,
)
from pamident.seat.synthetic import SYNTHETIC_TRUTH
from pamident.seat.valves import ValveParams, pressure_to_voltage, valve_response
from pamident.units import P_ATM

MUSCLE = Muscle()
PASSIVE = PassiveParams()


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def _bandpass_rms(x, fs, lo=1.0, hi=10.0):
    sos = ss.butter(4, [lo, hi], "bandpass", fs=fs, output="sos")
    return _rms(ss.sosfiltfilt(sos, x))


def _peak_frequency(res, lo=0.6, hi=6.0):
    nper = int(20 * res.fs)  # 0.05 Hz resolution
    f, pxy = ss.csd(res.platform_acc, res.body_acc, fs=res.fs, nperseg=nper)
    _, pxx = ss.welch(res.platform_acc, fs=res.fs, nperseg=nper)
    sel = (f > lo) & (f < hi)
    return float(f[sel][np.argmax(np.abs(pxy[sel] / pxx[sel]))])


@pytest.fixture(scope="module")
def broadband():
    return band_limited_noise(120.0, 1000.0, (0.5, 8.0), 0.6, seed=11)


@pytest.fixture(scope="module")
def em5():
    from pamident.signals.excitation import synthesize

    return synthesize("EM5", 30.0, seed=4)


# -- numerics ---------------------------------------------------------------------------

def test_linear_system_matches_lsim():
    """Friction off, muscles vented, inside the free stroke: a linear 1-DOF with an exact answer."""
    passive = PassiveParams(fd0=0.0, c=300.0)
    m = band_limited_noise(20.0, 1000.0, (0.5, 15.0), 0.5, seed=3)
    res = simulate(m, passive=passive, controller="vented")
    assert np.max(np.abs(res.z)) < passive.zb
    k, c, m1 = passive.kc, passive.c, passive.m1
    # body acceleration / platform acceleration = (c s + k)/(m s² + c s + k); lsim's
    # default linear input interpolation is what the simulator assumes between samples
    _, y, _ = ss.lsim(([c, k], [m1, c, k]), m.acceleration, m.time)
    assert _rms(res.body_acc - y) < 1e-4 * _rms(y)


@pytest.mark.parametrize("controller", ["atmega328p", "passive"])
def test_halving_the_step_changes_body_rms_below_one_percent(em5, controller):
    # Uncontrolled at the full ISO level, the seat slams its progressive buffers; that impact
    # sequence is chaotic (runs at 10 and 20 kHz part after 2–4 s and the impact-dominated
    # rms differs by 10–20 %), so the passive seat's numerics are checked with the linear
    # buffers of the synthetic passive test; the controlled seat with the default ones.
    passive = SYNTHETIC_TRUTH if controller == "passive" else None
    a = simulate(em5, controller=controller, passive=passive, internal_rate=10_000.0)
    b = simulate(em5, controller=controller, passive=passive, internal_rate=20_000.0)
    assert b.internal_rate == 2 * a.internal_rate
    assert abs(_rms(b.body_acc) / _rms(a.body_acc) - 1) < 0.01


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_numba_and_numpy_engines_agree():
    m = band_limited_noise(1.5, 1000.0, (0.5, 20.0), 1.5, seed=8)
    a = simulate(m, controller="atmega328p", seed=3, engine="numba")
    b = simulate(m, controller="atmega328p", seed=3, engine="numpy")
    assert (a.engine, b.engine) == ("numba", "numpy")
    for name in ("z", "body_acc", "p1", "p2", "u1", "u2", "force_demand", "z_measured"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-12)


def test_gain_table_error_is_small():
    z, g1, g2, info = gain_table(MUSCLE, PASSIVE.zb)
    # the default seat mounts its muscles pre-contracted: g1 = g(lm0·(1 − ε0) − z)
    eps = Mounting().contraction
    np.testing.assert_allclose(g1, MUSCLE.gain(MUSCLE.geometry.l_m0 * (1 - eps) - z))
    np.testing.assert_allclose(g2, MUSCLE.gain(MUSCLE.geometry.l_m0 * (1 - eps) + z))
    _, g1_rest, _, _ = gain_table(MUSCLE, PASSIVE.zb, mounting=Mounting(contraction=0.0))
    np.testing.assert_allclose(g1_rest, MUSCLE.gain(MUSCLE.geometry.l_m0 - z))
    assert info["max_error_rel_to_g_lm0"] < 1e-6
    assert z[0] <= -(PASSIVE.zb + 0.04) and z[-1] >= PASSIVE.zb + 0.04


# -- consistency with the chain modules ---------------------------------------------------

def test_equation_of_motion_holds_at_every_output(em5):
    res = simulate(em5, controller="crio9074")
    zdot = res.body_vel - res.platform_vel
    lhs = res.passive.m1 * res.body_acc
    rhs = passive_force(res.z, zdot, res.passive) + res.force_achieved
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-6)
    l1, l2 = res.lengths                      # lm0·(1 − ε0) ∓ z, the seat's mounting
    assert res.seat.mounting.contraction > 0
    exact = MUSCLE.force(res.p1 + P_ATM, l1) - MUSCLE.force(res.p2 + P_ATM, l2)
    np.testing.assert_allclose(res.force_achieved, exact, rtol=1e-6, atol=1e-3)


def test_controller_output_is_the_chain_of_array_functions(em5):
    prof = get_profile("atmega328p", jitter=0.0)
    valve = ValveParams()
    res = simulate(em5, controller=prof, valve=valve)
    f = desired_force(res.vel_measured, res.z_measured, res.gains)
    split = split_force(f)
    cmd = command_pressures(split.fax1, split.fax2, res.z_measured, MUSCLE, res.seat.mounting)
    u1 = dac_output(pressure_to_voltage(cmd.p1, valve), prof)
    u2 = dac_output(pressure_to_voltage(cmd.p2, valve), prof)
    # latency one sample: the output applied at t_k was computed from the reading at t_(k-1)
    for rec, calc in ((res.u1, u1), (res.u2, u2)):
        diff = np.abs(rec[1:] - calc[:-1])
        assert np.max(diff) <= prof.dac_lsb * 1.001
        assert np.mean(diff < 1e-9) > 0.999
    np.testing.assert_allclose(res.force_demand[1:], f[:-1], rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("dead_time", [0.0, 0.005])
def test_pressures_follow_the_valve_model(em5, dead_time):
    valve = ValveParams(dead_time=dead_time)
    res = simulate(em5, controller=get_profile("atmega328p", jitter=0.0), valve=valve)
    for p, u in ((res.p1, res.u1), (res.p2, res.u2)):
        np.testing.assert_allclose(p, valve_response(u, res.fs, valve, p_initial=p[0]),
                                   rtol=1e-9, atol=1e-3)


# -- physics -------------------------------------------------------------------------------

def test_passive_seat_resonates_near_2_hz(broadband):
    res = simulate(broadband, controller="passive")
    # linearised stiffness: springs + both muscles at the set level (p0 gauge)
    dl = 1e-6
    slope = (MUSCLE.gain(0.25 + dl) - MUSCLE.gain(0.25 - dl)) / (2 * dl)
    k_lin = PASSIVE.kc + 2 * P_ATM * float(slope)
    f_lin = np.sqrt(k_lin / PASSIVE.m1) / (2 * np.pi)
    assert 1.8 < f_lin < 2.0
    f_sim = _peak_frequency(res)
    assert abs(f_sim - f_lin) < 0.12 * f_lin
    vented = simulate(broadband, controller="vented")
    assert _peak_frequency(vented) < 0.85 * f_sim  # springs only: near 1.4 Hz


def test_active_control_beats_passive_in_1_to_10_hz(broadband):
    active = simulate(broadband, controller="atmega328p")
    passive = simulate(broadband, controller="passive")
    ratio = _bandpass_rms(active.body_acc, active.fs) / _bandpass_rms(passive.body_acc, passive.fs)
    assert ratio < 0.7


def test_strong_low_frequency_input_hits_the_bumpers():
    from pamident.signals.excitation import synthesize

    em3 = synthesize("EM3", 60.0, seed=1)
    res = simulate(em3, controller="atmega328p")
    s = res.summary()
    assert 18.0 < s["max_abs_z_mm"] < 32.0
    assert s["endstop_contacts"] >= 5
    assert 0 < s["time_in_contact_s"] < 0.3 * s["duration_s"]
    passive = simulate(em3, controller="passive").summary()
    assert passive["time_in_contact_s"] > s["time_in_contact_s"]


def test_atmega_and_crio_close_but_not_identical(em5):
    a = simulate(em5, controller="atmega328p").summary()
    c = simulate(em5, controller="crio9074").summary()
    rel = abs(a["body_aw_mps2"] / c["body_aw_mps2"] - 1)
    assert 1e-6 < rel < 0.03


def test_ten_bit_quantisation_visible_in_atmega_readings(em5):
    atm = simulate(em5, controller="atmega328p")
    crio = simulate(em5, controller="crio9074")
    step = atm.profile.z_resolution
    codes = (atm.z_measured - atm.profile.z_range[0]) / step
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-6)
    smallest = lambda x: np.min(np.diff(np.unique(x)))  # noqa: E731
    assert smallest(atm.z_measured) == pytest.approx(step, rel=1e-6)
    assert smallest(crio.z_measured) < step / 30
    # the control voltage moves in steps: far fewer distinct values than samples
    assert np.unique(atm.u1).size < 0.3 * np.unique(crio.u1).size
    # what if the board had a 12-bit ADC? four times finer readings
    atm12 = simulate(em5, controller=get_profile("atmega328p", adc_bits=12))
    assert smallest(atm12.z_measured) == pytest.approx(step / 4, rel=1e-6)


@pytest.mark.parametrize("controller, level", [("passive", P_ATM), ("vented", 0.0)])
def test_profiles_without_control_use_no_air(em5, controller, level):
    res = simulate(em5, controller=controller)
    np.testing.assert_allclose(res.p1, level)
    np.testing.assert_allclose(res.p2, level)
    assert np.all(res.air_power == 0.0)
    assert res.summary()["peak_air_power_W"] == 0.0


@pytest.mark.parametrize("controller, tol", [("passive", 1e-12), ("ideal", 1e-12),
                                             ("atmega328p", 2e-4)])
def test_zero_input_keeps_the_seat_centred(controller, tol):
    n = 5001
    still = PlatformMotion(np.arange(n) / 1000.0, np.zeros(n), np.zeros(n), 1000.0)
    res = simulate(still, controller=controller, seed=1)
    assert np.max(np.abs(res.z)) < tol
    assert abs(np.mean(res.z)) < tol / 2


# -- result and input handling ------------------------------------------------------------

def test_result_round_trip_and_summary(tmp_path, em5):
    res = simulate(em5, controller="atmega328p", seed=7)
    path = res.to_csv(tmp_path / "sim.csv")
    meta, frame = read_timeseries(path, require=["body_acc_mps2", "p1_bar", "u2_V"])
    np.testing.assert_allclose(frame["displacement_mm"], res.z * 1e3, rtol=1e-7, atol=1e-9)
    assert json.loads(meta["gains"]) == {"ka1": 600.0, "ka2": 900.0}
    assert json.loads(meta["controller"])["adc_bits"] == 10
    d = res.to_dict()
    json.dumps(d, allow_nan=True)
    s = d["summary"]
    assert s["weighting"] == "Wd" and s["seat"] == pytest.approx(s["body_aw_mps2"] / s["platform_aw_mps2"])
    assert d["parameters"]["seed"] == 7 and "atmega328p" in str(res)
    fig = res.plot(t_range=(0, 5))
    assert len(fig.axes) == 4
    import matplotlib.pyplot as plt

    plt.close(fig.figure)


def test_frame_input_without_velocity_is_integrated(em5):
    frame = pd.DataFrame({"time_s": em5.time, "platform_acc_mps2": em5.acceleration})
    a = simulate(frame, controller="ideal")
    b = simulate(em5, controller="ideal")
    assert "integrated" in a.source["velocity"]
    assert _rms(a.body_acc - b.body_acc) < 1e-3 * _rms(b.body_acc)


def test_leaving_the_gain_grid_is_reported():
    soft = PassiveParams(kb=500.0, kb3=0.0, cb=0.0)  # bumpers too soft to stop a hard push
    n = 3001
    t = np.arange(n) / 1000.0
    push = PlatformMotion(t, np.where(t < 1.0, 30.0, 0.0), np.minimum(t, 1.0) * 30.0, 1000.0)
    with pytest.warns(DataWarning, match="tabulated stroke"):
        res = simulate(push, passive=soft, controller="vented")
    assert np.max(np.abs(res.z)) > soft.zb + 0.05 and res.notes


def test_bad_inputs():
    m = band_limited_noise(1.0, 1000.0, seed=0)
    with pytest.raises(UsageError):
        simulate(m, engine="fortran")
    with pytest.raises(UsageError):
        simulate(m, controller=get_profile("crio9074", rate=5000.0), internal_rate=2000.0)
    with pytest.raises(UsageError):
        simulate([1, 2, 3])
    with pytest.raises(UsageError):
        simulate(m, seed=-1)
    bad = PlatformMotion(m.time, np.where(m.time > 0.5, np.nan, m.acceleration), m.velocity, m.fs)
    with pytest.raises(DataError):
        simulate(bad)
    with pytest.raises(DataError):
        simulate(pd.DataFrame({"time_s": [0.0, 0.001], "acc": [0.0, 1.0]}))


def test_a_run_too_long_for_memory_is_refused_before_allocating():
    import numpy as np

    from pamident.errors import UsageError
    from pamident.seat.plant import MAX_STEPS, PlatformMotion, simulate

    fs = 100.0
    n = 2000
    t = np.arange(n) / fs
    platform = PlatformMotion(t, np.zeros(n), np.zeros(n), fs)
    rate = 1.05 * MAX_STEPS / (t[-1])  # just over the limit
    with pytest.raises(UsageError, match="internal steps"):
        simulate(platform, controller="ideal", internal_rate=rate)


def test_a_muscle_rated_below_8_bar_is_kept_within_its_rating():
    from pamident.muscle.models import Muscle, MuscleGeometry
    from pamident.seat.plant import simulate
    from pamident.signals.excitation import synthesize
    from pamident.units import BAR

    weak = Muscle(geometry=MuscleGeometry(p_max_gauge=4.0 * BAR))
    em3 = synthesize("EM3", duration=20.0, fs=500.0, seed=2)
    res = simulate(em3, muscle=weak, controller="crio9074", seed=2)
    assert max(res.p1.max(), res.p2.max()) <= 4.0 * BAR * (1 + 1e-9)
    # and the demand did reach the rating: the limit, not a weak input, bounds it
    assert max(res.p1.max(), res.p2.max()) > 3.9 * BAR

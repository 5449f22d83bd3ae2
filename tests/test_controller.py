"""Controller hardware profiles: the signal chain and the orderings the paper reports."""

import numpy as np
import pytest
import scipy.signal as ss
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import UsageError
from pamident.seat.controller import (
    PROFILES,
    adc_read,
    dac_output,
    get_profile,
    measure,
    reading_to_value,
    sensor_voltage,
)
from pamident.seat.plant import band_limited_noise, simulate

ATM = PROFILES["atmega328p"]
CRIO = PROFILES["crio9074"]


def test_shipped_profiles():
    assert set(PROFILES) == {"atmega328p", "crio9074", "ideal", "passive", "vented"}
    assert ATM.adc_bits == 10 and ATM.dac_bits == 12 and ATM.amp_gain == 2.0
    assert CRIO.adc_bits == 16 and CRIO.rate > ATM.rate
    assert not PROFILES["passive"].uses_air and not PROFILES["vented"].uses_air
    # Atmega: 10 V sensor span over a 1:2 divider onto a 5 V, 10-bit ADC -> 100 mm / 1024
    assert ATM.z_resolution == pytest.approx(0.1 / 1024)
    assert ATM.dac_lsb == pytest.approx(10.0 / 4096)


def test_what_if_overrides():
    p = get_profile("atmega328p", adc_bits=12, rate=2000.0)
    assert p.z_resolution == pytest.approx(ATM.z_resolution / 4)
    assert p.period == pytest.approx(0.5e-3) and p.name == "atmega328p*"
    assert PROFILES["atmega328p"].adc_bits == 10  # the shipped profile is untouched
    with pytest.raises(UsageError):
        get_profile("arduino")
    with pytest.raises(UsageError):
        get_profile("atmega328p", adc_resolution=12)


@pytest.mark.parametrize("kw", [{"mode": "digital"}, {"jitter": 0.6e-3}, {"adc_bits": 10.5},
                                {"z_range": (0.05, -0.05)}, {"rate": 0.0}])
def test_bad_profiles(kw):
    with pytest.raises(UsageError):
        get_profile("atmega328p", **kw)


@given(st.floats(-0.05, 0.0499, allow_nan=False))
def test_adc_reads_down_to_the_lattice(z):
    zm = float(measure(z, ATM.z_range, ATM))
    step = ATM.z_resolution
    assert -1e-12 <= z - zm < step * (1 + 1e-9)
    code = (zm - ATM.z_range[0]) / step
    assert code == pytest.approx(round(code), abs=1e-6)


def test_sensor_saturates_and_ideal_is_exact():
    z = np.array([-0.2, 0.2])
    zm = measure(z, ATM.z_range, ATM)
    assert zm[0] == pytest.approx(-0.05) and zm[1] == pytest.approx(0.05 - ATM.z_resolution)
    np.testing.assert_array_equal(measure(z, ATM.z_range, PROFILES["ideal"]), z)
    v = sensor_voltage(np.array([-0.05, 0.0, 0.05]), ATM.z_range, ATM)
    np.testing.assert_allclose(v, [0.0, 5.0, 10.0])
    np.testing.assert_allclose(reading_to_value(adc_read(v, CRIO), ATM.z_range, CRIO)[:2],
                               [-0.05, 0.0])


@given(st.floats(0.0, 9.99, allow_nan=False))
def test_dac_rounds_to_nearest_code(u):
    out = float(dac_output(u, ATM))
    assert abs(out - u) <= ATM.dac_lsb / 2 + 1e-12
    assert out / ATM.dac_lsb == pytest.approx(round(out / ATM.dac_lsb), abs=1e-9)


def test_crio_is_faster():
    assert CRIO.mean_delay < ATM.mean_delay
    assert ATM.mean_delay == pytest.approx(1.5e-3)


@pytest.fixture(scope="module")
def runs():
    m = band_limited_noise(40.0, 1000.0, (0.5, 12.0), 0.8, seed=5)
    return {c: simulate(m, controller=c, seed=2) for c in ("atmega328p", "crio9074", "ideal")}


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_crio_departs_less_from_the_ideal_controller(runs):
    ideal = runs["ideal"].body_acc
    d_atm = _rms(runs["atmega328p"].body_acc - ideal)
    d_crio = _rms(runs["crio9074"].body_acc - ideal)
    assert d_crio < 0.8 * d_atm


def test_atmega_control_signals_are_less_noisy(runs):
    # content above 100 Hz: far above the excitation (≤ 12 Hz) and the valve bandwidth
    sos = ss.butter(4, 100.0, "highpass", fs=1000.0, output="sos")
    hf = {c: _rms(ss.sosfiltfilt(sos, r.u1)) + _rms(ss.sosfiltfilt(sos, r.u2))
          for c, r in runs.items()}
    assert hf["atmega328p"] < 0.7 * hf["crio9074"]
    assert hf["ideal"] < hf["atmega328p"]

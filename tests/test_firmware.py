"""The firmware's Python side, without the AVR toolchain: twin, timing file, co-simulation.

The tests that need avr-gcc and simavr are in test_firmware_pil.py.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pamident.errors import DataError, UsageError
from pamident.firmware import timing
from pamident.firmware.params import as_float32, firmware_constants, params_header_text
from pamident.firmware.pil import KernelController, cosimulate, quiet_profile
from pamident.firmware.pil import test_vector as make_vector
from pamident.firmware.twin import LookupTable, TableSpec, Twin, model_codes, table_header
from pamident.seat.controller import get_profile

ALL_Z, ALL_V = (a.ravel() for a in np.meshgrid(np.arange(1024), np.arange(1024), indexing="ij"))


@pytest.fixture(scope="module")
def table_path(tmp_path_factory):
    return table_header(TableSpec(), path=tmp_path_factory.mktemp("table") / "pam_table.h")


@pytest.fixture(scope="module")
def em5():
    from pamident.signals.excitation import synthesize

    return synthesize("EM5", duration=3.0, fs=1000.0, seed=1)


# -- the profile from the measurement ---------------------------------------------------

def test_profile_rate_and_latency_come_from_the_committed_measurement():
    data = json.loads(timing.TIMING_FILE.read_text())
    prof = get_profile("atmega328p")
    assert prof.rate == data["profile"]["rate_Hz"]
    assert prof.latency == data["profile"]["latency_samples"]
    meas = data["variants"][data["profile"]["variant"]]
    # never faster than the firmware can run, never less latency than its worst step
    assert prof.rate <= meas["max_loop_rate_Hz"]
    assert prof.latency >= math.ceil(meas["step_time_max_s"] * prof.rate)
    # the rate is the timer's period measured in simavr
    assert prof.rate == pytest.approx(data["f_cpu_Hz"] / meas["tick_period_cycles"])


def test_timing_file_that_contradicts_its_profile_is_refused(tmp_path):
    data = json.loads(timing.TIMING_FILE.read_text())
    too_fast = json.loads(json.dumps(data))
    too_fast["profile"]["rate_Hz"] = 2 * data["variants"]["expf"]["max_loop_rate_Hz"]
    path = tmp_path / "t.json"
    path.write_text(json.dumps(too_fast))
    with pytest.raises(DataError, match="above"):
        timing.load_timing(path)
    short = json.loads(json.dumps(data))
    short["variants"]["expf"]["step_time_max_s"] = 1.5 / data["profile"]["rate_Hz"]
    path.write_text(json.dumps(short))
    with pytest.raises(DataError, match="latency"):
        timing.load_timing(path)
    with pytest.raises(DataError, match="missing"):
        timing.load_timing(tmp_path / "none.json")


# -- the twin against the float64 model and the pressure map ----------------------------

def test_expf_twin_is_within_one_code_of_the_float64_model_everywhere():
    d1, d2 = Twin("expf").step(ALL_Z, ALL_V)
    m1, m2 = model_codes(ALL_Z, ALL_V)
    err = np.maximum(np.abs(m1 - d1.astype(int)), np.abs(m2 - d2.astype(int)))
    assert err.max() == 1  # float32 against float64: off by one code only at boundaries
    assert np.count_nonzero(err) < 1e-3 * err.size


def test_table_twin_reproduces_the_pressure_map_at_its_nodes(table_path):
    from pamident.seat.pressure_map import pressure_map

    spec = TableSpec()
    force = np.linspace(0.0, spec.force_max, spec.n_force)
    z = np.linspace(-spec.z_max_mm, spec.z_max_mm, spec.n_z)
    c1, c2, _ = pressure_map(force=force, z=z * 1e-3).dac_codes("atmega328p")
    table = LookupTable.from_header(table_path)
    np.testing.assert_array_equal(table.muscle1, c1)
    np.testing.assert_array_equal(table.muscle2, c2)
    F, Z = (a.astype(np.float32) for a in np.meshgrid(force, z, indexing="ij"))
    np.testing.assert_array_equal(table.lookup(1, F, Z), c1)
    np.testing.assert_array_equal(table.lookup(2, F, Z), c2)
    # between the nodes it interpolates: within the stroke, mostly within a few codes
    d1, d2 = Twin("table", table=table).step(ALL_Z, ALL_V)
    m1, m2 = model_codes(ALL_Z, ALL_V)
    err = np.maximum(np.abs(m1 - d1.astype(int)), np.abs(m2 - d2.astype(int)))
    assert np.median(err) == 0 and np.percentile(err, 90) <= 2
    assert err.max() > 10  # the saturation kink is where a bilinear table errs (docs)


def test_set_level_and_saturation_codes():
    twin = Twin("expf")
    assert twin.set_level == 415  # p0 = 1.01325 bar → 1.01325 V → round(1.01325/2/(5/4096))
    d1, d2 = twin.step([512, 1023, 0], [512, 0, 1023])
    assert (d1[0], d2[0]) == (415, 415)  # z = 0, v = 0: F* = 0, both at the set level
    assert (d1[1], d2[1]) == (3692, 415)  # contracted muscle 1 saturates at p_max
    assert (d1[2], d2[2]) == (415, 3692)


def test_header_constants_are_the_twins_float32_values():
    consts = firmware_constants()
    text = params_header_text(consts)
    f32 = as_float32(consts)
    for name, value in f32.items():
        literal = text.split(f"#define {name} ")[1].split("\n")[0].strip("()f")
        assert np.float32(literal) == value, name


def test_bad_codes_and_models_are_refused():
    from pamident.muscle.models import Muscle

    with pytest.raises(UsageError):
        Twin("expf").step([1024], [0])
    with pytest.raises(UsageError):
        Twin("float64")
    with pytest.raises(UsageError, match="table variant"):
        Twin("expf", Muscle("tondu_lopez"))


def test_vector_covers_range_saturation_and_set_level():
    z, v = make_vector(1000, seed=0)
    assert z.size == 1000 and z.min() == 0 and z.max() == 1023 and v.min() == 0 and v.max() == 1023
    m1, m2 = model_codes(z, v)
    assert np.any((m1 == 415) & (m2 == 415))
    assert np.any(m1 == 3692) and np.any(m2 == 3692)
    with pytest.raises(UsageError):
        make_vector(999)


# -- the co-simulation --------------------------------------------------------------------

@pytest.mark.parametrize("noise", [False, True])
def test_cosimulation_with_the_simulators_controller_is_the_simulator(em5, noise):
    from pamident.muscle.models import Muscle
    from pamident.seat.control_law import ControlGains
    from pamident.seat.passive import PassiveParams
    from pamident.seat.plant import simulate
    from pamident.seat.seat import default_valve

    prof = get_profile("atmega328p", jitter=0.0) if noise else quiet_profile()
    ref = simulate(em5, controller=prof, seed=3)
    m = Muscle()
    ctrl = KernelController(prof, m, ControlGains(), default_valve(m), PassiveParams())
    co = cosimulate(em5, ctrl, profile=prof, seed=3)
    for name in ("z", "body_acc", "p1", "p2", "u1", "u2", "force_demand", "z_measured"):
        np.testing.assert_array_equal(getattr(co, name), getattr(ref, name), err_msg=name)


def test_cosimulation_with_the_twin_agrees_with_the_simulator(em5):
    from pamident.seat.plant import simulate

    prof = quiet_profile()
    ref = simulate(em5, controller=prof)
    co = cosimulate(em5, Twin("expf"), profile=prof)
    lsb = prof.dac_lsb
    differ = np.count_nonzero(np.abs(co.u1 - ref.u1) > lsb / 2) + np.count_nonzero(
        np.abs(co.u2 - ref.u2) > lsb / 2)
    assert differ <= 0.01 * co.u1.size  # float32 vs float64 commands: rare 1-code steps
    assert co.summary()["body_aw_mps2"] == pytest.approx(ref.summary()["body_aw_mps2"], rel=1e-3)
    assert np.max(np.abs(co.z - ref.z)) < 1e-4


def test_cosimulation_refuses_jitter_and_unsampled_profiles(em5):
    with pytest.raises(UsageError, match="jitter"):
        cosimulate(em5, Twin("expf"), profile="atmega328p")
    with pytest.raises(UsageError):
        cosimulate(em5, Twin("expf"), profile="ideal")


def test_cli_names_the_debian_packages_when_the_toolchain_is_missing(run_cli, monkeypatch):
    import shutil

    real = shutil.which
    monkeypatch.setattr(shutil, "which", lambda t: None if t.startswith("avr") else real(t))
    code, out, err = run_cli("firmware", "--steps", "1000")
    assert code == 1
    assert err.count("\n") == 1 and "gcc-avr avr-libc" in err and "simavr" in err


def test_cli_bad_usage(run_cli):
    code, _, err = run_cli("firmware", "--steps", "10")
    assert code == 2 and "1000" in err

"""The Seat: parameters by name, copies, serialisation, and simulate(seat, motion)."""

import json
import math

import numpy as np
import pytest

from pamident.errors import DataError, UsageError
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.seat.control_law import ControlGains
from pamident.seat.kernel import KernelParams, kernel_params
from pamident.seat.motion import band_limited_noise
from pamident.seat.passive import PassiveParams
from pamident.seat.plant import simulate
from pamident.seat.seat import Seat
from pamident.seat.valves import ValveParams


def test_short_and_dotted_names_reach_the_same_parameter():
    seat = Seat()
    assert seat.resolve("kc") == seat.resolve("passive.kc") == seat.resolve("passive__kc") == "passive.kc"
    assert seat.get("ka1") == 600.0 and seat.get("muscle.nu_m") == pytest.approx(0.040)
    assert seat.get("controller.adc_bits") == 10


def test_ambiguous_and_unknown_names_are_refused():
    seat = Seat()
    with pytest.raises(UsageError, match="ambiguous: say .*muscle.p_max_gauge.* or .*valve.p_max_gauge"):
        seat.resolve("p_max_gauge")
    with pytest.raises(UsageError, match="no parameter 'kx'"):
        seat.get("kx")


def test_with_replaces_only_what_is_named_and_validates():
    seat = Seat()
    other = seat.with_(kc=6000.0, gains__ka1=800.0, controller__adc_bits=12, nu_m=0.05)
    assert other.passive.kc == 6000.0 and other.passive.zb == seat.passive.zb
    assert other.gains == ControlGains(ka1=800.0, ka2=900.0)
    assert other.controller.adc_bits == 12 and other.controller.name == "atmega328p*"
    assert other.muscle.params["nu_m"] == 0.05
    assert seat.passive.kc == 5000.0                       # the original is untouched
    with pytest.raises(UsageError, match="kc must be a finite number ≥ 0"):
        seat.with_(kc=-1.0)


def test_with_text_reads_json_units():
    seat = Seat().with_text({"beta_m": "25", "passive.zb": "0.02", "muscle.p0": "1.0",
                             "controller.z_range": "-0.04:0.04"})
    assert seat.muscle.params["beta_m"] == pytest.approx(math.radians(25))
    assert seat.passive.zb == 0.02
    assert seat.muscle.geometry.p0 == pytest.approx(1.0e5)   # geometry pressures in bar
    assert seat.controller.z_range == (-0.04, 0.04)
    with pytest.raises(UsageError, match="expected a number"):
        Seat().with_text({"kc": "stiff"})


def test_default_valve_follows_the_muscle_rating():
    weak = Muscle(geometry=MuscleGeometry(p_max_gauge=4e5))
    seat = Seat(muscle=weak)
    assert seat.valve.p_max_gauge == 4e5
    assert seat.with_(tau=0.02).valve.p_max_gauge == 4e5     # a valve parameter keeps it
    back = seat.with_(muscle=Muscle())
    assert back.valve.p_max_gauge == 8e5                      # re-derived for the new muscle
    explicit = Seat(valve=ValveParams(p_max_gauge=3e5)).with_(muscle=weak)
    assert explicit.valve.p_max_gauge == 3e5                  # an explicit valve stays


def test_round_trip_through_json():
    seat = Seat(controller="crio9074").with_(kb3=1e8, ka2=1500.0, tau=0.02, beta_m=0.4)
    text = json.dumps(seat.to_dict())
    back = Seat.from_dict(json.loads(text))
    assert back == seat
    assert back.to_dict() == seat.to_dict()
    with pytest.raises(DataError, match="unknown parameter.*bogus"):
        Seat.from_dict({"passive": {"bogus": 1.0}})


def test_kernel_layout_comes_from_the_specs():
    fields = KernelParams._fields
    n = len(PassiveParams.names())
    assert fields[:n] == PassiveParams.names()
    assert fields[n:n + 2] == ControlGains.names()
    seat = Seat().with_(kc=1234.0, ka2=55.0, cb=7.0)
    ph = kernel_params(seat, 1e-4, -0.068, 1 / 2.5e-5, 1e5, 1.0)
    assert (ph.kc, ph.ka2, ph.cb, ph.dt) == (1234.0, 55.0, 7.0, 1e-4)
    assert all(isinstance(v, float) for v in ph)


def test_simulate_takes_a_seat_and_overrides_agree():
    motion = band_limited_noise(duration=4.0, rms=0.6, seed=3)
    seat = Seat().with_(kc=6000.0, ka1=400.0)
    a = simulate(motion, seat, seed=2)
    b = simulate(motion, passive=PassiveParams(kc=6000.0), gains=ControlGains(ka1=400.0), seed=2)
    np.testing.assert_array_equal(a.z, b.z)
    assert a.seat == seat and a.passive.kc == 6000.0
    c = simulate(motion, seat.with_(kc=5000.0), seed=2)
    assert not np.array_equal(a.z, c.z)                       # the parameter really acts
    with pytest.raises(UsageError, match="seat must be a Seat"):
        simulate(motion, PassiveParams())


def test_simulation_json_round_trips_without_series(tmp_path):
    from result_protocol import assert_result_protocol

    run = simulate(band_limited_noise(duration=3.0, rms=0.5, seed=1), Seat(), seed=1)
    assert_result_protocol(run, tmp_path=tmp_path)
    back = type(run).from_dict(run.to_dict())
    assert back.summary() == run.summary() and back.seat == run.seat
    assert not back.has_series and run.has_series
    with pytest.raises(DataError, match="holds no time series"):
        back.to_frame()


def test_cli_set_reaches_the_simulation(tmp_path, run_cli):
    out = tmp_path / "s.json"
    code, _, err = run_cli("simulate", "--excitation", "EM5", "--duration", "5", "--set",
                           "passive.kc=6500", "--set", "ka1=700,controller.adc_bits=12",
                           "--json", out)
    assert code == 0, err
    params = json.loads(out.read_text())["parameters"]
    assert params["passive"]["kc"] == 6500.0 and params["gains"]["ka1"] == 700.0
    assert params["controller"]["adc_bits"] == 12
    code, _, err = run_cli("simulate", "--duration", "5", "--set", "p_max_gauge=3")
    assert code == 2 and "ambiguous" in err and "Traceback" not in err

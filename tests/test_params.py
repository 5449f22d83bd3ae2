"""ParamSpec and ParamSet: validation, JSON units, parsing, round trips (hypothesis)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import DataError, UsageError
from pamident.muscle.models import MODELS, MuscleGeometry
from pamident.params import ParamSpec
from pamident.seat.control_law import ControlGains
from pamident.seat.controller import PROFILES, ControllerProfile
from pamident.seat.passive import PassiveParams
from pamident.seat.valves import ValveParams

FAMILIES = (PassiveParams, ControlGains, ValveParams, ControllerProfile, MuscleGeometry)


@pytest.mark.parametrize("cls", FAMILIES)
def test_every_family_declares_documented_specs(cls):
    specs = cls.specs()
    assert specs and [s.name for s in specs] == list(cls.names())
    for s in specs:
        assert s.description, f"{cls.__name__}.{s.name} has no description"
        assert s.unit
    default = cls()
    assert cls.from_dict(default.to_dict()) == default


@pytest.mark.parametrize("name", list(PROFILES))
def test_profiles_round_trip_with_their_derived_keys(name):
    profile = PROFILES[name]
    d = profile.to_dict()
    assert "mean_delay_s" in d                      # derived keys are written ...
    assert ControllerProfile.from_dict(d) == profile   # ... and ignored on reading


def test_model_specs_are_paramspecs():
    for model in MODELS.values():
        assert all(isinstance(s, ParamSpec) for s in model.specs)


@given(st.floats(1e-6, 1e7, allow_nan=False))
def test_json_units_round_trip_exactly(value):
    for spec in (MuscleGeometry.spec("p0"), MODELS["exponential"].spec("beta_m"),
                 PassiveParams.spec("kc")):
        assert spec.from_json(spec.to_json(value)) == pytest.approx(value, rel=1e-15)


def test_bar_conversion_is_exact_for_round_numbers():
    spec = MuscleGeometry.spec("p0")
    assert spec.to_json(101325.0) == 1.01325 and spec.from_json(1.01325) == 101325.0


def test_validation_messages_name_the_bound():
    spec = MODELS["exponential"].spec("eta_m")
    with pytest.raises(UsageError, match=r"eta_m = 1\.5 1 is outside \[0\.3, 0\.99\]"):
        spec.validate(1.5)
    with pytest.raises(UsageError, match="latency must be an integer in"):
        ControllerProfile(latency=40)
    with pytest.raises(UsageError, match="mode must be one of sampled, continuous, hold"):
        ControllerProfile(mode="fast")
    with pytest.raises(UsageError, match="z_range must be .min, max. with max > min"):
        ControllerProfile(z_range=(0.1, -0.1))


def test_parse_reads_command_line_text():
    assert PassiveParams.spec("kc").parse("6e3") == 6000.0
    assert ControllerProfile.spec("adc_bits").parse("12") == 12
    assert ControllerProfile.spec("z_range").parse("-0.04:0.04") == (-0.04, 0.04)
    assert MODELS["exponential"].spec("beta_m").parse("30") == pytest.approx(math.radians(30))
    with pytest.raises(UsageError, match="expected a whole number"):
        ControllerProfile.spec("adc_bits").parse("10.5")


def test_from_dict_refuses_unknown_keys_and_bad_values():
    with pytest.raises(DataError, match="unknown parameter.*zz"):
        PassiveParams.from_dict({"zz": 1})
    with pytest.raises(DataError, match="passive: passive parameter m1 must be a positive number"):
        PassiveParams.from_dict({"m1": 0})


def test_replace_validates_and_names_the_family():
    p = PassiveParams()
    assert p.replace(kc=1.0).kc == 1.0
    with pytest.raises(UsageError, match="passive has no parameter 'kq'"):
        p.replace(kq=1.0)

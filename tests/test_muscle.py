"""Properties of every muscle model in MODELS (pamident.muscle.models).

Each property is checked with hypothesis over parameters drawn inside the model's bounds,
pressures up to the rating and lengths across and beyond the free stroke: inverse(forward)
round trip, monotonic force in pressure and stretch, a restoring pair (odd in z, positive
slope), no force at atmospheric pressure, no NaN or warning at or below maximum
contraction, saturation above the rated pressure.
"""

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from pamident.errors import DataError
from pamident.muscle.models import MODELS, ExponentialModel, Muscle, MuscleGeometry
from pamident.units import BAR

GEOM = MuscleGeometry()
STROKE = 0.018  # free stroke of the seat [m]


def _param_strategy(model):
    """Parameter sets inside the model's bounds (log-uniform over wide bounds)."""
    parts = {}
    for spec in model.specs:
        lo, hi = spec.min, spec.max
        if lo > 0 and hi / lo > 10:
            parts[spec.name] = st.floats(math.log(lo), math.log(hi)).map(
                lambda x, lo=lo, hi=hi: min(max(math.exp(x), lo), hi))
        else:
            parts[spec.name] = st.floats(lo, hi)
    return st.fixed_dictionaries(parts)


def _muscle(model_name, params):
    return Muscle(model_name, params, GEOM)


gauge = st.floats(0.05 * BAR, 8.0 * BAR)
model_names = pytest.mark.parametrize("name", sorted(MODELS))


@model_names
def test_defaults_are_inside_bounds_and_pull_at_rest(name):
    m = Muscle(name)
    assert m.single_force(1, 8 * BAR, 0.0) > 0
    assert m.min_length < GEOM.l_m0


@model_names
@given(data=st.data(), p=st.floats(0.05 * BAR, 7.999 * BAR), frac=st.floats(0.0, 1.0))
def test_inverse_of_forward_is_identity(name, data, p, frac):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    lo = max(m.min_length, 0.5 * GEOM.l_m0)
    length = lo + (GEOM.l_m0 + 2 * STROKE - lo) * (0.02 + 0.98 * frac)
    f = m.force(GEOM.p0 + p, length)
    assume(f > 1e-9)
    inv = m.inverse_pressure(f, length)
    assert not inv.saturated and not inv.infeasible
    assert inv.pressure == pytest.approx(GEOM.p0 + p, rel=1e-7)


@model_names
@given(data=st.data(), p1=gauge, p2=gauge, z=st.floats(-STROKE, STROKE))
def test_force_is_monotonic_in_pressure(name, data, p1, p2, z):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    lo, hi = sorted((p1, p2))
    for i in (1, 2):
        assert m.single_force(i, lo, z) <= m.single_force(i, hi, z)


@model_names
@given(data=st.data(), p=gauge, l1=st.floats(0.1, 0.3), l2=st.floats(0.1, 0.3))
def test_force_is_monotonic_in_stretch(name, data, p, l1, l2):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    short, long_ = sorted((l1, l2))
    assert m.force(GEOM.p0 + p, short) <= m.force(GEOM.p0 + p, long_)


@model_names
@given(data=st.data(), p=gauge, z=st.floats(-STROKE, STROKE))
def test_pair_force_is_odd_and_restoring(name, data, p, z):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    f = m.pair_force(p, z)
    assert m.pair_force(p, -z) == pytest.approx(-f, rel=1e-9, abs=1e-9 * (abs(f) + 1e-12))
    # positive slope: the load cell pushes back harder the further the body is moved —
    # strictly wherever a muscle's gain still changes with length (a Weibull muscle far
    # beyond its scale length has a flat gain in floating point, and a flat pair force)
    dz = 1e-4
    hi, lo = m.pair_force(p, z + dz), m.pair_force(p, z - dz)
    assert hi >= lo
    l1, l2 = m.lengths(z)
    if m.gain(l2 + dz) > m.gain(l2 - dz) or m.gain(l1 + dz) > m.gain(l1 - dz):
        assert hi > lo
    assert np.sign(f) == np.sign(z) or f == 0


@model_names
@given(data=st.data(), below=st.floats(0.0, 0.5 * BAR), z=st.floats(-STROKE, STROKE))
def test_no_force_at_or_below_atmospheric(name, data, below, z):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    assert m.force(GEOM.p0 - below, GEOM.l_m0 - z) == 0.0
    assert m.pair_force(0.0, z) == 0.0
    inv = m.inverse_pressure(0.0, GEOM.l_m0 - z)
    assert inv.pressure == GEOM.p0 and not inv.saturated


@model_names
@given(data=st.data())
def test_no_nan_or_warning_at_and_below_maximum_contraction(name, data):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    lmin = m.min_length
    below = np.linspace(0.0, lmin * (1 - 1e-9), 50)
    lengths = np.concatenate([below, [lmin, 2 * GEOM.l_m0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = m.force(GEOM.p_max, lengths)
        inv = m.inverse_pressure(np.full(lengths.shape, 100.0), lengths)
        g = m.gain(lengths)
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(g)) and np.all(np.isfinite(inv.pressure))
    assert np.all(inv.pressure <= GEOM.p_max) and np.all(inv.pressure >= GEOM.p0)
    if lmin > 0:  # a model with a finite maximum contraction pulls with nothing there
        n = below.size
        assert np.all(f[:n] == 0.0)
        assert np.all(inv.infeasible[:n]) and np.all(inv.saturated[:n])
        assert f[n] < 1e-9  # at the contraction itself: nothing to speak of
        assert inv.saturated[n]


@pytest.mark.parametrize("name", ["exponential", "tondu_lopez", "chou_hannaford"])
def test_force_is_exactly_zero_at_maximum_contraction(name):
    for angle in np.linspace(math.radians(6), math.radians(50), 89):
        m = Muscle(name, {MODELS[name].specs[0].name: float(angle)})
        assert m.force(GEOM.p_max, m.min_length) == 0.0
        assert m.inverse_pressure(100.0, m.min_length).infeasible


@model_names
@given(data=st.data(), extra=st.floats(1.01, 5.0), z=st.floats(-STROKE, STROKE))
def test_demand_beyond_rating_saturates_and_is_flagged(name, data, extra, z):
    m = _muscle(name, data.draw(_param_strategy(MODELS[name])))
    length = GEOM.l_m0 - z
    f_rated = m.force(GEOM.p_max, length)
    assume(f_rated > 1e-6)
    over = m.inverse_pressure(extra * f_rated, length)
    assert over.saturated and not over.infeasible and over.pressure == GEOM.p_max
    under = m.inverse_pressure(f_rated / extra, length)
    assert not under.saturated and under.pressure < GEOM.p_max


def test_the_rated_pressure_itself_is_not_saturation():
    m = Muscle(params={"beta_m": 0.6065306597126334, "mu_m": 1.4238740391551596,
                       "eta_m": 0.5, "nu_m": 0.22313016014842982})
    length = m.min_length + 0.02 * (GEOM.l_m0 + 2 * STROKE - m.min_length)
    inv = m.inverse_pressure(m.force(GEOM.p_max, length), length)
    assert not inv.saturated


def test_pair_force_matches_the_lumped_gain_form():
    # docs/model/muscle.md#identifiability: F2 − F1 = 2·G·(p − p0)·sinh(z/νm) for the exponential model
    m = Muscle()
    z = np.linspace(-STROKE, STROKE, 13)
    p = 5 * BAR
    g = ExponentialModel.lumped_gain(GEOM, **m.params)
    expected = 2 * g * p * np.sinh(z / m.params["nu_m"])
    np.testing.assert_allclose(m.pair_force(p, z), expected, rtol=1e-10, atol=1e-9)


def test_shipped_muscle_pulls_630_N_at_8_bar_at_rest():
    assert float(Muscle().single_force(1, 8 * BAR, 0.0)) == pytest.approx(630, rel=0.01)


@model_names
def test_json_round_trip_keeps_the_forces(name):
    m = Muscle(name)
    back = Muscle.from_dict(m.to_dict())
    z = np.linspace(-STROKE, STROKE, 7)
    np.testing.assert_allclose(back.pair_force(4 * BAR, z), m.pair_force(4 * BAR, z), rtol=1e-12)


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["params"]["beta_m"].update(value=80.0), "beta_m = 80 deg is outside"),
    (lambda d: d["constants"].update(d_m=-1.0), "d_m must be a positive number"),
    (lambda d: d["params"].update(nu_m={"value": None}), "not a muscle description"),
])
def test_a_bad_fit_json_is_a_data_error_naming_the_file(tmp_path, edit, words):
    doc = json.loads(json.dumps(Muscle().to_dict()))
    edit(doc)
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(DataError, match=words) as info:
        Muscle.from_json(path)
    assert str(info.value).startswith(f"{path}: ")

"""Muscle models with a threshold pressure (pamident.muscle.threshold) and their consumers.

Properties over parameters drawn inside each model's bounds: the force is
max(g·(p − p0) − e, 0) with e ≥ 0, zero below the threshold pressure e/g and exactly
inverted above it; monotonic in pressure and in stretch; a pair that never pushes the
wrong way. Then the consumers that must work with any model: the simulator's kernel
(force max(p·g − e, 0), inverse (F + e)/g — a merge that drops the elastic tables fails
here), the pressure map and its C table, and the firmware's refusal of what it cannot run.
"""

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from test_muscle import _param_strategy  # parameters drawn inside each model's bounds

from pamident.errors import UsageError
from pamident.muscle.models import ALL_MODELS, MODELS, Muscle, MuscleGeometry
from pamident.muscle.threshold import SarosiModel, TonduLopezElasticModel
from pamident.units import BAR

GEOM = MuscleGeometry()
STROKE = 0.018
THRESHOLD = sorted(set(ALL_MODELS) - set(MODELS))
names = pytest.mark.parametrize("name", THRESHOLD)


def test_the_threshold_family_is_registered_beside_the_linear_one():
    assert THRESHOLD == ["sarosi", "tondu_lopez_elastic"]
    assert all(not ALL_MODELS[n].pressure_linear and ALL_MODELS[n].pressure_affine
               for n in THRESHOLD)
    assert all(m.pressure_linear for m in MODELS.values())


def _muscle(name, data):
    return Muscle(name, data.draw(_param_strategy(ALL_MODELS[name])), GEOM)


lengths = st.floats(0.5 * GEOM.l_m0, GEOM.l_m0 + 2 * STROKE)


@names
@given(data=st.data(), p=st.floats(0.0, 8 * BAR), length=lengths)
def test_force_is_the_affine_law_and_zero_below_threshold(name, data, p, length):
    m = _muscle(name, data)
    g, e = float(m.gain(length)), float(m.elastic(length))
    assert g >= 0 and e >= 0
    f = float(m.force(GEOM.p0 + p, length))
    assert f == pytest.approx(max(g * p - e, 0.0), rel=1e-12, abs=1e-9)
    if g > 0 and p < float(m.threshold_pressure(length)):
        assert f == 0.0


@names
@given(data=st.data(), p=st.floats(0.05 * BAR, 7.99 * BAR), length=lengths)
def test_inverse_of_forward_is_identity_above_threshold(name, data, p, length):
    m = _muscle(name, data)
    f = float(m.force(GEOM.p0 + p, length))
    assume(f > 1e-6)
    inv = m.inverse_pressure(f, length)
    assert not inv.saturated and not inv.infeasible
    assert float(inv.pressure) == pytest.approx(GEOM.p0 + p, rel=1e-9)


@names
@given(data=st.data(), p1=st.floats(0.0, 8 * BAR), p2=st.floats(0.0, 8 * BAR),
       l1=lengths, l2=lengths)
def test_force_is_monotonic_in_pressure_and_stretch(name, data, p1, p2, l1, l2):
    m = _muscle(name, data)
    lo, hi = sorted((p1, p2))
    short, long_ = sorted((l1, l2))
    assert m.force(GEOM.p0 + lo, short) <= m.force(GEOM.p0 + hi, short)
    assert m.force(GEOM.p0 + lo, short) <= m.force(GEOM.p0 + lo, long_) * (1 + 1e-12) + 1e-9


@names
@given(data=st.data(), p=st.floats(0.0, 8 * BAR), z=st.floats(-STROKE, STROKE))
def test_pair_is_odd_never_pushes_back_and_no_air_no_force(name, data, p, z):
    m = _muscle(name, data)
    f = float(m.pair_force(p, z))
    assert float(m.pair_force(p, -z)) == pytest.approx(-f, rel=1e-9, abs=1e-9)
    assert np.sign(f) == np.sign(z) or f == 0.0
    assert float(m.pair_force(0.0, z)) == 0.0 and float(m.single_force(1, 0.0, z)) == 0.0


@names
@given(data=st.data(), extra=st.floats(1.01, 5.0), z=st.floats(-STROKE, STROKE))
def test_demand_beyond_rating_saturates(name, data, extra, z):
    m = _muscle(name, data)
    length = GEOM.l_m0 - z
    f_rated = float(m.force(GEOM.p_max, length))
    assume(f_rated > 1e-3)
    over = m.inverse_pressure(extra * f_rated, length)
    assert over.saturated and not over.infeasible and over.pressure == GEOM.p_max
    under = m.inverse_pressure(f_rated / extra, length)
    assert not under.saturated and under.pressure < GEOM.p_max


@names
@settings(max_examples=30)
@given(data=st.data())
def test_no_nan_and_infeasible_beyond_maximum_contraction(name, data):
    m = _muscle(name, data)
    lmin = m.min_length
    assume(0 < lmin < GEOM.l_m0)
    below = np.linspace(0.0, lmin * (1 - 1e-9), 40)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f = m.force(GEOM.p_max, below)
        inv = m.inverse_pressure(np.full(below.shape, 100.0), below)
    # zero force to a nanonewton: for a gain drawn as small as 1e-164 the bisection for the
    # minimum length stops a rounding step short, where the force is 1e-15 N (hypothesis);
    # there the muscle still pulls that femtonewton, so the demand is saturated rather than
    # infeasible — either way it is refused at the rated pressure
    assert np.all(np.abs(f) < 1e-9)
    assert np.all(inv.infeasible | (inv.saturated & (inv.pressure == GEOM.p_max)))
    assert np.all(np.isfinite(inv.pressure))


@names
def test_json_round_trip_and_defaults_pull_at_rest(name):
    m = Muscle(name)
    assert m.single_force(1, 6 * BAR, 0.0) > 100.0
    back = Muscle.from_dict(m.to_dict())
    z = np.linspace(-STROKE, STROKE, 7)
    np.testing.assert_allclose(back.pair_force(4 * BAR, z), m.pair_force(4 * BAR, z), rtol=1e-12)


def test_threshold_rises_with_contraction_as_real_muscles_do():
    # the defaults of both families: ~0 at rest, ~2 bar at 4 % (docs/model/muscle.md#threshold-models)
    for cls in (TonduLopezElasticModel, SarosiModel):
        m = Muscle(cls.name)
        eps = np.array([0.0, 0.04, 0.08, 0.12])
        th = m.threshold_pressure(GEOM.l_m0 * (1 - eps)) / BAR
        assert np.all(np.diff(th) > 0) and th[0] < 0.6 and 1.0 < th[1] < 2.5


def test_sarosi_defaults_are_the_published_dmsp10_coefficients():
    # F = (a p + b) exp(c k) + d p k + e p + f, p [bar], k [%]  (Sárosi et al. 2015)
    a, b, c, d, e, f = -9.2194, 203.70, -0.34221, -3.2256, 109.20, -208.37
    m = Muscle("sarosi")
    for p, k in [(2.0, 0.0), (4.0, 5.0), (6.0, 10.0), (6.0, 15.0)]:
        published = (a * p + b) * math.exp(c * k) + d * p * k + e * p + f
        ours = float(m.force(GEOM.p0 + p * BAR, GEOM.l_m0 * (1 - k / 100)))
        assert ours == pytest.approx(max(published, 0.0), abs=0.02 * abs(published) + 0.5)


# -- consumers -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def threshold_run():
    from pamident.seat.motion import band_limited_noise
    from pamident.seat.plant import simulate

    muscle = Muscle("tondu_lopez_elastic")
    motion = band_limited_noise(duration=3.0, rms=1.0, seed=1)
    return muscle, simulate(motion, controller="ideal", muscle=muscle, engine="numpy"), \
        simulate(motion, controller="ideal", muscle=muscle)


def test_simulated_force_is_the_threshold_model(threshold_run):
    muscle, slow, fast = threshold_run
    g = muscle.geometry
    for run in (slow, fast):
        l1, l2 = run.lengths                        # as mounted on the seat
        model = muscle.force(run.p1 + g.p0, l1) - muscle.force(run.p2 + g.p0, l2)
        # the elastic term is ~100 N here: dropping it would miss by that much
        elastic = muscle.elastic(l1)
        assert np.max(elastic) > 50.0
        np.testing.assert_allclose(run.force_achieved, model, atol=1e-3)
    np.testing.assert_allclose(fast.z, slow.z, rtol=1e-9, atol=1e-12)


def test_simulated_controller_inverts_with_the_elastic_term(threshold_run):
    muscle, _, run = threshold_run
    g = muscle.geometry
    demand = np.maximum(run.force_demand, 0.0)
    l1 = run.seat.mounting.lengths(muscle, run.z_measured)[0]   # as the controller sees it
    inv = muscle.inverse_pressure(demand, l1)
    ok = ~inv.saturated & (demand > 1.0)
    assert ok.sum() > 100
    # p = p0 + (F + e)/g: every command clears the threshold (about 0.5 bar at rest)
    np.testing.assert_allclose(run.u1[ok] * run.valve.km, inv.pressure[ok], rtol=1e-5)
    threshold = muscle.threshold_pressure(l1[ok])
    assert np.all(run.u1[ok] * run.valve.km - g.p0 > threshold)
    assert np.median(threshold) > 0.3 * BAR


def test_pressure_map_and_c_table_work_for_a_threshold_muscle(tmp_path):
    from pamident.seat.pressure_map import pressure_map

    muscle = Muscle("tondu_lopez_elastic")
    pmap = pressure_map(muscle)
    F, Z = np.meshgrid(pmap.force, pmap.z, indexing="ij")
    fine = ~pmap.saturated1 & (F > 0)
    back = muscle.force(pmap.p1, pmap.mounting.lengths(muscle, Z)[0])
    np.testing.assert_allclose(back[fine], F[fine], rtol=1e-9, atol=1e-9)
    # above zero demand the command starts at the threshold, not at p0
    threshold = muscle.threshold_pressure(pmap.mounting.lengths(muscle, pmap.z)[0])
    # (where the valve can deliver it: mounted pre-contracted, the muscle's threshold passes
    # the supply pressure near the end of its stroke)
    reach = ~pmap.saturated1[1]
    assert reach.sum() > pmap.z.size // 2
    assert np.all(pmap.p1[1][reach] > muscle.geometry.p0 + threshold[reach])
    assert np.all(pmap.p1[1][pmap.z >= 0] > muscle.geometry.p0 + 0.4 * BAR)
    text = pmap.to_c_header(tmp_path / "map.h").read_text()
    assert "tondu_lopez_elastic" in text and "pam_map_lookup" in text


def test_firmware_cosimulation_refuses_a_threshold_muscle_in_one_line():
    from pamident.firmware.pil import cosimulate, quiet_profile
    from pamident.seat.motion import band_limited_noise

    with pytest.raises(UsageError, match="linear in pressure") as info:
        cosimulate(band_limited_noise(duration=1.0, rms=0.5, seed=1), controller=None,
                   muscle=Muscle("sarosi"), profile=quiet_profile())
    assert "\n" not in str(info.value)


def test_a_batch_mixing_threshold_and_linear_muscles_runs_each_as_alone():
    # the batched kernel reads the elastic tables only for the seats whose model has one
    from pamident.muscle.synthetic import realistic_muscle
    from pamident.seat.batch import simulate_batch
    from pamident.seat.motion import band_limited_noise
    from pamident.seat.plant import simulate
    from pamident.seat.seat import Seat

    motion = band_limited_noise(duration=0.5, rms=0.5, seed=2)
    linear, threshold = Seat(), Seat(muscle=realistic_muscle())
    batch = simulate_batch(motion, [threshold, linear, threshold], series=True, engine="numpy")
    alone = [simulate(motion, s, engine="numpy") for s in (threshold, linear)]
    for got, want in zip(batch[:2], alone):
        np.testing.assert_array_equal(got.body_acc, want.body_acc)
        np.testing.assert_array_equal(got.p1, want.p1)
    assert np.max(np.abs(batch[0].body_acc - batch[1].body_acc)) > 0.05

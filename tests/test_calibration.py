"""The calibrated seat: its defaults are the recorded optimiser's, inside their physical bounds."""

import math

import numpy as np
import pytest

from pamident.muscle.models import Muscle
from pamident.paper import calibration, claims
from pamident.paper.evidence import Evidence
from pamident.paper.ka2 import linear_seat, set_level_stiffness
from pamident.paper.measures import VERDICTS
from pamident.seat.mounting import Mounting
from pamident.seat.seat import Seat
from pamident.signals.iso7096 import get_class, horizontal_level

RECORD = calibration.read_record()


def test_the_defaults_are_the_recorded_optimum_rounded():
    # the families own the values (no import of pamident.paper below it); they cannot drift
    in_code = calibration.defaults()
    assert RECORD["adopted"] == pytest.approx(in_code, rel=1e-12)
    for name, value in RECORD["optimum"]["values"].items():
        assert calibration.round_sig(value, 3) == pytest.approx(in_code[name], rel=1e-12), name
    settings = RECORD["optimum"]["settings"]
    assert settings["method"] == "Nelder-Mead" and settings["local_seeds"]
    assert len(RECORD["optimum"]["history"]) >= 10
    # the seat the calibration scores at the adopted values is the default seat
    seat, levels = calibration.seat_and_levels(RECORD["adopted"])
    assert seat == Seat() and levels == {c: horizontal_level(c) for c in levels}


def test_every_default_says_it_is_inferred_from_the_papers_text():
    from pamident.seat.passive import PassiveParams

    for spec in (Mounting.spec("contraction"), PassiveParams.spec("kb3")):
        assert "inferred from the paper's text" in spec.description
        assert "docs/model/calibration.md" in spec.description


def test_statements_served_are_recorded_and_are_ledger_claims():
    ids = {c.id for c in claims.CLAIMS}
    assert set(RECORD["statements_served"]) == {name for name, *_ in calibration.PARAMETERS}
    for name, served in RECORD["statements_served"].items():
        assert served and set(served) <= ids, name


def test_values_lie_inside_their_bounds_and_the_mounting_is_physical():
    lo, hi = calibration.physical_mount_range()
    assert RECORD["optimum"]["bounds"]["mount_contraction"] == pytest.approx([lo, hi])
    eps = Mounting().contraction
    assert lo < eps < hi
    in_code = calibration.defaults()
    for name, _, a, b, _, _ in calibration.PARAMETERS[1:]:
        assert a <= in_code[name] <= b * (1 + 1e-9), name
    # over the stroke the stretched muscle stays below the ideal McKibben force
    m = Muscle()
    z = np.linspace(-calibration.STROKE_LIMIT, calibration.STROKE_LIMIT, 201)
    l1, l2 = Mounting().lengths(m, z)
    bound = calibration.ideal_mckibben_gain(l2, m.geometry, m.params["beta_m"])
    assert np.all(m.gain(l2) < bound)
    assert 1 - l1.min() / m.geometry.l_m0 <= calibration.MAX_CONTRACTION
    # mounted at rest length it would not be: 42 % above the bound at +20 mm
    _, l2_rest = Mounting(contraction=0.0).lengths(m, 0.02)
    ratio = float(m.gain(l2_rest) / calibration.ideal_mckibben_gain(l2_rest, m.geometry,
                                                                    m.params["beta_m"]))
    assert ratio == pytest.approx(1.42, abs=0.01)


def test_ideal_mckibben_gain_is_the_cylinder_at_rest_length():
    m = Muscle()
    beta = m.params["beta_m"]
    g = calibration.ideal_mckibben_gain(m.geometry.l_m0, m.geometry, beta)
    assert g == pytest.approx(m.geometry.area * (2 / math.tan(beta) ** 2 - 1), rel=1e-12)
    b = m.geometry.l_m0 / math.cos(beta)
    assert calibration.ideal_mckibben_gain(b / math.sqrt(3) * 0.99, m.geometry, beta) == 0.0


def test_levels_keep_the_papers_ranking_of_input_power():
    rms = {c: horizontal_level(c) * get_class(c).rms_target for c in ("EM3", "EM5", "EM6")}
    assert rms["EM3"] > rms["EM5"] > rms["EM6"]
    assert horizontal_level("EM1") == 1.0        # a class the paper does not use: ISO level


def test_the_recorded_ledger_evaluates_every_claim():
    led = RECORD["ledger_at_adopted"]
    assert [c["id"] for c in led["claims"]] == [c.id for c in claims.CLAIMS]
    assert all(c["verdict"] in VERDICTS for c in led["claims"])
    assert sum(led["counts"].values()) == len(claims.CLAIMS)


def test_linearised_seat_lagged_displacement_feedback_is_negative_damping():
    f, tau, ka1, ka2 = 2.0, 0.03, 600.0, 10000.0
    _, _, c_eff, k_eff = linear_seat([f], k=7000.0, ka1=ka1, ka2=ka2, tau=tau, delay=0.0)
    w = 2 * math.pi * f
    assert c_eff[0] == pytest.approx((ka1 - tau * ka2) / (1 + (w * tau) ** 2))
    assert k_eff[0] == pytest.approx((ka2 + w * w * tau * ka1) / (1 + (w * tau) ** 2))
    # without lag the feedback is the stiffness ka2 and the damping ka1 exactly
    _, _, c0, k0 = linear_seat([f], k=7000.0, ka1=ka1, ka2=ka2, tau=0.0, delay=0.0)
    assert (c0[0], k0[0]) == pytest.approx((ka1, ka2))


def test_set_level_stiffness_falls_with_the_pre_contraction():
    k0 = set_level_stiffness(Seat().with_(contraction=0.0))
    k1 = set_level_stiffness()
    assert k0 == pytest.approx(5045.0, rel=1e-3)     # 2·G·p0/νm of the shipped muscle
    assert 0 < k1 < k0


def test_loss_terms_on_a_short_seat():
    ev = Evidence(duration=6.0, seed=2)
    terms = calibration.loss_terms(ev, controllers=("atmega328p",))
    assert {c for c, *_ in terms} <= {c.id for c in claims.CLAIMS}
    assert all(math.isfinite(x) for *_, x in terms)   # a missing quantity is a far violation
    assert calibration.loss(ev, ("atmega328p",)) >= 0.0
    assert calibration.term_cost("input_ranking", 1.0) == 10.0
    assert calibration.term_cost("em3_tp", 1.0) == pytest.approx(math.log(2.0))


def test_calibrate_runs_end_to_end_and_writes_a_record(tmp_path):
    # a tiny budget: one screened point, three local evaluations on a short record
    result = calibration.calibrate(duration=3.0, n_screen=1, screen_duration=3.0, maxfev=3,
                                   local_controllers=("atmega328p",))
    assert next(h["stage"] for h in result.history) == "screen"
    assert result.loss == min(h["loss"] for h in result.history if h["stage"] == "local")
    lo, hi = result.bounds["mount_contraction"]
    assert lo <= result.values["mount_contraction"] <= hi
    adopted = {k: calibration.round_sig(v) for k, v in result.values.items()}
    ledger = claims.evaluate(calibration.evidence_at(adopted, 3.0),
                             claims=[claims.get_claim("cost")])
    path = calibration.write_record(result, adopted, ledger, tmp_path / "rec.json")
    back = calibration.read_record(path)
    assert back["adopted"] == adopted and back["ledger_at_adopted"]["counts"]["reproduced"] == 1

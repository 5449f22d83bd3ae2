"""Batched kernel: K seats stepped together give each the run it has alone; the rational
tanh of the friction law: bounded, odd, monotone, accurate, and invisible in a_w."""

import math

import numpy as np
import pytest

from pamident.seat import passive as passive_module
from pamident.seat.batch import prepare_run, run_group, schedule_key, simulate_batch
from pamident.seat.motion import band_limited_noise
from pamident.seat.passive import TANH_CLIP, TANH_MAX_ERROR, tanh_rational
from pamident.seat.plant import numba_available, simulate
from pamident.seat.seat import Seat

MOTION = band_limited_noise(duration=4.0, rms=0.8, band=(0.5, 12.0), seed=5)


def _same(a: dict, b: dict) -> bool:
    """Equal summaries (NaN equal to NaN)."""
    return a.keys() == b.keys() and all(
        x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x)
                   and math.isnan(y)) for x, y in zip(a.values(), b.values()))


def _seats():
    base = Seat()
    return [base, base.with_(ka1=0.0, ka2=0.0), base.with_(ka1=2400.0, ka2=1800.0),
            base.with_(m1=110.0), base.with_(tau=0.06), base.with_(kb3=4e8, kc=7000.0),
            base.with_(controller="crio9074"), base.with_(dead_time=0.003),
            Seat(controller="ideal"), Seat(controller="passive"),
            base.with_(controller__adc_bits=8)]


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_batch_gives_every_seat_its_single_run_to_the_last_digit(engine):
    if engine == "numba" and not numba_available():
        pytest.skip("numba not installed")
    motion = MOTION if engine == "numba" else band_limited_noise(1.2, rms=0.8, seed=5)
    seats = _seats()
    runs = simulate_batch(motion, seats, seed=4, engine=engine, series=True, batch_size=3)
    for seat, run in zip(seats, runs):
        alone = simulate(motion, seat, seed=4, engine=engine)
        for name in ("z", "body_acc", "p1", "p2", "u1", "u2", "force_demand", "z_measured",
                     "air_power"):
            np.testing.assert_array_equal(getattr(run, name), getattr(alone, name), err_msg=name)
        assert _same(run.summary(), alone.summary())


def test_summary_only_batch_matches_and_holds_no_series():
    seats = _seats()[:4]
    full = simulate_batch(MOTION, seats, seed=1, series=True)
    brief = simulate_batch(MOTION, seats, seed=1)
    assert [r.summary() for r in brief] == [r.summary() for r in full]
    assert not brief[0].has_series and full[0].has_series


def test_seats_of_different_schedules_are_not_stepped_together():
    run = prepare_run(MOTION)
    a, b = Seat(), Seat().with_(controller__rate=500.0)
    assert schedule_key(a, run.rate_int) != schedule_key(b, run.rate_int)
    assert schedule_key(a, run.rate_int) == schedule_key(a.with_(ka1=1.0, tau=0.01),
                                                         run.rate_int)
    from pamident.errors import UsageError

    with pytest.raises(UsageError, match="share the controller schedule"):
        run_group(run, [a, b])


def test_the_gains_really_act_in_a_batch():
    runs = simulate_batch(MOTION, [Seat().with_(ka1=k) for k in (0.0, 1200.0)])
    assert runs[0].summary()["seat"] != runs[1].summary()["seat"]


def test_rational_tanh_is_bounded_odd_monotone_and_accurate():
    x = np.linspace(-3 * TANH_CLIP, 3 * TANH_CLIP, 600_001)
    t = tanh_rational(x)
    assert np.max(np.abs(t - np.tanh(x))) <= TANH_MAX_ERROR
    assert np.all(np.abs(t) < 1.0)
    np.testing.assert_array_equal(tanh_rational(-x), -t)
    assert np.all(np.diff(t) >= -4e-16)      # monotone up to rounding
    assert tanh_rational(0.0) == 0.0
    small = np.array([1e-9, 1e-6])
    np.testing.assert_allclose(tanh_rational(small), small, rtol=1e-10)   # slope 1 at 0
    for v in (0.3, -2.0, 7.5, 40.0):
        assert passive_module._tanh_rational_scalar(v) == pytest.approx(float(tanh_rational(v)),
                                                                       rel=1e-15)


def test_rational_tanh_changes_body_aw_and_travel_by_under_1e6(monkeypatch):
    """The same runs with the exact tanh in the (interpreted) kernel: a_w and max |z| agree."""
    from pamident.signals.excitation import synthesize

    motion = synthesize("EM5", 6.0, seed=2)
    seats = [Seat(), Seat().with_(ka1=2400.0, ka2=0.0), Seat(controller="passive")]
    approx = [simulate(motion, s, seed=1, engine="numpy").summary() for s in seats]
    monkeypatch.setattr(passive_module, "_tanh_rational_scalar", math.tanh)
    exact = [simulate(motion, s, seed=1, engine="numpy").summary() for s in seats]
    for a, e in zip(approx, exact):
        assert a["body_aw_mps2"] != e["body_aw_mps2"] or a["max_abs_z_mm"] != e["max_abs_z_mm"]
        assert abs(a["body_aw_mps2"] / e["body_aw_mps2"] - 1) <= 1e-6
        assert abs(a["max_abs_z_mm"] / e["max_abs_z_mm"] - 1) <= 1e-6


def test_weighted_rms_rows_equal_one_record_at_a_time():
    from pamident.signals.comfort import weighted_rms, weighted_rms_rows

    x = np.random.default_rng(0).standard_normal((4, 3001))
    for fs in (1000.0, 200.0):
        np.testing.assert_array_equal(weighted_rms_rows(x, fs), [weighted_rms(r, fs) for r in x])


def test_padded_tables_hold_the_end_values_exactly_and_interpolate_inside():
    """pad_tables repeats each seat's last entry once; the lookup then needs no select:
    beyond either end it returns the end entry bit for bit (flagged), inside it is linear
    interpolation; seats sharing a table share its padded copy."""
    from pamident.seat.kernel import _gains_table, pad_tables

    a = np.linspace(1.0, 2.0, 11) ** 2
    b = np.linspace(3.0, 1.0, 7) ** 3
    g1 = np.concatenate([a, b])
    goff, (p1, p2) = pad_tables([0, 11, 0], [10, 6, 10], g1, 2 * g1)
    assert list(goff) == [0, 12, 0] and p1.size == 11 + 1 + 7 + 1
    assert p1[11] == a[-1] and p1[19] == b[-1] and np.all(p2 == 2 * p1)
    for off, n, table in ((goff[0], 10, a), (goff[1], 6, b)):
        for z in (-5.0, -1e-9, 0.0, n, n + 1e-9, n + 3.0):
            ga, gb, flag = _gains_table(z, p1, p2, int(off), n, 0.0, 1.0)
            end = table[0] if z <= 0 else table[-1]
            assert (ga, gb) == (end, 2 * end) and flag == (z <= 0 or z >= n)
        z = np.linspace(0.01, n - 0.01, 37)
        got = np.array([_gains_table(x, p1, p2, int(off), n, 0.0, 1.0)[0] for x in z])
        np.testing.assert_allclose(got, np.interp(z, np.arange(n + 1), table), rtol=1e-14)

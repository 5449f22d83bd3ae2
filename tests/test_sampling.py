"""The sampling clock: uniform within the printed resolution, exact rates, gaps refused."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pamident.errors import DataError
from pamident.io.sampling import clock, printed_resolution, rate_from_step
from pamident.io.timeseries import read_timeseries, sampling_rate, write_timeseries


def _printed(t, fmt):
    return np.array([float(fmt % x) for x in t])


def test_400_hz_log_stamped_to_1_ms_is_uniform_at_exactly_400_hz():
    t = np.round(np.arange(40000) / 400.0, 3)          # steps of 2 and 3 ms
    assert set(np.round(np.diff(t), 4)) == {0.002, 0.003}
    c = clock(t)
    assert c.fs_Hz == 400.0 and c.exact
    assert c.resolution_s == pytest.approx(1e-3)
    assert 0 < c.jitter_max_s <= 0.5e-3 + 1e-12 and c.jitter_rms_s < c.jitter_max_s


def test_six_significant_digits_past_100_s():
    # FIELD case: a 400 Hz clock printed with 6 significant digits steps 2-3 ms past 100 s
    t = _printed(np.arange(60000) / 400.0, "%.6g")
    assert clock(t).fs_Hz == 400.0


def test_float32_time_vector():
    t = (np.arange(600000, dtype=np.float32) / np.float32(1000.0)).astype(float)
    c = clock(t)
    assert c.fs_Hz == 1000.0 and c.jitter_max_s > 1e-6  # float32 spacing at 600 s is 61 µs


def test_pamidents_own_excite_output_at_2048_hz(tmp_path):
    from pamident.cli import main

    out = tmp_path / "em5.csv"
    assert main(["excite", "EM5", "--fs", "2048", "--duration", "60", "-o", str(out)]) == 0
    _, frame = read_timeseries(out, require=["platform_acc_mps2"])
    assert frame.attrs["fs"] == 2048.0
    assert frame.attrs["clock"]["exact"] and frame.attrs["clock"]["jitter_max_s"] <= 5e-6 + 1e-12


@pytest.mark.parametrize("gap", [2, 3, 50])
def test_gap_is_refused_naming_the_step(gap):
    t = np.round(np.arange(20000) / 1000.0, 6)
    t = np.concatenate([t[:7000], t[7000 + gap - 1:]])  # gap-1 samples lost at sample 7000
    with pytest.raises(DataError, match=r"not uniformly sampled: the step at sample 7000 "
                                        r"\(t = 6\.999 s\)"):
        clock(t)


def test_one_lost_sample_of_a_column_printed_to_the_step_is_refused():
    t = np.round(np.arange(10000) / 1000.0, 3)
    t = np.delete(t, 4000)
    with pytest.raises(DataError, match="sample 4000"):
        clock(t)


def test_irregular_logger_is_refused():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 5000))
    with pytest.raises(DataError, match=r"not uniformly sampled.*steps are off"):
        clock(np.round(t, 6))


def test_drifting_clock_is_refused():
    k = np.arange(100000)
    t = np.round(k / 1000.0 * (1 + 2e-4 * np.sin(k / 2e4)), 6)
    with pytest.raises(DataError, match="not uniformly sampled"):
        clock(t)


def test_unusual_rate_falls_back_to_the_fitted_one():
    fs = 1e8 / 60503.0  # a DAQ divisor rate with no short decimal form
    t = _printed(np.arange(5000) / fs, "%.9f")
    c = clock(t)
    assert c.fs_Hz == pytest.approx(fs, rel=1e-9)


@pytest.mark.parametrize("step, rate", [("0.000977", 1024.0), ("3,906250E-5", 25600.0),
                                        ("1.953125E-5", 51200.0), ("0.000250", 4000.0),
                                        ("0.500000", 2.0), ("0.0025", 400.0)])
def test_rate_from_a_printed_step(step, rate):
    assert rate_from_step(step) == rate


def test_printed_resolution_models():
    assert printed_resolution(np.array([0.001, 0.25, 10.125])) == pytest.approx(1e-3)
    q = printed_resolution(_printed(np.linspace(0.5001234, 500, 50), "%.6g"))
    assert q[0] == pytest.approx(1e-6) and q[-1] == pytest.approx(1e-3)


def test_csv_time_series_printed_to_ms_reads(tmp_path):
    t = np.round(np.arange(4000) / 400.0, 3)
    frame = pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(t), "body_acc_mps2": np.cos(t)})
    path = tmp_path / "ms.csv"
    write_timeseries(path, frame)
    _, back = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    assert back.attrs["fs"] == 400.0


@settings(max_examples=60, deadline=None)
@given(fs=st.sampled_from([100.0, 400.0, 500.0, 1000.0, 1024.0, 2048.0, 2500.0, 5000.0]),
       n=st.integers(50, 3000), t0=st.floats(0, 1000), decimals=st.integers(3, 8))
def test_rounded_uniform_clocks_are_accepted_with_their_rate(fs, n, t0, decimals):
    t0 = round(t0, 2)
    if 10.0 ** -decimals > 0.45 / fs:
        decimals = 6
    t = np.round(t0 + np.arange(n) / fs, decimals)
    if np.any(np.diff(t) <= 0):
        return
    c = clock(t)
    assert c.fs_Hz == pytest.approx(fs, rel=max(10.0 ** -decimals * fs / n * 4, 1e-9))
    assert c.jitter_max_s <= 0.5 * 10.0 ** -decimals + 1e-9


@settings(max_examples=40, deadline=None)
@given(n=st.integers(200, 3000), at=st.floats(0.1, 0.9), lost=st.integers(2, 20))
def test_lost_samples_are_always_refused(n, at, lost):
    t = np.round(np.arange(n + lost) / 1000.0, 6)
    i = int(at * n)
    t = np.concatenate([t[:i], t[i + lost:]])
    with pytest.raises(DataError, match="not uniformly sampled"):
        sampling_rate(t)

"""Time-series reader: uniform sampling, required columns, finite values."""

import numpy as np
import pandas as pd
import pytest

from pamident.errors import DataError
from pamident.io.timeseries import read_timeseries, sampling_rate, write_timeseries


def _frame(n=200, fs=500.0):
    t = np.arange(n) / fs
    return pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(2 * np.pi * 3 * t),
                         "body_acc_mps2": 0.5 * np.sin(2 * np.pi * 3 * t)})


def test_round_trip_and_rate(tmp_path):
    p = tmp_path / "ts.csv"
    write_timeseries(p, _frame(), {"controller": "atmega328p"})
    meta, frame = read_timeseries(p, require=["platform_acc_mps2", "body_acc_mps2"])
    assert meta["controller"] == "atmega328p"
    assert frame.attrs["fs"] == pytest.approx(500.0)
    np.testing.assert_allclose(frame["body_acc_mps2"], _frame()["body_acc_mps2"], atol=1e-8)


def test_missing_column(tmp_path):
    p = tmp_path / "ts.csv"
    write_timeseries(p, _frame().drop(columns="body_acc_mps2"))
    with pytest.raises(DataError, match="missing column.*body_acc_mps2"):
        read_timeseries(p, require=["body_acc_mps2"])


def test_nan_refused_with_row(tmp_path):
    f = _frame()
    f.loc[17, "platform_acc_mps2"] = np.nan
    p = tmp_path / "ts.csv"
    write_timeseries(p, f)
    with pytest.raises(DataError, match="first at data row 18"):
        read_timeseries(p)


@pytest.mark.parametrize("t, message", [
    ([0.0, 0.1, 0.1, 0.3], "must increase"),
    ([0.0, 0.1, 0.2, 0.5], "not uniformly sampled"),
    ([0.0], "at least 2"),
])
def test_bad_time_axis(t, message):
    with pytest.raises(DataError, match=message):
        sampling_rate(t)


def test_time_axis_in_milliseconds_is_named(tmp_path):
    f = _frame(n=200, fs=500.0)
    f["time_s"] = f["time_s"] * 1000.0  # a recorder that writes ms under time_s
    p = tmp_path / "ms.csv"
    write_timeseries(p, f)
    with pytest.raises(DataError, match="divide it by 1000"):
        read_timeseries(p)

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


def test_writer_gives_pandas_text_byte_for_byte_and_reads_back_to_8_digits(tmp_path):
    """The block writer's text is what pandas writes with %.8g; read back, every value is
    the written one to 8 significant digits; a NaN (written empty by pandas' rules)
    and a mixed-type table go through pandas."""
    import pandas as pd

    from pamident.io.timeseries import csv_text, read_timeseries, write_timeseries

    rng = np.random.default_rng(7)
    n = 45_001                                           # more than one block of rows
    frame = pd.DataFrame({
        "time_s": np.arange(n) / 1000.0,
        "platform_acc_mps2": rng.standard_normal(n),
        "wide": rng.standard_normal(n) * 10.0 ** rng.integers(-12, 9, n),  # not validated
        "body_acc_mps2": rng.standard_normal(n),
        "edge": np.r_[-0.0, 0.0, 1e30, -1e-30, 123456789.0, np.zeros(n - 5)],
    })
    pandas_text = frame.to_csv(index=False, float_format="%.8g", lineterminator="\n")
    assert csv_text(frame) == pandas_text
    path = write_timeseries(tmp_path / "run.csv", frame, {"source": "test", "fs_Hz": 1000})
    text = path.read_text()
    assert text.startswith("# source: test\n# fs_Hz: 1000\ntime_s,platform_acc_mps2,")
    _, back = read_timeseries(path, require=["platform_acc_mps2"])
    for col in frame.columns:
        np.testing.assert_allclose(back[col].to_numpy(), frame[col].to_numpy(), rtol=5e-8,
                                   atol=0, err_msg=col)
    # exactly the 8-digit decimal of each value, no more
    wide = frame["wide"].to_numpy()
    assert [float(f"{v:.8g}") for v in wide[:500]] == back["wide"].tolist()[:500]
    odd = frame.head(4).assign(air_power_W=[1.0, np.nan, 2.0, 3.0])
    assert csv_text(odd) == odd.to_csv(index=False, float_format="%.8g", lineterminator="\n")
    assert ",\n" in csv_text(odd)                        # the NaN written empty
    mixed = pd.DataFrame({"time_s": [0.0, 0.5], "n": [1, 2]})
    assert csv_text(mixed) == "time_s,n\n0,1\n0.5,2\n"

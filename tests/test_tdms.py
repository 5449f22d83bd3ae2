"""NI TDMS files as DAQmx and LabVIEW write them, written here with npTDMS's writer."""

import numpy as np
import pytest
from test_recordings import _write_tdms as _write  # one TDMS writer for the tests

from pamident.errors import DataError, DataWarning
from pamident.io.recordings import describe, load_table
from pamident.io.timeseries import read_timeseries


def _wave(fs, unit, start=0.0):
    return {"wf_increment": 1.0 / fs, "wf_start_offset": start, "unit_string": unit}


@pytest.fixture
def daq_file(tmp_path):
    """A DAQmx-like file: a 1 kHz group with a digital line, a decimated 100 Hz group."""
    fs, n = 1000.0, 3000
    t = np.arange(n) / fs
    acc_p = 0.3 * np.sin(2 * np.pi * 4 * t)
    acc_b = 0.1 * np.sin(2 * np.pi * 4 * t + 0.5) / 9.80665  # in g
    trigger = (np.arange(n) % 100) < 50
    path = tmp_path / "daq.tdms"
    _write(path, {
        "Acceleration": ({"rate": "1 kHz"}, {
            "Dev1/ai0": (acc_p, _wave(fs, "m/s^2")),
            "Dev1/ai1": (acc_b, _wave(fs, "g")),
            "Dev1/port0/line0": (trigger, {}),           # digital: no waveform properties
        }),
        "Decimated": ({}, {"Dev1/ai0": (acc_p[::10], _wave(fs / 10, "m/s^2"))}),
    }, file_props={"name": "seat run 3"})
    return path, t, acc_p, acc_b * 9.80665


def test_digital_line_without_waveform_properties_is_no_traceback(daq_file):
    path, t, acc_p, acc_b = daq_file
    meta, frame = load_table(path)
    assert meta["tdms_group"] == "Acceleration"
    np.testing.assert_allclose(frame["time_s"], t)
    assert set(np.unique(frame["Dev1/port0/line0"])) == {0.0, 1.0}  # bool → float
    assert frame.attrs["fs_Hz"] == 1000.0


def test_mapping_and_units_from_unit_string(daq_file):
    path, t, acc_p, acc_b = daq_file
    cmap = {"platform_acc_mps2": "Dev1/ai0", "body_acc_mps2": "Dev1/ai1"}
    with pytest.warns(DataWarning, match=r"converted body_acc_mps2: g → m/s2 .*unit from the file"):
        meta, frame = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"],
                                      map=cmap)
    np.testing.assert_allclose(frame["body_acc_mps2"], acc_b, rtol=1e-12)  # g → m/s²
    np.testing.assert_allclose(frame["platform_acc_mps2"], acc_p)
    assert frame.attrs["fs"] == 1000.0
    assert any("body_acc_mps2: g → m/s2" in c for c in frame.attrs["conversions"])


def test_without_a_map_the_needed_columns_are_missing_and_check_proposes(daq_file):
    path, *_ = daq_file
    with pytest.raises(DataError, match="missing column.*platform_acc_mps2"):
        read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    info = describe(path)
    assert info["fs_Hz"] == 1000.0 and info["samples"] == 3000
    assert info["groups"] == ["Acceleration", "Decimated"]
    names = {c["name"]: c for c in info["channels"]}
    assert names["Dev1/ai1"]["unit"] == "g" and names["Dev1/ai0"]["fs_Hz"] == 1000.0
    assert names["Dev1/port0/line0"]["fs_Hz"] is None
    # two accelerations with no word telling platform from seat: the user must say
    assert "platform_acc_mps2" not in info["proposal"]["map"]
    assert any("two accelerations" in n for n in info["proposal"]["notes"])


def test_decimated_group_by_name_and_unknown_group(daq_file):
    path, t, acc_p, _ = daq_file
    _, frame = load_table(path, group="Decimated")
    np.testing.assert_allclose(frame["time_s"], t[::10])
    assert frame.attrs["fs_Hz"] == 100.0
    with pytest.raises(DataError, match=r"no TDMS group 'Nope'.*'Acceleration', 'Decimated'"):
        load_table(path, group="Nope")


def test_the_group_holding_the_needed_channels_is_chosen(tmp_path):
    path = tmp_path / "two.tdms"
    _write(path, {
        "Setup": ({}, {"note": (np.arange(3.0), {})}),
        "Run": ({}, {"time": (np.arange(500) / 500.0, {"unit_string": "s"}),
                     "force": (np.linspace(0, 1, 500), {"unit_string": "kN"})}),
    })
    meta, frame = load_table(path, map={"force_N": "force"})
    assert meta["tdms_group"] == "Run"
    np.testing.assert_allclose(frame["force_N"], np.linspace(0, 1000, 500))
    np.testing.assert_allclose(frame["time_s"], np.arange(500) / 500.0)


def test_channels_of_different_rates_asked_together(tmp_path):
    path = tmp_path / "rates.tdms"
    n = 1000
    _write(path, {"g": ({}, {
        "fast": (np.sin(np.arange(n) / 50.0), _wave(1000.0, "m/s^2")),
        "slow": (np.sin(np.arange(n // 4) / 12.5), _wave(250.0, "m/s^2")),
    })})
    cmap = {"platform_acc_mps2": "fast", "body_acc_mps2": "slow"}
    with pytest.raises(DataError, match="different rates.*resample"):
        load_table(path, map=cmap)
    meta, frame = load_table(path, map=cmap, resample=True)
    assert frame.attrs["fs_Hz"] == 1000.0 and len(frame) == n
    inside = frame["time_s"] <= (n // 4 - 1) / 250.0
    np.testing.assert_allclose(frame["body_acc_mps2"][inside],
                               np.sin(frame["time_s"][inside] * 20.0), atol=2e-3)
    assert "linear interpolation" in meta["slow.resampled"]


def test_integer_channel_and_timestamp_time_channel(tmp_path):
    path = tmp_path / "ints.tdms"
    stamps = np.datetime64("2024-07-22T10:00:00") + (np.arange(200) * 5).astype("timedelta64[ms]")
    _write(path, {"log": ({}, {"Time": (stamps, {}), "counts": (np.arange(200, dtype=np.int16), {})})})
    _, frame = load_table(path)
    np.testing.assert_allclose(frame["time_s"], np.arange(200) * 0.005)
    assert frame["counts"].dtype.kind == "f"


@pytest.mark.parametrize("content", [b"TDSm" + b"\x00" * 20, b"TDSm\x0e\x00\x00\x00" + b"\xff" * 40,
                                     b"hello, this is text\n" * 5])
def test_broken_files_give_one_line(tmp_path, content):
    path = tmp_path / "bad.tdms"
    path.write_bytes(content)
    with pytest.raises(DataError) as exc:
        load_table(path)
    assert "\n" not in str(exc.value) and "bad.tdms" in str(exc.value)


def test_truncated_file_gives_one_line(tmp_path, daq_file):
    path, *_ = daq_file
    raw = path.read_bytes()
    cut = tmp_path / "cut.tdms"
    cut.write_bytes(raw[: len(raw) // 3])
    try:
        load_table(cut)
    except DataError as exc:
        assert "\n" not in str(exc)

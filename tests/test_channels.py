"""Channel names onto pamident columns, units converted, mappings proposed; unit slips."""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pamident.errors import DataError, UsageError
from pamident.io import csvio
from pamident.io.channels import ChannelInfo, ChannelMap, propose_mapping, split_unit_suffix
from pamident.io.recordings import describe, load_table
from pamident.io.timeseries import read_timeseries, write_timeseries
from pamident.muscle.forcedata import read_pam_forces
from pamident.units import convert, parse_unit, unit_factor

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.mark.parametrize("text, symbol", [("kN", "kN"), ("Newtons", "N"), ("m/s^2", "m/s2"),
                                          ("g", "g"), ("KPA", "kPa"), ("Deg C", "degC"),
                                          ("[mm]", "mm"), ("µm", "um"), ("Volts", "V"),
                                          ("ms", "ms"), ("mm/s²", "mm/s2")])
def test_unit_strings_of_real_files(text, symbol):
    assert parse_unit(text).symbol == symbol


def test_unknown_and_incompatible_units():
    assert parse_unit("EU") is None and parse_unit("NA") is None and parse_unit("") is None
    assert unit_factor("kN", "N") == 1000.0 and unit_factor("g", "m/s2") == 9.80665
    assert convert([1.0, 2.0], "bar", "kPa").tolist() == [100.0, 200.0]
    with pytest.raises(UsageError, match="cannot convert g .* to mm"):
        unit_factor("g", "mm")
    with pytest.raises(UsageError, match="unknown unit 'furlong'"):
        unit_factor("furlong", "m")


def test_unit_suffixes():
    assert split_unit_suffix("force_kN") == ("force", parse_unit("kN"))
    assert split_unit_suffix("platform_acc_mps2")[0] == "platform_acc"
    assert split_unit_suffix("Dev1/ai0") == ("Dev1/ai0", None)


def test_channel_map_from_command_line_items():
    cmap = ChannelMap.parse(["platform_acc_mps2=Dev1/ai0", "body_acc_mps2=seat"],
                            ["platform_acc=g"])
    assert cmap.columns == {"platform_acc_mps2": "Dev1/ai0", "body_acc_mps2": "seat"}
    with pytest.raises(UsageError, match="takes NAME=VALUE"):
        ChannelMap.parse(["platform_acc_mps2"])
    with pytest.raises(UsageError, match="not a pamident column.*did you mean platform_acc_mps2"):
        ChannelMap({"platform_acc_mps": "x"})
    with pytest.raises(UsageError, match="'furlongs' is not a unit"):
        ChannelMap(units={"force": "furlongs"})
    with pytest.raises(UsageError, match="more than one column"):
        ChannelMap({"platform_acc_mps2": "a", "body_acc_mps2": "a"})


def _csv(tmp_path, frame, meta=None, name="x.csv"):
    path = tmp_path / name
    csvio.write_commented_csv(path, frame, meta or {}, float_format="%.10g")
    return path


def test_map_and_declared_units_convert_onto_the_columns(tmp_path):
    t = np.arange(1000) / 500.0
    frame = pd.DataFrame({"t_ms": t * 1e3, "floor": 100 * np.sin(t), "seat": np.cos(t) / 9.80665})
    path = _csv(tmp_path, frame)
    with pytest.raises(DataError, match="missing column"):
        read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    meta, back = read_timeseries(
        path, require=["platform_acc_mps2", "body_acc_mps2"],
        map={"time_s": "t_ms", "platform_acc_mps2": "floor", "body_acc_mps2": "seat"},
        units={"time": "ms", "platform_acc": "cm/s2", "body_acc": "g"})
    np.testing.assert_allclose(back["time_s"], t, atol=1e-12)
    np.testing.assert_allclose(back["platform_acc_mps2"], np.sin(t), rtol=1e-9)
    np.testing.assert_allclose(back["body_acc_mps2"], np.cos(t), rtol=1e-9)
    assert back.attrs["fs"] == 500.0 and set(back.attrs["declared"]) >= {"time_s", "body_acc_mps2"}


def test_unit_suffix_columns_map_themselves(tmp_path):
    t = np.arange(500) / 250.0
    path = _csv(tmp_path, pd.DataFrame({"time_ms": t * 1e3, "platform_acc_mps2": np.sin(t),
                                        "body_acc_g": np.cos(t) / 9.80665}))
    _, back = read_timeseries(path, require=["platform_acc_mps2", "body_acc_mps2"])
    np.testing.assert_allclose(back["body_acc_mps2"], np.cos(t), rtol=1e-9)
    assert back.attrs["fs"] == 250.0


def test_mapped_channel_missing_or_of_the_wrong_quantity(tmp_path):
    path = _csv(tmp_path, pd.DataFrame({"time_s": np.arange(50) / 100.0, "ai0": np.ones(50)}))
    with pytest.raises(DataError, match=r"no channel 'ai1'.*did you mean 'ai0'"):
        load_table(path, map={"force_N": "ai1"})
    with pytest.raises(DataError, match=r"'ai0' .* is in V \(voltage\), not force.*sensitivity"):
        load_table(path, map={"force_N": "ai0"}, units={"ai0": "V"})


def test_usecols_reads_only_what_is_asked_for(tmp_path):
    t = np.arange(200) / 100.0
    path = _csv(tmp_path, pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(t),
                                        "body_acc_mps2": np.cos(t), "p1_bar": t}))
    _, back = read_timeseries(path, require=["platform_acc_mps2"], usecols=["body_acc_mps2"])
    assert list(back.columns) == ["time_s", "platform_acc_mps2", "body_acc_mps2"]


def test_proposal_for_a_file_of_lab_names():
    chans = [ChannelInfo("Time", "s", None, 100), ChannelInfo("Seat accel", "g", 1000.0, 100),
             ChannelInfo("Floor accel", "m/s^2", 1000.0, 100),
             ChannelInfo("LVDT", "mm", 1000.0, 100), ChannelInfo("P1", "kPa", 1000.0, 100),
             ChannelInfo("Dev1/ai7", "V", 1000.0, 100)]
    p = propose_mapping(chans)
    assert p["map"] == {"time_s": "Time", "body_acc_mps2": "Seat accel",
                        "platform_acc_mps2": "Floor accel", "displacement_mm": "LVDT",
                        "p1_bar": "P1"}
    assert p["units"] == {"body_acc_mps2": "g", "p1_bar": "kPa"}
    assert p["unassigned"] == ["Dev1/ai7"]


def test_describe_csv(tmp_path):
    t = np.round(np.arange(4000) / 400.0, 3)
    path = _csv(tmp_path, pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(t), "x": t}))
    info = describe(path)
    assert info["fs_Hz"] == 400.0 and info["samples"] == 4000 and info["format"] == "csv"
    assert [c["name"] for c in info["channels"]] == ["time_s", "platform_acc_mps2", "x"]
    assert info["proposal"]["map"]["platform_acc_mps2"] == "platform_acc_mps2"


# -- unit slips ---------------------------------------------------------------------
def _shipped_scaled(tmp_path, name, column, factor):
    """A shipped data file with one column multiplied by ``factor`` (a unit slip)."""
    meta, frame = csvio.read_commented_csv(DATA / name)
    frame[column] = frame[column] * factor
    return _csv(tmp_path, frame, meta), frame


def test_forces_in_kn_are_refused_naming_the_slip(tmp_path):
    path, frame = _shipped_scaled(tmp_path, "pam_forces.csv", "force_N", 1e-3)
    with pytest.raises(DataError, match=r"forces look like kN: max 1\.1.*--unit force=kN"):
        read_pam_forces(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = read_pam_forces(path, units={"force": "kN"})
    assert np.max(np.abs(data.force)) == pytest.approx(np.max(np.abs(frame["force_N"])) * 1000)


def test_pressures_in_mpa_are_refused(tmp_path):
    path, _ = _shipped_scaled(tmp_path, "pam_forces.csv", "pressure_bar", 0.1)
    with pytest.raises(DataError, match=r"pressures look like MPa.*--unit pressure=MPa"):
        read_pam_forces(path)


def test_passive_test_timed_in_ms_is_refused(tmp_path):
    from pamident.identification.passive import read_passive_forces

    path, _ = _shipped_scaled(tmp_path, "passive_forces.csv", "time_s", 1000.0)
    with pytest.raises(DataError, match=r"time_s looks like ms.*--unit time=ms"):
        read_passive_forces(path)


@pytest.mark.parametrize("column, factor, slip", [
    ("platform_acc_mps2", 1000.0, "mm/s²"), ("body_acc_mps2", 1000.0, "mm/s²"),
    ("p1_bar", 100.0, "kPa"), ("displacement_mm", 1000.0, "µm"), ("displacement_mm", 1e-3, "metres"),
])
def test_time_series_slips_are_named(tmp_path, column, factor, slip):
    t = np.arange(2000) / 500.0
    frame = pd.DataFrame({"time_s": t, "platform_acc_mps2": 1.5 * np.sin(9 * t),
                          "body_acc_mps2": 0.7 * np.sin(9 * t), "displacement_mm": 12 * np.sin(9 * t),
                          "p1_bar": 3 + np.sin(t)})
    frame[column] = frame[column] * factor
    path = tmp_path / "ts.csv"
    write_timeseries(path, frame)
    with pytest.raises(DataError, match=f"look like {slip}"):
        read_timeseries(path)


def test_declared_unit_is_not_second_guessed(tmp_path):
    t = np.arange(2000) / 500.0
    frame = pd.DataFrame({"time_s": t, "platform_acc_mps2": 1500 * np.sin(9 * t)})
    path = tmp_path / "ts.csv"
    write_timeseries(path, frame)
    with pytest.raises(DataError, match="look like mm/s²"):
        read_timeseries(path)
    _, back = read_timeseries(path, units={"platform_acc": "mm/s2"})
    assert np.max(back["platform_acc_mps2"]) == pytest.approx(1.5, rel=1e-3)


def test_values_that_overflow_are_refused(tmp_path):
    from pamident.io.plausibility import check_column

    with pytest.raises(DataError, match="overflow"):
        check_column(np.array([1.0, 1e200]), "force_N", "x", declared=True)

"""`pamident simulate`: summary, JSON, optional time series, and one-line errors."""

import json

import pytest

from pamident.io.timeseries import read_timeseries, write_timeseries
from pamident.seat.plant import band_limited_noise


@pytest.fixture(scope="module")
def platform_csv(tmp_path_factory):
    import pandas as pd

    m = band_limited_noise(4.0, 1000.0, (0.5, 10.0), 1.0, seed=2)
    path = tmp_path_factory.mktemp("sim") / "platform.csv"
    write_timeseries(path, pd.DataFrame({"time_s": m.time, "platform_acc_mps2": m.acceleration}),
                     {"source": "test"})
    return path


def test_default_class_summary_and_json_without_time_series(run_cli, tmp_path):
    out = tmp_path / "sim.json"
    code, stdout, err = run_cli("simulate", "--duration", "5", "--seed", "3", "--json", out)
    assert code == 0, err
    assert "EM5" in stdout and "SEAT" in stdout and "end-stop contacts" in stdout
    d = json.loads(out.read_text())
    s = d["summary"]
    for key in ("platform_aw_mps2", "body_aw_mps2", "max_abs_z_mm", "endstop_contacts",
                "peak_air_power_W"):
        assert key in s
    assert s["excitation"] == "EM5" and d["parameters"]["controller"]["name"] == "atmega328p"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.json"]


def test_file_input_time_series_output_and_options(run_cli, tmp_path, platform_csv):
    out = tmp_path / "out.csv"
    code, stdout, err = run_cli("simulate", "--excitation", platform_csv, "--controller",
                                "crio9074", "--ka1", "400", "--duration", "3", "-o", out)
    assert code == 0, err
    meta, frame = read_timeseries(out, require=["body_acc_mps2", "displacement_mm", "u1_V"])
    assert frame["time_s"].iloc[-1] == pytest.approx(3.0)
    assert json.loads(meta["gains"])["ka1"] == 400.0


def test_passive_uses_no_air(run_cli, tmp_path, platform_csv):
    out = tmp_path / "p.json"
    code, _, err = run_cli("simulate", "--excitation", platform_csv, "--controller", "passive",
                           "--json", out)
    assert code == 0, err
    assert json.loads(out.read_text())["summary"]["peak_air_power_W"] == 0.0


@pytest.mark.parametrize("args, needle", [
    (["--excitation", "EM42"], "unknown excitation class"),
    (["--excitation", "missing.csv"], "no such file"),
    (["--controller", "arduino"], "invalid choice"),
    (["--duration", "-1"], "positive"),
])
def test_bad_usage_one_line_exit_2(run_cli, args, needle):
    code, out, err = run_cli("simulate", *args)
    assert code == 2
    assert needle in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_bad_files_leave_outputs_alone(run_cli, tmp_path, platform_csv):
    keep = tmp_path / "keep.csv"
    keep.write_text("precious\n")
    bad_json = tmp_path / "fit.json"
    bad_json.write_text("{not json")
    code, _, err = run_cli("simulate", "--muscle", bad_json, "-o", keep)
    assert code == 2 and "not a JSON file" in err
    text_csv = tmp_path / "text.csv"
    text_csv.write_text("time_s,platform_acc_mps2\n0,a\n0.001,b\n")
    code, _, err = run_cli("simulate", "--excitation", text_csv, "-o", keep)
    assert code == 2 and "text" in err
    code, _, err = run_cli("simulate", "--excitation", platform_csv, "--duration", "60")
    assert code == 2 and "holds" in err
    code, _, err = run_cli("simulate", "--excitation", platform_csv, "-o", platform_csv)
    assert code == 2 and "overwrite an input" in err
    assert keep.read_text() == "precious\n"


def test_record_shorter_than_the_air_power_window_is_simulated(run_cli, tmp_path):
    # the 1 s moving-average peak is undefined for a short record: say so, don't refuse
    out = tmp_path / "short.json"
    code, stdout, err = run_cli("simulate", "--duration", "0.5", "--json", out)
    assert code == 0, err
    d = json.loads(out.read_text())
    assert d["summary"]["peak_air_power_W"] is None
    assert d["summary"]["duration_s"] == pytest.approx(0.5, abs=2e-3)
    assert any("shorter than" in n for n in d["notes"]) and "n/a" in stdout


def test_muscle_option_must_be_a_file(run_cli, tmp_path):
    code, _, err = run_cli("simulate", "--muscle", tmp_path, "--duration", "2")
    assert code == 2 and "folder" in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_bad_json_path_writes_no_time_series(run_cli, tmp_path, platform_csv):
    folder = tmp_path / "taken"
    folder.mkdir()
    code, _, err = run_cli("simulate", "--excitation", platform_csv, "-o", tmp_path / "out.csv",
                           "--json", folder)
    assert code == 2 and "folder" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


def test_a_class_is_applied_at_its_horizontal_level_unless_scale_is_given(run_cli, tmp_path):
    from pamident.signals.iso7096 import get_class, horizontal_level

    cls = get_class("EM3")
    out = tmp_path / "lvl.json"
    code, _, err = run_cli("simulate", "--excitation", "EM3", "--duration", "4", "--json", out)
    assert code == 0, err
    s = json.loads(out.read_text())["summary"]
    assert s["excitation_scale"] == pytest.approx(horizontal_level("EM3")) != 1.0
    assert "inferred from the paper" in s["excitation_scale_source"]
    assert s["platform_rms_mps2"] == pytest.approx(horizontal_level("EM3") * cls.rms_target,
                                                   rel=0.02)
    code, _, err = run_cli("simulate", "--excitation", "EM3", "--duration", "4", "--scale", "1",
                           "--json", out)
    assert code == 0, err
    s = json.loads(out.read_text())["summary"]
    assert s["excitation_scale"] == 1.0 and s["excitation_scale_source"] == "--scale"
    assert s["platform_rms_mps2"] == pytest.approx(cls.rms_target, rel=0.02)


def test_a_file_is_scaled_only_by_scale(run_cli, tmp_path, platform_csv):
    out = tmp_path / "file.json"
    code, _, err = run_cli("simulate", "--excitation", platform_csv, "--json", out)
    assert code == 0, err
    s = json.loads(out.read_text())["summary"]
    assert s["excitation_scale"] == 1.0 and s["excitation_scale_source"] == "file as recorded"


def test_summary_states_both_air_power_measures_and_the_window(run_cli, tmp_path):
    out = tmp_path / "air.json"
    code, stdout, err = run_cli("simulate", "--duration", "4", "--json", out)
    assert code == 0, err
    s = json.loads(out.read_text())["summary"]
    assert s["air_power_window_s"] == 1.0 and s["peak_air_power_W"] > 0
    # exergy = flow power × ln(p_supply/p0), supply at the valves' 8 bar gauge
    assert s["peak_air_exergy_W"] == pytest.approx(s["peak_air_power_W"] * 2.18557, rel=1e-4)
    assert "flow" in stdout and "exergy" in stdout

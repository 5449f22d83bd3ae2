"""Real recording layouts through the command line: --map, --unit, --group, check's JSON.

The issue this answers: a TDMS file that ``check`` called usable and ``analyze`` then
refused, LabVIEW files that could not be analysed because their channels are not named
as pamident's columns. Now ``check`` proposes a mapping, the commands take it, and both
run the same reader, so they agree.
"""

import json

import numpy as np
import pytest
from test_lvm import _cells, _file_header, _segment_header
from test_recordings import _write_tdms


def _labview_run(tmp_path, fs=500.0, seconds=40.0):
    """X_Columns No, decimal comma, accelerations in g on channels named by the DAQ."""
    n = int(fs * seconds)
    rng = np.random.default_rng(2)
    platform = np.convolve(rng.standard_normal(n), np.ones(25) / 25, mode="same")
    body = 0.6 * np.convolve(platform, np.ones(9) / 9, mode="same")
    text = _file_header("No", ",") + _segment_header(n, ["g", "g"], "2,000000E-3")
    text += "X_Value\tVoltage_0\tVoltage_1\tComment\n"
    for x, y in zip(_cells(platform / 9.80665, "{:.8f}"), _cells(body / 9.80665, "{:.8f}")):
        text += f"\t{x}\t{y}\n"
    path = tmp_path / "shaker_run.lvm"
    path.write_bytes(text.encode("cp1252"))
    return path, platform, body


def test_a_labview_recording_is_analysed_with_map_end_to_end(tmp_path, run_cli):
    path, platform, body = _labview_run(tmp_path)
    out = tmp_path / "a.json"
    code, _, err = run_cli("analyze", path, "--json", out)
    assert code == 2 and "platform_acc_mps2" in err and "Traceback" not in err
    code, text, err = run_cli("check", path, "--json", tmp_path / "c.json")
    assert code == 2
    listing = json.loads((tmp_path / "c.json").read_text())
    assert listing["usable"] is False and listing["reason"]
    assert [c["name"] for c in listing["channels"]][:2] == ["Voltage_0", "Voltage_1"]
    assert listing["fs_Hz"] == pytest.approx(500.0) and listing["samples"] == platform.size
    code, text, err = run_cli("analyze", path, "--map", "platform_acc_mps2=Voltage_0",
                              "--map", "body_acc_mps2=Voltage_1", "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text())
    # the file states g: converted to m/s², so the ratio is the true one
    from pamident.signals.comfort import weighted_rms

    want = weighted_rms(body, 500.0) / weighted_rms(platform, 500.0)
    assert doc["metrics"]["seat"] == pytest.approx(want, rel=2e-3)
    code, _, err = run_cli("check", path, "--map", "platform_acc_mps2=Voltage_0,"
                           "body_acc_mps2=Voltage_1", "--json", tmp_path / "c2.json")
    assert code == 0, err
    again = json.loads((tmp_path / "c2.json").read_text())
    assert again["usable"] is True and "analyze" in again["usable_by"]


def test_check_and_analyze_agree_on_a_tdms_file(tmp_path, run_cli):
    fs, n = 1000.0, 30_000
    t = np.arange(n) / fs
    acc = 0.3 * np.sin(2 * np.pi * 3 * t)
    wave = {"wf_increment": 1 / fs, "wf_start_offset": 0.0, "unit_string": "m/s^2"}
    path = tmp_path / "daq.tdms"
    _write_tdms(path, {"Acc": ({}, {"Dev1/ai0": (acc, wave), "Dev1/ai1": (0.5 * acc, wave),
                                    "Dev1/port0/line0": ((t % 1) < 0.5, {})})})
    # without a map: neither accepts it, and check says why and proposes channels
    code_c, out_c, err_c = run_cli("check", path, "--json", tmp_path / "c.json")
    code_a, _, err_a = run_cli("analyze", path)
    assert code_c == code_a == 2
    info = json.loads((tmp_path / "c.json").read_text())
    assert info["usable"] is False and "Dev1/ai0" in {c["name"] for c in info["channels"]}
    mapping = ["--map", "platform_acc_mps2=Dev1/ai0,body_acc_mps2=Dev1/ai1"]
    code_c, _, err_c = run_cli("check", path, *mapping)
    code_a, out_a, err_a = run_cli("analyze", path, *mapping)
    assert code_c == code_a == 0, (err_c, err_a)
    assert "SEAT" in out_a or "seat" in out_a.lower()


def test_unit_flag_converts_and_a_slip_is_named(tmp_path, run_cli):
    from pamident.muscle.forcedata import read_pam_forces

    data = read_pam_forces("data/pam_forces.csv")
    frame = data.to_frame()
    kn = frame.assign(force_N=frame["force_N"] / 1000.0)
    path = tmp_path / "kn.csv"
    kn.to_csv(path, index=False)
    code, _, err = run_cli("fit", path, "--starts", "0")
    assert code == 2 and "kN" in err                       # the slip is named
    code, out, err = run_cli("fit", path, "--starts", "0", "--unit", "force=kN")
    assert code == 0, err


def test_check_json_is_written_for_a_file_no_command_can_use(tmp_path, run_cli):
    path = tmp_path / "odd.csv"
    path.write_text("a,b\n1,2\n3,4\n5,6\n")
    code, _, err = run_cli("check", path, "--json", tmp_path / "o.json")
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1
    info = json.loads((tmp_path / "o.json").read_text())
    assert info["usable"] is False and info["kind"] is None and info["samples"] == 3

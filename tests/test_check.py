"""``pamident check``: tells the file kind by its columns, says what it holds, exit 0/2."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io

from pamident.io.timeseries import write_timeseries

DATA = Path(__file__).resolve().parents[1] / "data"


def _one_line_error(code, err):
    assert code == 2
    assert "Traceback" not in err and err.count("\n") == 1
    assert err.startswith("pamident check: error: ")


def test_shipped_muscle_data_are_usable(tmp_path, run_cli):
    out = tmp_path / "check.json"
    code, stdout, err = run_cli("check", DATA / "pam_forces.csv", "--json", out)
    assert code == 0, err
    assert "1616 rows" in stdout and "usable: yes (muscle force table)" in stdout
    assert "8 level(s) 1, 2, 3, 4, 5, 6, 7, 8 bar" in stdout
    info = json.loads(out.read_text())
    assert info["kind"] == "pam_forces" and info["usable"] is True
    assert info["rows"] == 1616 and len(info["curves"]) == 16 and info["single_muscle"] is True
    assert info["geometry"]["l_m0_mm"] == 250.0


def test_shipped_passive_loop_is_usable(run_cli):
    pytest.importorskip("pamident.identification.passive")
    code, stdout, err = run_cli("check", DATA / "passive_forces.csv")
    assert code == 0, err
    assert "usable: yes (passive loop)" in stdout


def _series(n=500, fs=100.0):
    t = np.arange(n) / fs
    return pd.DataFrame({"time_s": t,
                         "platform_acc_mps2": np.sin(2 * np.pi * 2 * t),
                         "displacement_mm": 3 * np.cos(2 * np.pi * 2 * t)})


def test_time_series_csv(tmp_path, run_cli):
    path = tmp_path / "ts.csv"
    write_timeseries(path, _series(), {"source": "test"})
    code, stdout, err = run_cli("check", path)
    assert code == 0, err
    assert "500 samples at 100 Hz" in stdout and "platform_acc_mps2" in stdout
    assert "usable: yes (time series)" in stdout


def test_time_series_mat(tmp_path, run_cli):
    path = tmp_path / "ts.mat"
    frame = _series()
    scipy.io.savemat(path, {c: frame[c].to_numpy() for c in frame.columns})
    code, stdout, err = run_cli("check", path)
    assert code == 0, err
    assert "500 samples at 100 Hz" in stdout


def test_time_series_with_gaps_is_refused(tmp_path, run_cli):
    frame = _series()
    frame.loc[100:, "time_s"] += 0.5  # a gap in the record
    for path in (tmp_path / "gap.csv", tmp_path / "gap.mat"):
        if path.suffix == ".csv":
            write_timeseries(path, frame)
        else:
            scipy.io.savemat(path, {c: frame[c].to_numpy() for c in frame.columns})
        code, _, err = run_cli("check", path)
        _one_line_error(code, err)
        assert "not uniformly sampled" in err


def test_unknown_table_names_all_kinds(tmp_path, run_cli):
    path = tmp_path / "x.csv"
    path.write_text("a,b\n1,2\n3,4\n")
    code, _, err = run_cli("check", path)
    _one_line_error(code, err)
    assert "pam_forces" in err and "passive loop" in err and "time series" in err
    assert "the columns are: a, b" in err


def test_force_without_pressure_is_a_pam_forces_error(tmp_path, run_cli):
    path = tmp_path / "x.csv"
    path.write_text("displacement_mm,force_N\n1,2\n3,4\n")
    code, _, err = run_cli("check", path)
    _one_line_error(code, err)
    assert "missing column(s) pressure_bar" in err


def test_unknown_suffix_and_missing_file(tmp_path, run_cli):
    path = tmp_path / "x.xlsx"
    path.write_bytes(b"PK\x03\x04")
    code, _, err = run_cli("check", path)
    _one_line_error(code, err)
    assert "unknown file type" in err
    code, _, err = run_cli("check", tmp_path / "missing.csv")
    assert code == 2 and "no such file" in err and "Traceback" not in err


def test_json_onto_the_input_is_refused(tmp_path, run_cli):
    path = tmp_path / "p.csv"
    path.write_bytes((DATA / "pam_forces.csv").read_bytes())
    code, _, err = run_cli("check", path, "--json", path)
    assert code == 2 and "overwrite an input" in err
    assert path.read_bytes() == (DATA / "pam_forces.csv").read_bytes()

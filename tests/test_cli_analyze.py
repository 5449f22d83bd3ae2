"""`pamident analyze FILE`: summary, JSON contract (docs/cli.md#pamident-analyze), figure, one-line errors."""

import json

import numpy as np
import pandas as pd
import pytest
from test_spectral import assert_analyze_contract, base_excited_record, tp_1dof

from pamident.io.timeseries import write_timeseries


def _write(path, duration=60.0, fs=200.0, **columns):
    t, platform, body = base_excited_record(duration=duration, fs=fs, band=(0.5, 10.0))
    frame = pd.DataFrame({"time_s": t, "platform_acc_mps2": platform, "body_acc_mps2": body,
                          "displacement_mm": 0.0 * t})
    for name, value in columns.items():
        frame[name] = value
    write_timeseries(path, frame, {"source": "test 1-DOF"})
    return path


@pytest.fixture
def record(tmp_path):
    return _write(tmp_path / "run.csv")


def _one_line_error(code, out, err, *words):
    assert code == 2, (code, err)
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for w in words:
        assert w in err, err


def test_summary_json_and_plot(run_cli, record, tmp_path):
    js, png = tmp_path / "out" / "a.json", tmp_path / "out" / "a.png"
    code, out, err = run_cli("analyze", record, "--resolution", "0.1", "--json", js,
                             "--plot", png)
    assert code == 0, err
    assert "SEAT" in out and "a_w" in out and "resolution 0.1 Hz" in out
    doc = json.loads(js.read_text())
    assert_analyze_contract(doc)
    assert doc["resolution_Hz"] == pytest.approx(0.1)
    assert doc["input_meta"]["source"] == "test 1-DOF"
    # the JSON carries the physics: Tp of the 1-DOF seat inside the excited band
    f = np.array(doc["frequency_Hz"])
    tp = np.array([np.nan if v is None else v for v in doc["transmissibility"]])
    sel = np.array(doc["excited"]) & (f > 0.8) & (f < 8)
    np.testing.assert_allclose(tp[sel], np.abs(tp_1dof(f[sel])), rtol=0.06)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_weighting_and_band_options(run_cli, record, tmp_path):
    js_d, js_k = tmp_path / "d.json", tmp_path / "k.json"
    assert run_cli("analyze", record, "--json", js_d)[0] == 0
    code, out, err = run_cli("analyze", record, "--weighting", "Wk", "--band", "1", "6",
                             "--json", js_k)
    assert code == 0, err
    d, k = json.loads(js_d.read_text()), json.loads(js_k.read_text())
    assert k["metrics"]["weighting"] == "Wk" and d["metrics"]["weighting"] == "Wd"
    assert k["metrics"]["body"]["aw_mps2"] != d["metrics"]["body"]["aw_mps2"]
    assert k["band_Hz"] == [1.0, 6.0]
    f = np.array(k["frequency_Hz"])
    np.testing.assert_array_equal(np.array(k["excited"]), (f >= 1) & (f <= 6))
    # default resolution for 60 s: max(0.05, 9/60) = 0.15 Hz
    assert d["resolution_Hz"] == pytest.approx(0.15, rel=1e-3)


def test_missing_column(run_cli, tmp_path):
    path = tmp_path / "platform_only.csv"
    t = np.arange(2000) / 100.0
    write_timeseries(path, pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(t)}))
    _one_line_error(*run_cli("analyze", path), "body_acc_mps2")


def test_too_short_for_resolution(run_cli, tmp_path):
    path = _write(tmp_path / "short.csv", duration=10.0, fs=100.0)
    _one_line_error(*run_cli("analyze", path, "--resolution", "0.05"), "too short")


def test_nan_in_data(run_cli, tmp_path, record):
    text = record.read_text().splitlines()
    i = next(n for n, line in enumerate(text) if line and line[0].isdigit()) + 100
    cells = text[i].split(",")
    cells[1] = "nan"
    text[i] = ",".join(cells)
    bad = tmp_path / "nan.csv"
    bad.write_text("\n".join(text) + "\n")
    _one_line_error(*run_cli("analyze", bad), "non-finite")


def test_non_uniform_time(run_cli, tmp_path):
    t = np.arange(4000) / 100.0
    t[2000:] += 0.004
    path = tmp_path / "jitter.csv"
    write_timeseries(path, pd.DataFrame({"time_s": t, "platform_acc_mps2": np.sin(t),
                                         "body_acc_mps2": np.cos(t)}))
    _one_line_error(*run_cli("analyze", path), "not uniformly sampled")


@pytest.mark.parametrize("args, words", [
    (("--band", "5", "1"), ("band",)),
    (("--overlap", "1.2"), ("overlap",)),
    (("--weighting", "Wz"), ("invalid choice",)),
    (("--resolution", "-1"), ("positive",)),
])
def test_bad_options(run_cli, record, args, words):
    _one_line_error(*run_cli("analyze", record, *args), *words)


def test_missing_file(run_cli, tmp_path):
    _one_line_error(*run_cli("analyze", tmp_path / "nope.csv"), "no such file")


def test_outputs_never_touch_input_or_existing_files_on_error(run_cli, record, tmp_path):
    before = record.read_bytes()
    _one_line_error(*run_cli("analyze", record, "--json", record), "overwrite an input")
    assert record.read_bytes() == before
    js = tmp_path / "keep.json"
    js.write_text("old")
    _one_line_error(*run_cli("analyze", record, "--resolution", "1000", "--json", js))
    assert js.read_text() == "old"
    # an unknown figure format fails before anything is written
    _one_line_error(*run_cli("analyze", record, "--json", js, "--plot", tmp_path / "f.xyz"),
                    "f.xyz")
    assert js.read_text() == "old" and not (tmp_path / "f.xyz").exists()
    _one_line_error(*run_cli("analyze", record, "--json", js, "--plot", js), "choose different")


def test_record_shorter_than_the_mtvv_window_is_analysed_without_mtvv(run_cli, tmp_path):
    path = _write(tmp_path / "half.csv", duration=0.5, fs=1000.0)
    js = tmp_path / "h.json"
    from pamident.errors import DataWarning

    with pytest.warns(DataWarning, match="MTVV not computed"):
        code, out, err = run_cli("analyze", path, "--json", js)
    assert code == 0, err
    assert "Traceback" not in err and "MTVV" in out
    doc = json.loads(js.read_text())
    assert doc["metrics"]["body"]["mtvv"] is None and doc["metrics"]["body"]["aw_mps2"] > 0


@pytest.mark.parametrize("bad", ["folder", "afile/x.json"])
def test_bad_json_path_is_one_line_and_leaves_no_plot(run_cli, record, tmp_path, bad):
    (tmp_path / "folder").mkdir()
    (tmp_path / "afile").write_text("")
    png = tmp_path / "a.png"
    _one_line_error(*run_cli("analyze", record, "--plot", png, "--json", tmp_path / bad))
    assert not png.exists() and list((tmp_path / "folder").iterdir()) == []


def test_band_above_nyquist(run_cli, record):
    _one_line_error(*run_cli("analyze", record, "--band", "150", "180"), "no frequency")

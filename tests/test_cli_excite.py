"""``pamident excite CLASS``: the §5.1 CSV, the summary, JSON, figure and bad input."""

import json

import numpy as np
import pytest

from pamident.io.timeseries import read_timeseries

# short, coarse records keep the command-line tests fast; the physics is in test_excitation
FAST = ("--duration", "20", "--fs", "200")


def test_writes_the_time_series_and_prints_a_summary(run_cli, tmp_path):
    out, js, png = tmp_path / "em5.csv", tmp_path / "em5.json", tmp_path / "em5.png"
    code, stdout, err = run_cli("excite", "EM5", *FAST, "--seed", "3", "-o", out,
                                "--json", js, "--plot", png)
    assert code == 0, err
    meta, frame = read_timeseries(out, require=["platform_acc_mps2", "platform_vel_mps",
                                                "platform_disp_mm"])
    assert frame.attrs["fs"] == pytest.approx(200.0) and len(frame) == 4000
    assert meta["class"].startswith("EM5") and meta["seed"] == "3"
    assert meta["band_Hz"] == "0.5 12.5"
    result = json.loads(js.read_text())
    assert result["class"] == "EM5" and result["rms_mps2"] == pytest.approx(1.94)
    assert result["target_rms_mps2"] == 1.94 and result["band_Hz"] == [0.5, 12.5]
    assert result["peak_displacement_mm"] == pytest.approx(
        np.abs(frame["platform_disp_mm"]).max(), rel=1e-6)
    assert result["params"]["seed"] == 3 and result["output"] == str(out)
    assert png.stat().st_size > 10_000
    # the summary: rms against the target, peak displacement, band
    assert "1.9400 m/s² (target 1.9400 m/s²)" in stdout
    assert "peak" in stdout and "mm" in stdout and "0.5–12.5 Hz" in stdout
    assert err == ""


def test_options_reach_the_synthesis(run_cli, tmp_path):
    js = tmp_path / "r.json"
    code, _, err = run_cli("excite", "em3", *FAST, "--band", "1", "4", "--scale", "0.5",
                           "--method", "gaussian", "--level", "psd", "--seed", "9",
                           "-o", tmp_path / "r.csv", "--json", js)
    assert code == 0, err
    r = json.loads(js.read_text())
    assert r["band_Hz"] == [1.0, 4.0] and r["scale"] == 0.5 and r["method"] == "gaussian"
    assert r["level"] == "psd" and r["psd_gain"] == 1.0 and r["seed"] == 9
    assert r["duration_s"] == 20.0 and r["fs_Hz"] == 200.0


def test_same_seed_same_file_other_seed_other_file(run_cli, tmp_path):
    paths = [tmp_path / f"{i}.csv" for i in range(3)]
    for path, seed in zip(paths, ("1", "1", "2")):
        assert run_cli("excite", "EM6", *FAST, "--seed", seed, "-o", path)[0] == 0
    assert paths[0].read_bytes() == paths[1].read_bytes()
    assert paths[0].read_bytes() != paths[2].read_bytes()


def test_defaults_are_180_s_at_1_khz(run_cli, tmp_path):
    out = tmp_path / "d.csv"
    assert run_cli("excite", "EM6", "-o", out)[0] == 0
    _, frame = read_timeseries(out)
    assert len(frame) == 180_000 and frame.attrs["fs"] == pytest.approx(1000.0)


@pytest.mark.parametrize("args, fragment", [
    (("EM10",), "unknown excitation class"),
    (("EM3", "--band", "4", "2"), "below its upper edge"),
    (("EM3", "--band", "2", "2"), "below its upper edge"),
    (("EM3", "--band", "0", "5"), "must be > 0"),
    (("EM3", "--band", "-1", "5"), "must be > 0"),
    (("EM3", "--band", "0.5", "100"), "fs/2"),
    (("EM3", "--band", "0.5", "inf"), "finite"),
    (("EM6", "--fs", "30"), "fs/2"),
    (("EM3", "--band", "0.5"), "--band"),
    (("EM3", "--band", "a", "5"), "--band"),
    (("EM3", "--duration", "0"), "--duration"),
    (("EM3", "--duration", "-5"), "--duration"),
    (("EM3", "--duration", "0.001"), "no frequency bin"),
    (("EM3", "--fs", "0"), "--fs"),
    (("EM3", "--scale", "-1"), "--scale"),
    (("EM3", "--seed", "-1"), "--seed"),
    (("EM3", "--seed", "1.5"), "--seed"),
    (("EM3", "--method", "pink"), "--method"),
    (("EM3", "--plot", "fig.xyz"), "unknown figure format"),
    (("EM6", "--scale", "1e300"), "overflow"),
    (("EM3", "--band", "40", "90"), "measuring band"),
    (("EM3", "--fs", "1e9"), "samples"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(run_cli, tmp_path, args, fragment):
    out = tmp_path / "keep.csv"
    out.write_text("precious\n")
    args = tuple(str(tmp_path / a) if a.startswith("fig.") else a for a in args)
    extra = () if "--fs" in args else ("--fs", "200")
    code, stdout, err = run_cli("excite", *args, *extra, "-o", out)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in err
    assert out.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv"]


def test_output_is_required(run_cli):
    code, _, err = run_cli("excite", "EM3")
    assert code == 2 and "-o" in err and len(err.strip().splitlines()) == 1


def test_the_same_path_twice_is_refused(run_cli, tmp_path):
    out = tmp_path / "x.csv"
    code, _, err = run_cli("excite", "EM3", *FAST, "-o", out, "--json", out)
    assert code == 2 and "choose different paths" in err and not out.exists()


@pytest.mark.parametrize("bad", ["folder", "afile/x.json"])
def test_a_bad_second_output_leaves_no_first_output(run_cli, tmp_path, bad):
    (tmp_path / "folder").mkdir()
    (tmp_path / "afile").write_text("")
    out, png = tmp_path / "x.csv", tmp_path / "x.png"
    code, _, err = run_cli("excite", "EM3", *FAST, "-o", out, "--plot", png,
                           "--json", tmp_path / bad)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists() and not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "folder"]
    assert list((tmp_path / "folder").iterdir()) == []


def test_excite_keeps_the_iso_rms_while_simulate_applies_the_horizontal_level(run_cli, tmp_path):
    from pamident.signals.iso7096 import get_class, horizontal_level

    out, js = tmp_path / "em3.csv", tmp_path / "em3.json"
    code, _, err = run_cli("excite", "EM3", *FAST, "-o", out, "--json", js)
    assert code == 0, err
    r = json.loads(js.read_text())
    assert horizontal_level("EM3") != 1.0
    assert r["scale"] == 1.0 and r["target_rms_mps2"] == pytest.approx(get_class("EM3").rms_target)
    assert r["rms_mps2"] == pytest.approx(get_class("EM3").rms_target, rel=1e-6)

"""``pamident fit`` (docs/cli.md): exit codes, the JSON, --fix, inputs never touched."""

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from pamident.io.csvio import write_commented_csv
from pamident.muscle.forcedata import read_pam_forces
from pamident.muscle.models import Muscle

SHIPPED = Path(__file__).resolve().parents[1] / "data" / "pam_forces.csv"


def sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture
def forces(tmp_path):
    """A copy of the shipped force tests (pair tests and isobars)."""
    path = tmp_path / "pam_forces.csv"
    shutil.copyfile(SHIPPED, path)
    return path


@pytest.fixture
def pair_only(tmp_path):
    """The shipped pair tests alone (the paper's experiment)."""
    data = read_pam_forces(SHIPPED)
    sub = data.subset(data.muscle == 0)
    path = tmp_path / "pairs.csv"
    write_commented_csv(path, sub.to_frame(), {**sub.geometry_meta(), "source": "pair rows"})
    return path


def test_fit_prints_the_table_and_writes_the_design_json(run_cli, forces, tmp_path):
    before = sha(forces)
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", forces, "--json", out_json)
    assert code == 0, err
    assert sha(forces) == before  # the input is never written
    assert "νm" in out and "mm" in out and "max relative error" in out
    assert "determined" in out and "not identified" in out  # the identifiability sentence
    d = json.loads(out_json.read_text())
    assert d["model"] == "exponential"
    for name in ("beta_m", "mu_m", "eta_m", "nu_m"):
        assert {"value", "stderr", "vary"} <= set(d["params"][name])
    assert 15 < d["params"]["beta_m"]["value"] < 35          # degrees
    assert 0.02 < d["params"]["nu_m"]["value"] < 0.08         # metres
    assert d["params"]["beta_m"]["stderr"] is None            # βm/μm: one combination
    assert d["params"]["nu_m"]["stderr"] > 0
    assert d["constants"] == {**d["constants"], "d_m": 0.01, "l_m0": 0.25}
    assert d["constants"]["p0"] == pytest.approx(1.01325)     # bar
    assert 0 < d["max_relative_error"] < 0.1
    assert len(d["per_pressure"]) == 8
    assert {"pressure_bar", "max_relative_error", "rms_error_N"} == set(d["per_pressure"][0])
    assert d["identifiability"]["not_identified"] == ["beta_m", "mu_m"]
    assert d["source"].endswith("pam_forces.csv")
    # the simulator loads it back
    m = Muscle.from_json(out_json)
    assert m.params["nu_m"] == pytest.approx(d["params"]["nu_m"]["value"])


def test_fix_is_honoured_in_json_units(run_cli, forces, tmp_path):
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", forces, "--fix", "beta_m=25", "--fix", "nu_m=0.041",
                             "--json", out_json)
    assert code == 0, err
    d = json.loads(out_json.read_text())
    assert d["params"]["beta_m"] == {**d["params"]["beta_m"], "value": pytest.approx(25.0),
                                     "vary": False, "stderr": None}
    assert d["params"]["nu_m"]["value"] == pytest.approx(0.041) and not d["params"]["nu_m"]["vary"]
    assert d["params"]["mu_m"]["stderr"] is not None  # identified once βm is fixed
    assert d["settings"]["fix"] == {"beta_m": pytest.approx(25.0), "nu_m": pytest.approx(0.041)}


def test_pair_only_file_reports_the_lumped_gain(run_cli, pair_only, tmp_path):
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", pair_only, "--json", out_json, "--seed", "3")
    assert code == 0, err
    d = json.loads(out_json.read_text())
    ident = d["identifiability"]
    assert ident["not_identified"] == ["beta_m", "mu_m", "eta_m"]
    assert [c["name"] for c in ident["combinations"]] == ["lumped_gain"]
    truth = json.loads(SHIPPED.with_suffix(".truth.json").read_text())
    g = ident["combinations"][0]
    assert abs(g["value_display"] - truth["derived"]["lumped_gain_N_per_bar"]) < 4 * g["stderr_display"]
    assert "G =" in out and d["settings"]["seed"] == 3


def test_plot_is_written(run_cli, forces, tmp_path):
    png = tmp_path / "fit.png"
    code, out, err = run_cli("fit", forces, "--plot", png, "--loss", "soft_l1",
                             "--error", "absolute")
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("args, message", [
    (["--fix", "foo=1"], "no parameter 'foo'"),
    (["--fix", "beta_m"], "expected NAME=VALUE"),
    (["--fix", "beta_m=abc"], "not a number"),
    (["--fix", "beta_m=80"], "outside"),
    (["--fix", "beta_m=20", "--fix", "beta_m=21"], "given twice"),
    (["--prior", "eta_m=3"], "outside"),
    (["--model", "nope"], "unknown muscle model"),
    (["--starts", "-1"], "0 or more"),
])
def test_bad_options_exit_2_with_one_line_and_write_nothing(run_cli, forces, tmp_path, args,
                                                            message):
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", forces, *args, "--json", out_json)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out_json.exists()


@pytest.mark.parametrize("content", [b"", b"\x00\x01\x02binary", b"a,b\n1,2\n",
                                     b"pressure_bar,displacement_mm,force_N\n1,x,3\n"])
def test_bad_files_exit_2_and_leave_an_existing_output_alone(run_cli, tmp_path, content):
    bad = tmp_path / "bad.csv"
    bad.write_bytes(content)
    out_json = tmp_path / "fit.json"
    out_json.write_text("previous result")
    code, out, err = run_cli("fit", bad, "--json", out_json)
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert out_json.read_text() == "previous result"
    assert bad.read_bytes() == content


def test_missing_file_exits_2(run_cli, tmp_path):
    code, out, err = run_cli("fit", tmp_path / "none.csv")
    assert code == 2 and "no such file" in err


def test_output_onto_the_input_is_refused(run_cli, forces):
    before = sha(forces)
    code, out, err = run_cli("fit", forces, "--json", forces)
    assert code == 2 and "overwrite an input" in err
    assert sha(forces) == before
    code, out, err = run_cli("fit", forces, "--plot", forces)
    assert code == 2 and sha(forces) == before


def test_unusable_plot_path_writes_no_json(run_cli, forces, tmp_path):
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", forces, "--json", out_json, "--plot", tmp_path / "fig.nope")
    assert code == 2 and "Traceback" not in err
    assert not out_json.exists()
    assert not list(tmp_path.glob("*.nope")) and not list(tmp_path.glob(".fig*"))


def test_same_path_for_json_and_plot_is_refused(run_cli, forces, tmp_path):
    code, out, err = run_cli("fit", forces, "--json", tmp_path / "x.png", "--plot", tmp_path / "x.png")
    assert code == 2 and "two outputs" in err


def test_fit_is_reproducible(run_cli, forces, tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert run_cli("fit", forces, "--json", a)[0] == 0
    assert run_cli("fit", forces, "--json", b)[0] == 0
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    for k in da["params"]:
        assert da["params"][k]["value"] == db["params"][k]["value"]
    assert np.isclose(da["max_relative_error"], db["max_relative_error"])


def test_every_parameter_fixed_evaluates_the_given_muscle(run_cli, forces, tmp_path):
    # Nothing left to fit: the command reports the given muscle's errors (it used to
    # crash with an IndexError while writing the identifiability sentence).
    out_json = tmp_path / "fit.json"
    code, out, err = run_cli("fit", forces, "--fix", "beta_m=23,mu_m=3.8,eta_m=0.75,nu_m=0.04",
                             "--json", out_json)
    assert code == 0, err
    assert "no parameter was fitted" in out
    doc = json.loads(out_json.read_text())
    assert all(p["status"] == "fixed" and p["stderr"] is None and not p["vary"]
               for p in doc["params"].values())
    assert doc["max_relative_error"] < 0.1  # the true muscle on its own data
    assert Muscle.from_json(out_json).params["nu_m"] == pytest.approx(0.04)


def test_bad_json_path_writes_no_figure(tmp_path, run_cli):
    # all outputs or none: a --json that cannot be written must not leave the --plot behind
    folder = tmp_path / "taken"
    folder.mkdir()
    code, _, err = run_cli("fit", SHIPPED, "--plot", tmp_path / "fig.png", "--json", folder)
    assert code == 2 and "folder" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]

"""Real-muscle tests: the isometric protocol, continuous sweeps, the realistic synthetic
muscle, recovery of its parameters, the lack-of-fit verdict and model choice.

``data/pam_isometric.csv`` holds isometric tests of a muscle with a threshold pressure
(``tondu_lopez_elastic``), hysteresis and three repeats, generated with ground truth: the
best model must recover that truth at the noise floor, and the paper's exponential model,
which cannot follow a threshold, must be flagged as lack of fit.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pamident.errors import DataError, DataWarning, UsageError
from pamident.identification.adequacy import runs_z
from pamident.identification.muscle import MuscleFit, fit_muscle
from pamident.identification.selection import name_better_model, select_model
from pamident.io import csvio
from pamident.muscle.forcedata import ForceData, read_pam_forces
from pamident.muscle.models import Muscle
from pamident.muscle.synthetic import generate_isometric_forces, realistic_muscle
from pamident.units import BAR

DATA = Path(__file__).resolve().parents[1] / "data"
ISO = DATA / "pam_isometric.csv"
TRUTH = json.loads((DATA / "pam_isometric.truth.json").read_text())


def _write(path, frame, meta):
    csvio.write_commented_csv(path, frame, meta)
    return path


# -- the shipped file ------------------------------------------------------------------------
def test_regenerating_reproduces_the_isometric_files_byte_for_byte(tmp_path, run_cli):
    out = tmp_path / "pam_isometric.csv"
    code, _, err = run_cli("synth", "pam-isometric", "-o", out)
    assert code == 0, err
    assert out.read_bytes() == ISO.read_bytes()
    assert (tmp_path / "pam_isometric.truth.json").read_bytes() == \
        (DATA / "pam_isometric.truth.json").read_bytes()
    readme = (DATA / "README.md").read_text()
    assert "pamident synth pam-isometric -o data/pam_isometric.csv" in readme
    assert TRUTH["command"].startswith("pamident synth pam-isometric --seed 20240723")


def test_truth_is_the_realistic_muscle_the_description_asks_for():
    muscle = Muscle.from_dict(TRUTH)
    assert muscle == realistic_muscle()
    g = muscle.geometry
    f6 = [float(muscle.force(g.p0 + 6 * BAR, g.l_m0 * (1 - e))) for e in (0.0, 0.13)]
    assert f6[0] == pytest.approx(430, abs=5) and f6[1] == pytest.approx(50, abs=5)
    assert float(muscle.threshold_pressure(g.l_m0 * 0.96)) / BAR == pytest.approx(2.0, abs=0.1)
    assert TRUTH["derived"]["force_at_6_bar_N"][0] == pytest.approx(f6[0], rel=1e-9)


def test_the_header_protocol_groups_rows_by_length():
    data = read_pam_forces(ISO)
    assert data.protocol == "isometric" and data.has_branches
    curves = data.curves()
    assert len(curves) == 8      # two muscles at four lengths
    for _m, _held, mask in curves:
        # a curve: one length, both branches and all three repeats
        assert np.ptp(data.z[mask]) == 0 and set(data.branch[mask]) == {"loading", "unloading"}
        assert mask.sum() == 3 * 63
    assert any("slightly below zero" in n for n in data.notes)   # kept as measured
    assert data.force.min() < 0


def test_isometric_tests_are_recognised_without_the_header(tmp_path):
    text = "".join(line for line in ISO.read_text().splitlines(keepends=True)
                   if not line.startswith("# protocol"))
    path = tmp_path / "iso.csv"
    path.write_text(text)
    data = read_pam_forces(path)
    assert data.protocol == "isometric"
    assert any("recognised from the data" in n for n in data.notes)
    assert read_pam_forces(DATA / "pam_forces.csv").protocol == "isobaric"
    # the caller can still say otherwise
    assert read_pam_forces(path, protocol="isobaric").protocol == "isobaric"


def test_a_curve_needs_three_distinct_points(tmp_path):
    frame, _ = generate_isometric_forces(cycles=1, muscles=(1,), pressures_bar=(2.0, 4.0, 6.0),
                                         seed=1)
    ok = read_pam_forces(_write(tmp_path / "three.csv", frame, {"protocol": "isometric"}))
    assert len(ok.curves()) == 4     # 5 rows at 3 pressure levels each: usable
    two = frame[frame["pressure_bar"].round(0) != 6.0]
    with pytest.raises(DataError, match=r"curve \(muscle 1, from line \d+\) has only \d+ row\(s\) "
                                         r"at 2 pressure level"):
        read_pam_forces(_write(tmp_path / "two.csv", two, {"protocol": "isometric"}))


# -- continuous sweeps -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    frame, truth = generate_isometric_forces(cycles=2, muscles=(1,), sweep=True, fs=50.0,
                                             rate_bar_s=1.0, seed=2)
    path = tmp_path_factory.mktemp("sweep") / "sweep.csv"
    return _write(path, frame, truth["header"]), frame


def test_a_continuous_sweep_is_binned_with_the_width_reported(sweep_file):
    path, frame = sweep_file
    data = read_pam_forces(path)
    assert data.protocol == "isometric" and data.binning is not None
    b = data.binning
    assert b["width"] == 0.1 and b["unit"] == "bar" and b["samples"] == len(frame)
    assert b["branch_from"] == "phase column" and b["cycles"] == 2
    assert len(data) == b["points"] < len(frame) / 3
    assert any("0.1 bar bins" in n for n in data.notes)
    # each bin of each curve, branch and cycle is one point: 2 cycles × 2 branches × ~62 bins
    for _m, _held, mask in data.curves():
        assert 200 < mask.sum() < 260
    wide = read_pam_forces(path, bin_width=0.5)
    assert wide.binning["width"] == 0.5 and len(wide) < len(data) / 3


def test_without_a_phase_column_the_branch_is_the_sign_of_dp_dt(sweep_file, tmp_path):
    path, frame = sweep_file
    with_phase = read_pam_forces(path)
    bare = _write(tmp_path / "bare.csv", frame.drop(columns=["phase"]), {})
    data = read_pam_forces(bare)
    assert data.protocol == "isometric"          # recognised: the pressure is swept
    assert data.binning["branch_from"] == "sign of d(pressure)/dt"
    loading = {b: int(np.sum(d.branch == b)) for d in (data, with_phase) for b in ("loading",)}
    assert abs(int(np.sum(data.branch == "loading")) - int(np.sum(with_phase.branch == "loading"))) \
        <= 0.05 * len(data) + 5, loading


def test_sweep_fit_recovers_the_muscle(sweep_file):
    path, _ = sweep_file
    fit = fit_muscle(read_pam_forces(path), model="tondu_lopez_elastic", hysteresis=True, starts=1)
    assert not fit.lack_of_fit
    assert fit.protocol["binning"]["width"] == 0.1
    truth = realistic_muscle()
    l = truth.geometry.l_m0 * (1 - np.array([0.0, 0.04, 0.13]))
    p = truth.geometry.p0 + 5 * BAR
    np.testing.assert_allclose(fit.muscle.force(p, l), truth.force(p, l), rtol=0.03, atol=2.0)


# -- recovery, verdict, choice on the shipped isometric data -------------------------------------
@pytest.fixture(scope="module")
def iso_data():
    return read_pam_forces(ISO)


@pytest.fixture(scope="module")
def auto_fit(iso_data):
    return select_model(iso_data, hysteresis=True, starts=2)


def test_the_best_model_is_the_true_one_at_the_noise_floor(auto_fit):
    fit = auto_fit
    assert fit.model.name == "tondu_lopez_elastic"
    assert fit.comparison[0]["model"] == "tondu_lopez_elastic"
    assert fit.rms_error_N == pytest.approx(TRUTH["noise"]["std_N"], rel=0.1)
    assert not fit.lack_of_fit and fit.adequacy.ratio < 1.5
    assert fit.adequacy.noise_from == "repeats"   # three cycles per cell, per branch


def test_its_parameters_are_recovered_within_their_standard_errors(auto_fit):
    fit = auto_fit
    truth = realistic_muscle().params
    z = {}
    for name, value in truth.items():
        se = fit.stderr[name]
        assert se is not None and se > 0, name
        z[name] = (fit.values[name] - value) / se
    z["hysteresis"] = (fit.values["hysteresis"] - TRUTH["hysteresis"]["fraction"]) / \
        fit.stderr["hysteresis"]
    assert all(abs(v) < 3.0 for v in z.values()), z
    assert sum(abs(v) < 1.0 for v in z.values()) >= 3, z   # most within one standard error
    band = fit.band["max_half_width_N"]
    assert band == pytest.approx(0.03 * fit.band["at_tension_N"], rel=0.1)


def test_the_exponential_model_is_flagged_and_the_better_model_named(iso_data, auto_fit):
    paper = auto_fit.alternatives["exponential"]
    assert paper.lack_of_fit and paper.adequacy.ratio > 50
    a = paper.adequacy
    assert a.runs["too_few"] == a.runs["curves"] == 8
    assert a.systematic["by_length"]["one_sided"] >= 6
    single = name_better_model(fit_muscle(iso_data, model="exponential", starts=1), iso_data,
                               starts=1)
    assert single.adequacy.better_model in ("tondu_lopez_elastic", "sarosi")
    report = single.report()
    assert report.splitlines()[1].startswith("WARNING: the exponential model does not describe")
    assert f"--model {single.adequacy.better_model}" in report and "LACK OF FIT" in report


def test_without_the_hysteresis_term_the_band_counts_as_scatter(iso_data):
    fit = fit_muscle(iso_data, model="tondu_lopez_elastic", starts=1)
    assert not fit.lack_of_fit
    assert fit.adequacy.noise_from == "repeats and the loading/unloading band"
    assert fit.band is None and "hysteresis" not in fit.values


def test_the_shipped_isobaric_data_are_described_by_their_true_model():
    data = read_pam_forces(DATA / "pam_forces.csv")
    for hysteresis in (False, True):
        fit = fit_muscle(data, starts=0, hysteresis=hysteresis)
        assert not fit.lack_of_fit, fit.adequacy.sentence
    wrong = fit_muscle(data, model="chou_hannaford", starts=0)
    assert wrong.lack_of_fit


def test_runs_z_counts_runs():
    assert runs_z([1, -1] * 10) > 3            # alternating: too many runs
    assert runs_z([1] * 10 + [-1] * 10) < -3   # one shape: too few
    assert runs_z([1, 1, 1]) == 0.0


def test_json_round_trip_keeps_the_new_keys(auto_fit, tmp_path):
    path = tmp_path / "fit.json"
    doc = json.loads(auto_fit.to_json(path))
    assert {"comparison", "adequacy", "protocol", "hysteresis"} <= set(doc)
    assert "hysteresis" not in doc["params"]          # params load as a Muscle
    assert Muscle.from_dict(doc).model.name == "tondu_lopez_elastic"
    row = doc["comparison"][0]
    assert {"model", "aic", "bic", "rms_error_N", "max_relative_error"} <= set(row)
    assert doc["protocol"]["name"] == "isometric"
    back = MuscleFit.from_json(path)
    assert back.report() == auto_fit.report()
    assert back.adequacy.to_dict() == auto_fit.adequacy.to_dict()


# -- geometry from the user -----------------------------------------------------------------------
def _pair(tmp_path, meta):
    frame = pd.DataFrame({"pressure_bar": np.repeat([2.0, 4.0], 7),
                          "displacement_mm": np.tile(np.linspace(-15, 15, 7), 2)})
    z = frame["displacement_mm"].to_numpy() * 1e-3
    frame["force_N"] = Muscle().pair_force(frame["pressure_bar"].to_numpy() * BAR, z)
    return _write(tmp_path / "pair.csv", frame, meta)


def test_geometry_in_metres_is_honoured_not_replaced(tmp_path):
    data = read_pam_forces(_pair(tmp_path, {"l_m0": 0.26, "d_m": 0.012}))
    assert data.geometry.l_m0 == pytest.approx(0.26) and data.geometry.d_m == pytest.approx(0.012)
    assert not any("geometry assumed" in n for n in data.notes)


def test_two_spellings_must_agree_and_unknown_keys_are_reported(tmp_path):
    with pytest.raises(DataError, match="gives l_m0 twice"):
        read_pam_forces(_pair(tmp_path, {"l_m0_mm": 250, "l_m0": 0.26}))
    with pytest.warns(DataWarning, match="header key.* lm0 not known"):
        data = read_pam_forces(_pair(tmp_path, {"lm0": 0.26}))
    assert data.geometry.l_m0 == 0.25 and any("lm0 not known" in n for n in data.notes)


def test_cli_diameter_and_length_override_the_header(tmp_path, run_cli):
    path = _pair(tmp_path, {"d_m_mm": 10, "l_m0_mm": 250})
    out = tmp_path / "fit.json"
    code, stdout, err = run_cli("fit", path, "--diameter-mm", "12", "--length-mm", "300",
                                "--starts", "0", "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert doc["constants"]["d_m"] == pytest.approx(0.012)
    assert doc["constants"]["l_m0"] == pytest.approx(0.3)
    assert any("overrides the header's 10 mm" in n for n in doc["notes"])


# -- the command line ------------------------------------------------------------------------------
def test_cli_auto_prints_the_table_and_writes_comparison(tmp_path, run_cli):
    out = tmp_path / "auto.json"
    code, stdout, err = run_cli("fit", ISO, "--model", "auto", "--starts", "0", "--json", out)
    assert code == 0, err
    assert "model choice by BIC" in stdout and "* tondu_lopez_elastic" in stdout
    doc = json.loads(out.read_text())
    assert doc["model"] == "tondu_lopez_elastic"
    assert len(doc["comparison"]) == 6 and doc["comparison"][0]["chosen"]
    assert doc["adequacy"]["lack_of_fit"] is False and doc["adequacy"]["sentence"]
    flagged = {r["model"] for r in doc["comparison"] if r["lack_of_fit"]}
    assert {"exponential", "weibull", "tondu_lopez", "chou_hannaford"} <= flagged


@pytest.mark.parametrize("argv, pattern", [
    (["--model", "auto", "--fix", "beta_m=20"], "--fix and --prior name one model"),
    (["--hysteresis"], "needs loading and unloading branches"),
    (["--bin-width", "0"], "positive"),
    (["--protocol", "isochoric"], "invalid choice"),
])
def test_cli_refuses_bad_requests_in_one_line(tmp_path, run_cli, argv, pattern):
    path = _pair(tmp_path, {})
    code, _, err = run_cli("fit", path, "--starts", "0", *argv)
    assert code == 2 and pattern in err and "Traceback" not in err


def test_generator_refuses_bad_plans():
    with pytest.raises(UsageError, match="3 or more"):
        generate_isometric_forces(pressures_bar=(1.0, 2.0))
    with pytest.raises(UsageError, match="contractions"):
        generate_isometric_forces(contractions=(0.5,))
    with pytest.raises(UsageError, match="seed"):
        generate_isometric_forces(seed=-1)
    a, _ = generate_isometric_forces(cycles=1, muscles=(2,), seed=9)
    b, _ = generate_isometric_forces(cycles=1, muscles=(2,), seed=9)
    assert a.equals(b)


def test_from_arrays_takes_a_protocol_and_a_sweep():
    frame, _ = generate_isometric_forces(cycles=1, muscles=(1,), sweep=True, fs=20.0,
                                         rate_bar_s=1.0, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        data = ForceData.from_arrays(frame["pressure_bar"] * BAR, frame["displacement_mm"] / 1e3,
                                     frame["force_N"], muscle=frame["muscle"],
                                     time=frame["time_s"], phase=frame["phase"],
                                     protocol="isometric")
    assert data.binning["samples"] == len(frame) and math.isclose(data.binning["width"], 0.1)

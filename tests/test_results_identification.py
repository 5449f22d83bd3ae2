"""The fit results on the result protocol, and the one vocabulary of both fits.

MuscleFit and PassiveFit pass ``assert_result_protocol`` (summary of JSON scalars, report,
tagged JSON that round-trips through a file, provenance, a PamPlot); their summaries,
parameter tables and JSON use the same keys for the same things; a fit read back from its
JSON plots from its data file (checked by sha256) and still loads as a Muscle.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from result_protocol import assert_result_protocol

from pamident.errors import DataError
from pamident.identification.identifiability import STATUSES
from pamident.identification.muscle import MuscleFit, fit_muscle
from pamident.identification.passive import PassiveFit, fit_passive
from pamident.muscle.forcedata import read_pam_forces
from pamident.muscle.models import Muscle
from pamident.results import load, sha256_of
from pamident.seat.passive import PassiveParams
from pamident.seat.synthetic import synthesize_passive_loop

DATA = Path(__file__).resolve().parents[1] / "data"

#: Summary keys every fit has, with the same meaning.
SHARED = {"n_points", "n_varied", "rms_error_N", "max_error_N", "max_relative_error",
          "chisqr", "redchi", "aic", "bic", "success", "identified", "n_not_identified"}


@pytest.fixture(scope="module")
def muscle_fit(tmp_path_factory):
    """A fit of a copy of the shipped force tests (fast settings: one start)."""
    path = tmp_path_factory.mktemp("muscle") / "pam_forces.csv"
    shutil.copyfile(DATA / "pam_forces.csv", path)
    return fit_muscle(read_pam_forces(path), starts=1)


@pytest.fixture(scope="module")
def passive_fit(tmp_path_factory):
    """A fit of a copy of the shipped passive loop, given as a path."""
    path = tmp_path_factory.mktemp("passive") / "passive_forces.csv"
    shutil.copyfile(DATA / "passive_forces.csv", path)
    return fit_passive(path)


def test_muscle_fit_follows_the_result_protocol(muscle_fit, tmp_path):
    assert_result_protocol(muscle_fit, tmp_path=tmp_path)


def test_passive_fit_follows_the_result_protocol(passive_fit, tmp_path):
    assert_result_protocol(passive_fit, tmp_path=tmp_path)


def test_a_passive_fit_of_a_frame_in_memory_too(tmp_path):
    frame, _ = synthesize_passive_loop(seed=4, amplitude=0.015, speeds=(0.005, 0.05), fs=25.0)
    fit = fit_passive(frame)
    assert not fit.provenance.inputs and not fit.bumpers_reached
    assert_result_protocol(fit, tmp_path=tmp_path, plot=False)
    back = PassiveFit.from_dict(fit.to_dict())
    with pytest.raises(DataError, match="came from no file"):
        back.plot()


def test_both_fits_share_summary_keys_and_the_parameter_table(muscle_fit, passive_fit):
    m, p = muscle_fit.summary(), passive_fit.summary()
    assert SHARED <= set(m) and SHARED <= set(p)
    for s, fit in ((m, muscle_fit), (p, passive_fit)):
        assert s["n_points"] == len(fit.fitted_force) == fit.statistics["ndata"]
        assert s["rms_error_N"] == pytest.approx(np.sqrt(np.mean(fit.residuals**2)))
        assert s["max_error_N"] == pytest.approx(np.max(np.abs(fit.residuals)))
        assert s["identified"] == fit.identifiability.identified
    # parameters in JSON units, keyed with their unit
    assert m["beta_m_deg"] == pytest.approx(23.0) and m["beta_m_deg_stderr"] is None
    assert m["nu_m_m"] == pytest.approx(muscle_fit.values["nu_m"])
    assert p["kc_N_per_m"] == pytest.approx(passive_fit.values["kc"])
    assert p["m1_kg"] == 70.0 and p["m1_kg_stderr"] is None
    for fit in (muscle_fit, passive_fit):
        d = fit.to_dict()
        assert SHARED - {"n_varied", "chisqr", "redchi", "aic", "bic", "success", "identified",
                         "n_not_identified"} <= set(d)
        assert {"params", "identifiability", "statistics", "notes", "provenance"} <= set(d)
        for name, row in fit.params.items():
            assert row.status in STATUSES
            entry = d["params"][name]
            assert {"value", "stderr", "vary", "unit", "status", "symbol"} <= set(entry)
            assert entry["status"] == row.status
            assert (entry["stderr"] is None) == (row.stderr is None)
        ident = d["identifiability"]
        assert {"identified", "sentence", "determined", "not_identified", "resolved_by_prior",
                "fixed_by_user", "consistent_with_zero"} <= set(ident)
        assert ident["sentence"] == fit.identifiability.sentence in fit.report()


def test_the_status_says_how_each_value_was_obtained(muscle_fit, passive_fit):
    status = {k: p.status for k, p in muscle_fit.params.items()}
    assert status == {"beta_m": "prior", "mu_m": "fitted given priors", "eta_m": "fitted",
                      "nu_m": "fitted"}
    status = {k: p.status for k, p in passive_fit.params.items()}
    assert status["m1"] == "prior" and status["kc"] == status["fd0"] == "fitted"
    assert status["kb3"] == status["c"] == "consistent with zero"  # both are 0 in the truth
    # the passive fit's own verdict words stay where they were
    assert passive_fit.status["kc"] == "determined"
    fixed = fit_passive(DATA / "passive_forces.csv", fix={"v0": 0.01}, mass=80.0)
    assert fixed.params["v0"].status == fixed.params["m1"].status == "fixed"
    assert fixed.params["v0"].stderr is None and fixed.passive.m1 == 80.0


def test_the_reports_share_one_layout(muscle_fit, passive_fit):
    for fit in (muscle_fit, passive_fit):
        lines = fit.report().splitlines()
        assert lines[1].startswith("data: ") and lines[3] == ""
        assert lines[4].split() == ["parameter", "value", "stderr", "unit", "status"]
        assert any(line.startswith("chi-square ") and "AIC" in line for line in lines)
    assert "kN/m" in passive_fit.report() and "°" in muscle_fit.report()


def test_provenance_names_the_input_file_and_the_settings(muscle_fit, passive_fit):
    for fit in (muscle_fit, passive_fit):
        (source,) = fit.provenance.inputs
        assert source.sha256 == sha256_of(source.path)
        assert fit.provenance.version
    assert muscle_fit.provenance.seed == 0
    assert muscle_fit.provenance.parameters["starts"] == 1
    assert passive_fit.provenance.parameters["smooth_s"] == 0.1


def test_a_fit_read_back_plots_from_its_data_and_refuses_a_changed_file(tmp_path):
    import matplotlib.pyplot as plt

    data = tmp_path / "pam_forces.csv"
    shutil.copyfile(DATA / "pam_forces.csv", data)
    muscle_fit = fit_muscle(read_pam_forces(data), starts=0)
    path = tmp_path / "fit.json"
    muscle_fit.to_json(path)
    back = load(path)
    assert isinstance(back, MuscleFit) and back.data is None
    handle = back.plot()
    try:
        assert len(handle.axes) == 4
    finally:
        plt.close(handle.figure)
    np.testing.assert_allclose(back.fitted_force, muscle_fit.fitted_force, rtol=1e-12)
    # still the fit JSON of the simulator
    assert Muscle.from_json(path).params == pytest.approx(muscle_fit.muscle.params)
    assert back.values == muscle_fit.values and back.stderr == muscle_fit.stderr
    source = Path(back.provenance.inputs[0].path)
    source.write_text(source.read_text() + "\n")
    again = MuscleFit.from_json(path)
    with pytest.raises(DataError, match="changed since the fit"):
        again.plot()


def test_the_passive_fit_is_a_seat_fragment_and_keeps_its_old_names(passive_fit):
    assert isinstance(passive_fit.passive, PassiveParams)
    assert passive_fit.rms_error == passive_fit.rms_error_N
    np.testing.assert_array_equal(passive_fit.fitted, passive_fit.fitted_force)
    d = json.loads(passive_fit.to_json())
    assert d["kind"] == "passive_fit" and d["passive"]["kc"] == passive_fit.passive.kc
    assert d["params"]["kc"]["verdict"] == "determined"
    assert set(d["correlations"]) and all("," in k for k in d["correlations"])
    assert passive_fit.correlation("kb", "kb3") == pytest.approx(d["correlations"]["kb,kb3"])


def test_conf_interval_of_the_passive_fit_is_in_si(passive_fit):
    ci = passive_fit.conf_interval(sigmas=(1,))
    assert ci["method"] in ("profile", "covariance")
    for k in ("kc", "fd0"):
        lo, best, hi = (v for _, v in ci["intervals"][k])
        assert lo < passive_fit.values[k] < hi and best == pytest.approx(passive_fit.values[k])
        assert 0.3 < (hi - lo) / (2 * passive_fit.stderr[k]) < 3.0

"""Passive sub-system identification: ground-truth recovery, identifiability, reader, CLI."""

import hashlib
import json

import numpy as np
import pandas as pd
import pytest

from pamident.errors import DataError, UsageError
from pamident.identification.passive import PARAMS, design_matrix, fit_passive
from pamident.seat.passive import PassiveParams, load_cell_force
from pamident.seat.passive_data import read_passive_forces
from pamident.seat.synthetic import SYNTHETIC_TRUTH, synthesize_passive_loop, write_passive_dataset

OTHER = PassiveParams(m1=50.0, kc=8000.0, zb=0.015, kb=6.0e4, kb3=2.0e8, cb=300.0,
                      fd0=35.0, v0=0.005, c=100.0)

# Absolute tolerances [SI] for parameters whose truth may be 0; relative ones otherwise.
REL = {"kc": 0.02, "zb": 0.02, "kb": 0.03, "cb": 0.25, "fd0": 0.12, "v0": 0.2}
ABS = {"kb3": 3e7, "c": 80.0}


def _check_recovery(fit, truth: PassiveParams):
    for k in PARAMS:
        got, want = fit.values[k], getattr(truth, k)
        se = fit.stderr[k]
        assert se is not None and se > 0, k
        # The truth lies within 4 standard errors (the errors are honest) ...
        assert abs(got - want) < 4 * se + 1e-12 * abs(want), (k, got, want, se)
        # ... and the errors are small enough to matter.
        if k in REL:
            assert abs(got - want) <= REL[k] * want, (k, got, want)
        else:
            assert abs(got - want) <= ABS[k], (k, got, want)


def test_design_matrix_matches_the_library_law():
    rng = np.random.default_rng(0)
    z = rng.uniform(-30, 30, 200)            # mm
    v = rng.uniform(-80, 80, 200)            # mm/s
    p = PassiveParams(kc=6000, zb=0.017, kb=8e4, kb3=1e8, cb=400, fd0=25, v0=0.008, c=50)
    theta = np.array([p.kc / 1e3, p.kb / 1e3, p.kb3 / 1e9, p.cb / 1e3, p.fd0, p.c / 1e3])
    got = design_matrix(z, v, p.zb * 1e3, p.v0 * 1e3) @ theta
    np.testing.assert_allclose(got, load_cell_force(z * 1e-3, v * 1e-3, p), rtol=1e-12,
                               atol=1e-9)


@pytest.mark.parametrize("seed, noise", [(1, 0.01), (7, 0.01), (3, 0.003)])
def test_recovers_default_truth(seed, noise):
    frame, truth = synthesize_passive_loop(seed=seed, noise=noise)
    fit = fit_passive(frame)
    _check_recovery(fit, PassiveParams(**truth["params"]))
    assert fit.bumpers_reached
    assert fit.status["kc"] == fit.status["kb"] == fit.status["fd0"] == "determined"
    # residual at the noise floor
    assert fit.rms_error == pytest.approx(truth["noise"]["force_std_N"], rel=0.1)


def test_recovers_another_truth_with_cubic_bumper_and_viscous_friction():
    frame, _ = synthesize_passive_loop(OTHER, seed=5, amplitude=0.025)
    fit = fit_passive(frame, mass=OTHER.m1)
    _check_recovery(fit, OTHER)
    assert fit.status["kb3"] == "determined"
    assert fit.passive.m1 == OTHER.m1


def test_derived_velocity_gives_the_same_parameters():
    frame, truth = synthesize_passive_loop(seed=2)
    fit = fit_passive(frame.drop(columns=["velocity_mps"]))
    assert "derived" in fit.data.attrs["velocity_source"]
    t = PassiveParams(**truth["params"])
    assert fit.values["kc"] == pytest.approx(t.kc, rel=0.02)
    assert fit.values["kb"] == pytest.approx(t.kb, rel=0.03)
    assert fit.values["fd0"] == pytest.approx(t.fd0, rel=0.15)


def test_loop_inside_the_free_stroke_reports_bumpers_not_determined():
    prior = PassiveParams(zb=0.02, kb=7e4, cb=321.0)
    frame, truth = synthesize_passive_loop(seed=4, amplitude=0.015)
    fit = fit_passive(frame, prior=prior)
    assert not fit.bumpers_reached
    for k in ("zb", "kb", "kb3", "cb"):
        assert fit.status[k] == "not determined"
        assert fit.stderr[k] is None and not fit.vary[k]
    # the simulator gets the prior's bumpers, not an invented fit
    assert fit.passive.kb == 7e4 and fit.passive.cb == 321.0 and fit.passive.zb == 0.02
    assert any("never reaches the bumpers" in n for n in fit.notes)
    d = fit.to_dict()
    assert set(d["identifiability"]["not_determined"]) >= {"zb", "kb", "kb3", "cb", "m1"}
    # what the data do determine is still right
    assert fit.values["kc"] == pytest.approx(5000, rel=0.01)
    assert fit.values["fd0"] == pytest.approx(20, rel=0.05)


def test_prior_free_stroke_below_the_reach_is_raised_to_it():
    frame, _ = synthesize_passive_loop(seed=4, amplitude=0.015)
    fit = fit_passive(frame, prior=PassiveParams(zb=0.010))
    assert not fit.bumpers_reached
    assert fit.passive.zb >= 0.0149   # no contact was seen up to 15 mm


def test_fixed_parameters_stay_fixed_and_others_still_recovered():
    frame, truth = synthesize_passive_loop(seed=6)
    fit = fit_passive(frame, fix={"zb": 0.018, "kb3": 0.0})
    assert fit.values["zb"] == 0.018 and fit.status["zb"] == "fixed"
    assert fit.values["kb3"] == 0.0 and fit.stderr["kb3"] is None
    assert fit.values["kb"] == pytest.approx(1e5, rel=0.02)
    with pytest.raises(UsageError, match="cannot fix"):
        fit_passive(frame, fix={"bogus": 1.0})


def test_result_object_report_dict_plot():
    frame, _ = synthesize_passive_loop(seed=1)
    fit = fit_passive(frame)
    text = fit.report()
    assert "m1" in text and "not be identified" in text
    d = json.loads(json.dumps(fit.to_dict()))
    assert set(d["params"]) == {"m1", *PARAMS}
    assert d["params"]["m1"]["status"] == "prior"
    assert {"rms_error_N", "max_error_N", "aic", "correlations", "passive"} <= set(d)
    assert isinstance(fit.passive, PassiveParams)
    np.testing.assert_allclose(fit.residuals, fit.fitted - frame["force_N"].to_numpy())
    import matplotlib.pyplot as plt

    fig = fit.plot()
    assert len(fig.axes) >= 3
    plt.close(fig.figure)


# ---------------------------------------------------------------------------- reader
def _write(tmp_path, frame, name="p.csv"):
    path = tmp_path / name
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def loop():
    return synthesize_passive_loop(seed=1, speeds=(0.005, 0.05))[0]


def test_reader_round_trip(tmp_path):
    csv, truth = write_passive_dataset(tmp_path / "pf.csv", seed=3)
    data = read_passive_forces(csv)
    frame, _ = synthesize_passive_loop(seed=3)
    np.testing.assert_allclose(data["force_N"], frame["force_N"], rtol=1e-5)
    assert json.loads(truth.read_text())["params"]["kc"] == 5000.0


@pytest.mark.parametrize("mutate, message", [
    (lambda f: f.drop(columns=["force_N"]), "missing column"),
    (lambda f: f.drop(columns=["velocity_mps", "time_s"]), "velocity_mps or time_s"),
    (lambda f: f.assign(displacement_mm=f["displacement_mm"] / 1000), "look like metres"),
    (lambda f: f.assign(velocity_mps=f["velocity_mps"] * 1000), "look like mm/s"),
    (lambda f: f.assign(force_N=f["force_N"] / 1e4), "look like kN"),
    (lambda f: f.assign(force_N=f["force_N"].where(f.index != 17)), "non-finite"),
    (lambda f: f.head(5), "at least 20"),
])
def test_reader_rejects_bad_files_in_one_line(tmp_path, loop, mutate, message):
    path = _write(tmp_path, mutate(loop))
    with pytest.raises(DataError, match=message) as info:
        read_passive_forces(path)
    assert "\n" not in str(info.value)


def test_reader_rejects_text_in_numbers(tmp_path, loop):
    f = loop.astype({"force_N": object})
    f.loc[3, "force_N"] = "oops"
    with pytest.raises(DataError, match="text"):
        read_passive_forces(_write(tmp_path, f))


# ---------------------------------------------------------------------------- CLI
def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_cli_fit_passive(tmp_path, run_cli):
    csv, _ = write_passive_dataset(tmp_path / "pf.csv", seed=2)
    before = _digest(csv)
    js, png = tmp_path / "out.json", tmp_path / "fig.png"
    code, out, err = run_cli("fit-passive", csv, "--json", js, "--plot", png,
                             "--mass", "80", "--fix", "v0=0.01")
    assert code == 0, err
    assert "kc" in out and "determined" in out
    d = json.loads(js.read_text())
    assert d["params"]["m1"]["value"] == 80.0
    assert d["params"]["v0"] == {**d["params"]["v0"], "value": 0.01, "vary": False,
                                 "status": "fixed"}
    assert d["passive"]["kc"] == pytest.approx(5000, rel=0.02)
    assert png.stat().st_size > 1000
    assert _digest(csv) == before


@pytest.mark.parametrize("extra, message", [
    (("--fix", "zb"), "NAME=VALUE"),
    (("--fix", "nope=1"), "cannot fix"),
    (("--mass", "-3"), "positive"),
])
def test_cli_bad_usage_exit_2(tmp_path, run_cli, extra, message):
    csv, _ = write_passive_dataset(tmp_path / "pf.csv", seed=2)
    code, out, err = run_cli("fit-passive", csv, *extra)
    assert code == 2 and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_cli_bad_data_and_output_onto_input(tmp_path, run_cli, loop):
    bad = _write(tmp_path, loop.drop(columns=["force_N"]))
    code, _, err = run_cli("fit-passive", bad, "--json", tmp_path / "x.json")
    assert code == 2 and "missing column" in err and not (tmp_path / "x.json").exists()
    good = _write(tmp_path, loop, "good.csv")
    before = _digest(good)
    code, _, err = run_cli("fit-passive", good, "--json", good)
    assert code == 2 and "overwrite an input" in err
    assert _digest(good) == before
    code, _, err = run_cli("fit-passive", tmp_path / "missing.csv")
    assert code == 2 and "no such file" in err


def test_shipped_file_is_regenerated_byte_for_byte(tmp_path):
    from pathlib import Path

    shipped = Path(__file__).resolve().parents[1] / "data" / "passive_forces.csv"
    csv, truth = write_passive_dataset(tmp_path / "passive_forces.csv")
    assert csv.read_bytes() == shipped.read_bytes()
    assert truth.read_bytes() == shipped.with_name("passive_forces.truth.json").read_bytes()
    # the shipped test keeps its own truth (linear buffers), not the default seat's
    # progressive ones (inferred from the paper's text)
    assert json.loads(truth.read_text())["params"] == SYNTHETIC_TRUTH.as_dict()


def test_derive_velocity_uniform_and_non_uniform():
    from pamident.seat.passive_data import derive_velocity

    t = np.arange(0, 20, 0.01)
    z = 0.02 * np.sin(2 * np.pi * 0.2 * t)
    v_true = 0.02 * 2 * np.pi * 0.2 * np.cos(2 * np.pi * 0.2 * t)
    v = derive_velocity(t, z)
    err = np.abs(v - v_true) / np.max(np.abs(v_true))
    # quadratic Savitzky–Golay bias ~ (ω·window)²/40 inside, one-sided fits at the edges
    assert err[10:-10].max() < 1e-3 and err.max() < 3e-3
    t_nu = np.sort(np.random.default_rng(0).uniform(0, 20, 2000))
    z_nu = 0.02 * np.sin(2 * np.pi * 0.2 * t_nu)
    v_nu = derive_velocity(t_nu, z_nu)
    v_nu_true = 0.02 * 2 * np.pi * 0.2 * np.cos(2 * np.pi * 0.2 * t_nu)
    assert np.median(np.abs(v_nu - v_nu_true)) < 1e-3 * np.max(np.abs(v_nu_true))


def test_sinusoidal_test_with_derived_velocity_is_fitted_too():
    # not the shipped protocol: a slow sine into the bumpers, no velocity column
    rng = np.random.default_rng(3)
    t = np.arange(0, 60, 0.02)
    z = 0.026 * np.sin(2 * np.pi * 0.1 * t)
    p = PassiveParams()
    force = load_cell_force(z, np.gradient(z, t), p) + rng.normal(0, 5, t.size)
    frame = pd.DataFrame({"time_s": t, "displacement_mm": z * 1e3, "force_N": force})
    fit = fit_passive(frame)
    assert fit.bumpers_reached
    assert fit.values["kc"] == pytest.approx(p.kc, rel=0.02)
    assert fit.values["zb"] == pytest.approx(p.zb, rel=0.02)
    assert fit.values["kb"] == pytest.approx(p.kb, rel=0.03)
    assert fit.values["fd0"] == pytest.approx(p.fd0, rel=0.2)


@pytest.mark.parametrize("fs", [50.0, 100.0])
def test_loop_inside_the_free_stroke_without_velocity_finds_no_bumpers(fs):
    # Another seat, never reaching its bumpers, recorded without velocity: the derived
    # velocity is smoothed across each reversal, and a damping-only "bumper" at the turning
    # points must not be taken for an end stop (no stiffening was seen).
    seat = PassiveParams(kc=8000.0, zb=0.030, fd0=30.0, v0=0.005)
    frame, _ = synthesize_passive_loop(seat, seed=3, amplitude=0.02, fs=fs)
    fit = fit_passive(frame.drop(columns=["velocity_mps"]))
    assert not fit.bumpers_reached
    assert all(fit.status[k] == "not determined" for k in ("zb", "kb", "kb3", "cb"))
    assert fit.passive.zb >= 0.0199
    assert fit.values["kc"] == pytest.approx(seat.kc, rel=0.02)
    assert fit.values["fd0"] == pytest.approx(seat.fd0, rel=0.1)


def test_cli_bad_json_path_writes_no_figure(tmp_path, run_cli, loop):
    good = _write(tmp_path, loop, "good.csv")
    folder = tmp_path / "taken"
    folder.mkdir()
    code, _, err = run_cli("fit-passive", good, "--plot", tmp_path / "fig.png", "--json", folder)
    assert code == 2 and "folder" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.csv", "taken"]

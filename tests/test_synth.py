"""The synthetic muscle data: reproducible byte for byte, truth complete, noise and
hysteresis as documented."""

import json
from pathlib import Path

import numpy as np
import pytest

from pamident.errors import UsageError
from pamident.muscle.forcedata import ForceData, read_pam_forces
from pamident.muscle.models import Muscle
from pamident.muscle.synthetic import generate_pam_forces, write_with_truth
from pamident.units import BAR

DATA = Path(__file__).resolve().parents[1] / "data"


def test_regenerating_reproduces_the_shipped_files_byte_for_byte(tmp_path, run_cli):
    out = tmp_path / "pam_forces.csv"
    code, stdout, err = run_cli("synth", "pam-forces", "-o", out)
    assert code == 0, err
    assert out.read_bytes() == (DATA / "pam_forces.csv").read_bytes()
    assert (tmp_path / "pam_forces.truth.json").read_bytes() == \
        (DATA / "pam_forces.truth.json").read_bytes()


def test_readme_gives_the_command_recorded_in_the_truth():
    truth = json.loads((DATA / "pam_forces.truth.json").read_text())
    readme = (DATA / "README.md").read_text()
    assert "pamident synth pam-forces -o data/pam_forces.csv" in readme
    assert truth["command"].startswith("pamident synth pam-forces")
    assert f"--seed {truth['seed']}" in truth["command"] and str(truth["seed"]) in readme


def test_truth_records_every_parameter():
    truth = json.loads((DATA / "pam_forces.truth.json").read_text())
    for key in ("model", "params", "constants", "header", "derived", "tests", "hysteresis",
                "noise", "pressure_wander", "seed", "generator", "generator_version",
                "call", "command", "curves", "rows", "columns"):
        assert key in truth, key
    assert set(truth["params"]) == {"beta_m", "mu_m", "eta_m", "nu_m"}
    assert truth["params"]["beta_m"] == {"value": 23.0, "unit": "deg"}
    assert Muscle.from_dict(truth) == Muscle()  # the truth rebuilds the shipped muscle
    assert truth["rows"] == len(read_pam_forces(DATA / "pam_forces.csv"))
    G = truth["derived"]["lumped_gain_N_per_bar"] / BAR
    z = np.linspace(-0.018, 0.018, 5)
    m = Muscle()
    np.testing.assert_allclose(m.pair_force(4 * BAR, z), 2 * G * 4 * BAR * np.sinh(z / 0.04),
                               rtol=1e-9)


def _residual_and_sigma(data, truth):
    """Measured force minus the truth (model + signed hysteresis band), and the σ per row."""
    m = Muscle.from_dict(truth)
    clean = np.select([data.muscle == 0, data.muscle == 1, data.muscle == 2],
                      [m.pair_force(data.pressure, data.z), m.single_force(1, data.pressure, data.z),
                       m.single_force(2, data.pressure, data.z)])
    h = truth["hysteresis"]["fraction_of_rest_tension"] * m.force(data.pressure + m.geometry.p0,
                                                                  m.geometry.l_m0)
    sign = np.where(data.branch == "loading", 1.0, -1.0)
    band = np.where(data.muscle == 0, 2.0, 1.0) * h
    resid = data.force - clean - sign * band
    sigma = np.zeros(len(data))
    for _mm, _p, mask in data.curves():
        peak = np.max(np.abs(clean[mask] + sign[mask] * band[mask]))
        sigma[mask] = truth["noise"]["noise_rel"] * peak
    return resid, sigma, clean


def test_noise_is_one_percent_of_each_curves_peak():
    truth = json.loads((DATA / "pam_forces.truth.json").read_text())
    data = read_pam_forces(DATA / "pam_forces.csv")
    resid, sigma, _ = _residual_and_sigma(data, truth)
    ratio = resid / sigma
    assert abs(np.mean(ratio)) < 0.1  # no bias left: model, pressure and band are right
    assert np.std(ratio) == pytest.approx(1.0, abs=0.06)
    peaks = []
    for _m, _p, mask in data.curves():
        peaks.append(np.std(resid[mask]) / np.max(np.abs(data.force[mask])))
    assert np.median(peaks) == pytest.approx(0.01, rel=0.15)  # "about 1 %" of the peak force


def test_hysteresis_puts_loading_above_unloading_by_the_band():
    truth = json.loads((DATA / "pam_forces.truth.json").read_text())
    data = read_pam_forces(DATA / "pam_forces.csv")
    by_curve = {(c["muscle"], c["pressure_bar"]): c for c in truth["curves"]}
    for m, p, mask in data.curves():
        key = ("pair" if m == 0 else str(m), round(p / BAR))
        info = by_curve[key]
        load = mask & (data.branch == "loading")
        unload = mask & (data.branch == "unloading")
        # the same displacements in both branches, so the mean difference is 2h ± noise
        diff = np.mean(data.force[load]) - np.mean(data.force[unload])
        stderr = info["noise_std_N"] * np.sqrt(1 / load.sum() + 1 / unload.sum())
        assert diff == pytest.approx(2 * info["hysteresis_half_width_N"], abs=4 * stderr)


def test_noise_free_data_are_the_model_exactly():
    frame, truth = generate_pam_forces(noise_rel=0.0, hysteresis=0.0, pressure_wander_bar=0.0,
                                       seed=1)
    data = ForceData.from_frame(frame, truth["header"])
    resid, _, clean = _residual_and_sigma(data, truth)
    np.testing.assert_allclose(data.force, clean, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(np.unique(data.pressure / BAR), np.arange(1.0, 9.0))


def test_seed_decides_the_noise():
    a, _ = generate_pam_forces(seed=5)
    b, _ = generate_pam_forces(seed=5)
    c, _ = generate_pam_forces(seed=6)
    assert a.equals(b) and not a["force_N"].equals(c["force_N"])


def test_other_muscle_models_and_plans():
    muscle = Muscle("tondu_lopez")
    frame, truth = generate_pam_forces(muscle, pressures_bar=(2, 6), single_muscle=False,
                                       stroke_mm=10, step_mm=2.5, seed=3)
    assert len(frame) == 2 * 2 * 9 and set(frame["muscle"]) == {"pair"}
    assert truth["model"] == "tondu_lopez" and "lumped_gain_N_per_bar" not in truth["derived"]
    assert Muscle.from_dict(truth) == muscle and truth["tests"]["single"] is None
    assert "muscle=" in truth["call"] and "seed=3" in truth["call"]


@pytest.mark.parametrize("kwargs, pattern", [
    ({"stroke_mm": 18.0, "step_mm": 0.7}, "not a whole number"),
    ({"pressures_bar": (1, 9)}, r"9 bar is outside \(0, 8\]"),
    ({"pressures_bar": ()}, "at least one pressure"),
    ({"single_stroke_mm": (-70.0, 18.0)}, "maximum contraction"),
    ({"stroke_mm": 70.0}, "maximum contraction"),
    ({"noise_rel": -0.1}, "noise_rel must be"),
    ({"seed": -1}, "seed must be a whole number"),
    ({"seed": 1.5}, "seed must be a whole number"),
    ({"noise_rel": 0.5}, r"reader refuses .*negative.*lower noise_rel \(0\.5\)"),
])
def test_bad_plans_are_refused(kwargs, pattern):
    with pytest.raises(UsageError, match=pattern):
        generate_pam_forces(**kwargs)


def test_write_with_truth_writes_both_or_neither(tmp_path):
    frame, truth = generate_pam_forces(single_muscle=False, pressures_bar=(4,), seed=2)
    path = tmp_path / "x.csv"
    csv_path, truth_path = write_with_truth(path, frame, truth, {"source": "test"})
    assert truth_path == tmp_path / "x.truth.json"
    before = (csv_path.read_bytes(), truth_path.read_bytes())
    with pytest.raises(TypeError):
        write_with_truth(path, frame.iloc[:3], {"bad": object()}, {"source": "other"})
    assert (csv_path.read_bytes(), truth_path.read_bytes()) == before  # nothing half-written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.csv", "x.truth.json"]


def test_cli_noise_option_and_usage_errors(tmp_path, run_cli):
    out = tmp_path / "n.csv"
    code, stdout, _ = run_cli("synth", "pam-forces", "-o", out, "--noise", "0.02", "--seed", "7")
    assert code == 0 and "seed 7" in stdout
    truth = json.loads((tmp_path / "n.truth.json").read_text())
    assert truth["noise"]["noise_rel"] == 0.02 and truth["command"].endswith("--seed 7 --noise 0.02")
    assert read_pam_forces(out).meta["command"] == truth["command"]
    code, _, err = run_cli("synth", "pam-forces", "--noise", "abc")
    assert code == 2 and "not a number" in err
    code, _, _ = run_cli("synth")
    assert code == 2
    for dataset in ("pam-forces", "passive"):  # a negative seed used to end in a traceback
        code, _, err = run_cli("synth", dataset, "-o", tmp_path / "neg.csv", "--seed", "-1")
        assert code == 2 and "0 or more" in err and "Traceback" not in err
    assert not (tmp_path / "neg.csv").exists()


def test_cli_passive_reproduces_the_shipped_passive_data(tmp_path, run_cli):
    pytest.importorskip("pamident.identification.passive")
    out = tmp_path / "passive_forces.csv"
    code, _, err = run_cli("synth", "passive", "-o", out)
    assert code == 0, err
    assert out.read_bytes() == (DATA / "passive_forces.csv").read_bytes()
    assert (tmp_path / "passive_forces.truth.json").read_bytes() == \
        (DATA / "passive_forces.truth.json").read_bytes()

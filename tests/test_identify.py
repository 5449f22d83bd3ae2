"""Identification of the seat from shaker tests: the truth of the shipped synthetic tests is
recovered to the targets of docs/identification.md#dynamic-identification, what a record
cannot determine is reported as such, bad input is one line, and the pieces (HAC
covariance, shipped data) hold their own properties."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pamident.identification.dynamic import identify_seat
from pamident.identification.uncertainty import hac_covariance
from pamident.seat.seat import Seat
from pamident.seat.shaker import (
    SHIPPED,
    identified_values,
    synthesize_shaker_test,
    truth_seat,
    write_shaker_dataset,
)

DATA = Path(__file__).resolve().parents[1] / "data"

#: The targets of the issue: relative (or absolute, for zb) errors against the truth.
TARGETS = {"kc": 0.02, "kb": 0.15, "cb": 0.30}


def _truth(stem):
    return json.loads((DATA / f"{stem}.truth.json").read_text(encoding="utf-8"))


def _check_targets(values, stderr, truth):
    p = truth["params"]
    for k, tol in TARGETS.items():
        assert abs(values[k] / p[k] - 1) < tol, (k, values[k], p[k])
    assert abs(values["zb"] - p["zb"]) < 0.5e-3
    fd = values["fd0"] * math.tanh(0.1 / values["v0"]) + values["c"] * 0.1
    assert abs(fd / truth["derived"]["dissipated_force_0p1mps_N"] - 1) < 0.10
    for k in ("kc", "zb", "kb", "cb", "fd0", "c"):
        assert stderr[k] is not None and 0 < stderr[k] < 0.2 * abs(values[k]), k


@pytest.fixture(scope="module")
def vented(tmp_path_factory):
    """``pamident identify`` on the shipped EM5 test, validated on the EM3 one."""
    from pamident.cli import main

    out = tmp_path_factory.mktemp("identify") / "em5.json"
    code = main(["identify", str(DATA / "shaker_em5_vented.csv"), "--validate",
                 str(DATA / "shaker_em3_vented.csv"), "--json", str(out)])
    assert code == 0
    return json.loads(out.read_text(encoding="utf-8"))


def test_the_verdict_says_where_the_known_values_came_from(vented, gentle):
    # the mass and the mounting came from the header: not "fixed by the user"
    sentence = vented["identifiability"]["sentence"]
    assert "fixed by the user" not in sentence
    assert "m1 = 70 kg and ε0 = 0.133 from the file's header" in sentence
    assert "m1" not in vented["identifiability"]["fixed_by_user"]
    known = vented["settings"]["known"]
    assert known["passive.m1"] == {"value": 70.0, "source": "header"}
    assert known["mounting.contraction"] == {"value": 0.133, "source": "header"}
    # given as an argument it is the user's
    fit = gentle[0]
    assert "m1 = 70 kg fixed by the user" in fit.identifiability.sentence
    # the synthesised frame carries its header in attrs: the mounting came from there
    assert "ε0 = 0.133 from the file's header" in fit.identifiability.sentence
    assert fit.settings["mounting_source"] == "header"


def test_the_mounting_is_known_from_header_option_or_default():
    from pamident.identification.dynamic import prepare
    from pamident.seat.mounting import Mounting

    path = DATA / "shaker_em5_vented.csv"
    truth = _truth("shaker_em5_vented")
    assert truth["mounting_contraction"] == Seat.from_dict(truth["seat"]).mounting.contraction
    prep = prepare(path)
    assert prep.seat.mounting.contraction == truth["mounting_contraction"]
    assert prep.known["mounting.contraction"]["source"] == "header"
    prep = prepare(path, fix={"mounting.contraction": 0.05, "kc": 5000.0})
    assert prep.seat.mounting.contraction == 0.05 and prep.fixed == {"kc": 5000.0}
    assert prep.known["mounting.contraction"] == {"value": 0.05, "source": "argument"}
    frame, _ = synthesize_shaker_test(truth_seat("vented"), duration=12.0, seed=2)
    frame.attrs["meta"] = {}
    prep = prepare(frame, mass=70.0)
    assert prep.seat.mounting == Mounting()
    assert prep.known["mounting.contraction"]["source"] == "default"
    # the mounting changes the muscle force the equation error subtracts
    from pamident.identification.equation_error import muscle_force

    at_rest = prep.seat.with_(contraction=0.0)
    assert muscle_force(prep.seat, 0.01, 2e5, 1e5) != muscle_force(at_rest, 0.01, 2e5, 1e5)


def test_vented_test_recovers_the_truth_in_si(vented):
    truth = _truth("shaker_em5_vented")
    params = vented["params"]
    values = {k: e["value"] for k, e in params.items()}
    _check_targets(values, {k: e["stderr"] for k, e in params.items()}, truth)
    assert params["kc"]["unit"] == "N/m" and params["zb"]["unit"] == "m"
    for k in ("kc", "zb", "kb", "cb", "fd0", "c"):
        assert params[k]["status"] == "fitted", k
    assert vented["identifiability"]["bumpers_reached"] is True
    assert vented["settings"]["mass_source"] == "header"
    d = vented["derived"]["dissipated_force_0p1mps_N"]
    assert abs(d["value"] / truth["derived"]["dissipated_force_0p1mps_N"] - 1) < 0.10
    assert d["stderr"] > 0
    for k, parts in vented["uncertainty_budget"].items():
        total = math.sqrt(sum(x * x for x in parts.values()))
        assert total == pytest.approx(params[k]["stderr"], rel=1e-6), k


def test_the_identified_seat_predicts_the_other_record(vented):
    assert vented["nrmse"]["body_acc"] < 0.15 and vented["nrmse"]["displacement"] < 0.10
    v = vented["validation"]
    assert v["source"].endswith("shaker_em3_vented.csv")
    assert v["nrmse"]["body_acc"] < 0.15 and v["nrmse"]["displacement"] < 0.10
    assert "does not describe" not in v["adequacy"]["sentence"]


def test_active_test_recovers_the_truth_and_the_valve():
    truth = _truth("shaker_em5_active")
    fit = identify_seat(DATA / "shaker_em5_active.csv")
    assert fit.settings["controller"] == "atmega328p"
    _check_targets(fit.values, fit.stderr, truth)
    tau = truth["params"]["valve_tau_s"]
    assert abs(fit.values["valve_tau_s"] / tau - 1) < 0.15
    assert abs(fit.values["muscle_mu_m"] / truth["params"]["muscle_mu_m"] - 1) < 0.05
    assert set(fit.nrmse) == {"body_acc", "displacement", "p1", "p2"}


@pytest.fixture(scope="module")
def gentle():
    """A short test that never reaches the bumpers."""
    frame, truth = synthesize_shaker_test(truth_seat("vented"), scale=0.12, duration=20.0,
                                          seed=5)
    assert truth["derived"]["max_abs_z_mm"] < 1e3 * truth["params"]["zb"]
    return identify_seat(frame, mass=70.0, internal_rate=4000.0), truth


def test_bumpers_not_reached_are_reported_as_priors(gentle):
    fit, truth = gentle
    prior = identified_values(Seat())
    for k in ("zb", "kb", "cb"):
        assert fit.params[k].status == "prior", k
        assert fit.stderr[k] is None
        assert fit.values[k] == prior[k], k
    assert fit.identifiability.extra["bumpers_reached"] is False
    assert "never reaches the bumpers" in fit.identifiability.sentence
    assert abs(fit.values["kc"] / truth["params"]["kc"] - 1) < 0.05
    assert fit.params["kc"].status == "fitted"


def test_result_protocol(gentle, tmp_path):
    from result_protocol import assert_result_protocol

    assert_result_protocol(gentle[0], tmp_path=tmp_path, plot=False)


def test_a_model_that_does_not_describe_the_data_is_said_in_words():
    # body acceleration 50 ms late against the displacement: no seat reproduces both
    frame, _ = synthesize_shaker_test(truth_seat("vented"), scale=0.3, duration=20.0, seed=6)
    frame["body_acc_mps2"] = np.roll(frame["body_acc_mps2"].to_numpy(), 10)
    fit = identify_seat(frame, mass=70.0, internal_rate=4000.0)
    assert fit.adequacy["lack_of_fit"] is True
    assert fit.adequacy["ratio"] > 2.0
    assert "does not describe" in fit.adequacy["sentence"]
    assert "should not be used" in fit.adequacy["sentence"]


# -- bad input: one line, exit 2 ---------------------------------------------------------

def _variant(tmp_path, name, edit):
    lines = (DATA / "shaker_em5_vented.csv").read_text(encoding="utf-8").splitlines()
    path = tmp_path / f"{name}.csv"
    path.write_text("\n".join(edit(lines)) + "\n", encoding="utf-8")
    return path


def _scale_column(lines, col, factor):
    out = []
    for line in lines:
        if line.startswith("#") or line.startswith("time_s"):
            out.append(line)
            continue
        cells = line.split(",")
        cells[col] = f"{float(cells[col]) * factor:.6g}"
        out.append(",".join(cells))
    return out


BAD = {
    "no_mass": (lambda ls: [x for x in ls if not x.startswith("# m1_kg")], "load mass"),
    "no_column": (lambda ls: [x.replace("displacement_mm", "disp") for x in ls],
                  "displacement_mm"),
    "nan": (lambda ls: [*ls[:40], ls[40].rsplit(",", 1)[0] + ",nan", *ls[41:]], "non-finite"),
    "short": (lambda ls: ls[:900], "at least"),
    "metres": (lambda ls: _scale_column(ls, 3, 1e-3), "metres"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input_is_one_line_and_exit_2(name, tmp_path, run_cli):
    edit, words = BAD[name]
    path = _variant(tmp_path, name, edit)
    out = tmp_path / "out.json"
    code, stdout, err = run_cli("identify", path, "--json", out)
    assert code == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert words in err
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["--fix", "nonsense=3"], "cannot identify"),
    (["--fix", "kc=-5"], "outside"),
    (["--free", ","], "at least one name"),
    (["--controller", "nope"], "invalid choice"),
    (["--fix", "mounting.contraction=0.9"], "outside"),
    (["--fix", "m1=80"], "--mass"),
])
def test_bad_options_are_one_line(args, words, run_cli):
    code, _, err = run_cli("identify", DATA / "shaker_em5_vented.csv", *args)
    assert code == 2 and words in err and "Traceback" not in err


# -- the pieces ------------------------------------------------------------------------

def test_hac_covariance_is_the_ols_covariance_for_white_residuals():
    rng = np.random.default_rng(1)
    n, sigma = 4000, 0.3
    J = rng.normal(size=(n, 2))
    r = rng.normal(0.0, sigma, n)
    blocks = [np.arange(i, i + 400)[None, :] for i in range(0, n, 400)]
    cov, _ = hac_covariance(J, r, blocks, lags=0)
    ols = np.linalg.inv(J.T @ J) * sigma**2
    assert np.allclose(np.sqrt(np.diag(cov)), np.sqrt(np.diag(ols)), rtol=0.1)
    # residuals correlated over ~20 samples: the plain covariance is too small by ~√20
    smooth = np.convolve(rng.normal(0.0, sigma, n + 19), np.ones(20) / 20, mode="valid")
    Js = np.column_stack([np.ones(n), np.convolve(rng.normal(size=n + 19), np.ones(20),
                                                  mode="valid")])
    wide, lags = hac_covariance(Js, smooth, blocks, lags=None)
    plain = np.linalg.inv(Js.T @ Js) * np.var(smooth)
    assert lags >= 10
    assert np.sqrt(wide[0, 0] / plain[0, 0]) > 3.0


def test_regenerating_a_shipped_test_reproduces_it_byte_for_byte(tmp_path, run_cli):
    stem = "shaker_em3_vented"
    args = SHIPPED[stem]
    out = tmp_path / f"{stem}.csv"
    code, _, err = run_cli("synth", "shaker", "-o", out, "--excitation", args["excitation"],
                           "--controller", args["controller"], "--scale", args["scale"],
                           "--seed", args["seed"])
    assert code == 0, err
    assert out.read_bytes() == (DATA / f"{stem}.csv").read_bytes()
    truth = _truth(stem)
    assert truth["command"].startswith("pamident synth shaker")
    assert 0.01 < truth["derived"]["time_in_contact_fraction"] < 0.1


def test_shipped_tests_are_small_and_record_their_truth():
    for stem in SHIPPED:
        assert (DATA / f"{stem}.csv").stat().st_size < 2e6
        truth = _truth(stem)
        assert truth["noise"]["fraction_of_std"] == 0.01
        seat = Seat.from_dict(truth["seat"])
        assert truth["params"] == pytest.approx(identified_values(seat))
        assert truth["m1_kg"] == seat.passive.m1
        # the whole seat behind the data, mounting and progressive buffer term included
        assert seat == truth_seat(truth["controller"])
        assert truth["seat"]["mounting"]["contraction"] == truth["mounting_contraction"]
        assert truth["seat"]["passive"]["kb3"] == truth["params"]["kb3"]
        head = (DATA / f"{stem}.csv").read_text(encoding="utf-8").split("time_s", 1)[0]
        assert f"# mounting_contraction: {truth['mounting_contraction']:g}" in head


def test_write_shaker_dataset_refuses_a_bad_rate(tmp_path):
    from pamident.errors import UsageError

    with pytest.raises(UsageError, match="integer multiple"):
        write_shaker_dataset(tmp_path / "x.csv", fs=300.0, sim_fs=1000.0)


def test_bootstrap_over_segments_from_the_command_line(tmp_path, run_cli):
    path = tmp_path / "short.csv"
    write_shaker_dataset(path, excitation="EM5", scale=0.45, seed=8, duration=20.0)
    out = tmp_path / "boot.json"
    code, _, err = run_cli("identify", path, "--bootstrap", "3", "--seed", "4",
                           "--internal-rate", "4000", "--json", out)
    assert code == 0, err
    doc = json.loads(out.read_text(encoding="utf-8"))
    boot = doc["bootstrap"]
    assert doc["settings"]["bootstrap"] == 3 and boot["requested"] == 3 and boot["seed"] == 4
    n = boot["replicates"]
    assert 2 <= n <= 3
    fitted = [k for k, e in doc["params"].items() if e["vary"]]
    assert set(boot["stderr"]) == set(fitted) == set(boot["values"])
    for k in fitted:
        reps = np.array(boot["values"][k])
        assert reps.size == n
        assert boot["stderr"][k] == pytest.approx(float(np.std(reps, ddof=1)), rel=1e-9)
    # resampled segments move the estimate, but not far from the full-record one
    assert np.ptp(boot["values"]["kc"]) > 0
    kc = doc["params"]["kc"]["value"]
    assert all(abs(v / kc - 1) < 0.1 for v in boot["values"]["kc"])


# -- coverage: the truth within ~3 standard errors, at an optimum as good as the truth's ---

#: Seeds of the coverage test (30 s synthetic EM5 tests of the vented seat, 1 % noise).
COVERAGE_SEEDS = (1, 2, 3, 4)
#: Identified quantities checked (kb3 is held at zero by its score test on these records).
COVERED = ("kc", "zb", "kb", "cb", "fd0", "v0", "c")


def _refined_from_truth(fit, truth):
    """The output-error refinement (and polish) started at the truth, on the final objective
    of ``fit`` (same simulator, scales and start-state responses): its cost."""
    from pamident.identification import output_error as oe
    from pamident.identification.oe_multistart import polish

    prep, sim, s = fit.prepared, fit.simulator, fit.settings
    free = [k for k, v in fit.vary.items() if v]
    start = {**fit.values, **{k: truth["params"][k] for k in free}}
    f = oe.refine(sim, prep.seat, prep.params, start, free, loss=s["loss"],
                  f_scale=s["f_scale"], tol=s["tol"])
    return polish(sim, prep.seat, prep.params, f, loss=s["loss"], f_scale=s["f_scale"])[0].cost


@pytest.fixture(scope="module")
def coverage():
    runs = []
    for seed in COVERAGE_SEEDS:
        frame, truth = synthesize_shaker_test(truth_seat("vented"), duration=30.0, seed=seed)
        fit = identify_seat(frame, mass=70.0)
        runs.append((seed, fit, truth, _refined_from_truth(fit, truth)))
    return runs


def test_the_truth_lies_within_three_standard_errors(coverage):
    # the z-scores |estimate − truth|/stderr of every identified quantity on every seed:
    # too small a standard error, or an estimate stuck away from the best optimum, fails
    z = {(seed, k): abs(fit.values[k] - truth["params"][k]) / fit.stderr[k]
         for seed, fit, truth, _ in coverage for k in COVERED}
    within = [v < 3.0 for v in z.values()]
    assert sum(within) >= 0.9 * len(within), sorted(z.items(), key=lambda kv: -kv[1])[:6]
    assert max(z.values()) < 5.0, max(z.items(), key=lambda kv: kv[1])
    # and the standard errors are not inflated to get there: a few percent at most
    for _, fit, truth, _ in coverage:
        for k in ("kc", "zb", "kb", "cb", "fd0"):
            assert fit.stderr[k] < 0.05 * truth["params"][k], (k, fit.stderr[k])


def test_the_optimum_is_as_good_as_the_one_found_from_the_truth(coverage):
    # the same objective refined from the truth ends no lower than the identification,
    # within 2 % or three rms jumps of the jagged cost (a single refinement from the
    # equation-error start ended 20 % above it on the shipped EM5 test)
    for seed, fit, _, from_truth in coverage:
        jitter = fit.statistics["cost_jitter"]
        allowed = max(1.02 * from_truth, from_truth + 3.0 * jitter)
        assert fit.statistics["cost"] <= allowed, (seed, fit.statistics["cost"], from_truth, jitter)


def test_the_uncertainty_budget_names_its_parts(coverage):
    _, fit, _, _ = coverage[0]
    for k in COVERED:
        parts = fit.uncertainty_budget[k]
        assert set(parts) == {"statistical", "numerical", "input_noise", "optimum",
                              "curvature"}, parts
        assert math.sqrt(sum(x * x for x in parts.values())) == pytest.approx(fit.stderr[k],
                                                                              rel=1e-6)
    assert fit.statistics["cost_jitter"] > 0
    assert fit.stages[-1]["multistart"]["held_first"] == ["zb"]


def test_fitted_start_states_absorb_an_error_of_the_estimated_state():
    from pamident.identification import dynamic as dyn
    from pamident.identification import output_error as oe

    frame, _ = synthesize_shaker_test(truth_seat("vented"), duration=12.0, seed=2)
    prep = dyn.prepare(frame, mass=70.0, internal_rate=4000.0)
    zs, vs = dyn.equation_error(prep)["state"]
    sim = oe.SegmentSimulator(prep.record, prep.seat, channels=prep.channels(),
                              scales={c: prep.noise[c] for c in prep.channels()},
                              segment_s=2.0, internal_rate=4000.0, prefilter=0.2,
                              initial_state=(zs, vs))
    plain = sim.residual(prep.seat)
    sim.fit_initial_states(prep.seat)
    fitted = sim.residual(prep.seat)
    # each segment's residual is orthogonal to its start-state responses
    parts = sim.residual_parts(prep.seat)
    for j, g in enumerate(sim.segments):
        S = np.vstack([sim._basis[g][c] / sim.scales[c] for c in sim.channels])
        r = np.concatenate([parts[c][j] for c in sim.channels])
        assert np.abs(S.T @ r).max() < 1e-8 * np.linalg.norm(S) * np.linalg.norm(r)
    # every segment's start state off by 0.1 mm or 2 mm/s: it moves the plain residual,
    # and hardly the fitted one
    for dz, dv in ((1e-4, 0.0), (0.0, 2e-3)):
        moved = sim.variant(initial_state=(zs + dz, vs + dv))
        shifted = moved.residual(prep.seat)
        moved._basis = None
        shifted_plain = moved.residual(prep.seat)
        assert np.linalg.norm(shifted_plain - plain) > 0.05 * np.linalg.norm(plain)
        assert np.linalg.norm(shifted - fitted) < 0.3 * np.linalg.norm(shifted_plain - plain)

"""Identification of the muscle model (pamident.identification.muscle).

Ground truth recovery on synthetic data made here from known muscles (three truth sets,
noise 0.3 %, 1 % and 3 % of each curve's peak force), identifiability worked out from the
data (pair tests alone determine only νm and the lumped gain G), priors, robust loss,
a bad start, every model of MODELS, and the JSON contract of docs/cli.md#pamident-fit.

Tolerances are in standard errors where the information in the data sets the accuracy
(4 σ: a correct fit fails one in ~15 000 times), and in per cent where the brief asks it.
"""

import json
import math

import lmfit
import numpy as np
import pytest

from pamident.errors import DataWarning, UsageError
from pamident.identification.muscle import compare_models, fit_muscle
from pamident.io.outputs import to_json_text
from pamident.muscle.forcedata import ForceData
from pamident.muscle.models import MODELS, ExponentialModel, Muscle
from pamident.units import BAR

TRUTHS = {
    "shipped": Muscle(),
    "soft": Muscle(params=dict(beta_m=math.radians(20.0), mu_m=2.5, eta_m=0.70, nu_m=0.030)),
    "stiff": Muscle(params=dict(beta_m=math.radians(28.0), mu_m=6.0, eta_m=0.80, nu_m=0.055)),
}
NOISES = (0.003, 0.01, 0.03)


def seed_of(*parts):
    """A reproducible seed per test case (str hashes are salted per process)."""
    return sum((i + 1) * 7919 * sum(map(ord, str(p))) for i, p in enumerate(parts)) % 2**32


def truth_force(muscle, data):
    """Noise-free force of every row of ``data`` [N]."""
    p, z, m = data.pressure, data.z, data.muscle
    return np.where(m == 0, muscle.pair_force(p, z),
                    np.where(m == 1, muscle.single_force(1, p, z), muscle.single_force(2, p, z)))


def make_data(truth, noise, seed, *, isobars=True, n=37, stroke=0.018,
              pressures_bar=tuple(range(1, 9)), contraction=0.045):
    """Pair curves at each pressure over ±``stroke`` (and isobars of both muscles from
    ``stroke`` stretched to ``contraction`` shortened), Gaussian noise of ``noise`` × the
    curve's peak |force|."""
    rng = np.random.default_rng(seed)
    rows = {"p": [], "z": [], "f": [], "m": []}
    for p in np.asarray(pressures_bar, dtype=float) * BAR:
        for m in (0, 1, 2) if isobars else (0,):
            z = np.linspace(-stroke, stroke, n)
            if m:  # muscle 1 shortens as z grows, muscle 2 as z falls
                z = np.linspace(-stroke, contraction, n) * (1 if m == 1 else -1)
            f = truth.pair_force(p, z) if m == 0 else truth.single_force(m, p, z)
            f = f + noise * np.max(np.abs(f)) * rng.standard_normal(n)
            for key, val in zip("pzfm", (np.full(n, p), z, f, np.full(n, m))):
                rows[key].append(val)
    cat = {k: np.concatenate(v) for k, v in rows.items()}
    return ForceData.from_arrays(cat["p"], cat["z"], cat["f"], cat["m"], geometry=truth.geometry)


def noise_sigma(data, noise):
    """Noise standard deviation of every row [N] (as made by make_data)."""
    out = np.empty(len(data))
    t = data.force
    for _, _, mask in data.curves():
        out[mask] = noise * np.max(np.abs(t[mask]))
    return out


def lumped_gain(muscle):
    return ExponentialModel.lumped_gain(muscle.geometry, **muscle.params)


def noise_floor(truth, data):
    """Max relative error of the true muscle itself on ``data`` (the best any fit can do)."""
    t = truth_force(truth, data)
    return max(np.max(np.abs(t[m] - data.force[m])) / np.ptp(data.force[m])
               for _, _, m in data.curves())


def assert_force_within_noise(fit, truth, noise):
    # The fitted curve must sit much closer to the truth than the noise scatter.
    dev = (fit.fitted_force - truth_force(truth, fit.data)) / noise_sigma(fit.data, noise)
    assert np.sqrt(np.mean(dev**2)) < 0.5


# -- pair tests alone: only νm and G ------------------------------------------------------
@pytest.mark.parametrize("noise", NOISES)
@pytest.mark.parametrize("truth_name", sorted(TRUTHS))
def test_pair_data_determine_only_nu_and_the_lumped_gain(truth_name, noise):
    truth = TRUTHS[truth_name]
    data = make_data(truth, noise, seed=seed_of(truth_name, noise), isobars=False, n=73)
    fit = fit_muscle(data)
    ident = fit.identifiability

    for k in ("beta_m", "mu_m", "eta_m"):
        assert k in ident.confounded
        assert fit.stderr[k] is None
        assert fit.to_dict()["params"][k]["stderr"] is None
    # resolved by the documented priors: braid angle 23°, maximum contraction 25 %
    assert fit.values["beta_m"] == pytest.approx(math.radians(23.0))
    assert fit.values["eta_m"] == pytest.approx(0.75)
    assert_force_within_noise(fit, truth, noise)
    if "nu_m" in ident.confounded:
        # a stiff muscle's pair force is nearly linear over the stroke: at 3 % noise its
        # curvature, and so νm, is lost in the noise — and must be reported as such
        assert noise >= 0.03 and fit.stderr["nu_m"] is None
        assert not ident.combinations
        return
    assert ident.confounded == ["beta_m", "mu_m", "eta_m"] and ident.determined == ["nu_m"]
    assert set(ident.resolved_by_prior) == {"beta_m", "eta_m"}

    g = fit.combination("lumped_gain")
    g_true, nu_true = lumped_gain(truth), truth.params["nu_m"]
    assert abs(g["value"] - g_true) < 4 * g["stderr"]
    assert abs(fit.values["nu_m"] - nu_true) < 4 * fit.stderr["nu_m"]
    if noise <= 0.003 and truth_name != "stiff":  # within a few per cent
        # (the stiff muscle's νm = 55 mm leaves little curvature over ±18 mm, and with
        # it little information: its G and νm are held to 4 σ only)
        assert abs(g["value"] / g_true - 1) < 0.05
        assert abs(fit.values["nu_m"] / nu_true - 1) < 0.05

    words = ident.sentence
    assert "not identified" in words and "G =" in words
    assert all(s in words for s in ("βm", "μm", "ηm", "νm"))


def test_pair_statement_says_what_would_separate_the_parameters():
    fit = fit_muscle(make_data(Muscle(), 0.01, seed=3, isobars=False))
    assert fit.identifiability.structural == ["beta_m", "mu_m"]
    assert "would separate ηm" in fit.identifiability.sentence
    assert "βm and μm cannot be separated by any force data" in fit.identifiability.sentence


# -- with single-muscle isobars -----------------------------------------------------------
@pytest.mark.parametrize("noise", NOISES)
@pytest.mark.parametrize("truth_name", sorted(TRUTHS))
def test_isobars_with_beta_fixed_recover_the_other_three(truth_name, noise):
    truth = TRUTHS[truth_name]
    data = make_data(truth, noise, seed=seed_of(truth_name, noise, "iso"))
    fit = fit_muscle(data, fix={"beta_m": truth.params["beta_m"]})

    assert fit.stderr["beta_m"] is None and not fit.vary["beta_m"]
    assert fit.identifiability.identified and fit.identifiability.confounded == []
    for k in ("mu_m", "eta_m", "nu_m"):
        assert fit.stderr[k] is not None
        assert abs(fit.values[k] - truth.params[k]) < 4 * fit.stderr[k], k
    for k, tol in (("eta_m", 0.06), ("nu_m", 0.06)):  # within a few per cent
        if noise <= 0.01:
            assert abs(fit.values[k] / truth.params[k] - 1) < tol, k
        if noise <= 0.003:
            assert abs(fit.values[k] / truth.params[k] - 1) < tol / 3, k
    assert_force_within_noise(fit, truth, noise)
    assert "are determined" in fit.identifiability.sentence


def test_isobars_alone_cannot_separate_braid_angle_and_scaling():
    # βm and μm enter every force of this model as (2/tan²βm − 1)/μm
    truth = TRUTHS["soft"]
    fit = fit_muscle(make_data(truth, 0.01, seed=11))
    ident = fit.identifiability
    assert ident.confounded == ["beta_m", "mu_m"]
    assert ident.determined == ["eta_m", "nu_m"]
    assert fit.stderr["beta_m"] is None and fit.stderr["mu_m"] is None
    k = fit.combination("braid_ratio")
    k_true = ExponentialModel.braid_term(truth.params["beta_m"]) / truth.params["mu_m"]
    assert abs(k["value"] - k_true) < 4 * k["stderr"]
    assert abs(fit.values["eta_m"] - 0.70) < 4 * fit.stderr["eta_m"]


def test_identifiability_comes_from_the_data_not_from_the_model_name():
    # Over ±2 mm the pair force is linear in z: νm is no longer determined either,
    # which only a look at the data can tell.
    fit = fit_muscle(make_data(Muscle(), 0.01, seed=5, isobars=False, stroke=0.002))
    assert "nu_m" in fit.identifiability.confounded
    assert all(v is None for v in fit.stderr.values())
    # ... while one pair curve over the full stroke still pins νm and G
    with pytest.warns(DataWarning, match="one pressure level"):
        single = make_data(Muscle(), 0.003, seed=5, isobars=False, pressures_bar=(5,), n=73)
    one = fit_muscle(single)
    assert one.identifiability.determined == ["nu_m"]
    assert one.combination("lumped_gain")["stderr"] is not None


# -- priors, fixes, options ---------------------------------------------------------------
def test_priors_are_honoured_and_leave_the_forces_unchanged():
    data = make_data(Muscle(), 0.01, seed=21, isobars=False)
    a = fit_muscle(data)
    b = fit_muscle(data, priors={"beta_m": math.radians(26.0), "eta_m": 0.80})
    assert b.values["beta_m"] == pytest.approx(math.radians(26.0))
    assert b.values["eta_m"] == pytest.approx(0.80)
    assert b.values["mu_m"] != pytest.approx(a.values["mu_m"], rel=0.05)
    rng = np.ptp(data.force)
    assert np.max(np.abs(a.fitted_force - b.fitted_force)) < 1e-5 * rng
    assert b.combination("lumped_gain")["value"] == pytest.approx(
        a.combination("lumped_gain")["value"], rel=1e-5)


def test_a_fixed_parameter_is_held_and_reported_as_fixed():
    fit = fit_muscle(make_data(Muscle(), 0.01, seed=22), fix={"eta_m": 0.76})
    assert fit.values["eta_m"] == 0.76 and not fit.vary["eta_m"]
    entry = fit.to_dict()["params"]["eta_m"]
    assert entry == {**entry, "value": 0.76, "stderr": None, "vary": False, "status": "fixed"}
    assert fit.identifiability.fixed_by_user == {"eta_m": 0.76}


def test_a_bad_start_still_converges():
    truth = Muscle()
    data = make_data(truth, 0.01, seed=31)
    params = lmfit.Parameters()
    params.add("beta_m", value=truth.params["beta_m"], vary=False)
    params.add("mu_m", value=5.0, min=0.05, max=200)
    params.add("eta_m", value=0.31, min=0.3, max=0.99)
    params.add("nu_m", value=0.0012, min=0.001, max=1.0)
    fit = fit_muscle(data, params=params, starts=4)
    for k in ("mu_m", "eta_m", "nu_m"):
        assert abs(fit.values[k] - truth.params[k]) < 4 * fit.stderr[k], k
    assert fit.identifiability.identified
    # from that start alone, the local fit ends far from the solution
    local = fit_muscle(data, params=params, starts=0)
    assert len(local.starts) == 1 and len(fit.starts) == 5
    assert local.starts[0]["cost"] > 1e6 * fit.starts[0]["cost"]


def test_robust_loss_resists_gross_outliers():
    truth = Muscle()
    clean = make_data(truth, 0.01, seed=41)
    force = clean.force.copy()
    rng = np.random.default_rng(4)
    bad = rng.choice(force.size, 10, replace=False)
    force[bad] += 0.4 * np.max(np.abs(force)) + 200.0
    data = ForceData.from_arrays(clean.pressure, clean.z, force, clean.muscle,
                                 geometry=clean.geometry)
    fix = {"beta_m": truth.params["beta_m"]}
    linear = fit_muscle(data, fix=fix)
    reference = fit_muscle(clean, fix=fix)
    target = truth_force(truth, data)
    for loss in ("soft_l1", "huber"):
        robust = fit_muscle(data, fix=fix, loss=loss)
        assert robust.settings.f_scale < 0.1  # estimated from the scatter, not the outliers
        err_r = np.max(np.abs(robust.fitted_force - target))
        err_l = np.max(np.abs(linear.fitted_force - target))
        assert err_r < 0.5 * err_l
        for k in ("mu_m", "eta_m", "nu_m"):
            assert abs(robust.values[k] - truth.params[k]) < 4 * robust.stderr[k]
        # and its standard errors are those of the clean data, not widened by outliers
        assert robust.stderr["nu_m"] == pytest.approx(reference.stderr["nu_m"], rel=0.35)


def test_absolute_error_also_recovers_the_truth():
    truth = TRUTHS["stiff"]
    fit = fit_muscle(make_data(truth, 0.01, seed=51), error="absolute",
                     fix={"beta_m": truth.params["beta_m"]})
    assert fit.settings.error == "absolute"
    for k in ("mu_m", "eta_m", "nu_m"):
        assert abs(fit.values[k] - truth.params[k]) < 4 * fit.stderr[k], k


@pytest.mark.parametrize("kwargs", [
    {"model": "nope"}, {"fix": {"foo": 1.0}}, {"fix": {"beta_m": 1.2}}, {"error": "squared"},
    {"loss": "l2"}, {"starts": -1}, {"priors": {"eta_m": 2.0}},
])
def test_bad_requests_raise_usage_errors(kwargs):
    data = make_data(Muscle(), 0.01, seed=1, isobars=False, pressures_bar=(2, 4))
    with pytest.raises(UsageError):
        fit_muscle(data, **kwargs)


# -- every model ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_fits_its_own_data(name):
    truth = Muscle(name)
    data = make_data(truth, 0.003, seed=61)
    fit = fit_muscle(data, model=name)
    assert fit.model.name == name
    assert_force_within_noise(fit, truth, 0.003)
    assert fit.max_relative_error < 1.1 * noise_floor(truth, data)
    back = Muscle.from_dict(json.loads(to_json_text(fit.to_dict())))
    np.testing.assert_allclose(truth_force(back, data), fit.fitted_force, rtol=1e-9, atol=1e-9)


def test_compare_models_ranks_the_true_model_first():
    table = compare_models(make_data(Muscle(), 0.01, seed=71))
    assert next(iter(table.index)) == "exponential"
    assert set(table.index) == set(MODELS)
    assert {"aic", "bic", "max_relative_error", "rms_error_N"} <= set(table.columns)
    assert table.loc["exponential", "max_relative_error"] < table.loc["chou_hannaford",
                                                                      "max_relative_error"]
    assert set(table.attrs["fits"]) == set(MODELS)


# -- the result object ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def shipped_like_fit():
    return fit_muscle(make_data(Muscle(), 0.01, seed=81))


def test_json_holds_the_design_contract(shipped_like_fit):
    fit = shipped_like_fit
    d = json.loads(to_json_text(fit.to_dict()))
    assert d["model"] == "exponential"
    assert set(d["params"]) == {"beta_m", "mu_m", "eta_m", "nu_m"}
    for entry in d["params"].values():
        assert {"value", "stderr", "vary"} <= set(entry)
    assert d["params"]["beta_m"]["value"] == pytest.approx(23.0)  # degrees
    assert d["params"]["nu_m"]["value"] == pytest.approx(0.040, rel=0.1)  # metres
    assert d["params"]["beta_m"]["stderr"] is None
    assert d["constants"]["d_m"] == 0.01 and d["constants"]["l_m0"] == 0.25
    assert d["constants"]["p0"] == pytest.approx(1.01325)  # bar
    assert d["max_relative_error"] == pytest.approx(fit.max_relative_error)
    assert [r["pressure_bar"] for r in d["per_pressure"]] == pytest.approx(list(range(1, 9)))
    for row in d["per_pressure"]:
        assert set(row) == {"pressure_bar", "max_relative_error", "rms_error_N"}
        assert 0 < row["max_relative_error"] <= d["max_relative_error"]
    ident = d["identifiability"]
    assert ident["not_identified"] == ["beta_m", "mu_m"] and ident["sentence"]
    assert d["settings"]["error"] == "relative" and d["settings"]["seed"] == 0
    assert {"aic", "bic", "chisqr"} <= set(d["statistics"])
    assert d["pamident_version"]


def test_json_loads_back_as_the_fitted_muscle(shipped_like_fit):
    fit = shipped_like_fit
    back = Muscle.from_dict(json.loads(to_json_text(fit.to_dict())))
    assert back.model.name == "exponential"
    for k, v in fit.values.items():
        assert back.params[k] == pytest.approx(v, rel=1e-12)
    assert back.geometry == fit.muscle.geometry


def test_errors_per_curve_and_per_pressure_are_consistent(shipped_like_fit):
    fit = shipped_like_fit
    assert len(fit.per_curve) == 24
    worst = max(c.max_relative_error for c in fit.per_curve)
    assert fit.max_relative_error == worst
    assert max(r["max_relative_error"] for r in fit.per_pressure) == worst
    d = fit.fitted_force - fit.data.force
    assert fit.rms_error_N == pytest.approx(np.sqrt(np.mean(d**2)))
    # at the noise floor, far inside the paper's 10 %
    assert fit.max_relative_error < 1.1 * noise_floor(Muscle(), fit.data) < 0.1


def test_report_is_in_engineering_units(shipped_like_fit):
    text = shipped_like_fit.report()
    assert str(shipped_like_fit) == text
    assert "°" in text and "mm" in text and "AIC" in text
    assert shipped_like_fit.identifiability.sentence in text
    nu_mm = shipped_like_fit.values["nu_m"] * 1e3
    assert f"{nu_mm:.6g}" in text


def test_plot_shows_pairs_isobars_and_residuals(shipped_like_fit):
    import matplotlib.pyplot as plt

    fig = shipped_like_fit.plot()
    try:
        assert len(fig.axes) == 4
        assert any("isobar" in ax.get_title() for ax in fig.axes)
        assert all(ax.lines for ax in fig.axes)
    finally:
        plt.close(fig.figure)
    pair = fit_muscle(make_data(Muscle(), 0.01, seed=3, isobars=False, pressures_bar=(2, 6)))
    fig = pair.plot()
    try:
        assert len(fig.axes) == 2
    finally:
        plt.close(fig.figure)


def test_conf_interval_is_guarded(shipped_like_fit):
    ci = shipped_like_fit.conf_interval(sigmas=(1,))
    assert ci["method"] in ("profile", "covariance")
    for k, rows in ci["intervals"].items():
        lo = min(v for _, v in rows)
        hi = max(v for _, v in rows)
        assert lo < shipped_like_fit.values[k] < hi


def test_conf_interval_layout_is_the_same_both_ways(shipped_like_fit, monkeypatch):
    # The profile (lmfit) and the covariance fallback give one layout: (probability,
    # bound) from the lowest bound up, the fitted value as probability 0 in the middle
    # (the fallback used to give the lower bounds negative probabilities).
    fit = shipped_like_fit
    profile = fit.conf_interval(sigmas=(1, 2))
    monkeypatch.setattr(lmfit, "conf_interval", lambda *a, **k: 1 / 0)
    fallback = fit.conf_interval(sigmas=(1, 2))
    assert profile["method"] == "profile"
    assert fallback["method"] == "covariance" and "ZeroDivisionError" in fallback["reason"]
    for ci in (profile, fallback):
        assert set(ci["intervals"]) == {"eta_m", "nu_m"}
        for k, rows in ci["intervals"].items():
            probs = [p for p, _ in rows]
            bounds = [v for _, v in rows]
            assert probs == pytest.approx([0.9545, 0.6827, 0.0, 0.6827, 0.9545], abs=1e-4)
            assert bounds == sorted(bounds) and bounds[2] == pytest.approx(fit.values[k])
    for k, rows in profile["intervals"].items():  # the 1σ profile agrees with ±stderr
        assert 0.5 < (rows[3][1] - rows[1][1]) / (2 * fit.stderr[k]) < 2.0


def test_plot_of_isobars_alone_has_no_empty_pair_panel():
    import warnings

    import matplotlib.pyplot as plt

    data = make_data(Muscle(), 0.01, seed=7, pressures_bar=(2, 6))
    iso = fit_muscle(data.subset(data.muscle != 0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. matplotlib's "no artists with labels"
        fig = iso.plot()
    try:
        assert len(fig.axes) == 2 and all(ax.lines for ax in fig.axes)
        assert "isobar" in fig.axes[0].get_title()
        # each model line spans its own curve's stroke, not the whole data's
        z_lines = [ln.get_xdata() for ln in fig.axes[0].lines if ln.get_linestyle() == "-"]
        assert len(z_lines) == 4
        assert {(round(x.min()), round(x.max())) for x in z_lines} == {(-18, 45), (-45, 18)}
    finally:
        plt.close(fig.figure)
    # a wandering recorded pressure is labelled like the report's table (3 digits)
    p = data.pressure * (1 + 1e-4 * np.random.default_rng(0).standard_normal(len(data)))
    wander = ForceData.from_arrays(p, data.z, data.force, data.muscle, geometry=data.geometry)
    fig = fit_muscle(wander, starts=0).plot()
    try:
        labels = fig.axes[0].get_legend_handles_labels()[1]
        assert labels == ["2 bar", "6 bar"]
    finally:
        plt.close(fig.figure)

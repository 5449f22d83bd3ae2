"""The fit on isometric tests like the public tests of a 10 mm fluidic muscle.

pamident is run on real measurements it does not ship. The public isometric tests of a
10 mm fluidic muscle (force against pressure swept 0–6.2 bar at four held lengths, 0–13 %
contraction, repeats, inflating and venting) show a force close to linear in pressure above
a threshold pressure that rises with contraction (about 2 bar at 4 %), zero below it, about
430 N at 6 bar uncontracted falling to about 50 N at 13 %, and the venting branch apart
from the inflating one. The data here are made to look like that by a law that is *none
of pamident's models* — per-length thresholds and slopes from those figures, a rounded
knee, a slightly concave rise, a band that is partly proportional and partly constant,
repeats that drift — so the test asks what a real user asks: does the best model describe
such a muscle (within 12 N rms and 25 % of each curve's force range) and is the paper's
model, which cannot follow a threshold, flagged as lack of fit? Synthetic, not a measurement.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

#: Held contractions [-], threshold pressures [bar] and forces at 6 bar [N], as described.
CONTRACTION = (0.0, 0.04, 0.085, 0.13)
THRESHOLD_BAR = (0.6, 2.0, 3.3, 4.8)
FORCE_AT_6_BAR_N = (430.0, 265.0, 150.0, 50.0)
L_M0_MM = 250.0


def fluidic_isometric_rows(seed: int, *, knee_bar=0.3, concavity=0.03, vent_higher=True,
                           repeats=3, step_bar=0.2):
    """Rows (pressure_bar, displacement_mm, force_N, muscle, branch) of such tests."""
    rng = np.random.default_rng(seed)

    def rounded(x):                      # max(x, 0) with a knee of width knee_bar
        return knee_bar * np.logaddexp(0.0, x / knee_bar)

    up = np.arange(0.0, 6.2 + 1e-9, step_bar)
    sweep = np.concatenate([up, up[-2::-1]])
    venting = np.arange(sweep.size) >= up.size
    branch = np.where(venting, "unloading", "loading")
    sign = (1.0 if vent_higher else -1.0) * np.where(venting, 1.0, -1.0)
    rows = []
    for kappa, p_th, f6 in zip(CONTRACTION, THRESHOLD_BAR, FORCE_AT_6_BAR_N):
        slope = f6 / (rounded(6.0 - p_th) * (1.0 - concavity))
        for _ in range(repeats):
            p = sweep + rng.normal(0.0, 0.01, sweep.size)      # regulator wander [bar]
            f = slope * rounded(p - p_th) * (1.0 - concavity * (p - 3.0) / 3.0)
            f = f + sign * (0.035 * f + 5.0 * np.tanh(f / 20.0))  # inflate/vent band
            f += rng.normal(0.0, 1.5, f.size) + rng.normal(0.0, 1.0)  # cell noise, drift
            rows += [(round(float(a), 3), L_M0_MM * kappa, round(float(b), 2), 1, c)
                     for a, b, c in zip(p, f, branch)]
    return rows


def _write(path, rows):
    lines = ["# source: synthetic, resembling public isometric tests of a 10 mm fluidic "
             "muscle; not a measurement", "# protocol: isometric", "# d_m_mm: 10",
             f"# l_m0_mm: {L_M0_MM:g}", "pressure_bar,displacement_mm,force_N,muscle,branch"]
    lines += [",".join(str(v) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_data_look_like_the_description():
    rows = np.array([r[:3] for r in fluidic_isometric_rows(1)], dtype=float)
    p, z, f = rows.T
    for kappa, f6 in zip(CONTRACTION, FORCE_AT_6_BAR_N):
        at = (np.abs(z - L_M0_MM * kappa) < 1e-9) & (np.abs(p - 6.0) < 0.05)
        assert np.mean(f[at]) == pytest.approx(f6, rel=0.12)
    at4 = np.abs(z - L_M0_MM * 0.04) < 1e-9
    assert np.all(f[at4 & (p < 1.4)] < 15.0)                  # nothing well below 2 bar
    assert np.all(f[at4 & (p > 2.8)] > 30.0)


VARIANTS = {
    "vent above inflate": dict(seed=1),
    "vent below, sharper knee, straight": dict(seed=2, knee_bar=0.15, concavity=0.0,
                                               vent_higher=False),
}


@pytest.mark.parametrize("hysteresis", [False, True], ids=["plain", "hysteresis"])
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_the_best_model_describes_the_muscle_and_the_paper_model_is_flagged(
        tmp_path, run_cli, variant, hysteresis):
    path = _write(tmp_path / "fluidic.csv", fluidic_isometric_rows(**VARIANTS[variant]))
    out = tmp_path / "fit.json"
    code, stdout, _ = run_cli("fit", path, "--model", "auto", "--json", out,
                              *(["--hysteresis"] if hysteresis else []))
    assert code == 0
    doc = json.loads(out.read_text())
    assert doc["protocol"]["name"] == "isometric" and doc["protocol"]["curves"] == 4
    rows = {r["model"]: r for r in doc["comparison"]}
    best = doc["comparison"][0]
    assert best["chosen"] and best["model"] == doc["model"]
    assert doc["model"] in ("tondu_lopez_elastic", "sarosi")     # a threshold model
    assert doc["rms_error_N"] <= 12.0, doc["rms_error_N"]
    per_curve = [c["max_relative_error"] for c in doc["per_curve"]]
    assert len(per_curve) == 4 and max(per_curve) <= 0.25, per_curve
    paper = rows["exponential"]
    assert paper["lack_of_fit"] and paper["rms_error_N"] > 2 * best["rms_error_N"]
    assert paper["max_relative_error"] > 0.25
    assert "exponential" in stdout and "lack of fit" in stdout


def test_the_paper_model_alone_warns_and_names_a_threshold_model(tmp_path, run_cli):
    path = _write(tmp_path / "fluidic.csv", fluidic_isometric_rows(3))
    code, stdout, _ = run_cli("fit", path, "--starts", "2")
    assert code == 0
    assert stdout.splitlines()[1].startswith("WARNING: the exponential model does not describe")
    assert "--model tondu_lopez_elastic" in stdout or "--model sarosi" in stdout

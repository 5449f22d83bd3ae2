"""Pressure maps (paper Fig. 4): inverse/forward round trip, masks, set level, C table, CLI."""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from pamident.errors import UsageError
from pamident.muscle.models import Muscle
from pamident.seat.pressure_map import pressure_map
from pamident.units import BAR, P_ATM

MUSCLE = Muscle()


@pytest.fixture(scope="module")
def pmap():
    return pressure_map()


def test_forward_of_inverse_is_the_demand_on_the_feasible_region(pmap):
    F, Z = np.meshgrid(pmap.force, pmap.z, indexing="ij")
    l1, l2 = pmap.mounting.lengths(MUSCLE, Z)     # the seat's mounting, as the controller
    ok1 = ~(pmap.saturated1 | pmap.infeasible1)
    ok2 = ~(pmap.saturated2 | pmap.infeasible2)
    assert ok1.mean() > 0.5 and ok2.mean() > 0.5
    np.testing.assert_allclose(MUSCLE.force(pmap.p1, l1)[ok1], F[ok1], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(MUSCLE.force(pmap.p2, l2)[ok2], F[ok2], rtol=1e-10, atol=1e-9)


def test_orientation_muscle_1_shortens_forward(pmap):
    # muscle 1 is at lc − z: pulling harder needs more pressure as z grows (it shortens);
    # the largest demand that neither muscle saturates anywhere on the stroke
    i = max(k for k in range(pmap.force.size)
            if not (pmap.saturated1[k].any() or pmap.saturated2[k].any()))
    assert pmap.force[i] >= 20.0     # ≈ 50 N: all the shortest pre-contracted muscle pulls at 8 bar
    assert np.all(np.diff(pmap.p1[i]) > 0)
    assert np.all(np.diff(pmap.p2[i]) < 0)
    # mirror symmetry of the pair
    np.testing.assert_allclose(pmap.p1, pmap.p2[:, ::-1], rtol=1e-12)


def test_masks_where_demand_exceeds_8_bar(pmap):
    F, Z = np.meshgrid(pmap.force, pmap.z, indexing="ij")
    g1 = MUSCLE.gain(pmap.mounting.lengths(MUSCLE, Z)[0])
    demand = P_ATM + F / g1                     # absolute model pressure, unclipped
    np.testing.assert_array_equal(pmap.saturated1, demand > 8 * BAR)
    assert pmap.saturated1.any() and not pmap.saturated1[0].any()
    # the valve never delivers more than its rating, and saturated cells get the maximum
    assert pmap.delivered1.max() == pytest.approx(8 * BAR)
    assert np.all(pmap.delivered1[pmap.saturated1] == 8 * BAR)


def test_infeasible_below_maximum_contraction():
    # a muscle that is at its maximum contraction (ηm·lm0) within the stroke
    m = Muscle(params={"eta_m": 0.95})
    pm = pressure_map(m, force=np.linspace(0, 100, 5), z=np.linspace(-0.02, 0.02, 41))
    l1 = m.geometry.l_m0 * (1 - pm.mounting.contraction) - pm.z
    expect = (l1 <= m.min_length)[None, :] & (pm.force[:, None] > 0)
    np.testing.assert_array_equal(pm.infeasible1, expect)
    assert expect.any() and np.all(pm.saturated1[expect])


def test_set_level_at_zero_force(pmap):
    np.testing.assert_allclose(pmap.p1[0], P_ATM)
    np.testing.assert_allclose(pmap.p2[0], P_ATM)
    np.testing.assert_allclose(pmap.u1[0], P_ATM / 1e5)          # Eq. 6: u = p/km
    sl = pmap.set_level
    assert sl["delivered_gauge_bar"] == pytest.approx(1.01325)
    assert sl["command_V"] == pytest.approx(1.01325)
    np.testing.assert_allclose(pmap.pressure(1, gauge=True)[0], 0.0, atol=1e-9)


def test_frame_and_csv(tmp_path, pmap):
    frame = pmap.to_frame()
    assert len(frame) == pmap.force.size * pmap.z.size
    row = frame.iloc[5 * pmap.z.size + 7]
    assert row["force_N"] == pmap.force[5] and row["displacement_mm"] == pytest.approx(pmap.z[7] * 1e3)
    assert row["p1_abs_bar"] == pytest.approx(pmap.p1[5, 7] / BAR)
    path = pmap.to_csv(tmp_path / "m.csv")
    from pamident.io.csvio import read_commented_csv

    meta, back = read_commented_csv(path, numeric=["p2_abs_bar"])
    assert "lc - z" in meta["orientation"] and "lm0*(1 - 0.133)" in meta["orientation"]
    np.testing.assert_allclose(back["p2_abs_bar"], frame["p2_abs_bar"], rtol=1e-5)


def _parse_table(text, name):
    body = re.search(name + r"\[[^]]+\]\[[^]]+\][^=]*=\s*\{(.*?)\n\};", text, re.S).group(1)
    rows = re.findall(r"\{([^}]*)\}", body)
    return np.array([[int(x) for x in r.split(",")] for r in rows])


def test_c_header_values_match_the_map(tmp_path, pmap):
    path = pmap.to_c_header(tmp_path / "map.h")
    text = path.read_text()
    code1, code2, lsb = pmap.dac_codes("atmega328p")
    t1, t2 = _parse_table(text, "pam_map_muscle1"), _parse_table(text, "pam_map_muscle2")
    np.testing.assert_array_equal(t1, code1)
    np.testing.assert_array_equal(t2, code2)
    # codes reproduce the valve voltage to one DAC step (12 bit over 0–5 V, ×2)
    assert lsb == pytest.approx(10.0 / 4096)
    assert np.max(np.abs(t1 * lsb - pmap.u1)) <= lsb / 2 + 1e-12
    assert int(re.search(r"N_FORCE (\d+)", text).group(1)) == pmap.force.size
    assert float(re.search(r"Z_MIN_MM \(([-\d.]+)f\)", text).group(1)) == pytest.approx(-18.0)
    assert int(re.search(r"CODE_SET_LEVEL (\d+)u", text).group(1)) == t1[0, 0] == 415


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_c_header_compiles_and_interpolates_like_python(tmp_path, pmap):
    header = pmap.to_c_header(tmp_path / "map.h")
    subprocess.run(["gcc", "-fsyntax-only", "-std=c99", "-Wall", "-Wextra", "-pedantic",
                    "-Werror", "-x", "c", str(header)], check=True)
    src = tmp_path / "probe.c"
    src.write_text('#include <stdio.h>\n#include "map.h"\n'
                   "int main(void) { float f, z;\n"
                   "  while (scanf(\"%f %f\", &f, &z) == 2)\n"
                   "    printf(\"%u\\n\", (unsigned)pam_map_lookup(pam_map_muscle1, f, z));\n"
                   "  return 0; }\n")
    exe = tmp_path / "probe"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Werror", "-o", str(exe), str(src)], check=True)
    rng = np.random.default_rng(1)
    f = np.concatenate([pmap.force[[0, 3, 50]], rng.uniform(-50, 650, 30)])
    z = np.concatenate([pmap.z[[0, 20, 36]] * 1e3, rng.uniform(-20, 20, 30)])
    out = subprocess.run([str(exe)], input="\n".join(f"{a} {b}" for a, b in zip(f, z)),
                         capture_output=True, text=True, check=True).stdout.split()
    from scipy.interpolate import RegularGridInterpolator

    code1, _, _ = pmap.dac_codes()
    interp = RegularGridInterpolator((pmap.force, pmap.z * 1e3), code1.astype(float))
    fc = np.clip(f, pmap.force[0], pmap.force[-1])
    zc = np.clip(z, pmap.z[0] * 1e3, pmap.z[-1] * 1e3)
    want = np.floor(interp(np.column_stack([fc, zc])) + 0.5)
    np.testing.assert_allclose(np.array(out, dtype=float), want, atol=1)
    np.testing.assert_array_equal(np.array(out[:3], dtype=int), code1[[0, 3, 50], [0, 20, 36]])


def test_bad_grids():
    with pytest.raises(UsageError, match="≥ 0"):
        pressure_map(force=[-10, 0, 10])
    with pytest.raises(UsageError, match="increasing"):
        pressure_map(z=[0.01, 0.0])
    pm = pressure_map(force=[0, 10, 30])
    with pytest.raises(UsageError, match="uniform"):
        pm.to_c_header("never-written.h")
    with pytest.raises(UsageError, match="unknown output format"):
        pm.save("x.txt")


def test_plot(pmap):
    import matplotlib.pyplot as plt

    fig = pmap.plot()
    assert len(fig.axes) == 3
    plt.close(fig.figure)


# ---------------------------------------------------------------------------- CLI
def test_cli_map_outputs(tmp_path, run_cli):
    for suffix in (".csv", ".png", ".h"):
        out = tmp_path / f"map{suffix}"
        code, stdout, err = run_cli("map", "-o", out, "--n-force", "11", "--n-z", "9",
                                    "--json", tmp_path / "s.json")
        assert code == 0, err
        assert out.stat().st_size > 100 and "set level" in stdout
    d = json.loads((tmp_path / "s.json").read_text())
    assert d["set_level"]["delivered_gauge_bar"] == pytest.approx(1.01325)
    assert d["force_N"][2] == 11 and d["z_mm"][2] == 9


def test_cli_map_with_a_fit_json(tmp_path, run_cli):
    m = Muscle(params={"nu_m": 0.05})
    fit = tmp_path / "fit.json"
    fit.write_text(json.dumps(m.to_dict()))
    before = fit.read_bytes()
    out = tmp_path / "m.csv"
    code, _, err = run_cli("map", "--muscle", fit, "-o", out, "--force-max", "300")
    assert code == 0, err
    from pamident.io.csvio import read_commented_csv

    meta, frame = read_commented_csv(out, numeric=["p1_abs_bar"])
    assert "nu_m=0.05" in meta["params"] and frame["force_N"].max() == 300
    assert fit.read_bytes() == before


@pytest.mark.parametrize("args, message", [
    (("-o", "map.txt"), ".csv, .png, .pdf, .svg, .h"),
    (("-o", "map"), "unknown output format"),
    (("-o", "m.h", "--controller", "ideal"), "no DAC"),
    (("-o", "m.csv", "--n-z", "1"), "2 or more"),
    (("-o", "m.csv", "--muscle", "missing.json"), "no such file"),
])
def test_cli_map_errors(tmp_path, run_cli, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli("map", *args)
    assert code == 2 and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not any(tmp_path.iterdir())


def test_cli_map_bad_fit_json(tmp_path, run_cli):
    bad = tmp_path / "fit.json"
    bad.write_text("{not json")
    code, _, err = run_cli("map", "--muscle", bad, "-o", tmp_path / "m.csv")
    assert code == 2 and "not a JSON file" in err
    code, _, err = run_cli("map", "--muscle", bad, "-o", bad.with_suffix(".csv"), "--json", bad)
    assert code == 2 and "overwrite an input" in err


def test_cli_map_bad_json_path_writes_no_map(tmp_path, run_cli):
    folder = tmp_path / "taken"
    folder.mkdir()
    code, _, err = run_cli("map", "-o", tmp_path / "m.h", "--json", folder)
    assert code == 2 and "folder" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]

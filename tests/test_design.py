"""Design studies: grid parsing, sweeps (resume, refusal, files), executors that agree to
the last digit (this process, local processes, a dask cluster), tuning and robustness."""

import math

import numpy as np
import pandas as pd
import pytest
from result_protocol import assert_result_protocol

from pamident.design import (
    ParameterUncertainty,
    SweepSpec,
    TuneLimits,
    monte_carlo,
    pareto_front,
    parse_axis,
    read_results,
    run_sweep,
    tune_gains,
    violation,
)
from pamident.errors import DataError, UsageError
from pamident.results import Result
from pamident.seat.seat import Seat

DURATION = 2.0


def _spec(**kw):
    axes = (parse_axis("ka1=0:2400:3"), parse_axis("passive.m1=55:110:2"))
    return SweepSpec(axes, kw.pop("excitations", ("EM5", "EM6")), kw.pop("duration", DURATION),
                     kw.pop("seed", 3), **kw)


@pytest.fixture(scope="module")
def serial():
    return run_sweep(_spec(), task_size=4)


def test_grid_axis_values_units_and_refusals():
    a = parse_axis("passive.m1=55:110:5")
    assert a.values == (55.0, 68.75, 82.5, 96.25, 110.0) and a.dotted == "passive.m1"
    beta = parse_axis("beta_m=20:24:3")          # degrees in, radians inside
    assert beta.values == (20.0, 22.0, 24.0)
    assert beta.si[1] == pytest.approx(math.radians(22.0))
    bits = parse_axis("controller.adc_bits=8:16:5")
    assert bits.values == (8, 10, 12, 14, 16) and all(isinstance(v, int) for v in bits.si)
    for bad, match in [("ka1=0:10", "NAME=LO:HI:N"), ("ka1=0:10:2.5", "whole number"),
                       ("nosuch=0:1:2", "no parameter"), ("adc_bits=8:9:3", "whole numbers"),
                       ("m1=-5:10:3", "positive"), ("ka1=1:2:1", "LO = HI")]:
        with pytest.raises(UsageError, match=match):
            parse_axis(bad)


def test_sweep_rows_columns_and_protocol(serial):
    frame = serial.to_frame()
    assert len(frame) == 6 * 2
    for col in ("ka1", "passive.m1", "excitation", "seat", "body_aw_mps2", "max_abs_z_mm",
                "endstop_contacts", "peak_air_power_W"):
        assert col in frame.columns
    assert list(frame["excitation"].unique()) == ["EM5", "EM6"]
    assert frame["seat"].nunique() == len(frame)          # every point really differs
    assert_result_protocol(serial)


def test_a_row_is_the_single_simulation_of_its_point(serial):
    from pamident.seat.plant import simulate
    from pamident.signals.excitation import synthesize
    from pamident.signals.iso7096 import horizontal_level

    row = serial.rows[-1]
    seat = Seat().with_(ka1=row["ka1"], m1=row["passive.m1"])
    # the class at its horizontal level, as `pamident simulate --excitation` applies it
    level = horizontal_level(row["excitation"])
    s = simulate(synthesize(row["excitation"], DURATION, seed=3, scale=level), seat,
                 seed=3).summary()
    assert (row["seat"], row["max_abs_z_mm"], row["peak_air_power_W"]) == (
        s["seat"], s["max_abs_z_mm"], s["peak_air_power_W"])


def test_local_processes_and_task_size_give_identical_rows(serial):
    other = run_sweep(_spec(), workers=2, task_size=1)
    assert other.rows == serial.rows


def test_dask_cluster_gives_identical_rows(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=2,
                                  dashboard_address=None) as cluster:
        rows = run_sweep(_spec(), scheduler=cluster.scheduler_address, task_size=3).rows
    assert rows == serial.rows


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_resume_skips_done_points_and_refuses_other_settings(tmp_path, serial, suffix):
    if suffix == ".parquet":
        pytest.importorskip("pyarrow")
    out = tmp_path / f"sweep{suffix}"
    part = run_sweep(_spec(excitations=("EM5",)), output=out)
    with pytest.raises(UsageError, match="other settings"):
        run_sweep(_spec(), output=out)                    # classes differ: refused
    # the same sweep again: nothing computed, the file read back to the last digit
    again = run_sweep(_spec(excitations=("EM5",)), output=out)
    assert again.skipped == len(part.rows) and again.rows == part.rows
    settings, rows = read_results(out)
    assert rows == part.rows and settings["excitation"] == ["EM5"]
    # drop half of the rows: a resumed run computes only those
    from pamident.design.sweep import write_results

    write_results(out, settings, rows[:3], _spec(excitations=("EM5",)).columns)
    resumed = run_sweep(_spec(excitations=("EM5",)), output=out)
    assert resumed.skipped == 3 and resumed.rows == part.rows


def test_a_file_that_is_not_a_sweep_is_refused(tmp_path):
    bad = tmp_path / "x.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(DataError, match="not a pamident sweep"):
        run_sweep(_spec(), output=bad)


def test_pareto_front_keeps_exactly_the_non_dominated_rows():
    frame = pd.DataFrame({"seat": [1.0, 0.5, 0.5, 0.9, np.nan],
                          "max_abs_z_mm": [1.0, 2.0, 3.0, 2.5, 0.1],
                          "peak_air_power_W": [1.0, 1.0, 1.0, 0.5, 0.1]})
    assert list(pareto_front(frame)) == [True, True, False, True, False]


def test_violation_is_zero_within_limits_and_grows_with_the_excess():
    limits = TuneLimits(10.0, 0, 100.0)
    ok = {"max_abs_z_mm": 9.0, "endstop_contacts": 0, "peak_air_power_W": 99.0}
    assert violation(ok, limits) == 0.0
    worse = dict(ok, max_abs_z_mm=15.0)
    worst = dict(ok, max_abs_z_mm=20.0, endstop_contacts=2)
    assert 0 < violation(worse, limits) < violation(worst, limits)
    assert violation(worst, TuneLimits(None, None, None)) == 0.0


def test_tuning_is_deterministic_keeps_the_limits_and_beats_the_grid():
    kw = dict(duration=DURATION, coarse=3, refine=2, seed=1,
              limits=TuneLimits(None, None, 1e9))
    a = tune_gains(Seat(), ("EM6",), **kw)
    b = tune_gains(Seat(), ("EM6",), workers=2, **kw)
    assert a.recommended == b.recommended
    rec = a.recommended["EM6"]
    coarse = [r for r in a.evaluations if r["point"] < 10]
    assert rec["seat"] <= min(r["seat"] for r in coarse)
    assert rec["feasible"] and a.paper["EM6"]["ka1"] == 600.0
    # a travel limit below what the best pair travels moves the answer
    tight = tune_gains(Seat(), ("EM6",), **dict(kw, limits=TuneLimits(
        rec["max_abs_z_mm"] * 0.98, None, None)))
    t = tight.recommended["EM6"]
    assert (t["ka1"], t["ka2"]) != (rec["ka1"], rec["ka2"])
    assert not t["feasible"] or t["max_abs_z_mm"] <= rec["max_abs_z_mm"] * 0.98
    assert_result_protocol(a)
    assert "paper 600/900" in a.report()


def test_uncertainty_adapter_and_draws():
    u = ParameterUncertainty.from_stderr(
        {"passive.kc": 5000.0, "muscle.nu_m": 0.05, "fd0": 20.0},
        {"passive.kc": 300.0, "muscle.nu_m": 0.002, "fd0": None},
        {"passive.kc": {"muscle.nu_m": -0.5}})
    assert u.names == ("passive.kc", "muscle.nu_m")            # fd0 not determined: held
    assert u.cov[0, 1] == pytest.approx(-0.5 * 300.0 * 0.002)
    draws = u.sample(400, seed=2)
    assert draws == u.sample(400, seed=2)
    values = np.array([[d["passive.kc"], d["muscle.nu_m"]] for d in draws])
    assert np.corrcoef(values.T)[0, 1] == pytest.approx(-0.5, abs=0.12)
    assert np.std(values[:, 0]) == pytest.approx(300.0, rel=0.15)
    pairs = ParameterUncertainty.from_stderr({"kc": 5000.0, "kb": 1e5}, {"kc": 1.0, "kb": 2.0},
                                             {"kc,kb": 0.25})
    assert pairs.cov[0, 1] == pytest.approx(0.5)
    with pytest.raises(UsageError, match="positive semi-definite"):
        ParameterUncertainty(("kc", "kb"), (1.0, 1.0), np.array([[1.0, 2.0], [2.0, 1.0]]))
    wide = ParameterUncertainty(("kc",), (10.0,), np.array([[1e6]]))
    assert all(d["passive.kc"] >= 0 for d in wide.sample(20, seed=0))   # bounds kept


def test_monte_carlo_band_widens_with_the_uncertainty():
    def band(sd):
        u = ParameterUncertainty.from_stderr({"passive.kc": 5000.0}, {"passive.kc": sd})
        r = monte_carlo(Seat(), u, excitations=("EM6",), draws=8, duration=DURATION, seed=1)
        b = r.bands().iloc[0]
        return b["seat_q95"] - b["seat_q05"], r

    narrow, _ = band(50.0)
    wide, result = band(1500.0)
    assert 0 < narrow < wide
    assert_result_protocol(result)
    assert Result.from_dict(result.to_dict()).to_dict() == result.to_dict()


def test_cli_sweep_resumes_and_refuses(tmp_path, run_cli):
    out = tmp_path / "s.csv"
    args = ["sweep", "--grid", "ka1=0:1200:2", "--grid", "ka2=900:900:1", "--excitation",
            "EM6", "--duration", "2", "--seed", "1", "-o", out, "--quiet"]
    code, stdout, err = run_cli(*args)
    assert code == 0, err
    assert "lowest SEAT" in stdout
    first = out.read_text()
    code, stdout, _ = run_cli(*args, "--json", tmp_path / "s.json")
    assert code == 0 and "2 from the file" in stdout and out.read_text() == first
    code, _, err = run_cli(*[a if a != "2" else "3" for a in args])
    assert code == 2 and "other settings" in err and err.count("\n") == 1
    assert out.read_text() == first                               # nothing overwritten
    code, _, err = run_cli("sweep", "--excitation", "EM6", "-o", tmp_path / "t.csv")
    assert code == 2 and "--grid" in err
    code, _, err = run_cli("sweep", "--grid", "ka1=0:1:2", "-o", tmp_path / "t.xlsx")
    assert code == 2 and ".parquet" in err


def test_cli_tune_prints_the_gains_against_the_paper(tmp_path, run_cli):
    code, stdout, err = run_cli("tune", "--excitation", "EM6", "--duration", "2", "--coarse",
                                "2", "--refine", "1", "--max-air-power", "none", "--json",
                                tmp_path / "t.json", "--plot", tmp_path / "t.png", "--quiet")
    assert code == 0, err
    assert "paper 600/900" in stdout and "EM6" in stdout
    doc = Result.from_json(tmp_path / "t.json")
    assert doc.settings["limits"]["max_air_power_W"] is None
    assert (tmp_path / "t.png").stat().st_size > 0

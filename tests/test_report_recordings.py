"""``pamident report --recordings``: a folder of recordings of another seat drives the figures.

The folder is pamident's own synthetic runs of a seat that is not the shipped one
(:func:`pamident.report.example.write_example_recordings`), written as CSV, TDMS (DAQ
channel names, body acceleration in g, named by map.json) and MATLAB files, plus one run
too short for its figure. The report runs notebook 06 on short records; every number it
takes from a recording must equal what ``pamident analyze`` gives for that file.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

from pamident import report
from pamident.errors import DataError, UsageError
from pamident.io.timeseries import read_timeseries
from pamident.report.example import write_example_recordings
from pamident.report.measured import check_run
from pamident.report.recordings import read_map_file, scan_recordings
from pamident.results import load_dict

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
RUNS = {"EM3_passive": "tdms", "EM5_atmega328p": "csv", "EM6_atmega328p": "mat"}
ANALYZED = ("platform_aw_mps2", "body_aw_mps2", "seat", "tp_peak", "tp_peak_frequency_Hz")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return write_example_recordings(tmp_path_factory.mktemp("recordings") / "rig", runs=RUNS,
                                    duration=40.0, short=["EM5_crio9074"])


@pytest.fixture(scope="module")
def built(folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("report-rec") / "out"
    result = report.build_report([NOTEBOOKS / "06_spectra_transmissibility.ipynb"], out,
                                 recordings=folder, parameters={"DURATION_S": 40.0},
                                 timeout=600)
    return out, result


def _analyze_args(folder: Path, name: str) -> list[str]:
    """``pamident analyze`` flags for a file of the folder, from its map.json entry."""
    entry = json.loads((folder / "map.json").read_text()).get(Path(name).stem, {})
    args = []
    for col, channel in entry.get("map", {}).items():
        args += ["--map", f"{col}={channel}"]
    for key, unit in entry.get("units", {}).items():
        args += ["--unit", f"{key}={unit}"]
    return args


def test_build_succeeds_and_names_the_unusable_recording(built):
    out, result = built
    assert result.ok, result.failure_lines()
    doc = json.loads((out / "report.json").read_text())
    assert doc["unusable_recordings"] == ["EM5_crio9074.csv"]
    bad = [f for f in doc["recordings"] if not f["usable"]]
    assert len(bad) == 1 and "too short" in bad[0]["check"]
    index = (out / "index.html").read_text(encoding="utf-8")
    assert "EM5_crio9074.csv" in index and "too short" in index
    page = (out / "06_spectra_transmissibility.html").read_text(encoding="utf-8")
    assert "UNUSABLE" in page and "EM5_crio9074.csv: 5 s is too short" in page


def test_recorded_numbers_equal_analyze(built, folder, run_cli):
    _, result = built
    rows = [k for k in result.key_numbers if k["source"] != "simulated"]
    assert {k["source"] for k in rows} == {f"{n}.{f}" for n, f in RUNS.items()}
    for name in {k["source"] for k in rows}:
        code, text, err = run_cli("analyze", folder / name, *_analyze_args(folder, name),
                                  "--json", "-")
        assert code == 0, err
        doc = json.loads(text[text.index("{"):])
        m = doc["metrics"]
        tp = load_dict(doc).summary()          # the analysis as analyze wrote it, read back
        theirs = {"platform_aw_mps2": m["platform"]["aw_mps2"], "body_aw_mps2": m["body"]["aw_mps2"],
                  "seat": m["seat"], "tp_peak": tp["tp_peak"],
                  "tp_peak_frequency_Hz": tp["tp_peak_frequency_Hz"]}
        mine = {k["quantity"]: k["value"] for k in rows if k["source"] == name}
        for q in ANALYZED:
            assert mine[q] == pytest.approx(theirs[q], rel=1e-9, abs=1e-12), (name, q)
        opts = json.loads((folder / "map.json").read_text()).get(Path(name).stem, {})
        _, frame = read_timeseries(folder / name, require=["displacement_mm"], **opts)
        assert mine["max_abs_z_mm"] == pytest.approx(np.abs(frame["displacement_mm"]).max())
        assert isinstance(mine["endstop_contacts"], int)


def test_every_key_number_has_a_source_and_the_rest_is_simulated(built):
    _, result = built
    keys = {(k["class"], k["controller"]): k["source"] for k in result.key_numbers}
    assert keys[("EM5", "atmega328p")] == "EM5_atmega328p.csv"
    assert keys[("EM3", "passive")] == "EM3_passive.tdms"
    assert keys[("EM5", "crio9074")] == "simulated"          # its recording is unusable
    assert keys[("EM3", "atmega328p")] == "simulated"        # no file for that role
    for k in result.key_numbers:
        assert set(k) == {"quantity", "class", "controller", "value", "unit", "source"}


def test_page_labels_recorded_and_simulated_per_figure(built, folder):
    out, _ = built
    page = (out / "06_spectra_transmissibility.html").read_text(encoding="utf-8")
    sha = report.scan_recordings(folder, check=False).role("EM5_atmega328p").sha256
    assert "RECORDED" in page and "SIMULATED" in page and sha[:12] in page
    assert "injected parameters" in page
    # the Fig. 15 badge line and the model-beside-measurement one
    assert page.count("pam-sources") >= 2
    assert "Recorded against the model of the identified seat" in page


def test_model_beside_measurement_recovers_the_recorded_seat(built):
    """The recordings are simulations of another seat: the seat identified from its force
    tests, driven by the recorded platform, must come close to them (not a copy: the
    controller noise and the identification differ)."""
    _, result = built
    item = next(it for r in result.runs for it in r.published if it["name"] == "model_vs_recording")
    table = report.published_frame(item)
    aw = table[table["quantity"] == "platform_aw_mps2 [m/s²]"]
    assert np.allclose(aw["difference"], 0.0, atol=1e-9)     # the same platform input
    body = table[table["quantity"] == "body_aw_mps2 [m/s²]"]
    assert (body["difference [%]"].abs() < 25).all(), body


def test_scan_roles_maps_and_ignored_files(folder, tmp_path):
    rs = scan_recordings(folder, check=False)
    assert {f.role for f in rs.files} >= {"pam_forces", "passive_forces", "EM3_passive",
                                           "EM5_atmega328p", "EM6_atmega328p", "EM5_crio9074"}
    assert rs.role("EM3_passive").options["map"]["body_acc_mps2"] == "Dev1/ai1"
    assert any(line.startswith("truth.json") for line in rs.ignored)
    (tmp_path / "EM5_atmega328p.csv").write_text("x")
    (tmp_path / "EM5_atmega328p.tdms").write_text("x")
    with pytest.raises(UsageError, match="two files for EM5_atmega328p"):
        scan_recordings(tmp_path, check=False)


def test_unreadable_file_is_unusable_not_fatal(tmp_path):
    (tmp_path / "EM5_atmega328p.csv").write_text("time_s,something\n0,1\n")
    rs = scan_recordings(tmp_path)
    (f,) = rs.files
    assert not f.usable and "\n" not in f.check and f.check.startswith("EM5_atmega328p.csv")


@pytest.mark.parametrize("text, message", [
    ("{not json", "not JSON"),
    ('{"EM5_atmega328p": {"mapping": {}}}', "unknown key 'mapping'"),
    ('{"EM5_atmega328p": {"map": {"body_acc": "ai1"}}}', "not a pamident column"),
    ('{"EM5_atmega328p": {"units": {"ai1": "furlongs"}}}', "not a unit"),
    ('{"EM4_atmega328p": {"units": {"ai1": "g"}}}', "names no recording"),
])
def test_bad_map_json_is_one_line(tmp_path, run_cli, text, message):
    (tmp_path / "EM5_atmega328p.csv").write_text("time_s\n")
    (tmp_path / "map.json").write_text(text)
    with pytest.raises(UsageError, match=message):
        scan_recordings(tmp_path, check=False)
    code, out, err = run_cli("report", "--recordings", tmp_path, "--out", tmp_path / "out",
                             "--quiet")
    assert code == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_read_map_file_merges_star_entries(folder, tmp_path):
    (tmp_path / "map.json").write_text('{"*": {"units": {"force": "kN"}}}')
    assert read_map_file(tmp_path / "map.json") == {"*": {"units": {"force": "kN"}}}


def test_checks_say_what_the_figure_needs():
    check_run(1000.0, 40.0, "EM5")
    with pytest.raises(DataError, match=r"too short.*at least 36 s"):
        check_run(1000.0, 20.0, "EM5")
    with pytest.raises(DataError, match=r"too slow.*at least 50 Hz"):
        check_run(40.0, 200.0, "EM6")


def test_parameters_follow_the_roles_each_notebook_declares(folder):
    rs = scan_recordings(folder)
    nb1 = nbformat.read(NOTEBOOKS / "01_passive_characteristics.ipynb", as_version=4)
    p1 = rs.parameters(nb1)
    assert Path(p1["DATA"]).name == "passive_forces.csv" and p1["TRUTH"] is None
    assert p1["DATA_RECORDED"] is True
    nb2 = nbformat.read(NOTEBOOKS / "02_muscle_identification.ipynb", as_version=4)
    p2 = rs.parameters(nb2)
    assert Path(p2["DATA"]).name == "pam_forces.csv"
    # the force tests' channel map reaches notebook 02, which labels its figure recorded
    assert p2["DATA_RECORDED"] is True and p2["DATA_CHANNELS"] == rs.role("pam_forces").options
    nb5 = nbformat.read(NOTEBOOKS / "05_time_histories.ipynb", as_version=4)
    p5 = rs.parameters(nb5)
    assert set(p5["RECORDS"]) == {"EM3", "EM5", "EM6"}
    assert p5["RECORDS"]["EM3"]["passive"]["units"]["Dev1/ai1"] == "g"
    assert p5["CONTROLLERS"] == ["atmega328p", "crio9074", "passive"]
    assert "CLASSES" not in p5                                  # already the recorded ones
    report.inject_parameters(nb5, p5)
    ns: dict = {}
    exec(nb5.cells[2].source, ns)                               # the injected cell runs
    assert ns["RECORDS"] == p5["RECORDS"]
    nb4 = nbformat.read(NOTEBOOKS / "04_excitation_signals.ipynb", as_version=4)
    assert rs.parameters(nb4) == {}


def test_report_json_keys_are_documented(built):
    out, _ = built
    doc = json.loads((out / "report.json").read_text())
    page = (REPO / "docs" / "cli.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`([\w.-]+)`", page))
    keys = set(doc) | set(doc["key_numbers"][0]) | set(doc["recordings"][0])
    assert not keys - named, sorted(keys - named)


def test_cli_only_selects_notebooks(tmp_path, run_cli):
    code, out, err = run_cli("report", "--only", "99", "--out", tmp_path / "o", "--quiet")
    assert code == 2 and "--only 99" in err

"""The report build as a result: the protocol, report.json read back, provenance."""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import nbformat
import pytest
from result_protocol import assert_result_protocol

from pamident.report import ReportResult, build_report, render_index
from pamident.results import load

V4 = nbformat.v4
#: The keys report.json had before it became a result; they stay.
REPORT_KEYS = {"ok", "elapsed_s", "jobs", "cache", "notebooks"}
NOTEBOOK_KEYS = {"source", "name", "title", "n_cells", "elapsed_s", "ok", "failure", "page",
                 "figures", "published"}


def _nb(cells):
    nb = V4.new_notebook(metadata={"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                  "language": "python"}})
    nb.cells = cells
    return nb


@pytest.fixture(scope="module")
def build(tmp_path_factory):
    root = tmp_path_factory.mktemp("build")
    folder = root / "nb"
    folder.mkdir()
    nbformat.write(_nb([
        V4.new_markdown_cell("# Two figures"),
        V4.new_code_cell("import matplotlib.pyplot as plt\nfrom pamident.report import publish\n"
                         "plt.plot([1, 2]); plt.show()"),
        V4.new_markdown_cell("## Bars"),
        V4.new_code_cell("plt.bar([1], [2]); plt.show()\npublish('x_Hz', 1.25, unit='Hz', headline=True)"),
    ]), folder / "01_two.ipynb")
    nbformat.write(_nb([V4.new_markdown_cell("# Fails"), V4.new_code_cell("1 / 0")]),
                   folder / "02_fails.ipynb")
    result = build_report(folder, root / "out", jobs=2, timeout=60, cache=False)
    return folder, root / "out", result


def test_report_result_protocol(build, tmp_path):
    _, _, result = build
    assert_result_protocol(result, tmp_path=tmp_path, plot=True)


def test_summary_counts_the_build(build):
    _, _, result = build
    s = result.summary()
    assert s["ok"] is False and s["notebooks"] == 2
    assert (s["notebooks_ok"], s["notebooks_failed"]) == (1, 1)
    assert s["figures"] == 2 and s["published_values"] == 1
    assert s["jobs"] == 2 and s["cache"] is False
    assert s["elapsed_s"] == pytest.approx(result.elapsed, abs=1e-3) and s["elapsed_s"] > 0
    lines = result.report().splitlines()
    assert lines[1].startswith("01_two") and "ok" in lines[1]
    assert lines[2].startswith("02_fails") and "FAILED at cell 2" in lines[2]


def test_report_json_is_the_result_and_keeps_its_keys(build):
    _, out, result = build
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert data["kind"] == "report" and REPORT_KEYS <= set(data)
    assert all(NOTEBOOK_KEYS <= set(n) for n in data["notebooks"])
    assert data == json.loads(result.to_json())


def test_provenance_names_every_notebook_with_its_sha256(build):
    folder, out, result = build
    prov = result.provenance
    assert [Path(i.path).name for i in prov.inputs] == ["01_two.ipynb", "02_fails.ipynb"]
    for item in prov.inputs:
        assert item.sha256 == hashlib.sha256(Path(item.path).read_bytes()).hexdigest()
    assert prov.parameters["jobs"] == 2 and prov.parameters["cache"] is False
    assert prov.parameters["timeout_s"] == 60.0
    from pamident import __version__
    assert prov.version == __version__


def test_read_back_result_renders_the_same_index(build, monkeypatch):
    """report.json holds enough to rebuild the index page: figures, pages, failures."""
    _, out, result = build
    back = load(out / "report.json")
    assert isinstance(back, ReportResult) and back.ok is False
    assert back.failure_lines() == result.failure_lines() == [
        "02_fails.ipynb cell 2: ZeroDivisionError: division by zero"]
    figures = [f for r in back.runs for f in r.figures]
    assert [f.caption for f in figures] == ["Two figures", "Bars"]
    assert all(f.png.is_file() and f.thumb.is_file() and f.page.is_file() for f in figures)
    monkeypatch.setattr(time, "strftime", lambda fmt, *a: "2026-01-01 00:00")
    assert render_index(back) == render_index(result)


def test_plot_bars_every_notebook_and_marks_the_failure(build):
    import matplotlib.pyplot as plt

    _, _, result = build
    handle = result.plot()
    try:
        assert len(handle.lines["ok"]) == 1 and len(handle.lines["failed"]) == 1
        widths = sorted(b.get_width() for bars in handle.lines.values() for b in bars)
        assert widths == pytest.approx(sorted(r.elapsed for r in result.runs))
    finally:
        plt.close(handle.figure)

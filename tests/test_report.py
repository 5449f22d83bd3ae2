"""The report machinery on a tiny notebook set, publish/cached, and the built report."""

from __future__ import annotations

import json
import os
import re
import sys
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest

from pamident import paper, report
from pamident.errors import UsageError

REPO = Path(__file__).resolve().parents[1]
V4 = nbformat.v4
KERNELSPEC = {"name": "python3", "display_name": "Python 3", "language": "python"}


def _notebook(cells) -> nbformat.NotebookNode:
    nb = V4.new_notebook(metadata={"kernelspec": dict(KERNELSPEC)})
    nb.cells = cells
    return nb


def _write_set(folder: Path) -> None:
    params = V4.new_code_cell("n_points = 4")
    params.metadata["tags"] = ["parameters"]
    ok = _notebook([
        V4.new_markdown_cell("# A working notebook\nTwo figures and three values."),
        params,
        V4.new_code_cell("import sys\nimport matplotlib.pyplot as plt\n"
                         "fig, ax = plt.subplots(); ax.plot(range(n_points)); plt.show()"),
        V4.new_markdown_cell("## The second figure"),
        V4.new_code_cell("fig, ax = plt.subplots(); ax.bar([1, 2], [3, 4]); plt.show()\n"
                         "from pamident.report import publish\nimport pandas as pd\n"
                         "publish('kernel_python', sys.executable, label='Kernel interpreter')\n"
                         "publish('resonance_Hz', 2.0412345, label='Resonance', unit='Hz', headline=True, note='paper: 2 Hz')\n"
                         "publish('table', pd.DataFrame({'rms [m/s²]': [0.5, 0.25]}, index=['EM3', 'EM5']),"
                         " label='Per class')"),
    ])
    failing = _notebook([
        V4.new_markdown_cell("# A failing notebook"),
        V4.new_code_cell("x = 1"),
        V4.new_markdown_cell("text"),
        V4.new_code_cell("import matplotlib.pyplot as plt\nplt.plot([1, 2]); plt.show()\n"
                         "raise ValueError('the sensor file is empty')"),
        V4.new_code_cell("never = True"),
    ])
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(ok, folder / "01_ok.ipynb")
    nbformat.write(failing, folder / "02_fails.ipynb")
    nbformat.write(_notebook([V4.new_code_cell("raise SystemExit")]), folder / "helper.ipynb")


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs: list[str] = []

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("href", "src") and value:
                self.refs.append(value)


def _local_refs(index: Path) -> list[str]:
    parser = _Links()
    parser.feed(index.read_text(encoding="utf-8"))
    return [r for r in parser.refs if not re.match(r"^[a-z]+:", r)]


def _check_index_links_every_figure(out: Path) -> None:
    refs = _local_refs(out / "index.html")
    targets = {r.split("#")[0] for r in refs}
    for ref in targets:
        assert (out / ref).is_file(), f"index links a missing file {ref}"
    figures = sorted(p.relative_to(out).as_posix() for p in (out / "figures").glob("*.png"))
    thumbs = sorted(p.relative_to(out).as_posix() for p in (out / "figures" / "thumbs").glob("*.png"))
    assert figures, "no figures written"
    assert set(figures) <= targets, f"figures not linked: {set(figures) - targets}"
    assert set(thumbs) <= targets, f"thumbnails not shown: {set(thumbs) - targets}"
    # every figure anchor the index links exists on its page
    for ref in refs:
        if "#" in ref:
            page, anchor = ref.split("#")
            assert f'id="{anchor}"' in (out / page).read_text(encoding="utf-8"), ref


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    _write_set(root / "nb")
    result = report.build_report(root / "nb", root / "out", jobs=2, timeout=60)
    return root, result


def test_build_runs_numbered_notebooks_only_and_reports_failure(built):
    root, result = built
    assert [r.name for r in result.runs] == ["01_ok", "02_fails"]
    assert not result.ok
    ok, bad = result.runs
    assert ok.ok and ok.n_cells == 5 and len(ok.figures) == 2
    assert bad.failure.cell == 4 and bad.failure.ename == "ValueError"
    assert bad.failure.evalue == "the sensor file is empty"
    assert result.failure_lines() == ["02_fails.ipynb cell 4: ValueError: the sensor file is empty"]
    # the failing notebook's page is still written, with the figure made before the error
    assert bad.page.is_file() and len(bad.figures) == 1
    assert "the sensor file is empty" in bad.page.read_text(encoding="utf-8")
    # the sources are never touched
    assert not nbformat.read(root / "nb" / "01_ok.ipynb", as_version=4).cells[2].outputs


def test_kernel_runs_this_interpreter(built):
    _, result = built
    values = {it["name"]: it for it in result.runs[0].published}
    assert Path(values["kernel_python"]["value"]).resolve() == Path(sys.executable).resolve()


def test_index_links_every_figure_and_shows_published_values(built):
    root, result = built
    out = root / "out"
    _check_index_links_every_figure(out)
    text = (out / "index.html").read_text(encoding="utf-8")
    assert "Resonance" in text and "2.041 Hz" in text          # 4 significant digits
    glance = text[text.index("At a glance"):text.index("<h2>Notebooks")]
    assert "2.041 Hz" in glance and "paper: 2 Hz" in glance and "Kernel interpreter" not in glance
    assert "rms [m/s²]" in text and "EM5" in text and "0.25" in text
    assert "02_fails.ipynb cell 4: ValueError" in text         # failure banner
    pages = {p.name for p in out.glob("*.html")}
    assert pages == {"index.html", "01_ok.html", "02_fails.html"}
    summary = json.loads((out / "report.json").read_text())
    assert summary["ok"] is False and [n["ok"] for n in summary["notebooks"]] == [True, False]
    assert not list(out.rglob(".*.tmp")) and not [p for p in out.rglob(".*") if p.is_file()
                                                   and p.parent.name != ".cache"]


def test_page_folds_code_but_keeps_parameters_open(built):
    root, _ = built
    page = (root / "out" / "01_ok.html").read_text(encoding="utf-8")
    assert len(re.findall(r'<details class="pam-code" open(="")?><summary>parameters', page)) == 1
    assert page.count('<details class="pam-code"><summary>code') == 2
    assert 'href="index.html"' in page
    assert len(re.findall(r'<img[^>]*src="data:image/png;base64,', page)) == 2  # embedded


def test_cli_failure_is_one_line_with_exit_1(tmp_path, run_cli):
    folder = tmp_path / "nb"
    folder.mkdir()
    nbformat.write(_notebook([V4.new_markdown_cell("# x"), V4.new_code_cell("undefined_name")]),
                   folder / "01_broken.ipynb")
    code, out, err = run_cli("report", "--notebooks", folder, "--out", tmp_path / "out", "--quiet")
    assert code == 1
    lines = err.strip().splitlines()
    assert lines == ["pamident report: error: 01_broken.ipynb cell 2: NameError: "
                     "name 'undefined_name' is not defined"]
    assert (tmp_path / "out" / "01_broken.html").is_file()
    assert "01_broken" in out


@pytest.mark.parametrize("case", ["missing", "empty", "out_is_file"])
def test_cli_bad_usage_exit_2(tmp_path, run_cli, case):
    folder = tmp_path / "nb"
    out = tmp_path / "out"
    if case != "missing":
        folder.mkdir()
    if case == "out_is_file":
        nbformat.write(_notebook([V4.new_code_cell("1")]), folder / "01.ipynb")
        out.write_text("keep me")
    code, _, err = run_cli("report", "--notebooks", folder, "--out", out, "--quiet")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "error:" in err
    if case == "out_is_file":
        assert out.read_text() == "keep me"


# --- publish ------------------------------------------------------------------------------

def test_publish_without_runner_only_displays(monkeypatch, capsys):
    monkeypatch.delenv(report.PUBLISH_ENV, raising=False)
    assert report.publish("f_res", 2.5, unit="Hz") is None
    assert "f_res: 2.5 Hz" in capsys.readouterr().out


def test_publish_records_replaces_and_keeps_order(tmp_path, monkeypatch):
    import numpy as np
    import pandas as pd

    side = tmp_path / "side.json"
    monkeypatch.setenv(report.PUBLISH_ENV, str(side))
    report.publish("a", np.float64(1.5), display=False)
    report.publish("b", {"EM3": 98.1, "EM5": np.int64(63)}, display=False)
    frame = pd.DataFrame({"x [N]": [1.0, np.nan]}, index=pd.Index(["p", "q"], name="row"))
    report.publish("c", frame, display=False)
    report.publish("a", 7, label="A again", display=False)
    items = report.read_published(side)["items"]
    assert [it["name"] for it in items] == ["a", "b", "c"]
    assert items[0]["value"] == 7 and items[0]["label"] == "A again"
    assert items[1] == {**items[1], "kind": "mapping", "value": {"EM3": 98.1, "EM5": 63}}
    back = report.published_frame(items[2])
    assert back.index.name == "row" and back.iloc[0, 0] == 1.0 and np.isnan(back.iloc[1, 0])


@pytest.mark.parametrize("name, value", [("not valid", 1), ("ok", object())])
def test_publish_rejects_bad_input(name, value):
    with pytest.raises(UsageError):
        report.publish(name, value, display=False)


def test_format_value():
    assert report.format_value(0.000123456) == "0.0001235"
    assert report.format_value(98.1, ".1f") == "98.1"
    assert report.format_value(None) == report.format_value(float("nan")) == "–"
    assert report.format_value(True) == "yes"


# --- cached -------------------------------------------------------------------------------

CALLS: list[tuple] = []


def _expensive(path, scale=1.0):
    CALLS.append((path, scale))
    return {"sum": scale * sum(float(x) for x in Path(path).read_text().split())}


def test_cached_reuses_and_invalidates(tmp_path, monkeypatch):
    data = tmp_path / "data.txt"
    data.write_text("1 2 3")
    CALLS.clear()
    monkeypatch.delenv(report.CACHE_ENV, raising=False)
    report.cached(_expensive, data)
    report.cached(_expensive, data)
    assert len(CALLS) == 2                                   # no runner: plain calls
    monkeypatch.setenv(report.CACHE_ENV, str(tmp_path / "cache"))
    CALLS.clear()
    assert report.cached(_expensive, data) == {"sum": 6.0}
    assert report.cached(_expensive, str(data)) == {"sum": 6.0}   # same file, other spelling
    assert len(CALLS) == 1
    assert report.cached(_expensive, data, scale=2.0) == {"sum": 12.0}
    assert len(CALLS) == 2                                   # other argument → other key
    data.write_text("1 2 4")
    assert report.cached(_expensive, data) == {"sum": 7.0}     # file contents are the key
    assert len(CALLS) == 3
    entries = list((tmp_path / "cache").glob("*.json"))
    assert len(entries) == 3
    entries[0].write_bytes(b"garbage")                       # a damaged entry is recomputed
    for e in entries[1:]:
        e.unlink()
    CALLS.clear()
    report.cached(_expensive, data)
    report.cached(_expensive, data, scale=2.0)
    assert len(CALLS) == 2


def test_cache_prune_removes_unused_entries(tmp_path):
    import os
    import time

    old = tmp_path / "old-1.json"
    new = tmp_path / "new-2.json"
    for p in (old, new):
        p.write_bytes(b"x")
    os.utime(old, (time.time() - 3600, time.time() - 3600))
    report.prune_cache(tmp_path, time.time() - 60)
    assert not old.exists() and new.exists()


# --- the real report, when it has been built ------------------------------------------------

def test_built_report_index_links_every_figure():
    """Checks ``reports/`` after ``make report`` (CI builds it before the tests)."""
    out = REPO / "reports"
    if not (out / "report.json").is_file():
        if os.environ.get("PAMIDENT_REQUIRE_REPORT"):  # set by .ci/run, which builds it first
            pytest.fail("reports/report.json missing: the report build did not run or failed")
        pytest.skip("reports/ not built in this checkout (run `make report` first)")
    summary = json.loads((out / "report.json").read_text())
    assert summary["ok"], "the last report build failed"
    names = {Path(n["source"]).stem for n in summary["notebooks"]}
    assert names == {p.stem for p in (REPO / "notebooks").glob("[0-9]*.ipynb")}
    _check_index_links_every_figure(out)
    for n in summary["notebooks"]:
        assert n["figures"], f"{n['name']} displayed no figure"


def test_fitted_muscle_is_shared_through_the_cache(tmp_path, monkeypatch):
    from pamident.identification.muscle import fit_muscle
    from pamident.muscle.forcedata import read_pam_forces

    data = REPO / "data" / "pam_forces.csv"
    monkeypatch.setenv(report.CACHE_ENV, str(tmp_path / "cache"))
    first = paper.fitted_muscle(data)
    assert len(list((tmp_path / "cache").glob("*.json"))) == 1
    second = paper.fitted_muscle(str(data))
    assert second.params == first.params
    direct = fit_muscle(read_pam_forces(data)).muscle
    assert direct.params == pytest.approx(first.params)


def test_paper_simulations_share_the_excitation_between_controllers():
    res = paper.paper_simulations(classes=("EM6",), controllers=("crio9074", "passive"),
                                  duration=5.0, fs=200.0, seed=3)
    a, p = res["EM6"]["crio9074"], res["EM6"]["passive"]
    assert (a.platform_acc == p.platform_acc).all()
    assert a.source["seed"] == 3 and tuple(a.source["band"]) == (0.5, 20.0)
    assert a.profile.name == "crio9074" and p.profile.name == "passive"


def test_package_exports_are_not_shadowed_by_submodules():
    """``from pamident.report import publish`` is the function even after the runner ran.

    Importing a submodule binds its name on the package; a submodule named like one of
    the package's exports would replace the export there.
    """
    import importlib
    import pkgutil
    import types

    import pamident.report as package

    for info in pkgutil.iter_modules(package.__path__):
        importlib.import_module(f"pamident.report.{info.name}")
    for name in package.__all__:
        assert not isinstance(getattr(package, name), types.ModuleType), name
    from pamident.report import publish
    assert callable(publish)

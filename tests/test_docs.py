"""The documentation (docs/) against the code and the repository.

* every ``docs/<page>.md#<anchor>`` cited anywhere in the repository names a page that
  exists and a section of it;
* no file cites a document the repository does not ship (the old design notes): every
  citation points to a page of docs/;
* the tables the code relies on (ISO 7096 classes, ISO 2631-1 weightings, the default
  seat, valve and muscle, the controller profiles) say on their
  pages what the code holds;
* docs/cli.md names every JSON key that the commands write.

The Sphinx build itself (``make docs``, warnings as errors) runs in CI (``.ci/run``); the
examples of the pages run as doctests (``--doctest-glob=*.md`` in pyproject.toml).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from docutils.nodes import make_id

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Where the project cites its documentation.
CITING = ["src", "tests", "notebooks", "data", "benchmarks", "docs", "README.md"]
#: A citation of a docs page, with an optional section anchor.
DOCS_REF = re.compile(r"docs/((?:[\w-]+/)*[\w-]+\.md)(?:#([a-z0-9-]+))?")
#: A citation of a document the repository does not ship.
OUTSIDE = re.compile(r"DESIGN\b|FIELD-NOTES")


def _text_files():
    for name in CITING:
        path = ROOT / name
        files = [path] if path.is_file() else sorted(path.rglob("*"))
        for f in files:
            if f.is_file() and "_build" not in f.parts and "generated" not in f.parts \
                    and f.suffix in (".py", ".md", ".ipynb", ".csv", ".json", ".txt", ".sed"):
                yield f


def _anchors(page: Path) -> set[str]:
    """Section ids of a MyST page: its headings, as docutils makes ids from titles."""
    anchors, fenced = set(), False
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fenced = not fenced
        m = None if fenced else re.match(r"#{1,6}\s+(.*)", line)
        if m:
            title = re.sub(r"[`*]", "", m.group(1))
            title = re.sub(r"\$[^$]*\$", "", title)
            anchors.add(make_id(title))
    return anchors


def _bad_refs(text: str, where: str) -> list[str]:
    bad = []
    for page, anchor in DOCS_REF.findall(text):
        target = DOCS / page
        if not target.is_file():
            bad.append(f"{where}: docs/{page} does not exist")
        elif anchor and anchor not in _anchors(target):
            bad.append(f"{where}: docs/{page} has no section #{anchor}")
    return bad


def test_every_docs_citation_names_a_page_and_section():
    bad, seen = [], 0
    for f in _text_files():
        text = f.read_text(encoding="utf-8", errors="replace")
        seen += len(DOCS_REF.findall(text))
        bad += _bad_refs(text, str(f.relative_to(ROOT)))
    assert seen > 50  # the code, README and the pages themselves cite the docs
    assert not bad, "\n".join(bad)


def test_no_file_cites_a_document_the_repository_does_not_ship():
    left = []
    for f in _text_files():
        if f.parts[-2:] == ("tests", "test_docs.py"):
            continue                       # the pattern below names them
        text = f.read_text(encoding="utf-8", errors="replace")
        rel = str(f.relative_to(ROOT))
        left += [f"{rel}:{i}: {line.strip()}" for i, line in enumerate(text.splitlines(), 1)
                 if OUTSIDE.search(line)]
    assert not left, "cite the page of docs/ instead:\n" + "\n".join(left)


def _table(page: str, first_cell: str) -> list[list[str]]:
    """Rows (cells stripped) of the Markdown table whose header starts with ``first_cell``."""
    rows, inside = [], False
    for line in (DOCS / page).read_text(encoding="utf-8").splitlines():
        if line.startswith(f"| {first_cell} |"):
            inside = True
            continue
        if inside and line.startswith("|---"):
            continue
        if inside and line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif inside:
            break
    return rows


def test_iso7096_table_is_the_code_table():
    from pamident.signals.excitation import CLASSES

    rows = _table("model/excitation.md", "class")
    assert [r[0] for r in rows] == list(CLASSES)
    for name, machines, hp, lp, g0, rms, band, computed in rows:
        c = CLASSES[name]
        assert machines == c.machines
        assert hp == f"{c.hp_order}, {c.hp_fc:.1f}" and lp == f"{c.lp_order}, {c.lp_fc:.1f}"
        assert float(g0) == c.g0 and float(rms) == c.rms_target
        assert band == "–".join(f"{x:.2f}" for x in c.measuring_band())
        assert float(computed) == pytest.approx(c.computed_rms(), abs=6e-4)


def test_weighting_table_is_the_code_table():
    import math

    from pamident.signals.comfort import WEIGHTINGS

    rows = _table("model/analysis.md", "weighting")
    assert [r[0] for r in rows] == list(WEIGHTINGS)
    for name, _axis, *values in rows:
        w = WEIGHTINGS[name]
        for cell, value in zip(values, (w.f3, w.f4, w.q4, w.f5, w.q5, w.f6, w.q6)):
            if cell == "—":
                assert math.isinf(value) or value == 1.0  # no upward step
            else:
                assert float(cell) == value


def _number(text: str) -> float:
    return float(text.replace(" ", "").replace("°", ""))


def test_default_tables_are_the_code_defaults():
    from pamident.muscle.models import ExponentialModel, MuscleGeometry
    from pamident.seat.passive import PassiveParams
    from pamident.seat.valves import ValveParams

    def numbers(page):
        table = {}
        for row in _table(page, "parameter"):
            cell = row[2].split("(")[0].strip()          # "0.018 (18 mm)" -> "0.018"
            table[row[0].strip("`")] = cell
        return table

    seat = numbers("model/equation-of-motion.md")
    for name, value in PassiveParams().as_dict().items():
        assert _number(seat[name]) == pytest.approx(value), name
    valve = numbers("model/valves.md")
    for name, value in ValveParams().to_dict().items():
        assert _number(valve[name]) == pytest.approx(value), name
    muscle = numbers("model/muscle.md")
    for spec in ExponentialModel.specs:
        assert _number(muscle[spec.name]) == pytest.approx(spec.to_json(spec.default)), spec.name
    geometry = MuscleGeometry()
    assert _number(muscle["d_m"]) == geometry.d_m and _number(muscle["l_m0"]) == geometry.l_m0
    assert _number(muscle["p0"].replace("bar", "")) * 1e5 == pytest.approx(geometry.p0)
    assert _number(muscle["p_max_gauge"].replace("bar", "")) * 1e5 == geometry.p_max_gauge


def test_controller_table_is_the_shipped_profiles():
    from pamident.seat.controller import PROFILES

    def leading(cell, unit_scale):
        number, unit = re.match(r"([\d.]+)\s*(\S+)", cell).groups()
        return float(number) * unit_scale[unit]

    rows = _table("model/controllers.md", "profile")
    assert [r[0].strip("`") for r in rows] == list(PROFILES)
    for name, mode, rate, latency, jitter, adc, dac, noise in rows:
        profile = PROFILES[name.strip("`")]
        assert mode == profile.mode
        if mode != "sampled":
            continue
        assert leading(rate, {"kHz": 1e3, "Hz": 1.0}) == profile.rate
        assert int(latency.split()[0]) == profile.latency
        assert leading(jitter, {"µs": 1e-6, "ms": 1e-3}) == pytest.approx(profile.jitter)
        assert int(adc.split()[0]) == profile.adc_bits and int(dac.split()[0]) == profile.dac_bits
        assert leading(noise, {"mV": 1e-3, "V": 1.0}) == pytest.approx(profile.input_noise)


#: Mappings whose keys are data (header keys, parameter pairs, column names, copies of
#: parameter dataclasses): docs/cli.md describes them as a whole, not key by key.
_OPEN = {"input_meta", "correlations", "columns", "parameters", "passive", "prior", "units",
         "fixed", "fix", "priors", "resolved_by_prior", "fixed_by_user", "null_directions"}


def _keys(doc, depth: int = 0, out: set | None = None) -> set[str]:
    """Keys of a JSON document to depth 1 (and of dicts inside lists), open mappings excepted."""
    out = set() if out is None else out
    if isinstance(doc, dict):
        for key, value in doc.items():
            out.add(key)
            if depth < 1 and key not in _OPEN:
                _keys(value, depth + 1, out)
    elif isinstance(doc, list):
        for item in doc[:1]:
            _keys(item, depth, out)
    return out


@pytest.fixture(scope="module")
def json_outputs(tmp_path_factory):
    """The --json of every command that writes one, run on small inputs."""
    from pamident.cli import main

    tmp = tmp_path_factory.mktemp("cli-json")
    data = ROOT / "data"
    runs = {
        "fit": ["fit", str(data / "pam_forces.csv"), "--starts", "0"],
        "fit auto": ["fit", str(data / "pam_isometric.csv"), "--model", "auto", "--hysteresis",
                     "--starts", "0"],
        "check isometric": ["check", str(data / "pam_isometric.csv")],
        "fit-passive": ["fit-passive", str(data / "passive_forces.csv")],
        "excite": ["excite", "EM5", "--duration", "20", "--fs", "200",
                   "-o", str(tmp / "em5.csv")],
        "simulate": ["simulate", "--duration", "2", "--engine", "numpy", "--internal-rate",
                     "2000", "-o", str(tmp / "sim.csv")],
        "analyze": ["analyze", str(tmp / "sim.csv")],
        "map": ["map", "--n-force", "3", "--n-z", "3", "-o", str(tmp / "map.csv")],
        "check": ["check", str(data / "pam_forces.csv")],
        "check passive": ["check", str(data / "passive_forces.csv")],
        "check timeseries": ["check", str(tmp / "sim.csv")],
        "identify": ["identify", str(tmp / "shaker.csv"), "--internal-rate", "2000",
                     "--validate", str(tmp / "shaker.csv")],
    }
    from pamident.seat.shaker import write_shaker_dataset

    write_shaker_dataset(tmp / "shaker.csv", duration=12.0, seed=3)
    out = {}
    for name, argv in runs.items():
        path = tmp / f"{name.replace(' ', '_')}.json"
        assert main([*argv, "--json", str(path)]) == 0, name
        out[name] = json.loads(path.read_text(encoding="utf-8"))
    return out


def test_cli_page_names_every_json_key(json_outputs, capsys):
    page = (DOCS / "cli.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`([\w.-]+)`", page))
    missing = {command: sorted(_keys(doc) - named) for command, doc in json_outputs.items()}
    missing = {k: v for k, v in missing.items() if v}
    assert not missing, f"docs/cli.md does not name these JSON keys: {missing}"

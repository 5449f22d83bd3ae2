"""Notebook 02 runs on any force tests the CLI accepts and adapts its panels to them.

The notebook is executed with nbclient in a kernel of this interpreter (as
``pamident.report.runner`` does), its parameters cell pointed at small files of each kind:
pair tests only, isobars only, isometric tests (with the hysteresis term) and a single
pressure.
No cell may fail on valid data; what it publishes must say what the data hold.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
import numpy as np
import pytest

from pamident.io import csvio
from pamident.muscle.synthetic import generate_isometric_forces, generate_pam_forces

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "02_muscle_identification.ipynb"
GEOMETRY = {"d_m_mm": 10.0, "l_m0_mm": 250.0}


def _write(path: Path, frame, meta=None) -> Path:
    csvio.write_commented_csv(path, frame, {**GEOMETRY, **(meta or {})})
    return path


def _files(folder: Path) -> dict[str, Path]:
    small = dict(stroke_mm=18.0, step_mm=3.0, single_stroke_mm=(-45.0, 18.0), seed=3)
    both, _ = generate_pam_forces(pressures_bar=(2.0, 5.0, 8.0), single_pressures_bar=(3.0, 7.0),
                                  **small)
    iso, _ = generate_isometric_forces(cycles=2, muscles=(1,),
                                       pressures_bar=tuple(0.5 * k for k in range(13)), seed=4)
    single, _ = generate_pam_forces(pressures_bar=(4.0,), single_muscle=False, step_mm=2.0,
                                    seed=6)
    return {
        "pair tests only": _write(folder / "pair.csv", both[both["muscle"] == "pair"]),
        "isobars only": _write(folder / "isobars.csv", both[both["muscle"] != "pair"]),
        "isometric": _write(folder / "isometric.csv", iso, {"protocol": "isometric"}),
        "a single pressure": _write(folder / "single.csv", single),
    }


def _run(path: Path, data: Path, out: Path, hysteresis: bool):
    from nbclient import NotebookClient

    from pamident.report.published import PUBLISH_ENV
    from pamident.report.recordings import inject_parameters
    from pamident.report.runner import _kernel_manager_class

    nb = nbformat.read(path, as_version=4)
    # as the report injects a recording's values: after the notebook's own parameters cell
    inject_parameters(nb, {"DATA": str(data), "TRUTH": None, "MODEL": "auto",
                           "HYSTERESIS": hysteresis, "PAPER_MODEL": "exponential", "STARTS": 1,
                           "SEED": 0})
    published = out / f"{data.stem}.published.json"
    # figures reach the notebook as in the report build (not with the test session's Agg)
    env = {**os.environ, PUBLISH_ENV: str(published),
           "MPLBACKEND": "module://matplotlib_inline.backend_inline"}
    client = NotebookClient(nb, timeout=300, kernel_name="python3",
                            kernel_manager_class=_kernel_manager_class(),
                            resources={"metadata": {"path": str(out)}})
    client.execute(env=env)
    items = json.loads(published.read_text())["items"]
    return nb, {item["name"]: item for item in items}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("nb02")
    out = {}
    for kind, data in _files(folder).items():
        out[kind] = _run(NOTEBOOK, data, folder, hysteresis=kind == "isometric")
    return out


def _text(nb) -> str:
    parts = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            parts.append(o.get("text", ""))
            parts.append(o.get("data", {}).get("text/markdown", ""))
            parts.append(o.get("data", {}).get("text/plain", ""))
    return "\n".join(parts)


@pytest.mark.parametrize("kind", ["pair tests only", "isobars only", "isometric",
                                  "a single pressure"])
def test_runs_through_on_every_kind_of_force_test(runs, kind):
    nb, items = runs[kind]
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    assert {"model_chosen", "max_relative_error_pct", "rms_error_N",
            "paper_model_lack_of_fit"} <= set(items)
    figures = sum(1 for c in nb.cells for o in c.get("outputs", [])
                  if "image/png" in o.get("data", {}))
    assert figures >= 2   # the data and the fit at least


def test_panels_adapt_to_what_the_data_hold(runs):
    pair_text = _text(runs["pair tests only"][0])
    iso_text = _text(runs["isobars only"][0])
    assert "no pair-only subset" in pair_text and "no pair-only subset" in iso_text
    assert "isometric" in _text(runs["isometric"][0]) and "hysteresis" in _text(runs["isometric"][0])
    assert "only one pressure level" in _text(runs["a single pressure"][0])


def test_isometric_tests_choose_a_threshold_model_and_flag_the_papers(runs):
    _, items = runs["isometric"]
    assert items["model_chosen"]["value"] in ("tondu_lopez_elastic", "sarosi")
    assert items["paper_model_lack_of_fit"]["value"] is True
    assert np.isfinite(items["rms_error_N"]["value"]) and items["rms_error_N"]["value"] < 3.0

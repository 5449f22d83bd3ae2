"""Hygiene of the committed notebooks: clean (no outputs), runnable kernel, parameters first.

The notebooks themselves are executed by ``pamident report`` (``make report``, CI); here
only what can be checked without running them.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PAPER_FIGURES = ("01", "02", "03", "04", "05", "06")
ALL = sorted(NOTEBOOKS.glob("[0-9]*.ipynb"))


def test_one_notebook_per_paper_figure_and_one_beyond():
    prefixes = [p.name[:2] for p in ALL]
    assert all(prefix in prefixes for prefix in PAPER_FIGURES), prefixes
    assert len(ALL) > len(PAPER_FIGURES), "no notebook goes beyond the paper"
    assert len(set(prefixes)) == len(prefixes), "two notebooks share a number"


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    dirty = [i + 1 for i, c in enumerate(nb.cells)
             if c.cell_type == "code" and (c.outputs or c.execution_count is not None)]
    assert not dirty, f"{path.name}: cells {dirty} have outputs or execution counts " \
                      "(clear them before committing)"
    assert not nb.metadata.get("widgets"), f"{path.name}: widget state committed"


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_kernelspec_and_parameters_cell(path):
    nb = nbformat.read(path, as_version=4)
    spec = nb.metadata.get("kernelspec", {})
    assert spec.get("name") == "python3" and spec.get("language") == "python"
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert "parameters" in first_code.metadata.get("tags", []), \
        f"{path.name}: the first code cell must be tagged 'parameters'"
    assert re.search(r"^\w+\s*=", first_code.source, flags=re.M), "parameters cell assigns nothing"
    assert "import" not in first_code.source, "the parameters cell holds only assignments"


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_opens_with_what_the_paper_shows_and_what_is_synthetic(path):
    nb = nbformat.read(path, as_version=4)
    head = nb.cells[0]
    assert head.cell_type == "markdown" and head.source.startswith("# "), \
        f"{path.name}: must open with a Markdown title"
    text = head.source.lower()
    assert "what the paper shows" in text or "beyond the paper" in text
    assert "synthetic" in text or "reconstructed" in text


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_publishes_key_numbers_and_reads_data_from_parameters(path):
    nb = nbformat.read(path, as_version=4)
    code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
    assert "publish(" in code, f"{path.name}: publishes nothing to the report index"
    body = "\n".join(c.source for c in nb.cells[1:] if c.cell_type == "code"
                     and "parameters" not in c.metadata.get("tags", []))
    assert not re.search(r"['\"][^'\"]*data/[^'\"]+['\"]", body), \
        f"{path.name}: a data path outside the parameters cell"

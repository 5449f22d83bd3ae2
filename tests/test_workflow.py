"""The CI workflow for users runs what the README tells a user to run, nothing else.

``.github/workflows/report.yml`` is the README's set-up on a fresh machine; the commands
are read from the README's marked block and from the workflow's ``run:`` steps and must be
the same list, so README and CI cannot drift apart.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
WORKFLOW = REPO / ".github" / "workflows" / "report.yml"
MARKER = "<!-- set-up:"


def readme_commands(text: str) -> list[str]:
    """The commands of the fenced block that follows the README's set-up marker."""
    start = text.index(MARKER)
    block = re.search(r"```(?:sh|console|bash)\n(.*?)```", text[start:], flags=re.S)
    assert block, "no fenced block after the set-up marker"
    commands = [line.split("#", 1)[0].strip() for line in block.group(1).splitlines()]
    return [c for c in commands if c]


@pytest.fixture(scope="module")
def workflow() -> dict:
    return yaml.safe_load(WORKFLOW.read_text(encoding="utf-8"))


def _steps(workflow: dict) -> list[dict]:
    jobs = workflow["jobs"]
    assert len(jobs) == 1, "one job: the user's set-up"
    (job,) = jobs.values()
    return job["steps"]


def test_readme_block_is_found_and_holds_commands():
    commands = readme_commands((REPO / "README.md").read_text(encoding="utf-8"))
    assert commands and all(c.startswith("make ") for c in commands), commands


def test_readme_commands_are_makefile_targets():
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    targets = set(re.findall(r"^([A-Za-z][\w-]*):", makefile, flags=re.M))
    for command in readme_commands((REPO / "README.md").read_text(encoding="utf-8")):
        assert command.split()[1] in targets, f"README's {command!r} has no Makefile target"


def test_run_steps_are_exactly_the_readme_commands(workflow):
    runs = [step["run"].strip() for step in _steps(workflow) if "run" in step]
    assert runs == readme_commands((REPO / "README.md").read_text(encoding="utf-8"))


def test_fresh_ubuntu_python_311_and_the_report_uploaded(workflow):
    # PyYAML reads the bare key `on` as the boolean True (YAML 1.1)
    assert (workflow.get("on") or workflow.get(True)) is not None, "no trigger"
    (job,) = workflow["jobs"].values()
    assert job["runs-on"] == "ubuntu-latest"
    uses = {step["uses"].split("@")[0]: step for step in _steps(workflow) if "uses" in step}
    assert str(uses["actions/setup-python"]["with"]["python-version"]) == "3.11"
    requires = re.search(r'requires-python\s*=\s*">=\s*([\d.]+)"',
                         (REPO / "pyproject.toml").read_text(encoding="utf-8"))
    assert requires and requires.group(1) == "3.11", "CI tests the oldest supported Python"
    upload = uses["actions/upload-artifact"]
    assert upload["with"]["path"].rstrip("/") == "reports"
    assert upload.get("if") == "always()", "upload the report even when a step failed"
    assert "actions/checkout" in uses

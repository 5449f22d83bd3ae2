"""Shared pytest set-up: headless plotting, hypothesis profile, handy fixtures."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest
from hypothesis import settings

settings.register_profile("ci", deadline=None, max_examples=60)
settings.load_profile("ci")


@pytest.fixture
def run_cli(capsys):
    """Run ``pamident ARGS...`` in-process; return (exit_code, stdout, stderr)."""
    from pamident.cli import main

    def _run(*args):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse usage errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return _run

"""The command-line frame: help, usage errors, lean start-up."""

import subprocess
import sys
from pathlib import Path

from pamident.cli import COMMANDS, build_parser


def test_every_built_command_is_registered():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    import importlib.util

    for name, module in COMMANDS.items():
        built = importlib.util.find_spec(f"pamident.cli.{module}") is not None
        assert (name in sub.choices) == built, name


def test_no_command_prints_help_and_fails(run_cli):
    code, out, err = run_cli()
    assert code == 2 and "COMMAND" in out


def test_unknown_option_is_one_line(run_cli):
    code, out, err = run_cli("--bogus")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_import_is_lean():
    # `import pamident` and building the parser must not pull heavy libraries in
    # (start-up time of every command); checked by what gets imported, not by a timer.
    code = ("import sys, pamident, pamident.cli as c; c.build_parser(); "
            "heavy = [m for m in ('pandas', 'scipy', 'lmfit', 'matplotlib', 'numba', 'control', "
            "'nbclient') if m in sys.modules]; print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_output_into_a_closed_pipe_is_no_traceback():
    # `pamident check FILE | head -0`: the reader has gone; no BrokenPipeError traceback
    code = ("import os, sys; r, w = os.pipe(); os.close(r); os.dup2(w, 1); "
            "from pamident.cli import main; sys.exit(main(['check', 'data/pam_forces.csv']))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[1])
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.returncode == 1

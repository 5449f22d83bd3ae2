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


def test_commands_run_one_blas_thread_unless_told_otherwise():
    """main() sets the BLAS/OpenMP pools to one thread before numpy is loaded, and leaves
    a user's setting alone (docs/cli.md#threads)."""
    import os

    from pamident.cli import BLAS_THREAD_VARIABLES

    code = ("import contextlib, io, json, os; from pamident.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    main(['check', 'data/pam_forces.csv'])\n"
            "print(json.dumps({k: os.environ.get(k) for k in "
            f"{BLAS_THREAD_VARIABLES!r}}}))")
    root = Path(__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, env=env, check=True)
    assert out.stdout.strip().endswith('"1"}') and '"OPENBLAS_NUM_THREADS": "1"' in out.stdout
    env["OPENBLAS_NUM_THREADS"] = "2"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=root, env=env, check=True)
    assert '"OPENBLAS_NUM_THREADS": "2"' in out.stdout

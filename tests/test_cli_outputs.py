"""The command line's one output path: stdout ('-'), pipes, devices, links, consoles.

Every command writes its outputs through ``cli._common.emit``: ``--json -`` puts the JSON
alone on standard output (the summary goes to standard error), pipes and devices are
written in place, symbolic links are kept, suffixes that name another format are refused,
and a console that cannot encode the SI symbols gets ASCII spellings, never a traceback.
"""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "pam_forces.csv"


def _pamident(*args, env=None, cwd=None):
    """Run the installed console entry point in a fresh interpreter."""
    full_env = {**os.environ, **(env or {})}
    return subprocess.run([sys.executable, "-m", "pamident.cli", *map(str, args)],
                          capture_output=True, env=full_env, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    """A short simulated time series (platform and body) to analyse."""
    path = tmp_path_factory.mktemp("series") / "run.csv"
    from pamident.cli import main

    assert main(["simulate", "--excitation", "EM5", "--duration", "8", "--seed", "1",
                 "-o", str(path)]) == 0
    return path


@pytest.mark.parametrize("command", [
    ["fit", SHIPPED, "--starts", "0"],
    ["excite", "EM5", "--duration", "4", "-o", "{tmp}/e.csv"],
    ["map", "-o", "{tmp}/m.csv"],
    ["simulate", "--duration", "3"],
])
def test_json_dash_puts_only_json_on_stdout(command, tmp_path, run_cli):
    args = [str(a).replace("{tmp}", str(tmp_path)) for a in command]
    code, out, err = run_cli(*args, "--json", "-")
    assert code == 0, err
    doc = json.loads(out)                        # stdout is the JSON and nothing else
    assert isinstance(doc, dict) and doc
    assert err.strip()                           # the human summary went to stderr
    assert not (tmp_path / "-").exists() and not Path("-").exists()


def test_analyze_json_to_stdout_and_summary_to_stderr(series, run_cli):
    code, out, err = run_cli("analyze", series, "--json", "-")
    assert code == 0, err
    doc = json.loads(out)
    assert {"frequency_Hz", "psd_body", "metrics"} <= doc.keys()
    assert "SEAT" in err or "seat" in err.lower()


def test_two_outputs_on_stdout_are_refused(tmp_path, run_cli):
    code, out, err = run_cli("excite", "EM5", "--duration", "2", "-o", "-", "--json", "-")
    assert code == 2 and "only one output can go to standard output" in err
    assert out == ""


def test_plot_needs_a_file_name(run_cli):
    code, _, err = run_cli("fit", SHIPPED, "--starts", "0", "--plot", "-")
    assert code == 2 and "--plot" in err


def test_csv_to_stdout_through_dash(run_cli):
    code, out, err = run_cli("excite", "EM5", "--duration", "2", "-o", "-")
    assert code == 0, err
    lines = [ln for ln in out.splitlines() if not ln.startswith("#")]
    assert lines[0].startswith("time_s,") and len(lines) == 1 + 2000   # header + 2 s at 1 kHz
    assert "wrote" not in out                   # the summary went to stderr


def test_fifo_is_written_in_place(tmp_path, run_cli):
    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    got = {}

    def reader():
        with open(fifo, "rb") as fh:
            got["data"] = fh.read()

    thread = threading.Thread(target=reader, daemon=True)
    thread.start()
    code, _, err = run_cli("fit", SHIPPED, "--starts", "0", "--json", fifo)
    thread.join(timeout=60)
    assert code == 0, err
    assert json.loads(got["data"])["model"] == "exponential"
    assert fifo.is_fifo()                        # still a pipe, not replaced by a file


def test_symlink_is_kept_and_its_target_replaced(tmp_path, run_cli):
    target = tmp_path / "real.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    code, _, err = run_cli("fit", SHIPPED, "--starts", "0", "--json", link)
    assert code == 0, err
    assert link.is_symlink() and json.loads(target.read_text())["model"] == "exponential"


def test_dev_stdout_gets_the_series():
    proc = _pamident("excite", "EM6", "--duration", "1", "--fs", "200", "-o", "/dev/stdout")
    assert proc.returncode == 0, proc.stderr.decode()
    text = proc.stdout.decode()
    assert "time_s," in text and text.count("\n") > 200


@pytest.mark.parametrize("suffix", [".mat", ".parquet", ""])
def test_series_suffix_naming_another_format_is_refused(suffix, tmp_path, run_cli):
    out = tmp_path / f"x{suffix}"
    code, _, err = run_cli("excite", "EM5", "--duration", "2", "-o", out)
    assert code == 2 and "written as .csv" in err
    assert not out.exists()
    code, _, err = run_cli("simulate", "--duration", "2", "-o", out)
    assert code == 2 and not out.exists()


@pytest.mark.parametrize("encoding", ["cp1252", "ascii"])
def test_a_console_that_cannot_encode_gets_ascii(encoding, tmp_path):
    env = {"PYTHONIOENCODING": encoding}
    runs = [
        _pamident("fit", SHIPPED, "--starts", "0", env=env),
        _pamident("simulate", "--duration", "2", env=env),
        _pamident("excite", "EM5", "--duration", "2", "-o", tmp_path / "e.csv", env=env),
        _pamident("analyze", tmp_path / "e.csv", env=env),   # one line: no body column
        _pamident("map", "-o", tmp_path / "m.csv", env=env),
        _pamident("fit", "--help", env=env),
    ]
    for proc in runs:
        err = proc.stderr.decode(encoding, errors="replace")
        assert "Traceback" not in err and "UnicodeEncodeError" not in err, err
        assert proc.returncode in (0, 2), err
    assert runs[0].returncode == 0 and runs[1].returncode == 0 and runs[2].returncode == 0
    if encoding == "ascii":
        assert "m/s^2" in runs[1].stdout.decode("ascii")


def test_duration_equal_to_the_file_is_accepted(tmp_path, run_cli):
    rec = tmp_path / "five.csv"
    code, _, err = run_cli("excite", "EM5", "--duration", "5", "-o", rec)
    assert code == 0, err
    code, out, err = run_cli("simulate", "--excitation", rec, "--duration", "5")
    assert code == 0, err
    code, _, err = run_cli("simulate", "--excitation", rec, "--duration", "5.1")
    assert code == 2 and "holds 5" in err


def test_report_into_a_folder_that_cannot_be_made_is_one_line(tmp_path, run_cli):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    code, _, err = run_cli("report", "--out", blocker / "rep", "--quiet")
    assert code == 2 and "cannot write there" in err and "Traceback" not in err


def test_a_cell_timeout_is_one_line_without_the_kernels_traceback(tmp_path):
    import nbformat

    folder = tmp_path / "nb"
    folder.mkdir()
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("import time\ntime.sleep(60)")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nbformat.write(nb, folder / "01_slow.ipynb")
    proc = _pamident("report", "--notebooks", folder, "--out", tmp_path / "out", "--timeout",
                     "2", "--quiet")
    err = proc.stderr.decode()
    assert proc.returncode == 1
    assert "Traceback" not in err and "ZMQError" not in err, err
    assert "01_slow.ipynb cell 1" in err and "--timeout" in err

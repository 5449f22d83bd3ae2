"""Progress of long fits: the callback the fits call and the bar the command line draws."""

from __future__ import annotations

import io
import itertools
import json
import re
import sys

import pytest

from pamident.cli.progress import ProgressBar, progress_for
from pamident.identification.muscle import fit_muscle
from pamident.identification.progress import span
from pamident.identification.selection import select_model
from pamident.muscle.forcedata import read_pam_forces

FORCES = "data/pam_forces.csv"


@pytest.fixture(scope="module")
def data():
    return read_pam_forces(FORCES)


def _recorder():
    calls = []
    return calls, lambda fraction, label: calls.append((fraction, label))


def _monotone(fractions):
    return all(b >= a for a, b in itertools.pairwise(fractions))


def test_a_multistart_fit_reports_every_local_fit_and_ends_at_one(data):
    calls, progress = _recorder()
    fit_muscle(data, model="tondu_lopez", starts=3, progress=progress)
    fractions = [f for f, _ in calls]
    assert _monotone(fractions) and fractions[0] == 0.0 and fractions[-1] == 1.0
    labels = [label for _, label in calls]
    assert "screening the parameter box" in labels
    n = int(next(re.match(r"(\d+) local fit", x).group(1) for x in labels
                 if re.match(r"\d+ local fit", x)))
    assert n == 4                                   # the defaults and three Sobol points
    assert [x for x in labels if x.startswith("start")] == [f"start {i} of {n}"
                                                            for i in range(1, n + 1)]


def test_model_choice_gives_each_model_its_share(data):
    calls, progress = _recorder()
    models = ["exponential", "tondu_lopez", "chou_hannaford"]
    select_model(data, models=models, starts=1, progress=progress)
    fractions = [f for f, _ in calls]
    assert _monotone(fractions) and fractions[-1] == pytest.approx(1.0)
    for i, name in enumerate(models):
        mine = [f for f, label in calls if label.startswith(f"model {i + 1} of 3, {name}: ")]
        assert mine and min(mine) >= i / 3 - 1e-12 and max(mine) <= (i + 1) / 3 + 1e-12
        assert max(mine) == pytest.approx((i + 1) / 3)


def test_span_maps_a_part_onto_its_share_and_none_stays_none():
    calls, progress = _recorder()
    part = span(span(progress, 0.5, 1.0, "a"), 0.0, 0.5, "b")
    part(1.0, "x")
    part(2.0, "y")                                  # clipped to the part's end
    assert calls == [(0.75, "a: b: x"), (0.75, "a: b: y")]
    assert span(None, 0, 1, "a") is None


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_the_bar_redraws_one_line_on_a_terminal_and_erases_it():
    stream = _Tty()
    bar = ProgressBar(stream, "fit", clock=iter([0.0, 1.0, 2.5, 3.0]).__next__)
    bar(0.25, "model 1 of 4, a long label")
    bar(0.5, "short")
    text = stream.getvalue()
    assert "\n" not in text and text.count("\r") == 2
    assert "[#####...............]  25 %  model 1 of 4, a long label   1.0 s" in text
    last = text.rsplit("\r", 1)[1]
    assert last.startswith("fit [##########..........]  50 %  short   2.5 s")
    assert len(last) == len(text.split("\r")[1])    # padded over the longer line
    bar.close()
    assert stream.getvalue().endswith("\r" + " " * len(last) + "\r")


def test_the_bar_writes_lines_to_a_pipe():
    stream = io.StringIO()
    bar = ProgressBar(stream, "fit")
    bar(0.0, "a")
    bar(1.0, "b")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in stream.getvalue() and lines[1].startswith(
        "fit [####################] 100 %  b")


@pytest.mark.parametrize("progress, json_path, tty, shown", [
    (None, None, True, True),        # a terminal: shown
    (None, None, False, False),      # a pipe or a file: quiet unless asked
    (None, "-", True, False),        # the result on stdout: quiet unless asked
    (None, "out.json", True, True),
    (True, "-", False, True),        # asked for
    (False, None, True, False),      # asked not to
])
def test_when_progress_is_shown(progress, json_path, tty, shown):
    from argparse import Namespace
    from pathlib import Path

    args = Namespace(progress=progress, json=None if json_path is None else Path(json_path))
    bar = progress_for(args, "fit", stream=_Tty() if tty else io.StringIO())
    assert (bar is not None) == shown


def test_cli_progress_goes_to_stderr_and_leaves_the_result_alone(run_cli, tmp_path):
    args = ("fit", FORCES, "--model", "auto", "--starts", "0")
    code, quiet_out, quiet_err = run_cli(*args, "--json", tmp_path / "a.json")
    assert code == 0 and "[" not in quiet_err       # captured stderr is not a terminal
    code, out, err = run_cli(*args, "--progress", "--json", tmp_path / "b.json")
    assert code == 0 and out.replace("b.json", "a.json") == quiet_out
    lines = [x for x in err.splitlines() if x.startswith("pamident fit [")]
    assert lines[-1].startswith("pamident fit [####################] 100 %  model 6 of 6")
    for name in ("exponential", "weibull", "tondu_lopez_elastic", "sarosi"):
        assert any(f", {name}: " in x for x in lines)
    assert (json.loads((tmp_path / "a.json").read_text())["comparison"]
            == json.loads((tmp_path / "b.json").read_text())["comparison"])


def test_cli_json_to_stdout_is_quiet_on_a_terminal(run_cli, monkeypatch):
    code, out, err = run_cli("fit", FORCES, "--starts", "0", "--json", "-")
    assert code == 0 and json.loads(out)["kind"] == "muscle_fit"
    assert "pamident fit [" not in err
    # asked for, the progress goes to stderr and stdout stays pure JSON
    code, out, err = run_cli("fit", FORCES, "--starts", "1", "--json", "-", "--progress")
    assert code == 0 and json.loads(out)["kind"] == "muscle_fit"
    assert "pamident fit [" in err and "start 2 of 2" in err


def test_cli_progress_on_a_terminal_is_erased_before_the_report(monkeypatch, capsys):
    from pamident.cli import main

    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(["fit", FORCES, "--starts", "1"]) == 0
    drawn = tty.getvalue()
    assert "\rpamident fit [" in drawn and drawn.endswith("\r") and "\n" not in drawn
    assert capsys.readouterr().out.startswith("pamident fit: model exponential")

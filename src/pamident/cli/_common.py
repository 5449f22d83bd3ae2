"""Helpers shared by the sub-command modules: argument types, output guards, and
:func:`emit`, the one way every command prints its summary and writes ``--json``,
``--plot`` and its other outputs."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from pamident.errors import UsageError


def existing_file(text: str) -> Path:
    """argparse type: a path that must exist, be a file and be readable."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a folder, expected a file")
    try:
        with open(path, "rb"):
            pass
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{text}: cannot be read ({exc.strerror or exc})") \
            from None
    return path


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a positive number")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number ≥ 0 (noise levels, dead times)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (0 <= value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number ≥ 0")
    return value


def add_json_option(parser: argparse.ArgumentParser) -> None:
    """``--json PATH``: the machine-readable result (``-``: standard output)."""
    parser.add_argument("--json", metavar="PATH", type=Path,
                        help="write the machine-readable result to PATH (JSON); '-' writes it "
                             "to standard output, and the summary goes to standard error")


def add_plot_option(parser: argparse.ArgumentParser) -> None:
    """``--plot PATH``: a figure, its format from the suffix."""
    parser.add_argument("--plot", metavar="PATH", type=Path,
                        help="save a figure to PATH (format from the suffix: .png, .pdf, .svg)")


def say(text: str = "", *, to_stderr: bool = False) -> None:
    """Print a line of the human summary (on stderr when stdout carries a result).

    Parameters
    ----------
    text : str
        What to print.
    to_stderr : bool
        Print on standard error.
    """
    print(text, file=sys.stderr if to_stderr else sys.stdout)


def emit(args, text: str, *, document: Any = None, figure: Callable[[], Any] | None = None,
         files: Sequence[tuple[Any, Callable[[Path], Any]]] = ()) -> int:
    """Write every output of a command, all or none, then print its summary.

    The one output path of the command line: ``--json`` (``args.json``), ``--plot``
    (``args.plot``) and the command's own files are written to temporaries first and
    moved into place only when all succeeded (:func:`pamident.io.outputs.atomic_paths`:
    ``-`` is standard output, pipes and devices are written in place, links are kept).
    When a result goes to standard output, the summary goes to standard error, so that
    standard output holds only that result.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (``json`` and ``plot`` are read if present).
    text : str
        The human summary.
    document : dict, Result or callable, optional
        What ``--json`` writes (a result is written with ``to_dict()``; a callable is
        called first).
    figure : callable, optional
        Makes the figure for ``--plot`` (called only when asked, before anything is
        written); may return a Figure or a :class:`pamident.plotting.PamPlot`.
    files : sequence of (path, writer)
        The command's other outputs: ``writer(tmp_path)`` writes the content to the
        temporary path it is given (``None`` paths are skipped).

    Returns
    -------
    int
        0, the exit code.
    """
    from pamident.io.outputs import atomic_paths, is_stdout, save_figure, to_json_text

    outputs = [(path, writer) for path, writer in files if path is not None]
    json_path, plot_path = getattr(args, "json", None), getattr(args, "plot", None)
    if json_path is not None:
        doc = document() if callable(document) else document
        doc = doc.to_dict() if hasattr(doc, "to_dict") else doc
        text_json = to_json_text(doc)
        outputs.append((json_path, lambda tmp: tmp.write_text(text_json, encoding="utf-8")))
    if plot_path is not None:
        if is_stdout(plot_path):
            raise UsageError("--plot needs a file name: the figure's format follows its suffix")
        fig = figure() if figure is not None else None
        if fig is None:
            raise UsageError("this command has no figure for --plot")
        fig = getattr(fig, "figure", fig)
        outputs.append((plot_path, lambda tmp: save_figure(tmp, fig)))
    to_stdout = [p for p, _ in outputs if is_stdout(p)]
    if len(to_stdout) > 1:
        raise UsageError("only one output can go to standard output ('-')")
    with atomic_paths(*(p for p, _ in outputs)) as tmps:
        for (_, writer), tmp in zip(outputs, tmps):
            assert tmp is not None  # None paths were left out above
            writer(tmp)
    say(text, to_stderr=bool(to_stdout))
    written = [str(p) for p, _ in outputs if not is_stdout(p)]
    if written:
        say(f"  wrote {', '.join(written)}", to_stderr=bool(to_stdout))
    return 0


def check_outputs(inputs, outputs) -> None:
    """Refuse outputs that would overwrite an input, each other, or land in a read-only folder;
    then start hashing the inputs for the provenance (:func:`pamident.results.prefetch_sha256`).

    Parameters
    ----------
    inputs : iterable of path-like or None
        Files the command reads (never written).
    outputs : iterable of path-like or None
        Files the command will write (``None`` entries are skipped).
    """
    from pamident.io.outputs import is_stdout
    from pamident.results import prefetch_sha256

    inputs = [p for p in inputs if p is not None]
    ins = {Path(p).resolve() for p in inputs}
    seen: dict[Path, str] = {}
    for out in outputs:
        if out is None or is_stdout(out):
            continue
        key = Path(out).resolve()
        if key in ins:
            raise UsageError(f"{out}: output would overwrite an input file; choose another path")
        if key in seen:
            raise UsageError(f"{out}: given for two outputs; choose different paths")
        seen[key] = str(out)
        parent = key.parent
        special = key.exists() and not key.is_file() and not key.is_dir()  # FIFO, device
        if not special and parent.exists() and not os.access(parent, os.W_OK):
            raise UsageError(f"{out}: folder {parent} is not writable")
    # the inputs' digests for the provenance, hashed beside the reading (results.py)
    prefetch_sha256(inputs)


def check_plot_suffix(path) -> None:
    """Refuse a figure path whose suffix matplotlib cannot write (before any work is done).

    Parameters
    ----------
    path : path-like or None
        The ``--plot`` argument.
    """
    if path is None:
        return
    from pamident.io.outputs import is_stdout

    if is_stdout(path):
        raise UsageError("--plot needs a file name: the figure's format follows its suffix")
    from matplotlib.figure import Figure

    formats = Figure().canvas.get_supported_filetypes()
    suffix = Path(path).suffix.lstrip(".").lower()
    if suffix not in formats:
        raise UsageError(f"{path}: unknown figure format {suffix!r}; use one of "
                         f"{', '.join(sorted(formats))}")


#: Suffixes a time series can be written with (``-``: standard output, as CSV).
SERIES_SUFFIXES = (".csv", ".txt")


def check_suffix(path, allowed: Sequence[str], what: str) -> None:
    """Refuse an output whose suffix names a format this output is not written in.

    Parameters
    ----------
    path : path-like or None
        The output (``None`` and ``-`` pass).
    allowed : sequence of str
        Accepted suffixes, lower case with the dot.
    what : str
        What is written, for the message (``"the time series"``).
    """
    from pamident.io.outputs import is_stdout

    if path is None or is_stdout(path):
        return
    target = Path(path)
    if target.exists() and not target.is_file() and not target.is_dir():
        return  # a pipe or a device: the bytes go there as they are
    suffix = target.suffix.lower()
    if suffix not in allowed:
        raise UsageError(f"{path}: {what} is written as {', '.join(allowed)}, not "
                         f"{suffix or '(no suffix)'}; give a file name ending in "
                         f"{' or '.join(allowed)}")


def int_at_least(minimum: int, what: str = "a whole number"):
    """argparse type factory: a whole number ≥ ``minimum`` (seeds, grid sizes, workers)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{text!r} must be {minimum} or more")
        return value

    parse.__name__ = f"int>={minimum}"
    return parse


def name_value(text: str) -> tuple[str, float]:
    """argparse type: ``NAME=VALUE`` with a finite numeric value (``--fix beta_m=23``)."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE, e.g. beta_m=23")
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: {value.strip()!r} is not a number") from None
    if number != number or number in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{text!r}: the value must be finite")
    return name, number


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """``--set NAME=VALUE`` (repeatable): any Seat parameter, in JSON units."""
    parser.add_argument("--set", metavar="NAME=VALUE", action="append", default=[],
                        dest="set_params",
                        help="set a seat parameter, dotted (passive.kb=3e5, gains.ka1=800, "
                             "controller.adc_bits=12) or by its short name where unique "
                             "(kc=6000, tau=0.02); values in the units of the JSON files "
                             "(SI; beta_m in degrees); repeatable")


def add_recording_options(parser: argparse.ArgumentParser) -> None:
    """``--map``, ``--unit``, ``--group``, ``--variable``, ``--columns``: a recording's own
    channel names and units (``docs/formats-recordings.md``)."""
    g = parser.add_argument_group("recordings (a file's own channel names and units)")
    g.add_argument("--map", metavar="COLUMN=CHANNEL", action="append", default=[],
                   help="read the file's channel CHANNEL as pamident's COLUMN, e.g. "
                        "platform_acc_mps2=Dev1/ai0 (repeatable, or comma-separated; "
                        "'pamident check FILE' proposes a mapping)")
    g.add_argument("--unit", metavar="NAME=UNIT", action="append", default=[],
                   help="the unit NAME's values are in, NAME a column, its stem or a file "
                        "channel: force=kN, body_acc_mps2=g, time=ms, pressure=kPa "
                        "(repeatable); units the file states are used otherwise")
    g.add_argument("--group", metavar="NAME", default=None,
                   help="TDMS group or LVM segment to read (default: the one holding the "
                        "needed channels)")
    g.add_argument("--variable", metavar="NAME", default=None,
                   help="MAT variable to read, where a file holds several")
    g.add_argument("--columns", metavar="A,B,...", default=None,
                   help="names of the columns of a MAT 2-D array (samples x channels)")


def recording_options(args) -> dict[str, Any]:
    """Keyword arguments of the readers from :func:`add_recording_options` flags.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed command line.
    """
    out: dict[str, Any] = {}
    mapping = text_assignments(getattr(args, "map", []) or [], "--map")
    units = text_assignments(getattr(args, "unit", []) or [], "--unit")
    if mapping:
        out["map"] = mapping
    if units:
        out["units"] = units
    for name in ("group", "variable"):
        if getattr(args, name, None) is not None:
            out[name] = getattr(args, name)
    if getattr(args, "columns", None):
        out["columns"] = [c.strip() for c in args.columns.split(",") if c.strip()]
    return out


def text_assignments(items, option: str = "--set") -> dict[str, str]:
    """``NAME=VALUE`` items (repeatable, or comma-separated) → ``{name: text}``.

    Parameters
    ----------
    items : iterable of str
        The raw option values.
    option : str
        The option's name for messages.

    Raises
    ------
    UsageError
        A malformed item, or a name given twice.
    """
    out: dict[str, str] = {}
    for item in items:
        for text in filter(None, (t.strip() for t in str(item).split(","))):
            name, sep, value = text.partition("=")
            name = name.strip()
            if not sep or not name or not value.strip():
                raise UsageError(f"{option} {text!r}: expected NAME=VALUE, e.g. passive.kc=6000")
            if name in out:
                raise UsageError(f"{option} {name} given twice")
            out[name] = value.strip()
    return out


def parse_assignments(items, option: str) -> dict[str, float]:
    """``NAME=VALUE`` items (repeatable, or comma-separated) → ``{name: value}``.

    Parameters
    ----------
    items : iterable of str
        The raw option values, e.g. ``["beta_m=23", "eta_m=0.7,nu_m=0.04"]``.
    option : str
        The option's name for messages (``"--fix"``).

    Raises
    ------
    UsageError
        A malformed item, a non-numeric or non-finite value, or a name given twice.
    """
    out: dict[str, float] = {}
    for item in items:
        for text in filter(None, (t.strip() for t in str(item).split(","))):
            try:
                name, value = name_value(text)
            except argparse.ArgumentTypeError as exc:
                raise UsageError(f"{option} {exc}") from None
            if name in out:
                raise UsageError(f"{option} {name} given twice")
            out[name] = value
    return out

"""Helpers shared by the sub-command modules (argument types, output guards)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from pamident.errors import UsageError


def existing_file(text: str) -> Path:
    """argparse type: a path that must exist and be a file."""
    path = Path(text)
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: is a folder, expected a file")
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
    parser.add_argument("--json", metavar="PATH", type=Path,
                        help="write the machine-readable result to PATH (JSON)")


def add_plot_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--plot", metavar="PATH", type=Path,
                        help="save a figure to PATH (format from the suffix: .png, .pdf, .svg)")


def check_outputs(inputs, outputs) -> None:
    """Refuse outputs that would overwrite an input, each other, or land in a read-only folder.

    Parameters
    ----------
    inputs : iterable of path-like or None
        Files the command reads (never written).
    outputs : iterable of path-like or None
        Files the command will write (``None`` entries are skipped).
    """
    ins = {Path(p).resolve() for p in inputs if p is not None}
    seen: dict[Path, str] = {}
    for out in outputs:
        if out is None:
            continue
        key = Path(out).resolve()
        if key in ins:
            raise UsageError(f"{out}: output would overwrite an input file; choose another path")
        if key in seen:
            raise UsageError(f"{out}: given for two outputs; choose different paths")
        seen[key] = str(out)
        parent = key.parent
        if parent.exists() and not os.access(parent, os.W_OK):
            raise UsageError(f"{out}: folder {parent} is not writable")


def check_plot_suffix(path) -> None:
    """Refuse a figure path whose suffix matplotlib cannot write (before any work is done).

    Parameters
    ----------
    path : path-like or None
        The ``--plot`` argument.
    """
    if path is None:
        return
    from matplotlib.figure import Figure

    formats = Figure().canvas.get_supported_filetypes()
    suffix = Path(path).suffix.lstrip(".").lower()
    if suffix not in formats:
        raise UsageError(f"{path}: unknown figure format {suffix!r}; use one of "
                         f"{', '.join(sorted(formats))}")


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

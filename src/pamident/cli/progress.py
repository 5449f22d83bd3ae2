"""Progress of long fits on standard error (``--progress``, docs/cli.md#pamident-fit).

A fit that takes seconds says how far it is: on a terminal one line redrawn in place,

    fit [############........]  60 %  model 4 of 6, chou_hannaford: start 2 of 5   1.8 s

and erased before the result is printed; on a pipe or file (``--progress`` given, stderr
not a terminal) one such line per step, so a log keeps them. Progress is shown when
stderr is a terminal, or always with ``--progress``, and never with ``--no-progress``;
when the result goes to standard output (``--json -``) it is shown only on request, so
that a script reading the JSON sees nothing else. The bar is ASCII: any console shows it.
"""

from __future__ import annotations

import sys
import time

__all__ = ["ProgressBar", "add_progress_option", "progress_for"]

#: Characters of the bar.
WIDTH = 20


class ProgressBar:
    """A progress callback ``bar(fraction, label)`` that draws on a text stream.

    Parameters
    ----------
    stream : text stream
        Where to draw (standard error).
    title : str
        Put before the bar (the command's name).
    redraw : bool, optional
        Redraw one line in place (a terminal); default: whether ``stream`` is a terminal.
    clock : callable
        Seconds since an arbitrary origin (for the elapsed time) [s].
    """

    def __init__(self, stream, title: str = "", redraw: bool | None = None,
                 clock=time.monotonic):
        self.stream = stream
        self.title = title
        self.redraw = _isatty(stream) if redraw is None else bool(redraw)
        self.clock = clock
        self.start = clock()
        self.fraction = 0.0
        self._shown = 0

    def line(self, fraction: float, label: str) -> str:
        """The text of the bar at ``fraction`` done [0–1] with ``label``.

        Parameters
        ----------
        fraction : float
            Fraction done [0–1].
        label : str
            The step in words.
        """
        filled = int(round(WIDTH * fraction))
        bar = "#" * filled + "." * (WIDTH - filled)
        head = f"{self.title} " if self.title else ""
        return (f"{head}[{bar}] {100 * fraction:3.0f} %  {label}"
                f"   {self.clock() - self.start:.1f} s")

    def __call__(self, fraction: float, label: str) -> None:
        # a later phase (naming a better model) may start again from 0: the bar follows
        self.fraction = min(max(float(fraction), 0.0), 1.0)
        text = self.line(self.fraction, label)
        try:
            if self.redraw:
                pad = " " * max(self._shown - len(text), 0)
                self.stream.write("\r" + text + pad)
                self._shown = len(text) + len(pad)
            else:
                self.stream.write(text + "\n")
            self.stream.flush()
        except (OSError, ValueError):   # a closed stream: progress is not worth failing for
            pass

    def close(self) -> None:
        """Erase the redrawn line (the result is printed on a clean line)."""
        if self.redraw and self._shown:
            try:
                self.stream.write("\r" + " " * self._shown + "\r")
                self.stream.flush()
            except (OSError, ValueError):
                pass
            self._shown = 0


def _isatty(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


def add_progress_option(parser) -> None:
    """``--progress`` / ``--no-progress``: show the progress of a long fit on stderr.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The command's parser.
    """
    import argparse

    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                        help="show the fit's progress on standard error (default: when it is "
                             "a terminal and --json is not '-')")


def progress_for(args, title: str, stream=None) -> ProgressBar | None:
    """The progress bar a command should draw, or ``None`` for none.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments (``progress``: True, False or None for automatic; ``json``).
    title : str
        The command's name, put before the bar.
    stream : text stream, optional
        Where to draw (default standard error).

    Returns
    -------
    ProgressBar or None
        ``None`` when asked not to, or automatically when stderr is not a terminal or the
        result goes to standard output (``--json -``).
    """
    from pamident.io.outputs import is_stdout

    stream = sys.stderr if stream is None else stream
    wanted = getattr(args, "progress", None)
    if wanted is None:
        json_path = getattr(args, "json", None)
        wanted = _isatty(stream) and not (json_path is not None and is_stdout(json_path))
    return ProgressBar(stream, title) if wanted else None

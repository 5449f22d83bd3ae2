"""Options and helpers shared by the design commands (``sweep``, ``tune``): the seat they
start from, where the runs go, and a progress bar on standard error."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ._common import add_set_option, existing_file, int_at_least, positive_float

_CONTROLLERS = ("atmega328p", "crio9074", "ideal", "passive", "vented")
#: The paper's classes, the default of the design commands.
DEFAULT_CLASSES = "EM3,EM5,EM6"


def add_study_options(p, duration: float) -> None:
    """The seat, the classes, the record and the executor of a design study.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    duration : float
        Default record length [s].
    """
    p.add_argument("--excitation", metavar="A,B,...", default=DEFAULT_CLASSES,
                   help=f"ISO 7096 classes, comma-separated (default {DEFAULT_CLASSES})")
    p.add_argument("--duration", metavar="S", type=positive_float, default=duration,
                   help=f"seconds simulated per run (default {duration:g})")
    p.add_argument("--seed", metavar="N", type=int_at_least(0, "a whole number"), default=0,
                   help="seed of the excitations and of the controller's jitter and noise, "
                        "the same for every run (default 0)")
    p.add_argument("--controller", choices=_CONTROLLERS, default="atmega328p",
                   help="controller hardware profile (default atmega328p)")
    p.add_argument("--muscle", metavar="FIT.json", type=existing_file, default=None,
                   help="muscle model from 'pamident fit --json' (default: the shipped "
                        "synthetic muscle)")
    add_set_option(p)
    p.add_argument("--internal-rate", metavar="HZ", type=positive_float, default=10_000.0,
                   help="internal integration rate in Hz (default 10000)")
    p.add_argument("--workers", metavar="N", type=int_at_least(1, "a whole number"), default=1,
                   help="local processes to run on (default 1: this process)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on an existing dask.distributed cluster instead "
                        "(e.g. tcp://10.0.0.5:8786); its workers need pamident installed")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (there is none either when stderr is not a terminal)")


def base_seat(args):
    """The seat of a study: muscle, controller and ``--set`` overrides applied."""
    from pamident.muscle.models import Muscle
    from pamident.seat.seat import Seat

    from ._common import text_assignments

    seat = Seat(muscle=Muscle.from_json(args.muscle)) if args.muscle is not None else Seat()
    return seat.with_(controller=args.controller).with_text(text_assignments(args.set_params))


def classes(text: str) -> tuple[str, ...]:
    """``EM3,EM5`` → the class names (checked)."""
    from pamident.signals.excitation import get_class

    return tuple(get_class(t.strip()).name for t in str(text).split(",") if t.strip())


def inputs_of(args) -> list:
    """Files the study reads (never written)."""
    return [Path(args.muscle)] if args.muscle is not None else []


class ProgressBar:
    """``[#####     ] 120/400 runs  12 s, 28 s left`` on standard error, redrawn in place.

    Silent when ``enabled`` is false (``--quiet``, or standard error not a terminal).

    Parameters
    ----------
    enabled : bool
        Draw at all.
    width : int
        Characters of the bar.
    """

    def __init__(self, enabled: bool, width: int = 30):
        self.enabled = enabled and sys.stderr.isatty()
        self.width = width
        self.t0 = time.perf_counter()
        self._drawn = False

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        elapsed = time.perf_counter() - self.t0
        fill = int(self.width * done / total)
        left = f", {elapsed * (total - done) / done:.0f} s left" if 0 < done < total else ""
        sys.stderr.write(f"\r[{'#' * fill}{' ' * (self.width - fill)}] {done}/{total} runs  "
                         f"{elapsed:.0f} s{left}   ")
        sys.stderr.flush()
        self._drawn = True
        if done >= total:
            self.close()

    def close(self) -> None:
        """End the bar's line."""
        if self._drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False

"""The ``pamident`` command line (docs/cli.md).

Each sub-command lives in its own module ``pamident.cli.<name>`` exposing
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``run(args) -> int``. Command modules import heavy libraries inside ``run`` so that
``pamident --help`` and parsing stay fast.

Every command: prints a human summary; ``--json PATH`` writes the machine-readable result;
bad input gives one line on stderr and exit code 2 (1 for a failure while running), never a
traceback, and inputs are never touched (outputs are written atomically).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

from pamident.errors import PamidentError

#: Environment variables of the BLAS and OpenMP thread pools, set to 1 by :func:`main`
#: where the user has not set them (docs/cli.md#threads).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

#: Sub-command name → module under pamident.cli (module names cannot contain "-").
COMMANDS = {
    "fit": "fit",
    "fit-passive": "fit_passive",
    "identify": "identify",
    "synth": "synth",
    "excite": "excite",
    "simulate": "simulate",
    "analyze": "analyze",
    "map": "map",
    "report": "report",
    "check": "check",
    "firmware": "firmware",
    "sweep": "sweep",
    "tune": "tune",
}


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors in one line with exit code 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    from pamident import __version__

    parser = _Parser(
        prog="pamident",
        description="Identify, simulate and analyse pneumatic-muscle seat suspensions.",
    )
    parser.add_argument("--version", action="version", version=f"pamident {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module_name in COMMANDS.values():
        try:
            module = importlib.import_module(f"{__name__}.{module_name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{module_name}":
                raise
            continue  # command not built yet
        module.register(sub)
    return parser


def _format_warning(message, category, filename, lineno, line=None):
    return f"pamident: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``pamident`` console script; returns the exit code."""
    # A command line never shows windows: render figures off-screen unless told otherwise.
    os.environ.setdefault("MPLBACKEND", "Agg")
    # One BLAS thread unless told otherwise (docs/cli.md#threads): the linear algebra is
    # small and the parallel work runs in processes, against which a BLAS pool only spins.
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    from .console import configure_streams

    configure_streams()  # no UnicodeEncodeError on a console that cannot show "m/s²"
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    warnings.formatwarning = _format_warning
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # inside the guard: a closed pipe must not raise at exit
        return code
    except PamidentError as exc:
        print(f"pamident {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:
        # output piped into e.g. `head`, which closed early: stop quietly, as cat does
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print(f"pamident {args.command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"pamident {args.command}: error: out of memory", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

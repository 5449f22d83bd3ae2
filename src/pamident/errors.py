"""Exceptions that carry a one-line message for the user and a process exit code.

The command line turns any :class:`PamidentError` into one line on stderr and exits with
:attr:`PamidentError.exit_code` — 2 for bad usage or bad data, 1 for a failure while
running (DESIGN §5.2). Library callers get ordinary exceptions they can catch.
"""

from __future__ import annotations


class PamidentError(Exception):
    """Base class: a problem the user can act on, described in one line."""

    exit_code = 1


class DataError(PamidentError, ValueError):
    """The input data are unusable as given (missing column, NaN, unit slip, ...)."""

    exit_code = 2


class UsageError(PamidentError, ValueError):
    """The request itself is malformed (unknown option value, empty range, ...)."""

    exit_code = 2


class InfeasibleError(PamidentError, ValueError):
    """A demand the hardware cannot meet (e.g. a force needing more than 8 bar)."""

    exit_code = 2


class RunError(PamidentError, RuntimeError):
    """A failure while running (solver diverged, notebook cell failed, ...)."""

    exit_code = 1


class DataWarning(UserWarning):
    """Something in the input was repaired or is suspicious but usable (e.g. few NaNs dropped)."""

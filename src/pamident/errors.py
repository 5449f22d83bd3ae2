"""Exceptions that carry a one-line message for the user and a process exit code.

The command line turns any :class:`PamidentError` into one line on stderr and exits with
:attr:`PamidentError.exit_code` — 2 for bad usage or bad data, 1 for a failure while
running (docs/cli.md#behaviour-common-to-every-command). Library callers get ordinary exceptions they can catch.
"""

from __future__ import annotations

__all__ = ["PamidentError", "DataError", "UsageError", "InfeasibleError", "RunError",
           "DataWarning", "positive_number"]


class PamidentError(Exception):
    """Base class: a problem the user can act on, described in one line."""

    #: Exit status of the command line for this kind of error.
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


def positive_number(value, what: str) -> float:
    """``value`` as a float, refusing anything that is not a finite number > 0.

    The one check behind sampling rates, resolutions, durations, windows and the like.

    Parameters
    ----------
    value : object
        What the caller was given.
    what : str
        Its name in messages, with the unit where it helps (``"sampling rate [Hz]"``).

    Raises
    ------
    UsageError
        ``value`` is not a number, not finite, or not > 0.

    Examples
    --------
    >>> positive_number("2.5", "duration [s]")
    2.5
    >>> positive_number(0, "sampling rate [Hz]")
    Traceback (most recent call last):
    ...
    pamident.errors.UsageError: sampling rate [Hz] must be a finite number > 0, got 0
    """
    import math

    try:
        number = float(value)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise UsageError(f"{what} must be a finite number > 0, got {value!r}")
    return number

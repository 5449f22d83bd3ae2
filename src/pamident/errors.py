"""Exceptions that carry a one-line message for the user and a process exit code.

The command line turns any :class:`PamidentError` into one line on stderr and exits with
:attr:`PamidentError.exit_code` — 2 for bad usage or bad data, 1 for a failure while
running (docs/cli.md#behaviour-common-to-every-command). Library callers get ordinary exceptions they can catch.
"""

from __future__ import annotations

__all__ = ["PamidentError", "DataError", "UsageError", "InfeasibleError", "RunError",
           "DataWarning", "check_numbers", "positive_number"]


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


def check_numbers(obj, what: str, names=None, positive=()) -> None:
    """Refuse parameter values that are not finite numbers ≥ 0 (or > 0 where required).

    The one check behind the parameter dataclasses (``PassiveParams``, ``ValveParams``,
    ``ControlGains``, ``MuscleGeometry``, ``ControllerProfile``).

    Parameters
    ----------
    obj : object
        The parameter set (typically a dataclass instance).
    what : str
        Its name in messages (``"valve parameter"``).
    names : iterable of str, optional
        Attributes to check (default: every dataclass field).
    positive : iterable of str or True
        Attributes that must be strictly positive (``True``: all of them).

    Raises
    ------
    UsageError
        Naming the first offending attribute and its value.
    """
    import math
    from dataclasses import fields
    from numbers import Real

    if names is None:
        names = [f.name for f in fields(obj)]
    names = list(names)
    strict = set(names) if positive is True else set(positive)
    for name in names:
        v = getattr(obj, name)
        number = not isinstance(v, bool) and isinstance(v, Real) and math.isfinite(v)
        if name in strict:
            if not (number and v > 0):
                raise UsageError(f"{what} {name} must be a positive number, got {v!r}")
        elif not (number and v >= 0):
            raise UsageError(f"{what} {name} must be a finite number ≥ 0, got {v!r}")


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

"""Grids of seat parameters: the axes of a design sweep and their points.

An axis names one :class:`~pamident.seat.seat.Seat` parameter — dotted (``passive.m1``,
``gains.ka1``, ``valve.tau``, ``controller.adc_bits``) or by its short name where that is
unique (``ka1``, ``m1``, ``tau``) — and N values from LO to HI, in the parameter's JSON
units (the units of ``--set``). ``NAME=LO:HI:N`` is the command-line form
(:func:`parse_axis`); a sweep runs the full factorial of its axes (:func:`grid_points`),
in a fixed order, so a point's index names it (``docs/design.md``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pamident.errors import UsageError

__all__ = ["GridAxis", "grid_axis", "parse_axis", "grid_points", "point_changes"]


@dataclass(frozen=True)
class GridAxis:
    """One axis of a sweep: a seat parameter and its values.

    Parameters
    ----------
    name : str
        The parameter as given (the column name of the results: ``ka1``, ``passive.m1``).
    dotted : str
        Its dotted name in the seat (``gains.ka1``).
    values : tuple of float or int
        The values in the parameter's JSON units (as typed after ``--set``).
    si : tuple of float or int
        The same values in SI units (what :meth:`~pamident.seat.seat.Seat.with_` takes).
    """

    name: str
    dotted: str
    values: tuple
    si: tuple

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: name, dotted name and values (JSON units)."""
        return {"name": self.name, "dotted": self.dotted, "values": list(self.values)}


def grid_axis(name: str, lo: float, hi: float, n: int, seat=None) -> GridAxis:
    """An axis of ``n`` values from ``lo`` to ``hi`` (JSON units) of a seat parameter.

    Parameters
    ----------
    name : str
        Parameter name, dotted or short where unique (as in ``--set``).
    lo, hi : float
        First and last value [JSON units of the parameter].
    n : int
        Number of values (1 gives ``lo`` alone, which must then equal ``hi``).
    seat : Seat, optional
        The seat whose parameters are meant (default: the shipped seat).

    Raises
    ------
    UsageError
        Unknown or ambiguous name, a parameter that is not a number, n < 1, values a
        whole-number parameter cannot take, or values outside its bounds.
    """
    from pamident.seat.seat import Seat

    seat = seat if seat is not None else Seat()
    dotted = seat.resolve(name)
    spec = seat.parameters()[dotted]
    if spec.kind not in ("float", "int"):
        raise UsageError(f"--grid {name}: {dotted} is a {spec.kind} parameter, not a number; "
                         "sweep numeric parameters (set the others with --set)")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise UsageError(f"--grid {name}: the number of values must be a whole number ≥ 1, "
                         f"got {n!r}")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise UsageError(f"--grid {name}: LO and HI must be finite numbers")
    if n == 1 and lo != hi:
        raise UsageError(f"--grid {name}={lo:g}:{hi:g}:1: one value needs LO = HI")
    raw = np.linspace(float(lo), float(hi), int(n))
    if spec.kind == "int":
        if not np.all(np.abs(raw - np.rint(raw)) < 1e-9):
            raise UsageError(f"--grid {name}={lo:g}:{hi:g}:{n}: {dotted} takes whole numbers, "
                             f"and these steps give {', '.join(f'{v:g}' for v in raw)}")
        values: tuple[float, ...] = tuple(int(v) for v in np.rint(raw))
    else:
        values = tuple(float(v) for v in raw)
    si = []
    for v in values:
        value = spec.from_json(v) if spec.kind == "float" else v
        spec.validate(value, f"--grid {name}:")
        si.append(value)
    return GridAxis(str(name), dotted, values, tuple(si))


def parse_axis(text: str, seat=None) -> GridAxis:
    """An axis from its command-line form ``NAME=LO:HI:N``.

    Parameters
    ----------
    text : str
        ``ka1=0:2400:9``, ``passive.m1=55:110:5``, ``controller.adc_bits=8:16:5``.
    seat : Seat, optional
        The seat whose parameters are meant.

    Raises
    ------
    UsageError
        Malformed text (one line saying the form), or a refused axis (:func:`grid_axis`).
    """
    name, sep, rng = str(text).partition("=")
    parts = rng.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise UsageError(f"--grid {text!r}: expected NAME=LO:HI:N, e.g. ka1=0:2400:9")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n_float = float(parts[2])
    except ValueError:
        raise UsageError(f"--grid {text!r}: LO, HI and N must be numbers (NAME=LO:HI:N)") \
            from None
    if not n_float.is_integer():
        raise UsageError(f"--grid {text!r}: N must be a whole number")
    return grid_axis(name.strip(), lo, hi, int(n_float), seat)


def grid_points(axes: Sequence[GridAxis]) -> list[tuple]:
    """Every point of the full factorial of ``axes``, the last axis varying fastest.

    Parameters
    ----------
    axes : sequence of GridAxis
        The axes (no parameter twice).

    Returns
    -------
    list of tuple
        Per point, the index of its value on each axis.
    """
    dotted = [a.dotted for a in axes]
    if len(set(dotted)) != len(dotted):
        twice = sorted({d for d in dotted if dotted.count(d) > 1})
        raise UsageError(f"--grid names {', '.join(twice)} more than once")
    return list(itertools.product(*(range(len(a.values)) for a in axes)))


def point_changes(axes: Sequence[GridAxis], point: tuple) -> dict[str, Any]:
    """The :meth:`~pamident.seat.seat.Seat.with_` keyword arguments (SI) of one grid point.

    Parameters
    ----------
    axes : sequence of GridAxis
        The axes.
    point : tuple of int
        Index of the value on each axis (:func:`grid_points`).
    """
    return {a.dotted.replace(".", "__"): a.si[i] for a, i in zip(axes, point)}

"""Shaker (vibration) tests of the seat: the reader.

A shaker test (``docs/formats.md#shaker-tests``) is a time series with the columns of
``docs/formats.md#time-series``: ``time_s``, ``platform_acc_mps2``, ``body_acc_mps2``,
``displacement_mm`` and, from an active seat, ``p1_bar``, ``p2_bar`` (gauge) and ``u1_V``,
``u2_V``; ``platform_vel_mps`` is used when present. The header may name the inert load
mass (``m1_kg``), the controller (``controller``: a profile name of
:data:`pamident.seat.controller.PROFILES`) and the mounting of the muscles
(``mounting_contraction``: their pre-contraction ε0 with the seat centred,
:class:`pamident.seat.mounting.Mounting`), which
:func:`pamident.identification.dynamic.identify_seat` then needs not be told. :func:`read_shaker_test` reads CSV (with a ``# key: value``
header) or any recording :mod:`pamident.io.recordings` reads.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from pamident.errors import DataError

__all__ = ["REQUIRED", "ACTIVE", "ShakerTest", "read_shaker_test", "header_mass",
           "header_controller", "header_mounting"]

#: Columns every shaker test must have.
REQUIRED = ("platform_acc_mps2", "body_acc_mps2", "displacement_mm")
#: Optional columns of an active seat's test.
ACTIVE = ("p1_bar", "p2_bar", "u1_V", "u2_V")


@dataclass
class ShakerTest:
    """A shaker test as read.

    Parameters
    ----------
    frame : pandas.DataFrame
        The channels (``attrs["fs"]`` the sampling rate [Hz]).
    meta : dict
        Header metadata.
    source : str
        The file (or ``in memory``).
    """

    frame: Any
    meta: dict
    source: str

    @property
    def fs(self) -> float:
        """Sampling rate [Hz]."""
        return float(self.frame.attrs["fs"])

    @property
    def mass(self) -> float | None:
        """The load mass from the header [kg], if given (:func:`header_mass`)."""
        return header_mass(self.meta, self.source)

    @property
    def mounting(self) -> float | None:
        """The muscles' mounting pre-contraction from the header [-], if given
        (:func:`header_mounting`)."""
        return header_mounting(self.meta, self.source)

    @property
    def controller(self) -> str | None:
        """The controller from the header, if given (:func:`header_controller`)."""
        return header_controller(self.meta, self.source)


def _header_number(text, key: str, source: str, what: str) -> float:
    """A header value as a float, or one line saying it is not a number."""
    try:
        return float(str(text).strip())
    except ValueError:
        raise DataError(f"{source}: header {key} {text!r} is not a number {what}") from None


def header_mass(meta, source: str = "shaker test") -> float | None:
    """The load mass m1 of a header (``m1_kg``) [kg], or None.

    Parameters
    ----------
    meta : mapping
        Header metadata.
    source : str
        Name in messages.
    """
    text = (meta or {}).get("m1_kg")
    if text is None:
        return None
    value = _header_number(text, "m1_kg", source, "[kg]")
    if not (math.isfinite(value) and value > 0):
        raise DataError(f"{source}: header m1_kg must be a positive mass [kg], got {text!r}")
    return value


def header_mounting(meta, source: str = "shaker test") -> float | None:
    """The mounting pre-contraction ε0 of a header (``mounting_contraction``) [-], or None.

    Parameters
    ----------
    meta : mapping
        Header metadata.
    source : str
        Name in messages.
    """
    from pamident.seat.mounting import Mounting

    text = (meta or {}).get("mounting_contraction")
    if text is None:
        return None
    spec = Mounting.spec("contraction")
    value = _header_number(text, "mounting_contraction", source,
                           "(the muscles' pre-contraction with the seat centred, e.g. 0.133)")
    if not (math.isfinite(value) and spec.min <= value <= spec.max):
        raise DataError(f"{source}: header mounting_contraction must lie in "
                        f"[{spec.min:g}, {spec.max:g}], got {text!r}")
    return value


def header_controller(meta, source: str = "shaker test") -> str | None:
    """The controller profile named by a header (``controller``), or None.

    Parameters
    ----------
    meta : mapping
        Header metadata.
    source : str
        Name in messages.
    """
    from pamident.seat.controller import PROFILES

    name = (meta or {}).get("controller")
    if name is None or not str(name).strip():
        return None
    name = str(name).strip()
    if name not in PROFILES:
        raise DataError(f"{source}: header controller {name!r} is not a profile; known: "
                        f"{', '.join(PROFILES)} (or give --controller)")
    return name


def read_shaker_test(path: str | os.PathLike, *, map=None, units=None, group=None,
                     variable=None) -> ShakerTest:
    """Read a shaker test and check its channels.

    Parameters
    ----------
    path : path-like
        CSV, MAT, TDMS or LVM file with the columns above.
    map : mapping or ChannelMap, optional
        ``{COLUMN: CHANNEL}`` naming the file's own channels.
    units : mapping, optional
        Units of the values (``{"platform_acc": "g"}``).
    group, variable : optional
        TDMS group / LVM segment, MAT variable (:func:`pamident.io.timeseries.read_timeseries`).

    Returns
    -------
    ShakerTest

    Raises
    ------
    DataError
        A required channel is missing, or the file is not a uniformly sampled time series.
    """
    from pamident.io.timeseries import read_timeseries

    meta, frame = read_timeseries(path, require=REQUIRED,
                                  usecols=[*REQUIRED, "platform_vel_mps", *ACTIVE],
                                  map=map, units=units, group=group, variable=variable)
    test = ShakerTest(frame, dict(meta), str(path))
    test.mass, test.controller, test.mounting  # noqa: B018 - check the header keys now, not later
    return test

"""Physical constants and unit factors shared by every module (SI inside the library).

Besides the constants, this module knows the units recordings come in — the unit strings
NI DAQ, LabVIEW and lab scripts write (``"kN"``, ``"Newtons"``, ``"m/s^2"``, ``"g"``,
``"kPa"``, ``"ms"``, ...) — and converts between units of one quantity
(:func:`unit_factor`, :func:`convert`), with the SI's definitions (standard gravity, the
bar) [1]_. Readers use it to bring a file's channels onto
pamident's columns (``force_N``, ``platform_acc_mps2``, ...; see
:mod:`pamident.io.channels`).

References
----------
.. [1] BIPM, "The International System of Units (SI)", 9th ed., 2019 (standard
   acceleration of gravity g_n = 9.80665 m/s², bar = 1e5 Pa).
"""

from __future__ import annotations

__all__ = ["P_ATM", "BAR", "MM", "G_N", "UNITS", "Unit", "parse_unit", "unit_factor",
           "convert", "quantity_of"]

from dataclasses import dataclass

#: Atmospheric pressure [Pa].
P_ATM = 101325.0
#: Pascal per bar.
BAR = 1e5
#: Metres per millimetre.
MM = 1e-3
#: Standard acceleration of gravity [m/s²] (the SI brochure, the module's reference [1]).
G_N = 9.80665


@dataclass(frozen=True)
class Unit:
    """A unit: its canonical symbol, the quantity it measures and its size in SI.

    Parameters
    ----------
    symbol : str
        Canonical symbol (``"kN"``, ``"m/s2"``).
    quantity : str
        ``"time"``, ``"length"``, ``"velocity"``, ``"acceleration"``, ``"force"``,
        ``"pressure"``, ``"voltage"``, ``"power"``, ``"frequency"``, ``"temperature"``,
        ``"dimensionless"``.
    si : float
        Value of one unit in the SI unit of the quantity (kN → 1000 N).
    """

    symbol: str
    quantity: str
    si: float


def _table():
    q = {
        "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0, "h": 3600.0},
        "length": {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "um": 1e-6, "in": 0.0254},
        "velocity": {"m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2, "in/s": 0.0254},
        "acceleration": {"m/s2": 1.0, "mm/s2": 1e-3, "cm/s2": 1e-2, "g": G_N},
        "force": {"N": 1.0, "kN": 1e3, "mN": 1e-3, "daN": 10.0, "lbf": 4.4482216152605,
                  "kgf": G_N},
        "pressure": {"Pa": 1.0, "kPa": 1e3, "MPa": 1e6, "hPa": 1e2, "bar": BAR,
                     "mbar": 1e2, "psi": 6894.757293168},
        "voltage": {"V": 1.0, "mV": 1e-3},
        "power": {"W": 1.0, "kW": 1e3},
        "frequency": {"Hz": 1.0, "kHz": 1e3},
        "temperature": {"degC": 1.0},
        "dimensionless": {"1": 1.0, "%": 1e-2},
    }
    return {sym: Unit(sym, quantity, si) for quantity, units in q.items()
            for sym, si in units.items()}


#: Canonical unit symbol → :class:`Unit`.
UNITS: dict[str, Unit] = _table()

# Spellings found in recordings (NI, LabVIEW, MATLAB scripts, column suffixes) → symbol.
# Compared after lower-casing.
_ALIASES = {
    "sec": "s", "secs": "s", "second": "s", "seconds": "s", "msec": "ms", "µs": "us",
    "μs": "us", "millisecond": "ms", "milliseconds": "ms",
    "metre": "m", "meter": "m", "metres": "m", "meters": "m", "millimetre": "mm",
    "millimeter": "mm", "millimetres": "mm", "millimeters": "mm", "µm": "um", "μm": "um",
    "micron": "um", "inch": "in", "inches": "in",
    "mps": "m/s", "m s-1": "m/s", "m/sec": "m/s", "mmps": "mm/s", "mm/sec": "mm/s",
    "ips": "in/s",
    "mps2": "m/s2", "m/s^2": "m/s2", "m/s²": "m/s2", "m/s/s": "m/s2", "m s-2": "m/s2",
    "m/sec^2": "m/s2", "m/sec2": "m/s2", "mmps2": "mm/s2", "mm/s^2": "mm/s2", "mm/s²": "mm/s2",
    "cm/s^2": "cm/s2", "gal": "cm/s2", "gn": "g", "g0": "g", "gs": "g", "g's": "g",
    "newton": "N", "newtons": "N", "kilonewton": "kN", "kilonewtons": "kN", "kgf": "kgf",
    "lb": "lbf", "lbs": "lbf", "pascal": "Pa", "pascals": "Pa", "kpa": "kPa", "mpa": "MPa",
    "hpa": "hPa", "bars": "bar", "barg": "bar", "bar(g)": "bar", "psig": "psi",
    "volt": "V", "volts": "V", "v": "V", "millivolt": "mV", "millivolts": "mV", "mv": "mV",
    "watt": "W", "watts": "W", "w": "W", "kw": "kW", "hz": "Hz", "khz": "kHz",
    "deg c": "degC", "°c": "degC", "degc": "degC", "celsius": "degC",
    "-": "1", "": "1", "none": "1", "percent": "%",
}
#: Lower-cased symbol or alias → canonical symbol (no two of pamident's units differ only
#: by case, so "KN", "kpa", "Mpa" are read as kN, kPa, MPa).
_LOOKUP = {**{sym.lower(): sym for sym in UNITS}, **_ALIASES}


def parse_unit(text) -> Unit | None:
    """The :class:`Unit` a unit string names, or None when pamident does not know it.

    Parameters
    ----------
    text : str or None
        A unit as written in a file or on the command line (``"kN"``, ``"m/s^2"``,
        ``"Newtons"``, ``"g"``, ``"Deg C"``); surrounding brackets and spaces are ignored.

    Returns
    -------
    Unit or None
        None for an empty or unknown string (e.g. ``"EU"``, ``"NA"``).
    """
    if text is None:
        return None
    s = str(text).strip().strip("[]()").strip()
    if not s or s.upper() in ("NA", "N/A", "EU"):
        return None
    if s in UNITS:
        return UNITS[s]
    sym = _LOOKUP.get(" ".join(s.lower().split()))
    return UNITS.get(sym) if sym is not None else None


def quantity_of(text) -> str | None:
    """The quantity (``"force"``, ``"time"``, ...) a unit string measures, or None.

    Parameters
    ----------
    text : str or None
        A unit string (see :func:`parse_unit`).
    """
    unit = parse_unit(text)
    return unit.quantity if unit is not None else None


def unit_factor(from_unit, to_unit) -> float:
    """Factor that turns values in ``from_unit`` into values in ``to_unit``.

    Parameters
    ----------
    from_unit, to_unit : str or Unit
        Unit strings (see :func:`parse_unit`) or :class:`Unit` objects.

    Returns
    -------
    float
        ``unit_factor("kN", "N") == 1000``.

    Raises
    ------
    pamident.errors.UsageError
        An unknown unit, or units of different quantities (``g`` → ``mm``).
    """
    from pamident.errors import UsageError

    units = []
    for text in (from_unit, to_unit):
        unit = text if isinstance(text, Unit) else parse_unit(text)
        if unit is None:
            known = ", ".join(sorted(UNITS))
            raise UsageError(f"unknown unit {str(text)!r}; pamident knows {known}")
        units.append(unit)
    a, b = units
    if a.quantity != b.quantity:
        raise UsageError(f"cannot convert {a.symbol} ({a.quantity}) to {b.symbol} ({b.quantity})")
    return a.si / b.si


def convert(values, from_unit, to_unit):
    """``values`` in ``from_unit`` expressed in ``to_unit`` (arrays stay arrays).

    Parameters
    ----------
    values : float or array_like
        The numbers.
    from_unit, to_unit : str or Unit
        See :func:`unit_factor`.
    """
    import numpy as np

    factor = unit_factor(from_unit, to_unit)
    out = np.asarray(values, dtype=float) * factor
    return out if out.ndim else float(out)

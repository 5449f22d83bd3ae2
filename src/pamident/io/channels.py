"""A recording's own channels, and how they become pamident's columns.

A file written by LabVIEW, NI DAQ or a MATLAB script names its channels as the lab did
(``Dev1/ai0``, ``Excitation (Trigger)``, ``F``, ``acc_g``) and gives units where it can
(TDMS ``unit_string``, LVM ``Y_Unit_Label``, a unit suffix in a MATLAB field name).
pamident's readers need their own columns (``time_s``, ``platform_acc_mps2``,
``force_N``, ...), whose names carry the unit. This module

* knows those columns and their units (:data:`COLUMN_UNITS`, ``column_unit``),
* reads a unit from a name suffix (``split_unit_suffix``: ``force_kN`` → ``force``, kN),
* applies a user's mapping and unit declarations to a loaded table (:class:`ChannelMap`,
  :func:`apply_channel_map`), converting values onto the column's unit, and
* proposes a mapping for a file it has not seen (:func:`propose_mapping`), for ``check``.

The mapping is ``{COLUMN: CHANNEL}``: the pamident column on the left, the file's channel
on the right, as the command line's ``--map COLUMN=CHANNEL``. Unit declarations are
``{NAME: unit}`` where NAME is a column (``force_N``), its stem (``force``) or the file's
channel name, as ``--unit force=kN``.
"""

from __future__ import annotations

import difflib
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError
from pamident.io.timeseries import COLUMNS
from pamident.units import UNITS, Unit, parse_unit, unit_factor

__all__ = ["COLUMN_UNITS", "ChannelInfo", "ChannelMap", "column_unit", "column_stem",
           "split_unit_suffix", "apply_channel_map", "propose_mapping", "warn_conversions"]

# Unit suffixes of pamident's column names (the name says the unit: time_s, force_N).
_SUFFIX_UNITS = {"s": "s", "ms": "ms", "mps2": "m/s2", "mmps2": "mm/s2", "g": "g",
                 "mps": "m/s", "mmps": "mm/s", "mm": "mm", "m": "m", "um": "um",
                 "bar": "bar", "kPa": "kPa", "kpa": "kPa", "MPa": "MPa", "Pa": "Pa",
                 "psi": "psi", "mbar": "mbar", "N": "N", "kN": "kN", "daN": "daN",
                 "V": "V", "mV": "mV", "W": "W", "kW": "kW", "Hz": "Hz"}


def _column_units() -> dict[str, str | None]:
    names = [*COLUMNS, "pressure_bar", "displacement_mm", "force_N", "velocity_mps"]
    out = {}
    for name in names:
        stem, unit = split_unit_suffix(name)
        out[name] = unit.symbol if unit is not None else None
    out.update({"muscle": None, "branch": None})
    return out


def split_unit_suffix(name: str) -> tuple[str, Unit | None]:
    """Split a unit suffix off a channel or column name.

    Parameters
    ----------
    name : str
        ``force_kN``, ``time_ms``, ``platform_acc_mps2``, ``p1_bar``, ``acc_g``.

    Returns
    -------
    stem : str
        The name without the suffix (the whole name when there is none).
    unit : Unit or None
        The unit the suffix names.
    """
    m = re.match(r"^(.*\w)_([A-Za-z]+\d?)$", str(name))
    if m and m.group(2) in _SUFFIX_UNITS:
        return m.group(1), UNITS[_SUFFIX_UNITS[m.group(2)]]
    return str(name), None


#: pamident column → unit symbol its values are in (None: text or a code).
COLUMN_UNITS: dict[str, str | None] = _column_units()


def column_unit(column: str) -> Unit | None:
    """The unit of a pamident column (``force_N`` → N), None for text/unknown columns.

    Parameters
    ----------
    column : str
        A column name.
    """
    sym = COLUMN_UNITS.get(column)
    return UNITS[sym] if sym else None


def column_stem(column: str) -> str:
    """The short name of a column, as ``--unit`` takes it (``force_N`` → ``force``).

    Parameters
    ----------
    column : str
        A column name.
    """
    return split_unit_suffix(column)[0]


@dataclass(frozen=True)
class ChannelInfo:
    """One channel of a recording, as the file describes it.

    Parameters
    ----------
    name : str
        The file's own name (TDMS channel, LVM column heading, MAT variable or field).
    unit : str or None
        The unit the file gives (None: not given).
    fs_Hz : float or None
        Sampling rate [Hz] when the file gives one (waveform increment, ``Delta_X``, a
        rate scalar beside MATLAB vectors).
    samples : int
        Number of values.
    group : str or None
        TDMS group, LVM segment or MAT variable holding the channel.
    """

    name: str
    unit: str | None = None
    fs_Hz: float | None = None
    samples: int = 0
    group: str | None = None

    def to_dict(self) -> dict:
        """JSON-ready dict (``name``, ``unit``, ``fs_Hz``, ``samples``, ``group``)."""
        return {"name": self.name, "unit": self.unit, "fs_Hz": self.fs_Hz,
                "samples": int(self.samples), "group": self.group}


@dataclass(frozen=True)
class ChannelMap:
    """A user's naming of a file's channels and declaration of their units.

    Parameters
    ----------
    columns : mapping of str to str
        ``{COLUMN: CHANNEL}``: the pamident column each file channel becomes
        (``{"platform_acc_mps2": "Dev1/ai0"}``).
    units : mapping of str to str
        ``{NAME: unit}``: the unit the values of NAME are in, NAME a pamident column
        (``force_N``), its stem (``force``) or a file channel (``Dev1/ai0``).

    Examples
    --------
    >>> cmap = ChannelMap({"platform_acc_mps2": "Dev1/ai0"}, {"Dev1/ai0": "g"})
    >>> cmap.columns["platform_acc_mps2"], cmap.units["Dev1/ai0"]
    ('Dev1/ai0', 'g')
    """

    columns: Mapping[str, str] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def parse(cls, maps=(), units=()) -> ChannelMap:
        """Build from command-line items ``COLUMN=CHANNEL`` and ``NAME=UNIT``.

        Parameters
        ----------
        maps : iterable of str
            ``--map`` items.
        units : iterable of str
            ``--unit`` items.
        """
        def pairs(items, what):
            out = {}
            for item in items or ():
                key, sep, value = str(item).partition("=")
                if not sep or not key.strip() or not value.strip():
                    raise UsageError(f"{what} takes NAME=VALUE, got {item!r}")
                out[key.strip()] = value.strip()
            return out

        return cls(pairs(maps, "--map"), pairs(units, "--unit"))

    def __post_init__(self):
        object.__setattr__(self, "columns", dict(self.columns or {}))
        object.__setattr__(self, "units", dict(self.units or {}))
        known = set(COLUMN_UNITS)
        for col, channel in self.columns.items():
            if not isinstance(channel, str) or not channel:
                raise UsageError(f"map: {col} must name a channel of the file, got {channel!r}")
            if col not in known:
                close = difflib.get_close_matches(col, known, n=3)
                hint = f" (did you mean {', '.join(close)}?)" if close else ""
                raise UsageError(f"map: {col!r} is not a pamident column{hint}; columns are "
                                 f"{', '.join(sorted(known))}")
        dup = [ch for ch in set(self.columns.values())
               if list(self.columns.values()).count(ch) > 1]
        if dup:
            raise UsageError(f"map: channel {dup[0]!r} is mapped onto more than one column")
        for name, unit in self.units.items():
            if parse_unit(unit) is None:
                raise UsageError(f"unit for {name}: {unit!r} is not a unit pamident knows "
                                 f"({', '.join(sorted(UNITS))})")

    def __bool__(self) -> bool:
        return bool(self.columns or self.units)

    def wanted_channels(self) -> list[str]:
        """The file channels this map names (a reader can load just these)."""
        return list(self.columns.values())


def _declared_unit(cmap: ChannelMap, column: str, channel: str) -> str | None:
    for key in (column, column_stem(column), channel):
        if key in cmap.units:
            return cmap.units[key]
    return None


def apply_channel_map(frame, cmap: ChannelMap | None = None, source: str = "table"):
    """Rename a loaded table's channels onto pamident columns and convert their units.

    Parameters
    ----------
    frame : pandas.DataFrame
        A table as a reader returns it (the file's own channel names);
        ``frame.attrs["units"]`` may hold ``{channel: unit}`` from the file.
    cmap : ChannelMap, optional
        The user's mapping and unit declarations.
    source : str
        Named in messages (the file path).

    Returns
    -------
    pandas.DataFrame
        The table with pamident column names, values in each column's unit.
        ``attrs["conversions"]`` lists what was converted (``"force_N: kN → N × 1000"``),
        ``attrs["declared"]`` the columns whose unit the user declared, and
        ``attrs["sources"]`` the file channel behind each renamed column.

    Raises
    ------
    DataError
        A mapped channel is not in the file, a mapped column clashes with another
        channel, or a unit belongs to another quantity (a ``V`` channel mapped onto
        ``force_N``) or is unknown to pamident.
    """
    cmap = cmap or ChannelMap()
    file_units = dict(frame.attrs.get("units", {}))
    names = [str(c) for c in frame.columns]
    rename: dict[str, str] = {}
    for col, channel in cmap.columns.items():
        if channel not in names:
            close = difflib.get_close_matches(channel, names, n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            listed = ", ".join(map(repr, names[:12])) + (" ..." if len(names) > 12 else "")
            raise DataError(f"{source}: no channel {channel!r} to map onto {col}{hint} "
                            f"(channels: {listed})")
        rename[channel] = col
    # Channels named "<column stem>_<unit>" (force_kN, time_ms) become that column.
    taken = set(rename.values()) | (set(names) - set(rename))
    for name in names:
        if name in rename or name in COLUMN_UNITS:
            continue
        stem, suffix = split_unit_suffix(name)
        column = next((c for c in COLUMN_UNITS if column_stem(c) == stem
                       and (cu := column_unit(c)) is not None and suffix is not None
                       and cu.quantity == suffix.quantity), None)
        if column is not None and suffix is not None and column not in taken:
            rename[name] = column
            taken.add(column)
            file_units.setdefault(name, suffix.symbol)
    clash = [c for c in set(rename.values()) if c in names and c not in rename]
    if clash:
        raise DataError(f"{source}: the file already has a channel {clash[0]!r}; map it away "
                        f"or map another channel onto a different column")
    out = frame.rename(columns=rename) if rename else frame
    sources = {new: old for old, new in rename.items()}
    conversions, declared = [], []
    for col in list(out.columns):
        col = str(col)
        target = column_unit(col)
        if target is None:
            continue
        channel = sources.get(col, col)
        given = _declared_unit(cmap, col, channel)
        origin = "declared"
        if given is None:
            given, origin = file_units.get(channel), "the file"
        else:
            declared.append(col)
        if given is None or str(given).strip() == "":
            continue
        unit = parse_unit(given)
        if unit is None:
            raise DataError(f"{source}: {_who(col, channel)} has unit {given!r}, which pamident "
                            f"does not know; pass --unit {column_stem(col)}={target.symbol} "
                            f"(or the unit it is in)")
        if unit.quantity != target.quantity:
            raise DataError(f"{source}: {_who(col, channel)} is in {given} ({unit.quantity}), "
                            f"not {target.quantity}; {col} needs {target.symbol}"
                            + (" — convert with the sensor's sensitivity first"
                               if unit.quantity == "voltage" else ""))
        factor = unit_factor(unit, target)
        if factor != 1.0:
            values = np.asarray(out[col], dtype=float) * factor
            if not np.all(np.isfinite(values[np.isfinite(np.asarray(out[col], dtype=float))])):
                raise DataError(f"{source}: {col} overflows when converted from {unit.symbol} "
                                f"to {target.symbol}")
            out[col] = values
            conversions.append(f"{col}: {unit.symbol} → {target.symbol} × {factor:g} "
                               f"(unit from {origin})")
    if out is frame:
        out = frame.copy(deep=False)
    out.attrs.update(frame.attrs)
    out.attrs["units"] = {sources.get(str(c), str(c)): file_units.get(sources.get(str(c), str(c)))
                          for c in out.columns if file_units.get(sources.get(str(c), str(c)))}
    out.attrs["conversions"] = conversions
    out.attrs["declared"] = declared
    out.attrs["sources"] = sources
    if frame.attrs.get("first_line") is not None:
        out.attrs["first_line"] = frame.attrs["first_line"]
    return out


def _who(col: str, channel: str) -> str:
    return col if col == channel else f"channel {channel!r} (mapped onto {col})"


# -- proposing a mapping ---------------------------------------------------------------
#: Words in a channel name that tell which side of the suspension an accelerometer is on.
_PLATFORM_WORDS = ("platform", "floor", "base", "input", "excit", "shaker", "table", "cab")
_BODY_WORDS = ("body", "seat", "mass", "output", "response", "top", "occupant", "cushion")


def _words(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", " ", name.lower())


def propose_mapping(channels, have_time: bool = False) -> dict:
    """Propose which of a file's channels become which pamident columns.

    Parameters
    ----------
    channels : iterable of ChannelInfo
        The file's channels with their units (from :func:`~pamident.io.recordings.describe`).
    have_time : bool
        True when the file gives a time axis another way (waveform increment, ``Delta_X``,
        a rate scalar): no time channel is then proposed.

    Returns
    -------
    dict
        ``{"map": {COLUMN: CHANNEL}, "units": {COLUMN: unit}, "unassigned": [CHANNEL, ...],
        "notes": [str, ...]}``. Only confident guesses are in ``map``: a name that is a
        pamident column or ``<stem>_<unit>`` of one, or a unit of the column's quantity with
        a name saying which column (``seat``/``platform``, ``p1``/``p2``). The rest is in
        ``unassigned`` for the user to name with ``--map``.
    """
    channels = list(channels)
    out: dict = {"map": {}, "units": {}, "unassigned": [], "notes": []}
    taken: set[str] = set()

    def take(col, ch, unit=None):
        if col in taken:
            return False
        taken.add(col)
        out["map"][col] = ch.name
        u = parse_unit(unit) if unit else None
        if u is not None and (cu := column_unit(col)) is not None and u.symbol != cu.symbol:
            out["units"][col] = u.symbol
        return True

    rest = []
    for ch in channels:
        stem, suffix = split_unit_suffix(ch.name)
        if ch.name in COLUMN_UNITS:
            take(ch.name, ch, ch.unit)
            continue
        target = next((c for c in COLUMN_UNITS if column_stem(c) == stem and suffix is not None
                       and (cu := column_unit(c)) is not None
                       and cu.quantity == suffix.quantity), None)
        if target is not None and suffix is not None and take(target, ch, suffix.symbol):
            continue
        rest.append(ch)
    leftover = []
    accelerations = []
    for ch in rest:
        unit = parse_unit(ch.unit)
        q = unit.quantity if unit is not None else None
        w = _words(ch.name)
        if q == "time" or (q is None and w.strip() in ("t", "time", "x value", "zeit", "tempo")):
            if not have_time and take("time_s", ch, ch.unit):
                continue
        elif q == "acceleration" or (q is None and re.search(r"\bacc|accel", w)):
            accelerations.append(ch)
            continue
        elif q == "length" or re.search(r"\b(disp|stroke|travel|lvdt|z)\b", w):
            if take("displacement_mm", ch, ch.unit):
                continue
        elif q == "force" or re.search(r"\b(force|load|f)\b", w):
            if take("force_N", ch, ch.unit):
                continue
        elif q == "pressure" or re.search(r"\b(p|press|pressure)\s*([12])?\b", w):
            m = re.search(r"([12])\b", w)
            col = f"p{m.group(1)}_bar" if m else "pressure_bar"
            if take(col, ch, ch.unit):
                continue
        elif q == "velocity" and take("velocity_mps", ch, ch.unit):
            continue
        leftover.append(ch)
    for ch in accelerations:
        w = _words(ch.name)
        side = ("platform_acc_mps2" if any(k in w for k in _PLATFORM_WORDS) else
                "body_acc_mps2" if any(k in w for k in _BODY_WORDS) else None)
        if side is None or not take(side, ch, ch.unit):
            leftover.append(ch)
    if len(accelerations) == 2 and not ({"platform_acc_mps2", "body_acc_mps2"} & taken):
        a, b = accelerations
        out["notes"].append(f"two accelerations, {a.name!r} and {b.name!r}: say which is the "
                            "platform and which the seat with --map platform_acc_mps2=... "
                            "--map body_acc_mps2=...")
    out["unassigned"] = [ch.name for ch in leftover]
    for ch in channels:
        if ch.name in out["map"].values() and parse_unit(ch.unit) is None and ch.unit:
            out["notes"].append(f"{ch.name!r} has unit {ch.unit!r}, unknown to pamident: "
                                "declare it with --unit")
    return out


def warn_conversions(frame, source: str) -> None:
    """Emit one :class:`~pamident.errors.DataWarning` per conversion made on the file's word for the unit.

    Conversions the user declared (``units=``) are not announced: they were asked for.

    Parameters
    ----------
    frame : pandas.DataFrame
        A table from :func:`apply_channel_map`.
    source : str
        Named in the message.
    """
    for text in frame.attrs.get("conversions", ()):
        if text.endswith("(unit from the file)"):
            warnings.warn(f"{source}: converted {text}", DataWarning, stacklevel=3)

"""NI TDMS files (LabVIEW, NI DAQmx, VeriStand), read with npTDMS [1]_.

A TDMS file holds groups of channels; each channel carries properties: the unit
(``unit_string``), and for a waveform its timing (``wf_increment`` [s], ``wf_start_offset``
[s], ``wf_start_time``). Real files mix channels that are not waveforms — digital lines,
counters, a time-stamp channel — and groups of different rates (a fast acquisition group
beside a decimated one). This reader:

* reads one group: the one asked for (``group=``), else the first holding the channels
  the caller needs, else the first with data; a channel of another group can be named
  ``"group/channel"`` and is then read with it;
* gives the table a time axis from the waveform timing
  (``wf_start_offset + k·wf_increment``) or from a time channel of the group (seconds, or
  TDMS time stamps made relative to the first), never through npTDMS's ``time_track()``
  (a bare ``KeyError`` for channels without waveform properties);
* keeps channels of one rate: channels of another rate than those needed are listed in
  the metadata, or resampled onto the fastest clock on request (``resample=True``, linear
  interpolation — it adds nothing above the slower channel's Nyquist frequency);
* reads digital (bool) and integer channels as float, DAQmx raw data scaled by npTDMS;
* turns every npTDMS failure into one :class:`~pamident.errors.DataError` line.

References
----------
.. [1] npTDMS documentation, https://nptdms.readthedocs.io; National Instruments, "The
   NI TDMS File Format", NI white paper 3727.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import DataError, RunError
from pamident.io.channels import ChannelInfo

__all__ = ["read_tdms", "TIME_CHANNEL_NAMES"]

#: Channel names (lower case) taken as the time axis of a group that is not a waveform.
TIME_CHANNEL_NAMES = ("time", "time_s", "t", "timestamp", "time stamp", "zeit", "x_value")


def _text(value) -> str:
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    if isinstance(value, np.generic):
        value = value.item()
    return " ".join(str(value).split())


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().strip("'\"")
    return text.splitlines()[0] if text else exc.__class__.__name__


def _open(path: Path):
    try:
        from nptdms import TdmsFile
    except ImportError:  # pragma: no cover - npTDMS is in the pinned environment
        raise RunError(f"{path}: reading .tdms files needs the npTDMS package "
                       "(pip install npTDMS)") from None
    log = logging.getLogger("nptdms")
    level = log.level
    log.setLevel(logging.ERROR)  # its warnings on damaged files would print around our one line
    try:
        return TdmsFile.read(path)
    except MemoryError:
        raise DataError(f"{path}: the TDMS file claims more data than fits in memory; "
                        "it is damaged or truncated") from None
    except Exception as exc:  # npTDMS raises ValueError/KeyError/struct.error/EOFError on bad bytes
        raise DataError(f"{path}: not a readable TDMS file ({_first_line(exc)})") from None
    finally:
        log.setLevel(level)


def _timing(ch):
    """(increment [s], start offset [s]) of a waveform channel, or None."""
    props = ch.properties
    inc = props.get("wf_increment")
    try:
        inc = float(inc)
    except (TypeError, ValueError):
        return None
    if not (np.isfinite(inc) and inc > 0):
        return None
    try:
        start = float(props.get("wf_start_offset", 0.0) or 0.0)
    except (TypeError, ValueError):
        start = 0.0
    return inc, start


def _values(path, ch) -> np.ndarray:
    try:
        data = np.asarray(ch[:])
    except Exception as exc:  # DAQmx scaling or a truncated segment
        raise DataError(f"{path}: channel {ch.name!r} of group {ch.group_name!r} cannot be "
                        f"read ({_first_line(exc)})") from None
    if data.dtype.kind == "M":  # TDMS time stamps → seconds after the first
        ns = data.astype("datetime64[ns]").astype(np.int64)
        return (ns - ns[0]) * 1e-9 if ns.size else ns.astype(float)
    if data.dtype.kind in "biu":
        return data.astype(float)
    return data


def _is_time_channel(ch) -> bool:
    unit = str(ch.properties.get("unit_string", "")).strip().lower()
    name = ch.name.strip().lower()
    return name in TIME_CHANNEL_NAMES or (unit in ("s", "sec", "seconds") and "time" in name) \
        or str(getattr(ch, "dtype", "")).startswith("datetime64")


def read_tdms(path, *, group=None, wanted=(), resample: bool = False):
    """Read one group of a TDMS file into a table of its channels.

    Parameters
    ----------
    path : path-like
        The ``.tdms`` file.
    group : str, optional
        The group to read (default: the first holding every ``wanted`` channel, else the
        first with data).
    wanted : iterable of str
        Channel names the caller needs (``"channel"`` or ``"group/channel"``).
    resample : bool
        Bring channels of slower rates onto the fastest clock by linear interpolation
        instead of leaving them out.

    Returns
    -------
    meta : dict of str
        File and group properties, ``tdms_group``, channel properties as
        ``"<channel>.<property>"``, and notes on channels left out.
    frame : pandas.DataFrame
        One column per channel of the common rate, ``time_s`` first when the timing is
        known. ``attrs``: ``units`` (``unit_string``), ``channels``, ``fs_Hz``, ``groups``.
    """
    path = Path(path)
    tdms = _open(path)
    try:
        groups = [g for g in tdms.groups()]
        by_group = {g.name: {c.name: c for c in g.channels()} for g in groups}
    except Exception as exc:
        raise DataError(f"{path}: not a readable TDMS file ({_first_line(exc)})") from None
    wanted = list(wanted)
    grp = _choose_group(path, groups, by_group, group, wanted)
    chans = dict(by_group[grp.name])
    for w in wanted:  # "group/channel" names reach into another group
        g, sep, c = w.partition("/")
        if sep and w not in chans and g in by_group and c in by_group[g]:
            chans[w] = by_group[g][c]
    meta = {str(k): _text(v) for k, v in tdms.properties.items()}
    meta.update({str(k): _text(v) for k, v in grp.properties.items()})
    meta["tdms_group"] = grp.name
    if len(groups) > 1:
        meta["tdms_groups"] = ", ".join(f"{g.name} ({len(by_group[g.name])} channels)"
                                        for g in groups)
    infos, series, units = [], {}, {}
    time_channel = None
    for name, ch in chans.items():
        for k, v in ch.properties.items():
            meta[f"{name}.{k}"] = _text(v)
        values = _values(path, ch)
        timing = _timing(ch)
        unit = _text(ch.properties.get("unit_string", "")) or None
        fs = 1.0 / timing[0] if timing else None
        infos.append(ChannelInfo(name, unit, fs, int(values.size), ch.group_name))
        if values.size == 0:
            meta[f"{name}.note"] = "no values (not a column)"
            continue
        if time_channel is None and timing is None and _is_time_channel(ch):
            time_channel = name
        series[name] = (values, timing)
        if unit:
            units[name] = unit
    frame, notes, fs = _common_clock(path, series, wanted, time_channel, resample)
    meta.update(notes)
    if time_channel in units and "time_s" in frame.columns and time_channel not in frame.columns:
        units["time_s"] = units.pop(time_channel)
    frame.attrs.update({"units": units, "channels": infos, "fs_Hz": fs,
                        "groups": [g.name for g in groups]})
    return meta, frame


def _choose_group(path, groups, by_group, group, wanted):
    if group is not None:
        for g in groups:
            if g.name == group:
                return g
        names = ", ".join(repr(g.name) for g in groups) or "none"
        raise DataError(f"{path}: has no TDMS group {group!r} (groups: {names})")
    with_data = [g for g in groups if by_group[g.name]]
    if not with_data:
        raise DataError(f"{path}: the TDMS file has no channels")
    plain = [w for w in wanted if "/" not in w or w.split("/", 1)[0] not in by_group]
    if plain:
        holding = [g for g in with_data if all(w in by_group[g.name] for w in plain)]
        if holding:
            return holding[0]
        some = [g for g in with_data if any(w in by_group[g.name] for w in plain)]
        if some:
            return max(some, key=lambda g: sum(w in by_group[g.name] for w in plain))
    return with_data[0]


def _common_clock(path, series, wanted, time_channel, resample):
    """Columns sharing one clock; (frame, notes, fs)."""
    import pandas as pd

    notes: dict[str, str] = {}
    if not series:
        return pd.DataFrame(), notes, None
    # per channel ((rate, start) or None, length)
    key: dict[str, tuple[Any, int]] = {
        n: ((round(1.0 / tm[0], 9), round(tm[1], 12)) if tm else None, v.size)
        for n, (v, tm) in series.items()}
    need = [w for w in wanted if w in series]
    # The reference clock: that of the needed channels, else the most common one.
    pool = need or list(series)
    if time_channel is not None and not need:
        pool = [n for n in series if key[n][1] == series[time_channel][0].size]
    counts: dict = {}
    for n in pool:
        counts[key[n]] = counts.get(key[n], 0) + 1
    ref = max(counts, key=lambda k: (counts[k], k[1]))
    if need and len({key[n] for n in need}) > 1 and not resample:
        described = "; ".join(f"{n}: {_rate_text(key[n])}" for n in need)
        raise DataError(f"{path}: the channels asked for have different rates or lengths "
                        f"({described}); read them separately, or resample on request "
                        "(resample=True)")
    if resample:
        timed = {n: key[n] for n in series if key[n][0] is not None}
        if need and all(key[n][0] is not None for n in need):
            ref = max((key[n] for n in need), key=lambda k: k[0][0])
        elif timed:
            ref = max(timed.values(), key=lambda k: k[0][0])
    (clock, n_rows) = ref
    cols: dict[str, np.ndarray] = {}
    t_ref = None
    if clock is not None:
        fs, start = clock
        t_ref = start + np.arange(n_rows) / fs
    for name, (values, timing) in series.items():
        # a channel without timing of the table's length (a digital line of the same
        # task) shares the clock as far as the file tells
        if key[name] == ref or (timing is None and values.size == n_rows):
            cols[name] = values
        elif resample and timing is not None and t_ref is not None and values.dtype.kind == "f":
            t = timing[1] + np.arange(values.size) * timing[0]
            cols[name] = np.interp(t_ref, t, values, left=np.nan, right=np.nan)
            notes[f"{name}.resampled"] = (f"from {_rate_text(key[name])} onto "
                                          f"{_rate_text(ref)} (linear interpolation)")
        else:
            notes[f"{name}.note"] = (f"{_rate_text(key[name])}; not a column: the table "
                                     f"is {_rate_text(ref)}")
    frame = pd.DataFrame(cols)
    fs_out = None
    if clock is not None and "time_s" not in frame.columns:
        fs_out = clock[0]
        frame.insert(0, "time_s", t_ref)
    elif time_channel is not None and time_channel in frame.columns and "time_s" not in frame.columns:
        frame = frame.rename(columns={time_channel: "time_s"})
    return frame, notes, fs_out


def _rate_text(key) -> str:
    clock, n = key
    if clock is None:
        return f"{n} values, no waveform timing"
    return f"{n} values at {clock[0]:.6g} Hz"

"""MATLAB ``.mat`` files as lab scripts save them: vectors, 2-D arrays, structs, v7.3.

What a MATLAB user's file holds, and how it becomes a table:

* **vectors** of one length (``save(f, 't', 'acc', 'force')``): one column each;
* a **2-D array** of samples × channels (``data = [t acc force]``, or channels ×
  samples, transposed): one column per channel, named ``NAME_1``, ``NAME_2``, ... (1-based,
  as MATLAB counts) or as ``columns=[...]`` names them;
* a **struct** (``rec.t``, ``rec.acc``, nested ``rec.sensors.acc``): its fields, named by
  their last part when that is unique, else by the dotted path; a struct array ``s(k)``
  is chosen by ``variable="s(2)"``;
* a **rate scalar** beside them (``fs``, ``Fs``, ``sample_rate``, ... [Hz]; or ``dt``,
  ``Ts``, ... [s]; a unit suffix ``dt_ms`` is honoured) gives the time axis when no time
  vector (``t``, ``time``) is there;
* **v7.3** files (HDF5 behind a 512-byte MATLAB header) are read with h5py [2]_, arrays
  transposed back to MATLAB's column-major shape, ``char`` as text;
* MATLAB **table**, timetable, string and other class objects are MCOS opaque data that
  neither SciPy nor pamident can decode: they are named as unreadable together with the
  variables that can be read.

When a file holds several tables (two structs, a struct and a matrix), the one holding
the columns asked for is read, or the one ``variable=`` names; otherwise the reader says
which there are. Scalars and text go into the metadata. The layouts follow the MAT-file
format [1]_ and, for v7.3 files, HDF5 [2]_.

References
----------
.. [1] SciPy, ``scipy.io.loadmat``; The MathWorks, "MAT-File Format" (Version 7, 2021).
.. [2] The MathWorks, "MAT-File Versions" (v7.3 uses HDF5); h5py documentation,
   https://docs.h5py.org
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import DataError, RunError
from pamident.io.channels import ChannelInfo, split_unit_suffix
from pamident.units import unit_factor

__all__ = ["read_mat", "RATE_NAMES", "STEP_NAMES", "TIME_NAMES"]

#: Scalar names (lower case, underscores dropped) holding a sampling rate [Hz].
RATE_NAMES = ("fs", "fsamp", "samplerate", "samplingrate", "samplingfrequency", "srate",
              "rate", "sr", "fsample", "samplefreq", "fshz")
#: Scalar names (lower case, underscores dropped) holding a sampling interval [s].
STEP_NAMES = ("dt", "ts", "deltat", "deltax", "sampletime", "samplinginterval",
              "sampleinterval", "tsample", "dts")
#: Vector names (lower case) taken as the time axis.
TIME_NAMES = ("t", "time", "tt", "timevec", "timevector", "time_s", "t_s")

#: MATLAB classes stored as MCOS objects (opaque to SciPy and pamident).
_OBJECT_HINT = ("save its columns as plain variables, e.g. s = table2struct(T, "
                "'ToScalar', true); save(FILE, '-struct', 's'), or writetable(T, 'x.csv')")


@dataclass
class _Opaque:
    """A MATLAB class object that cannot be decoded (table, timetable, string, ...)."""

    classname: str


@dataclass
class _Table:
    """A candidate table: its columns, the scalars beside it, and how to name it."""

    name: str
    what: str
    columns: dict
    scalars: dict


# -- reading the file into a tree ------------------------------------------------------
def _is_v73(path: Path) -> bool:
    head = path.read_bytes()[:128] if path.stat().st_size < 1 << 20 else open(path, "rb").read(128)
    return len(head) == 128 and head[124:126] in (b"\x00\x02", b"\x02\x00") and \
        head[:6] == b"MATLAB"


def _isolated(load, path, **kwargs):
    """``load(path, **kwargs)`` in a forked child process, its result passed back pickled.

    SciPy's MAT v5 reader is compiled code, and some malformed files crash it — the whole
    process, with a segmentation fault (found by tests/test_readers_fuzz.py). In a child,
    a crash becomes one line saying the file is unreadable; a result costs one copy of
    the arrays through a pipe. Where there is no fork (Windows) the reader runs here.
    """
    import os
    import pickle

    if not hasattr(os, "fork"):
        return load(path, **kwargs)
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child (coverage does not follow it)
        try:
            os.close(read_end)
            try:
                outcome: tuple = ("ok", load(path, **kwargs))
            except Exception as exc:
                outcome = ("raised", exc.__class__.__name__, str(exc))
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL))
        finally:
            os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as pipe:
        payload = pipe.read()
    _, status = os.waitpid(pid, 0)
    if not payload:
        how = (f"signal {os.WTERMSIG(status)}" if os.WIFSIGNALED(status)
               else f"exit status {os.WEXITSTATUS(status)}")
        raise ValueError(f"the MAT reader crashed on it ({how})")
    outcome = pickle.loads(payload)
    if outcome[0] == "ok":
        return outcome[1]
    if outcome[1] == "NotImplementedError":
        raise NotImplementedError(outcome[2])
    raise ValueError(outcome[2] or outcome[1])


def _load_v5(path: Path) -> dict:
    import scipy.io
    from scipy.io.matlab import MatlabFunction, MatlabObject, MatlabOpaque, mat_struct

    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # duplicate 'None' names of MCOS objects
            raw = _isolated(scipy.io.loadmat, path, squeeze_me=False,
                            struct_as_record=False, chars_as_strings=True)
    except NotImplementedError:  # pragma: no cover - v7.3 is detected before
        raise DataError(f"{path}: a MATLAB v7.3 file SciPy cannot read") from None
    except Exception as exc:  # scipy raises ValueError/TypeError/OSError on foreign bytes
        first = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise DataError(f"{path}: not a readable MATLAB .mat file ({first})") from None

    def node(v):
        if isinstance(v, mat_struct):
            return {f: node(getattr(v, f)) for f in v._fieldnames}
        if isinstance(v, MatlabOpaque):
            try:
                cls = v[0]["s2"]
                cls = cls.decode("latin-1") if isinstance(cls, bytes) else str(cls)
            except Exception:
                cls = "object"
            return _Opaque(cls or "object")
        if isinstance(v, (MatlabObject, MatlabFunction)):
            return _Opaque(getattr(v, "classname", None) or "function handle")
        if isinstance(v, np.ndarray) and v.dtype == object:
            if v.size == 1:
                return node(v.reshape(-1)[0])
            items = [node(x) for x in v.reshape(-1, order="F")]
            if all(isinstance(x, dict) for x in items):
                return items  # struct array
            if all(isinstance(x, str) for x in items):
                return np.array(items, dtype=object)
            return ("cell", v.shape)
        if isinstance(v, np.ndarray) and v.dtype.kind == "U":
            if v.size == 1:
                return str(v.reshape(-1)[0]).strip()
            return np.array([s.strip() for s in v.reshape(-1)], dtype=object)
        return v

    tree = {}
    for name, value in raw.items():
        if name.startswith("__"):
            continue
        if isinstance(value, MatlabOpaque):
            try:
                name = value[0]["s0"]
                name = name.decode("latin-1") if isinstance(name, bytes) else str(name)
            except Exception:
                pass
        tree[name] = node(value)
    return tree


def _load_v73(path: Path) -> dict:
    try:
        import h5py
    except ImportError:  # pragma: no cover - h5py is in the pinned environment
        raise RunError(f"{path}: is a MATLAB v7.3 (HDF5) file; reading it needs h5py "
                       "(pip install h5py), or re-save it with save(FILE, VARS..., '-v7')") from None
    try:
        f = h5py.File(path, "r")
    except Exception as exc:
        raise DataError(f"{path}: a MATLAB v7.3 file whose HDF5 part cannot be read "
                        f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__}); "
                        "re-save it in MATLAB with save(FILE, VARS..., '-v7')") from None

    def cls_of(obj):
        c = obj.attrs.get("MATLAB_class", b"")
        return c.decode("latin-1") if isinstance(c, bytes) else str(c)

    def node(obj, depth=0):
        if depth > 20:
            return ("cell", ())
        cls = cls_of(obj)
        if isinstance(obj, h5py.Group):
            if cls not in ("struct", ""):
                return _Opaque(cls)
            return {k: node(obj[k], depth + 1) for k in obj if not k.startswith("#")}
        if "MATLAB_object_decode" in obj.attrs or cls in ("table", "timetable", "string",
                                                           "datetime", "categorical",
                                                           "duration", "containers.Map"):
            return _Opaque(cls or "object")
        if "MATLAB_empty" in obj.attrs and int(np.asarray(obj.attrs["MATLAB_empty"]).reshape(-1)[0]):
            return np.zeros((0, 0))
        data = obj[()]
        if obj.dtype.kind == "O" or cls == "cell":  # object references
            items = [node(f[r], depth + 1) for r in np.asarray(data).reshape(-1)]
            if items and all(isinstance(x, str) for x in items):
                return np.array(items, dtype=object)
            if items and all(isinstance(x, dict) for x in items):
                return items
            return ("cell", np.shape(data))
        arr = np.asarray(data)
        if arr.ndim >= 2:
            arr = arr.T  # HDF5 keeps MATLAB's column-major array reversed
        if cls == "char":
            codes = np.atleast_2d(arr).astype(np.uint32)
            rows = ["".join(map(chr, row)).rstrip("\x00 ") for row in codes]
            return rows[0] if len(rows) == 1 else np.array(rows, dtype=object)
        if cls == "logical":
            arr = arr.astype(bool)
        if arr.dtype.names and {"real", "imag"} <= set(arr.dtype.names):
            arr = arr["real"]
        return arr

    try:
        with f:
            return {k: node(f[k]) for k in f if not k.startswith("#")}
    except DataError:
        raise
    except Exception as exc:
        raise DataError(f"{path}: a MATLAB v7.3 file with data pamident cannot decode "
                        f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


# -- the tree as candidate tables --------------------------------------------------------
def _vector(v):
    """A 1-D column from a MATLAB vector (1×N or N×1), or None."""
    if isinstance(v, np.ndarray) and v.dtype.kind in "biufcO" and v.ndim <= 2 and v.size > 1:
        if v.ndim == 1 or min(v.shape) == 1:
            return np.real(v).reshape(-1) if v.dtype.kind == "c" else v.reshape(-1)
    return None


def _matrix(v):
    """Samples × channels from a 2-D numeric array (transposed when wider than long)."""
    if isinstance(v, np.ndarray) and v.dtype.kind in "biuf" and v.ndim == 2 and min(v.shape) > 1:
        if v.shape[0] == v.shape[1]:
            return None
        return v if v.shape[0] > v.shape[1] else v.T
    return None


def _scalar(v):
    if isinstance(v, np.ndarray) and v.size == 1 and v.dtype.kind in "biuf":
        return float(v.reshape(-1)[0])
    if isinstance(v, (int, float, np.generic)) and not isinstance(v, bool):
        return float(v)
    return None


def _describe(v) -> str:
    if isinstance(v, _Opaque):
        return f"MATLAB {v.classname} object"
    if isinstance(v, dict):
        return f"struct ({', '.join(list(v)[:4])}{', ...' if len(v) > 4 else ''})"
    if isinstance(v, list):
        return f"1x{len(v)} struct array"
    if isinstance(v, tuple):
        return f"{'x'.join(map(str, v[1]))} cell array"
    if isinstance(v, np.ndarray):
        return f"{'x'.join(map(str, v.shape))} {(v.dtype.kind == 'O' and 'text') or 'array'}"
    return type(v).__name__


def _flatten(prefix: str, tree: dict, columns: dict, scalars: dict, extra: dict):
    for key, v in tree.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(v, dict):
            _flatten(path, v, columns, scalars, extra)
        elif _vector(v) is not None:
            columns[path] = _vector(v)
        elif _matrix(v) is not None:
            m = _matrix(v)
            for j in range(m.shape[1]):
                columns[f"{path}_{j + 1}"] = m[:, j]
        elif _scalar(v) is not None or isinstance(v, str):
            scalars[path] = v if isinstance(v, str) else _scalar(v)
        else:
            extra[path] = _describe(v)


def _candidates(tree: dict):
    """Candidate tables of a file, the metadata of the rest, and unreadable objects."""
    tables, meta, opaque = [], {}, []
    top_cols = {}
    top_scalars = {}
    for name, v in tree.items():
        if isinstance(v, _Opaque):
            opaque.append(f"{name} ({v.classname})")
        elif isinstance(v, dict):
            cols: dict[str, Any] = {}
            sc: dict[str, Any] = {}
            extra: dict[str, Any] = {}
            _flatten("", v, cols, sc, extra)
            if cols:
                tables.append(_Table(name, f"struct {name}", cols, sc))
            meta.update({f"{name}.{k}": x for k, x in extra.items()})
            if not cols:
                top_scalars.update({f"{name}.{k}": x for k, x in sc.items()})
        elif isinstance(v, list):
            for k, item in enumerate(v, start=1):
                cols, sc, extra = {}, {}, {}
                _flatten("", item, cols, sc, extra)
                if cols:
                    tables.append(_Table(f"{name}({k})", f"struct {name}({k})", cols, sc))
        elif _vector(v) is not None:
            top_cols[name] = _vector(v)
        elif _matrix(v) is not None:
            m = _matrix(v)
            tables.append(_Table(name, f"{m.shape[0]}x{m.shape[1]} array {name}",
                                 {f"{name}_{j + 1}": m[:, j] for j in range(m.shape[1])}, {}))
        elif _scalar(v) is not None or isinstance(v, str):
            top_scalars[name] = v if isinstance(v, str) else _scalar(v)
        else:
            meta[name] = f"{_describe(v)} (not a column)"
    if top_cols:
        tables.insert(0, _Table("", "the file's vectors", top_cols, {}))
    return tables, top_scalars, meta, opaque


def _leaf_names(columns: dict) -> dict:
    """Dotted paths → last part, where that is unique within the table."""
    leaves = [p.rsplit(".", 1)[-1] for p in columns]
    return {p: (leaf if leaves.count(leaf) == 1 else p) for p, leaf in zip(columns, leaves)}


def _pick(path, tables, variable, wanted, opaque):
    names = "; ".join(f"{t.name or '(vectors)'}: {t.what}" for t in tables)
    if variable is not None:
        var = str(variable)
        for t in tables:
            if t.name == var:
                return t
        for t in tables:  # a field of a struct: variable="rec.sensors"
            sub = {p[len(var) - len(t.name):].lstrip("."): c for p, c in t.columns.items()
                   if t.name and (f"{t.name}.{p}").startswith(var + ".")}
            if sub:
                return _Table(var, f"struct {var}", sub, t.scalars)
        also = f"; unreadable: {', '.join(opaque)}" if opaque else ""
        raise DataError(f"{path}: no table {var!r} in the MATLAB file (tables: "
                        f"{names or 'none'}{also})")
    if len(tables) == 1:
        return tables[0]
    scores = [sum(w in _leaf_names(t.columns).values() or w in t.columns for w in wanted)
              for t in tables]
    best = max(scores) if scores else 0
    if best > 0 and scores.count(best) == 1:
        return tables[scores.index(best)]
    raise DataError(f"{path}: holds several tables ({names}); choose one with "
                    "variable=NAME (--variable NAME)")


def _rate(scalars: dict):
    """(fs [Hz], which scalar) from the scalars beside a table, or (None, None)."""
    for name, value in scalars.items():
        if not isinstance(value, float) or not (np.isfinite(value) and value > 0):
            continue
        leaf = name.rsplit(".", 1)[-1]
        stem, unit = split_unit_suffix(leaf)
        key = stem.lower().replace("_", "")
        full = leaf.lower().replace("_", "")
        if key in RATE_NAMES or full in RATE_NAMES:
            factor = unit_factor(unit, "Hz") if unit is not None and unit.quantity == "frequency" else 1.0
            return value * factor, name
        if key in STEP_NAMES or full in STEP_NAMES:
            factor = unit_factor(unit, "s") if unit is not None and unit.quantity == "time" else 1.0
            return 1.0 / (value * factor), name
    return None, None


def read_mat(path, *, variable=None, columns=None, wanted=()):
    """Read the table a MATLAB file holds (v4–v7 with SciPy, v7.3 with h5py).

    Parameters
    ----------
    path : path-like
        The ``.mat`` file.
    variable : str, optional
        The variable (struct, array; ``"rec.sensors"`` for a nested struct, ``"s(2)"``
        for an element of a struct array) to read, where the file holds several.
    columns : sequence of str, optional
        Names of the columns of a 2-D array, in order (``None`` or ``""`` leaves one
        out).
    wanted : iterable of str
        Column names the caller needs (to choose among several tables).

    Returns
    -------
    meta : dict of str
        Scalars and text of the file, other variables described, unreadable objects.
    frame : pandas.DataFrame
        The columns (``time_s`` from a time vector or a rate scalar when there is one).
        ``attrs``: ``units`` (from name suffixes), ``channels``, ``fs_Hz``.
    """
    path = Path(path)
    tree = _load_v73(path) if _is_v73(path) else _load_v5(path)
    tables, scalars, meta, opaque = _candidates(tree)
    meta = {**{k: _text(v) for k, v in scalars.items()}, **meta}
    if opaque:
        meta["unreadable"] = (f"{', '.join(opaque)}: MATLAB class objects (MCOS opaque "
                              f"data) pamident cannot decode; {_OBJECT_HINT}")
    if not tables:
        readable = ", ".join(k for k in tree if k not in {o.split(" (")[0] for o in opaque})
        if opaque:
            raise DataError(f"{path}: {', '.join(opaque)} cannot be read (MATLAB class objects, "
                            f"MCOS opaque data); readable variables: {readable or 'none'}; "
                            f"{_OBJECT_HINT}")
        raise DataError(f"{path}: holds no table (no vectors, 2-D arrays or structs of "
                        f"vectors; variables: {readable or 'none'})")
    table = _pick(path, tables, variable, list(wanted), opaque)
    cols = dict(table.columns)
    if columns is not None:
        cols = _name_columns(path, table, cols, list(columns))
    named = _leaf_names(cols) if table.name else {p: p for p in cols}
    frame, others = _one_length(cols, named, list(wanted))
    meta.update(others)
    meta.update({f"{table.name}.{k}" if table.name else k: _text(v)
                 for k, v in table.scalars.items()})
    for t in tables:
        if t is not table and t.name:
            meta.setdefault(t.name, f"{t.what} (not read)")
    fs, rate_name = _rate({**table.scalars, **scalars})
    units = {}
    for name in frame.columns:
        stem, unit = split_unit_suffix(name)
        if unit is not None:
            units[name] = unit.symbol
    time_col = next((c for c in frame.columns if str(c).lower() in TIME_NAMES
                     or (split_unit_suffix(str(c))[0].lower() in ("t", "time")
                     and units.get(c) and units[c] in ("s", "ms", "us", "min"))), None)
    if "time_s" not in frame.columns:
        if time_col is not None and str(time_col).lower() in TIME_NAMES:
            frame = frame.rename(columns={time_col: "time_s"})
            if time_col in units:
                units["time_s"] = units.pop(time_col)
        elif time_col is None and fs is not None and len(frame):
            frame.insert(0, "time_s", np.arange(len(frame)) / fs)
            meta["time_s"] = f"from {rate_name} = {scalars.get(rate_name, table.scalars.get(rate_name))}"
    channels = [ChannelInfo(str(c), units.get(c), fs, int(len(frame)), table.name or None)
                for c in frame.columns]
    frame.attrs.update({"units": units, "channels": channels, "fs_Hz": fs})
    return meta, frame


def _name_columns(path, table, cols, names):
    """Rename the columns of a 2-D array by position."""
    if len(names) != len(cols):
        raise DataError(f"{path}: columns= names {len(names)} columns but {table.what} "
                        f"has {len(cols)}")
    return {str(new): v for new, v in zip(names, cols.values()) if new}


def _one_length(cols, named, wanted):
    """The columns of the most common length (that of the wanted ones first)."""
    import pandas as pd

    lengths = {p: len(v) for p, v in cols.items()}
    want = [lengths[p] for p, n in named.items() if n in wanted]
    pool = want or list(lengths.values())
    counts: dict[int, int] = {}
    for n in pool:
        counts[n] = counts.get(n, 0) + 1
    n = max(counts, key=lambda k: (counts[k], k))
    frame = pd.DataFrame({named[p]: _plain(v) for p, v in cols.items() if len(v) == n})
    others = {named[p]: f"vector of {len(v)} values (not a column: the table has {n} rows)"
              for p, v in cols.items() if len(v) != n}
    return frame, others


def _plain(v: np.ndarray) -> np.ndarray:
    if v.dtype.kind in "USO":
        return np.array([x.strip() if isinstance(x, str) else x for x in v.tolist()], dtype=object)
    if v.dtype.kind in "biu":
        return v.astype(float)
    return v


def _text(value) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return f"{value:g}" if abs(value) < 1e6 else str(int(value))
    return " ".join(str(value).split())


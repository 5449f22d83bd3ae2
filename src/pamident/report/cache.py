"""Sharing expensive results between notebooks: a file cache keyed by what was computed.

:func:`cached` memoises a call on disk while the report runner sets :data:`CACHE_ENV` (the
report's ``.cache`` folder; ``pamident report --no-cache`` leaves it unset). The key
(:func:`cache_key`) is a SHA-256 of the function's qualified name, its arguments (the
*contents* of any argument that names an existing file) and the source of the installed
``pamident`` package (:func:`library_fingerprint`), so editing the library or the data
invalidates the entry. Notebooks running in parallel that ask for the same result wait for
each other (a file lock) instead of computing it twice. Entries not used by a successful
build are removed at its end (:func:`prune_cache`).

Entries run no code when they are read: a report folder may come from elsewhere (a CI
artifact, a colleague's copy), and unpickling a crafted file executes it. An entry is a
JSON document (``NAME-KEY.json``) — plain values, results of the result protocol in their
tagged JSON form (:mod:`pamident.results`) — plus, when it holds arrays, an ``.npz`` file
read with ``allow_pickle=False``. The JSON records its key and the sha256 of the arrays, and
both are checked on reading: a corrupt, truncated or foreign entry is recomputed, with a
warning saying so. Values that are neither plain data, arrays nor results are returned
uncached, with a warning.

What is cached in the shipped report: the muscle fit (:func:`pamident.paper.experiment.fitted_muscle`,
used by notebooks 03, 05, 06, 07). What is not: the simulations
(:func:`pamident.paper.experiment.paper_simulations`) — a 180 s run takes ≈ 0.3 s with the numba
kernel while its time series take ≈ 20 MB, so recomputing is cheaper than storing.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from pamident.io.outputs import write_bytes

__all__ = ["CACHE_ENV", "cached", "cache_key", "library_fingerprint", "prune_cache"]

#: Environment variable naming the cache folder used by :func:`cached`.
CACHE_ENV = "PAMIDENT_CACHE"

_LIBRARY_FINGERPRINT: str | None = None


def library_fingerprint() -> str:
    """SHA-256 (hex) of the source of the installed ``pamident`` package.

    Part of every cache key, so results computed by older library code are never reused.
    """
    global _LIBRARY_FINGERPRINT
    if _LIBRARY_FINGERPRINT is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parents[1]  # the pamident package, not report/
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _LIBRARY_FINGERPRINT = h.hexdigest()
    return _LIBRARY_FINGERPRINT


def _feed(h, obj: Any) -> None:
    """Feed a stable description of ``obj`` into the hash ``h``."""
    if isinstance(obj, (str, os.PathLike)):
        p = Path(obj)
        try:
            is_file = len(str(obj)) < 4096 and p.is_file()
        except OSError:
            is_file = False
        if is_file:  # a data file: its contents matter, not where it lives
            h.update(b"file:")
            h.update(hashlib.sha256(p.read_bytes()).digest())
            return
        h.update(b"str:" + str(obj).encode())
        return
    if isinstance(obj, Mapping):
        h.update(b"map{")
        for k in sorted(obj, key=str):
            _feed(h, k)
            _feed(h, obj[k])
        h.update(b"}")
        return
    if isinstance(obj, (list, tuple)):
        h.update(b"seq[")
        for v in obj:
            _feed(h, v)
        h.update(b"]")
        return
    try:
        import numpy as np
        if isinstance(obj, np.ndarray):
            h.update(f"nd{obj.dtype}{obj.shape}".encode())
            h.update(np.ascontiguousarray(obj).tobytes())
            return
    except ImportError:  # pragma: no cover
        pass
    if isinstance(obj, (bool, int, float)) or obj is None:
        h.update(f"{type(obj).__name__}:{obj!r}".encode())
        return
    if hasattr(obj, "to_dict"):  # parameter sets, seats, results: their JSON form
        h.update(f"{type(obj).__module__}.{type(obj).__qualname__}:".encode())
        _feed(h, obj.to_dict())
        return
    h.update(f"repr:{type(obj).__qualname__}:{obj!r}".encode())


def cache_key(func: Callable, args: Sequence = (), kwargs: Mapping | None = None) -> str:
    """The cache key of ``func(*args, **kwargs)`` (see :func:`cached`).

    Parameters
    ----------
    func : callable
        The function; its module and qualified name enter the key.
    args : sequence
        Positional arguments.
    kwargs : mapping, optional
        Keyword arguments.
    """
    h = hashlib.sha256()
    module = getattr(func, "__module__", None) or ""
    h.update(f"{module}.{getattr(func, '__qualname__', repr(func))}".encode())
    h.update(library_fingerprint().encode())
    if module.split(".")[0] != "pamident":
        # a function defined in a notebook: its own source is part of what it computes
        import inspect

        try:
            h.update(inspect.getsource(func).encode())
        except (OSError, TypeError):
            code = getattr(func, "__code__", None)
            h.update(code.co_code if code is not None else repr(func).encode())
    _feed(h, list(args))
    _feed(h, dict(kwargs or {}))
    return h.hexdigest()[:32]


@contextlib.contextmanager
def _locked(path: Path):
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+b") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


#: Version of the entry layout; entries of another version are recomputed.
_ENTRY_VERSION = 1


class _Uncacheable(TypeError):
    """A value the cache cannot store as JSON and arrays."""


def _value_type(spec):
    """The parameter type ``spec`` (a class or its dotted name) if the cache may store it.

    Only pamident's own parameter types are stored by value — muscles, seats and parameter
    sets, which rebuild themselves from their JSON (``from_dict``) — so reading an entry
    can import nothing but pamident modules and call nothing but their validating readers.
    """
    import importlib

    from pamident.muscle.models import Muscle
    from pamident.params import ParamSet
    from pamident.seat.seat import Seat

    if isinstance(spec, str):
        module, _, name = spec.rpartition(".")
        if not module.startswith("pamident.") or "." in name:
            return None
        try:
            spec = getattr(importlib.import_module(module), name)
        except (ImportError, AttributeError):
            return None
    if isinstance(spec, type) and issubclass(spec, (Muscle, Seat, ParamSet)):
        return spec
    return None


def _encode(value: Any, arrays: dict) -> Any:
    """JSON form of ``value``, arrays moved into ``arrays`` (name → ndarray)."""
    import numpy as np

    from pamident.results import Result

    if isinstance(value, Result):
        return {"__result__": _encode(value.to_dict(), arrays)}
    if _value_type(type(value)) is not None:
        cls = type(value)
        return {"__value__": f"{cls.__module__}.{cls.__qualname__}",
                "data": _encode(value.to_dict(), arrays)}
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise _Uncacheable("an array of Python objects")
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {"__ndarray__": name}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (str, bool, int, float)) or value is None:
        return value
    if isinstance(value, Path):
        return {"__path__": str(value)}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v, arrays) for v in value]}
    if isinstance(value, list):
        return [_encode(v, arrays) for v in value]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        if any(k.startswith("__") and k.endswith("__") for k in value):
            raise _Uncacheable("a mapping with a reserved key")
        return {k: _encode(v, arrays) for k, v in value.items()}
    raise _Uncacheable(f"a {type(value).__name__}")


def _decode(doc: Any, arrays) -> Any:
    if isinstance(doc, list):
        return [_decode(v, arrays) for v in doc]
    if not isinstance(doc, dict):
        return doc
    if "__ndarray__" in doc:
        return arrays[doc["__ndarray__"]]
    if "__result__" in doc:
        from pamident.results import load_dict

        return load_dict(_decode(doc["__result__"], arrays))
    if "__value__" in doc:
        cls = _value_type(str(doc["__value__"]))
        if cls is None:
            raise ValueError(f"{doc['__value__']!r} is not a type this cache stores")
        return cls.from_dict(_decode(doc["data"], arrays))
    if "__tuple__" in doc:
        return tuple(_decode(v, arrays) for v in doc["__tuple__"])
    if "__path__" in doc:
        return Path(doc["__path__"])
    return {k: _decode(v, arrays) for k, v in doc.items()}


def _write_entry(path: Path, key: str, value: Any) -> None:
    """Write ``value`` as ``path`` (JSON) and, when it has arrays, ``path.npz``."""
    import numpy as np

    arrays: dict = {}
    doc = _encode(value, arrays)
    npz = None
    if arrays:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        npz = buf.getvalue()
    header = {"pamident_cache": _ENTRY_VERSION, "key": key,
              "arrays_sha256": hashlib.sha256(npz).hexdigest() if npz is not None else None,
              "value": doc}
    text = json.dumps(header, allow_nan=True)
    if npz is not None:
        write_bytes(path.with_suffix(".npz"), npz)
    write_bytes(path, text.encode("utf-8"))


def _read_entry(path: Path, key: str) -> Any:
    """The value stored at ``path``, verified; raises ValueError when it is not ours."""
    import numpy as np

    header = json.loads(path.read_text(encoding="utf-8"))
    if not (isinstance(header, dict) and header.get("pamident_cache") == _ENTRY_VERSION
            and header.get("key") == key):
        raise ValueError("not an entry of this cache (version or key differs)")
    arrays: Any = {}
    digest = header.get("arrays_sha256")
    if digest is not None:
        data = path.with_suffix(".npz").read_bytes()
        if hashlib.sha256(data).hexdigest() != digest:
            raise ValueError("its arrays do not match the checksum the entry recorded")
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
    return _decode(header["value"], arrays)


def cached(func: Callable, /, *args, **kwargs):
    """``func(*args, **kwargs)``, memoised on disk while the report runner enables it.

    Without :data:`CACHE_ENV` in the environment (an interactive session, or
    ``pamident report --no-cache``) this is exactly ``func(*args, **kwargs)``. With it, the
    result is stored under the cache folder as JSON (and arrays in ``.npz``), keyed by
    :func:`cache_key`; a later call with the same function, arguments, data-file contents
    and library source (and, for a function defined outside pamident, e.g. in a notebook,
    the same function source) reads it instead. Reading runs no code; an entry that fails
    its checks is recomputed, with a warning. A result that is neither plain data, arrays
    nor a pamident result is returned uncached, with a warning.

    Parameters
    ----------
    func : callable
        A deterministic function (every random input must come in through a seed argument).
    *args, **kwargs
        Its arguments.
    """
    folder = os.environ.get(CACHE_ENV)
    if not folder:
        return func(*args, **kwargs)
    key = cache_key(func, args, kwargs)
    name = re.sub(r"[^A-Za-z0-9_.]", "_", getattr(func, "__qualname__", "call"))[:40]
    path = Path(folder) / f"{name}-{key}.json"
    with _locked(path.with_suffix(".lock")):
        if path.exists():
            try:
                result = _read_entry(path, key)
                os.utime(path)  # mark as used by this build (see prune_cache)
                return result
            except Exception as exc:  # corrupt or foreign: recomputed, never trusted
                warnings.warn(f"cache entry {path.name} is damaged or not pamident's "
                              f"({type(exc).__name__}: {exc}); recomputing it", stacklevel=2)
                path.unlink(missing_ok=True)
                path.with_suffix(".npz").unlink(missing_ok=True)
        result = func(*args, **kwargs)
        try:
            _write_entry(path, key, result)
        except _Uncacheable as exc:
            warnings.warn(f"cached: result of {name} not cached (it holds {exc})", stacklevel=2)
    return result


def prune_cache(folder: str | os.PathLike, since: float) -> None:
    """Remove cache entries not written or used since ``since``.

    The runner calls it at the end of a successful build with the build's start time, so
    the cache holds only what the last build used.

    Parameters
    ----------
    folder : path-like
        The cache folder (missing: nothing to do).
    since : float
        A ``time.time()`` value [s]; entries last used more than a second before it go.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return
    for entry in folder.glob("*.json"):
        with contextlib.suppress(OSError):
            if entry.stat().st_mtime < since - 1.0:
                entry.unlink()
                entry.with_suffix(".npz").unlink(missing_ok=True)
                entry.with_suffix(".lock").unlink(missing_ok=True)
    for stale in folder.glob("*.pkl"):  # entries of the pickle cache of earlier versions
        with contextlib.suppress(OSError):
            stale.unlink()
            stale.with_suffix(".lock").unlink(missing_ok=True)

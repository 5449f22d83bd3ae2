"""Sharing expensive results between notebooks: a file cache keyed by what was computed.

:func:`cached` memoises a call on disk while the report runner sets :data:`CACHE_ENV` (the
report's ``.cache`` folder; ``pamident report --no-cache`` leaves it unset). The key
(:func:`cache_key`) is a SHA-256 of the function's qualified name, its arguments (the
*contents* of any argument that names an existing file) and the source of the installed
``pamident`` package (:func:`library_fingerprint`), so editing the library or the data
invalidates the entry. Notebooks running in parallel that ask for the same result wait for
each other (a file lock) instead of computing it twice. Entries not used by a successful
build are removed at its end (:func:`prune_cache`).

What is cached in the shipped report: the muscle fit (:func:`pamident.paper.experiment.fitted_muscle`,
used by notebooks 03, 05, 06, 07). What is not: the simulations
(:func:`pamident.paper.experiment.paper_simulations`) — a 180 s run takes ≈ 0.3 s with the numba
kernel while its pickled time series take ≈ 22 MB, so recomputing is cheaper than storing.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
import re
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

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
    h.update(b"obj:" + pickle.dumps(obj, protocol=4))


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


def cached(func: Callable, /, *args, **kwargs):
    """``func(*args, **kwargs)``, memoised on disk while the report runner enables it.

    Without :data:`CACHE_ENV` in the environment (an interactive session, or
    ``pamident report --no-cache``) this is exactly ``func(*args, **kwargs)``. With it, the
    result is pickled under the cache folder, keyed by :func:`cache_key`; a later call with
    the same function, arguments, data-file contents and library source (and, for a
    function defined outside pamident, e.g. in a notebook, the same function source) loads
    it instead.
    A result that cannot be pickled is returned uncached, with a warning.

    Parameters
    ----------
    func : callable
        A deterministic function (every random input must come in through a seed argument).
    """
    folder = os.environ.get(CACHE_ENV)
    if not folder:
        return func(*args, **kwargs)
    key = cache_key(func, args, kwargs)
    name = re.sub(r"[^A-Za-z0-9_.]", "_", getattr(func, "__qualname__", "call"))[:40]
    path = Path(folder) / f"{name}-{key}.pkl"
    with _locked(path.with_suffix(".lock")):
        if path.exists():
            try:
                with open(path, "rb") as fh:
                    result = pickle.load(fh)
                os.utime(path)  # mark as used by this build (see prune_cache)
                return result
            except Exception:  # a damaged entry is recomputed, never trusted
                path.unlink(missing_ok=True)
        result = func(*args, **kwargs)
        try:
            data = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:
            warnings.warn(f"cached: result of {name} not cached ({type(exc).__name__}: {exc})",
                          stacklevel=2)
            return result
        write_bytes(path, data)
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
    for entry in folder.glob("*.pkl"):
        with contextlib.suppress(OSError):
            if entry.stat().st_mtime < since - 1.0:
                entry.unlink()
                entry.with_suffix(".lock").unlink(missing_ok=True)

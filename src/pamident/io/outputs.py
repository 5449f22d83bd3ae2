"""Atomic output: every file pamident writes appears whole or not at all.

A result is written to a temporary file in the destination folder and moved into place
with :func:`os.replace`, so an interrupted run never leaves a half-written file and a
failed run never overwrites an existing good one. Destinations that are not regular
files are written in place once the result is complete: ``"-"`` (``STDOUT``) is the
standard output, a pipe (FIFO) or device such as ``/dev/stdout`` is opened and written,
and a symbolic link is kept — its target is replaced atomically (``docs/cli.md``,
"Outputs").
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import RunError, UsageError

__all__ = ["STDOUT", "is_stdout", "atomic_path", "atomic_paths", "ensure_folder", "write_text",
           "write_bytes", "to_json_text", "json_ready", "write_json", "save_figure"]

#: The path that means "standard output".
STDOUT = "-"


def is_stdout(path) -> bool:
    """Whether ``path`` names the standard output (``"-"``).

    Parameters
    ----------
    path : path-like or None
        A destination.
    """
    return path is not None and os.fspath(path) == STDOUT


def _is_special(path: Path) -> bool:
    """An existing destination that is neither a regular file nor a folder (FIFO, device)."""
    try:
        return path.exists() and not path.is_file() and not path.is_dir()
    except OSError:
        return False


@contextlib.contextmanager
def _in_place(path: str | os.PathLike, suffix: str) -> Iterator[Path]:
    """Write to a private temporary file, then copy it to stdout or into a special file."""
    fd, tmp = tempfile.mkstemp(prefix=".pamident.", suffix=suffix)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        data = tmp_path.read_bytes()
        try:
            if is_stdout(path):
                import sys

                sys.stdout.flush()
                sys.stdout.buffer.write(data)
                sys.stdout.buffer.flush()
            else:
                with open(path, "wb") as fh:
                    fh.write(data)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise UsageError(f"{path}: cannot write there ({exc.strerror or exc})") from None
    finally:
        tmp_path.unlink(missing_ok=True)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success move it onto ``path``.

    Parameters
    ----------
    path : path-like
        Final destination. Its parent folder is created if missing.
    suffix : str, optional
        Suffix of the temporary file (defaults to that of ``path``, so that writers
        which pick a format from the suffix, like ``Figure.savefig``, still work).

    Raises
    ------
    UsageError
        ``path`` is a folder, or its folder cannot be created or written (a parent is a
        file, permissions): one line naming the path, nothing written.
    RunError
        The finished file could not be moved onto ``path``.
    """
    if is_stdout(path) or _is_special(Path(path)):
        with _in_place(path, suffix if suffix is not None else Path(path).suffix) as tmp:
            yield tmp
        return
    path = Path(path)
    if path.is_symlink():
        # keep the link: replace what it points to (whole or not at all, as any file)
        path = Path(os.path.realpath(path))
        if _is_special(path):
            with _in_place(path, suffix if suffix is not None else path.suffix) as tmp:
                yield tmp
            return
    if path.is_dir():
        raise UsageError(f"{path}: is a folder; give a file name")
    blocker = next((p for p in path.parents if p.exists()), None)
    if blocker is not None and not blocker.is_dir():
        raise UsageError(f"{path}: {blocker} is a file, not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=suffix if suffix is not None else path.suffix,
            dir=path.parent,
        )
    except OSError as exc:
        # e.g. a parent that is a file, a read-only or full disk: the user picks another path
        raise UsageError(f"{path}: cannot write there ({exc.strerror or exc})") from None
    os.close(fd)
    # mkstemp creates the file 0600; give the result the mode an ordinary open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_name, 0o666 & ~umask)
    tmp_path = Path(tmp_name)
    try:
        yield tmp_path
        try:
            os.replace(tmp_path, path)
        except OSError as exc:
            raise RunError(f"{path}: could not move the result into place "
                           f"({exc.strerror or exc})") from None
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_paths(*paths: str | os.PathLike | None) -> Iterator[list[Path | None]]:
    """:func:`atomic_path` for several outputs at once: all of them appear, or none.

    Every destination is checked and given its temporary before the caller writes anything,
    so a bad second path does not leave the first output written; the files are moved into
    place only when the whole block succeeds.

    Parameters
    ----------
    *paths : path-like or None
        Destinations; ``None`` entries (an output not asked for) yield ``None``.
    """
    with contextlib.ExitStack() as stack:
        yield [None if p is None else stack.enter_context(atomic_path(p)) for p in paths]


def ensure_folder(path: str | os.PathLike) -> Path:
    """Create the output folder ``path`` if needed and check that files can be written in it.

    Parameters
    ----------
    path : path-like
        The folder.

    Raises
    ------
    UsageError
        It is a file, lies under a file, cannot be created or is not writable (one line
        naming the path and the reason).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{path}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".pamident-probe.", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{path}: cannot write there ({exc.strerror or exc}); give another "
                         "folder") from None
    return path


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically and return the path.

    Parameters
    ----------
    path : path-like
        Destination file.
    text : str
        Content.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path.

    Parameters
    ----------
    path : path-like
        Destination file.
    data : bytes
        Content.
    """
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def _plain(obj: Any):
    """JSON-ready copy of ``obj`` in one pass: numpy → Python, NaN/inf → None.

    JSON has no NaN, and readers choke on it; a single recursive pass is several times
    faster than dumping with a ``default`` hook and re-parsing.
    """
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, (str, int, bool)) or obj is None:
        return obj
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        if type(obj) is _Numbers:
            return obj
        if len(obj) > _NUMERIC_RUN and _finite_floats(obj):
            return _Numbers(obj)          # already plain: no pass over every element
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biu" or (obj.dtype.kind == "f" and np.isfinite(obj).all()):
            # tolist() gives Python bools, ints and finite floats: JSON-ready as they are
            return _Numbers(obj.tolist()) if obj.ndim == 1 else obj.tolist()
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return _plain(obj.item())
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "to_dict"):
        return _plain(obj.to_dict())
    raise TypeError(f"cannot serialise {type(obj).__name__} to JSON")


def json_ready(obj: Any) -> Any:
    """A JSON-ready copy of ``obj``: what :func:`to_json_text` writes, as Python values.

    Numpy arrays and scalars become lists and numbers, NaN and infinities ``None``, tuples
    lists, paths strings, dict keys strings, and objects with ``to_dict()`` their dict.

    Parameters
    ----------
    obj : object
        Dicts, lists, numbers, strings, numpy arrays/scalars, paths, or objects with
        ``to_dict()``.

    Returns
    -------
    object
        Plain dicts, lists, strings, numbers, booleans and ``None``.

    Examples
    --------
    >>> import numpy as np
    >>> json_ready({"x": np.array([1.0, np.nan]), 2: (np.int64(3), "a")})
    {'x': [1.0, None], '2': [3, 'a']}
    """
    return _plain(obj)


class _Numbers(list):
    """A list known to hold only JSON-ready numbers (finite Python floats, ints or bools,
    from an array or a checked list): :func:`to_json_text` writes it on one line without
    looking at its elements."""

    __slots__ = ()


def _finite_floats(values) -> bool:
    """Whether a list holds only finite Python floats (then it is JSON-ready as it is)."""
    if not all(type(v) is float for v in values):
        return False
    return bool(np.isfinite(np.fromiter(values, dtype=float, count=len(values))).all())


#: Lists longer than this that hold only numbers are written on one line each by the C
#: encoder (an indented document is otherwise encoded element by element in Python).
_NUMERIC_RUN = 16


def _numeric_runs(obj, runs: list, mark: str):
    """``obj`` with every long list of numbers replaced by ``mark`` % its index in ``runs``."""
    if isinstance(obj, dict):
        return {k: _numeric_runs(v, runs, mark) for k, v in obj.items()}
    if isinstance(obj, list):
        if (type(obj) is _Numbers and len(obj) > _NUMERIC_RUN) or (len(obj) > _NUMERIC_RUN and all(
                type(v) in (float, int) or v is None for v in obj)):
            runs.append(obj)
            return mark % (len(runs) - 1)
        return [_numeric_runs(v, runs, mark) for v in obj]
    return obj


def to_json_text(obj: Any, indent: int = 2) -> str:
    """Serialise ``obj`` to JSON text (numpy arrays/scalars allowed, NaN → null).

    The document is indented; a long list of numbers (a spectrum, a time series) is
    written on one line, so that large documents are encoded at the C encoder's speed
    (the indenting encoder is pure Python).

    Parameters
    ----------
    obj : object
        Dicts, lists, numbers, strings, numpy arrays/scalars, paths, or objects with
        ``to_dict()``.
    indent : int
        Indentation of the output.
    """
    runs: list = []
    token = f"pamident-run-{uuid.uuid4().hex}"
    skeleton = _numeric_runs(_plain(obj), runs, token + "-%d")
    text = json.dumps(skeleton, indent=indent, allow_nan=False)
    if runs:
        flat = _flat_encoder()
        text = re.sub(f'"{token}-([0-9]+)"', lambda m: flat(runs[int(m.group(1))]), text)
    return text + "\n"


def _flat_encoder():
    """The encoder of one-line lists of numbers: orjson for long ones where installed.

    A long record's spectra are ≈ 150 000 floats, and the standard library formats a
    float in ≈ 0.5 µs, orjson in ≈ 25 ns, both with the shortest round-trip digits (parsed
    back they are the same floats; orjson may write ``1e-05`` as ``0.00001``). Lists under
    :data:`_FAST_RUN` numbers keep the standard library's text, so small documents (the
    truth files of the shipped data) are the same bytes with or without orjson. The lists
    hold no NaN (``_plain`` made them None), so orjson needs no NaN policy
    (docs/cli.md#json-text).
    """
    fast: Callable[[Any], bytes] | None
    try:
        from orjson import dumps as fast
    except ImportError:
        fast = None

    def encode(values):
        if fast is None or len(values) < _FAST_RUN:
            return json.dumps(values, allow_nan=False)
        return fast(values).replace(b",", b", ").decode()

    return encode


#: Length from which a one-line list of numbers is encoded by orjson (when installed).
_FAST_RUN = 1024


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as JSON to ``path`` atomically.

    Parameters
    ----------
    path : path-like
        Destination file.
    obj : object
        What to serialise (see :func:`to_json_text`).
    """
    return write_text(path, to_json_text(obj))


def save_figure(path: str | os.PathLike, fig, **savefig_kw) -> Path:
    """Save a matplotlib Figure atomically; the format follows the suffix of ``path``.

    Parameters
    ----------
    path : path-like
        Destination (``.png``, ``.pdf``, ``.svg``, ...).
    fig : matplotlib.figure.Figure
        The figure.
    **savefig_kw
        Passed to ``Figure.savefig`` (defaults: ``dpi=120``, ``bbox_inches="tight"``).
    """
    savefig_kw.setdefault("dpi", 120)
    savefig_kw.setdefault("bbox_inches", "tight")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **savefig_kw)
    return Path(path)

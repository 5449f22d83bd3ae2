"""The one result protocol every pamident result follows.

A *result* is what a computation hands back: a muscle or passive fit, a simulation, an
analysis, an excitation, a pressure map, a report run. Whatever it holds, it answers the
same questions the same way (the pattern of lmfit's ``ModelResult`` and python-control's
``TimeResponseData``; see ``docs/architecture.md#result-protocol``):

``summary()``
    The key figures as a flat ``dict`` of plain JSON scalars, units in the keys
    (``body_aw_mps2``, ``rms_error_N``).
``report()`` / ``str(result)``
    The same, in words and tables, for a person; ``_repr_html_`` shows it in a notebook.
``provenance``
    What produced it (:class:`Provenance`): input files with their sha256, the
    parameters, the seed and the pamident version.
``to_dict()`` / ``from_dict()``, ``to_json()`` / ``from_json()``
    The machine-readable form, tagged with ``kind`` and ``version``; reading it back
    gives an equal result (``from_dict(r.to_dict()).to_dict() == r.to_dict()``).
    :func:`load` reads any result file by its tag.
``plot(ax=None, **style)``
    A figure, drawn by :mod:`pamident.plotting` (computation modules never import
    matplotlib); returns a :class:`pamident.plotting.style.PamPlot`.

Subclasses set :attr:`Result.kind` and implement ``summary``, ``report``, ``_payload``
(the JSON body without the tag) and ``_from_payload``.
"""

from __future__ import annotations

import contextlib
import hashlib
import html
import json
import math
import os
import stat
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from pamident.errors import DataError

__all__ = ["Result", "Provenance", "InputFile", "load", "load_dict", "result_class", "sha256_of",
           "prefetch_sha256",
           "format_summary", "summary_html"]

#: kind → class, filled by :class:`Result` subclasses as they are defined.
_REGISTRY: dict[str, type[Result]] = {}


def sha256_of(path: str | os.PathLike) -> str:
    """Hex sha256 of a file's bytes.

    Takes the digest :func:`prefetch_sha256` computed for the same unchanged file, if any.

    Parameters
    ----------
    path : path-like
        The file.
    """
    key = _file_key(path)
    pending = _PREFETCHED.pop(key, None) if key is not None else None
    if pending is not None:
        pending[0].join()
        if pending[1] and _file_key(path) == key:
            return pending[1][0]
    return _digest(path)


def _digest(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _file_key(path):
    """(real path, size, mtime) of a regular file, else None (a pipe is read once only)."""
    try:
        st = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(st.st_mode):
        return None
    return os.path.realpath(path), st.st_size, st.st_mtime_ns


#: file key → (thread, [digest]) of the hashes started by prefetch_sha256
_PREFETCHED: dict[tuple, tuple[threading.Thread, list[str]]] = {}


def prefetch_sha256(paths) -> None:
    """Start hashing the regular files among ``paths`` on background threads.

    A command calls it before it reads its inputs: hashlib releases the GIL, so the
    provenance's digest (:func:`sha256_of`) is computed on the other core while the
    file is parsed, instead of after it. A file that changes in between is hashed again.

    Parameters
    ----------
    paths : iterable of path-like or None
        Input files (``None``, missing files, pipes and devices are skipped).
    """
    for path in paths:
        key = _file_key(path) if path is not None else None
        if key is None or key in _PREFETCHED:
            continue
        box: list[str] = []

        def work(path=path, box=box):
            with contextlib.suppress(OSError):
                box.append(_digest(path))

        thread = threading.Thread(target=work, name="pamident-sha256", daemon=True)
        _PREFETCHED[key] = (thread, box)
        thread.start()


@dataclass(frozen=True)
class InputFile:
    """One input of a result: where it was read and what it held.

    Parameters
    ----------
    path : str
        The path as given.
    sha256 : str
        Hex digest of its bytes when it was read.
    """

    path: str
    sha256: str

    @classmethod
    def of(cls, path: str | os.PathLike) -> InputFile:
        """Describe an existing file (hashing its bytes).

        Parameters
        ----------
        path : path-like
            The file.
        """
        return cls(str(path), sha256_of(path))

    def to_dict(self) -> dict[str, str]:
        """``{"path", "sha256"}``."""
        return {"path": self.path, "sha256": self.sha256}


@dataclass(frozen=True)
class Provenance:
    """What produced a result.

    Parameters
    ----------
    inputs : tuple of InputFile
        Files read.
    parameters : mapping
        Every setting that produced the result, JSON-ready (SI unless the key says).
    seed : int or None
        Seed of the random parts, if any.
    version : str
        pamident version that computed it (default: the running one).
    """

    inputs: tuple[InputFile, ...] = ()
    parameters: Mapping[str, Any] = field(default_factory=dict)
    seed: int | None = None
    version: str = ""

    def __post_init__(self):
        if not self.version:
            from pamident import __version__

            object.__setattr__(self, "version", __version__)
        object.__setattr__(self, "inputs", tuple(
            i if isinstance(i, InputFile) else InputFile(**i) for i in self.inputs))

    @classmethod
    def of(cls, inputs=(), parameters: Mapping[str, Any] | None = None,
           seed: int | None = None) -> Provenance:
        """Provenance of files that exist now (hashed) and the given settings.

        Parameters
        ----------
        inputs : iterable of path-like or InputFile
            Files read (paths are hashed; ``None`` entries are skipped).
        parameters : mapping, optional
            Settings that produced the result.
        seed : int, optional
            Seed of the random parts.
        """
        files = tuple(i if isinstance(i, InputFile) else InputFile.of(i)
                      for i in inputs if i is not None)
        return cls(files, dict(parameters or {}), seed)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"inputs": [i.to_dict() for i in self.inputs],
                "parameters": _plain(self.parameters), "seed": self.seed,
                "pamident_version": self.version}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any] | None) -> Provenance:
        """Inverse of :meth:`to_dict` (an absent or empty mapping gives an empty record).

        Parameters
        ----------
        data : mapping or None
            What :meth:`to_dict` wrote.
        """
        data = data or {}
        return cls(tuple(InputFile(**i) for i in data.get("inputs", ())),
                   dict(data.get("parameters", {})), data.get("seed"),
                   str(data.get("pamident_version", "")))


class Result:
    """Base class of every result (see the module docstring for the protocol).

    Examples
    --------
    >>> import pamident
    >>> from pamident.seat.motion import band_limited_noise
    >>> run = pamident.simulate(band_limited_noise(duration=3.0, seed=1), controller="ideal")
    >>> run.kind, sorted(run.to_dict())
    ('simulation', ['kind', 'notes', 'parameters', 'provenance', 'summary', 'version'])
    >>> type(run).from_dict(run.to_dict()).summary() == run.summary()
    True
    """

    #: Tag written into the JSON (``"muscle_fit"``, ``"simulation"`` ...).
    kind: ClassVar[str] = ""
    #: Version of the JSON layout of this kind; bump it when keys change meaning.
    version: ClassVar[int] = 1

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("kind"):
            _REGISTRY[cls.kind] = cls

    # -- to be provided by each result --------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Key figures as plain JSON scalars, units in the keys."""
        raise NotImplementedError

    def report(self) -> str:
        """The result in words and tables, for a person."""
        return format_summary(self.summary(), title=self.kind.replace("_", " "))

    @property
    def provenance(self) -> Provenance:
        """What produced the result (empty unless the result records it)."""
        return getattr(self, "_provenance", None) or Provenance()

    def _payload(self) -> dict[str, Any]:
        """The JSON body without the tag and provenance."""
        raise NotImplementedError

    @classmethod
    def _from_payload(cls, payload: Mapping[str, Any], provenance: Provenance) -> Result:
        """Rebuild from :meth:`_payload` output."""
        raise NotImplementedError

    def plot(self, ax=None, **style):
        """Figure of the result (see :mod:`pamident.plotting`)."""
        raise NotImplementedError(f"{type(self).__name__} has no figure")

    # -- shared -------------------------------------------------------------------------
    def __str__(self) -> str:
        return self.report()

    def _repr_html_(self) -> str:
        return summary_html(self.summary(), title=self.kind.replace("_", " "),
                            text=self.report())

    def to_dict(self) -> dict[str, Any]:
        """The tagged, JSON-ready form: ``kind``, ``version``, the body, ``provenance``."""
        body = _plain(self._payload())
        return {"kind": self.kind, "version": self.version, **body,
                "provenance": self.provenance.to_dict()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Result:
        """Rebuild a result from :meth:`to_dict` output (of this class or, on the base
        class, of any registered kind).

        Parameters
        ----------
        data : mapping
            A tagged result dictionary.

        Raises
        ------
        DataError
            The tag is missing, names another kind, or is of a newer version.
        """
        if not isinstance(data, Mapping):
            raise DataError("a result must be a JSON object")
        kind = data.get("kind")
        known = _REGISTRY.get(kind) if isinstance(kind, str) else None
        target = known if cls is Result else cls
        if target is None or (cls is not Result and kind != cls.kind):
            want = "a pamident result" if cls is Result else f"a {cls.kind!r} result"
            raise DataError(f"expected {want}, got kind {kind!r}")
        version = data.get("version")
        if not isinstance(version, int) or version > target.version:
            raise DataError(f"{kind} result of version {version!r}: this pamident reads "
                            f"up to version {target.version}; upgrade pamident")
        payload = {k: v for k, v in data.items() if k not in ("kind", "version", "provenance")}
        return target._from_payload(payload, Provenance.from_dict(data.get("provenance")))

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """JSON text of :meth:`to_dict`; also written (atomically) to ``path`` if given.

        Parameters
        ----------
        path : path-like, optional
            Destination file.
        """
        from pamident.io.outputs import to_json_text, write_text

        text = to_json_text(self.to_dict())
        if path is not None:
            write_text(path, text)
        return text

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> Result:
        """Read a result written by :meth:`to_json` (or ``--json`` of the command line).

        Parameters
        ----------
        path : path-like
            The JSON file.
        """
        return cls.from_dict(_read_json(path))


def result_class(kind: str) -> type[Result]:
    """The result class registered for ``kind``.

    Parameters
    ----------
    kind : str
        A result tag (``"muscle_fit"``).
    """
    try:
        return _REGISTRY[kind]
    except KeyError:
        raise DataError(f"unknown result kind {kind!r}; known: {', '.join(sorted(_REGISTRY))}") \
            from None


def load_dict(data: Mapping[str, Any]) -> Result:
    """A result from its tagged dictionary, whatever its kind.

    Parameters
    ----------
    data : mapping
        What ``to_dict()`` of a result wrote.
    """
    kind = data.get("kind") if isinstance(data, Mapping) else None
    if kind not in _REGISTRY:
        _import_result_modules()
    return Result.from_dict(data)


def load(path: str | os.PathLike) -> Result:
    """Read any result file, whatever its kind (the tag says which class).

    Parameters
    ----------
    path : path-like
        A JSON file written by ``to_json`` or a command's ``--json``.

    Examples
    --------
    >>> import os, tempfile
    >>> import pamident
    >>> path = os.path.join(tempfile.mkdtemp(), "map.json")
    >>> _ = pamident.pressure_map().to_json(path)
    >>> type(pamident.load(path)).__name__
    'PressureMap'
    """
    data = _read_json(path)
    try:
        return load_dict(data)
    except DataError as exc:
        raise DataError(f"{path}: {exc}") from None


def _import_result_modules() -> None:
    import importlib
    import pkgutil

    import pamident

    for info in pkgutil.walk_packages(pamident.__path__, "pamident."):
        if info.name.startswith(("pamident.cli", "pamident.plotting")):
            continue
        importlib.import_module(info.name)


def _read_json(path) -> Any:
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise DataError(f"{path}: is a folder, expected a JSON file") from None
    except PermissionError:
        raise DataError(f"{path}: not readable (permission denied)") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not a JSON file ({exc.__class__.__name__})") from None


def _plain(obj: Any) -> Any:
    """JSON-ready copy (numpy arrays and scalars, tuples, paths → plain types)."""
    from pamident.io.outputs import json_ready

    return json_ready(obj)


# -- reporting, shared by every result (as lmfit's printfuncs) --------------------------

def _format_value(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}" if math.isfinite(value) else "n/a"
    return str(value)


def format_summary(summary: Mapping[str, Any], title: str = "") -> str:
    """A summary dict as aligned ``key  value`` lines.

    Parameters
    ----------
    summary : mapping
        Flat mapping of names to scalars.
    title : str
        First line.
    """
    width = max((len(k) for k in summary), default=0)
    lines = [title] if title else []
    lines += [f"  {k:<{width}}  {_format_value(v)}" for k, v in summary.items()]
    return "\n".join(lines)


def summary_html(summary: Mapping[str, Any], title: str = "", text: str = "") -> str:
    """HTML for a notebook: a table of the summary, then the report text.

    Parameters
    ----------
    summary : mapping
        Flat mapping of names to scalars.
    title : str
        Caption.
    text : str
        The human report, shown below the table in a ``<pre>`` block.
    """
    rows = "".join(f"<tr><th style='text-align:left'>{html.escape(str(k))}</th>"
                   f"<td style='text-align:right'>{html.escape(_format_value(v))}</td></tr>"
                   for k, v in summary.items())
    caption = f"<caption>{html.escape(title)}</caption>" if title else ""
    pre = f"<details><summary>report</summary><pre>{html.escape(text)}</pre></details>" if text else ""
    return f"<table>{caption}{rows}</table>{pre}"

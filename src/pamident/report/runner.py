"""The report: execute the notebooks, write one HTML page each and a summary index.

``pamident report`` (and :func:`build_report`) executes every ``notebooks/[0-9]*.ipynb``
with nbclient [1]_ in a fresh ``python3`` kernel running the *same interpreter* as the
caller (so the kernel sees the same installed ``pamident``), at most ``jobs`` notebooks at
a time, and writes into the output folder (default ``reports/``)::

    index.html              "at a glance" headline values, the notebooks with status and
                            time, then per notebook its figure thumbnails (each linking to
                            the figure on its page) and every value it published
    NN_name.html            one self-contained page per notebook (figures embedded,
                            code folded under "code", the parameters cell left open)
    figures/NN_name-K.png   every figure the notebook displayed, K = 1, 2, ...
    figures/thumbs/...      thumbnails of the same, linked from the index
    published/NN_name.json  the values the notebook published (see below)
    report.json             machine-readable summary (status, timings, published values)
    .cache/                 results shared between notebooks (see :func:`cached`)

Every file is written atomically (:mod:`pamident.io.outputs`). A failing cell does not stop
the other notebooks: the page of the failing notebook is still written (with the
traceback where the cell failed), and the build ends with one line per failure naming
the notebook, the cell number (1-based, counting every cell as JupyterLab shows them) and
the last line of the error; :func:`build_report` returns a result whose ``ok`` is False and
the command line exits with status 1.

Publishing key numbers
----------------------
A notebook hands a value to the index with :func:`publish`::

    from pamident.report.runner import publish
    publish("resonance_Hz", f_res, label="Resonance frequency", unit="Hz")
    publish("fit_parameters", table, label="Fitted muscle parameters")   # a DataFrame

In an interactive session :func:`publish` only displays the value (Markdown for a number,
the table for a DataFrame). When the runner executes the notebook it sets the environment
variable :data:`PUBLISH_ENV` to a JSON side file, and :func:`publish` also records the value
there (replacing an earlier value of the same name). The index shows every published value
under the notebook that published it, in publication order, and values published with
``headline=True`` again in its "At a glance" table; so a number on the index page is always
one the notebook computed in that run. Side files are deleted before each notebook runs.

Sharing expensive results
-------------------------
:func:`cached` memoises a call on disk while the runner sets :data:`CACHE_ENV` (the report's
``.cache`` folder; ``--no-cache`` leaves it unset). The key is a SHA-256 of the function's
qualified name, its arguments (the *contents* of any argument that names an existing file)
and the source of the installed ``pamident`` package, so editing the library or the data
invalidates the entry. Notebooks running in parallel that ask for the same result wait for
each other (a file lock) instead of computing it twice. Entries not used by a successful
build are removed at its end. What is cached: the muscle fit (:func:`fitted_muscle`, used
by notebooks 03, 05, 06, 07). What is not: the simulations (:func:`paper_simulations`) —
a 180 s run takes ≈ 0.3 s with the numba kernel while its pickled time series take
≈ 22 MB, so recomputing is cheaper than storing.

References
----------
.. [1] nbclient — executing Jupyter notebooks from Python, https://nbclient.readthedocs.io
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import html
import io
import json
import os
import pickle
import re
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from pamident.errors import UsageError
from pamident.io.outputs import write_bytes, write_json, write_text

#: Environment variable naming the JSON side file :func:`publish` writes to.
PUBLISH_ENV = "PAMIDENT_PUBLISH"
#: Environment variable naming the cache folder used by :func:`cached`.
CACHE_ENV = "PAMIDENT_CACHE"
#: Default per-cell time limit of the runner [s].
DEFAULT_TIMEOUT = 600.0
#: Largest thumbnail size in the index [px] (width, height).
THUMB_SIZE = (480, 360)


# ---------------------------------------------------------------------------------------
# publish
# ---------------------------------------------------------------------------------------

def _plain(value: Any) -> Any:
    """A JSON-ready copy of a scalar, mapping or sequence (numpy scalars → Python)."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover - numpy is a hard dependency
        np = None
    if np is not None and isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if np is not None and isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _encode(value: Any) -> tuple[str, Any]:
    """(kind, JSON payload) of a published value."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover
        pd = None
    if pd is not None and isinstance(value, pd.Series):
        value = value.to_frame()
    if pd is not None and isinstance(value, pd.DataFrame):
        frame = value
        return "table", {
            "columns": [str(c) for c in frame.columns],
            "index": [_plain(i) for i in frame.index.tolist()],
            "index_name": None if frame.index.name is None else str(frame.index.name),
            "data": [[_plain(v) for v in row] for row in frame.itertuples(index=False)],
        }
    if isinstance(value, Mapping):
        return "mapping", _plain(value)
    plain = _plain(value)
    if isinstance(plain, (bool, int, float, str)) or plain is None:
        return "scalar", plain
    if isinstance(plain, list):
        return "list", plain
    raise UsageError(f"publish: cannot publish a {type(value).__name__}; "
                     "give a number, text, a mapping or a pandas DataFrame")


def format_value(value: Any, fmt: str | None = None) -> str:
    """Text of one published scalar: floats with ``fmt`` (default 4 significant digits).

    Parameters
    ----------
    value : object
        A number, text, ``None`` (shown as an en dash) or anything with ``str``.
    fmt : str, optional
        Python format specification for numbers, e.g. ``".2f"``.
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != value:  # NaN
            return "–"
        return format(value, fmt or ".4g")
    if isinstance(value, int):
        return format(value, fmt or "d")
    return str(value)


def publish(name: str, value: Any, *, label: str | None = None, unit: str | None = None,
            fmt: str | None = None, note: str | None = None, headline: bool = False,
            display: bool = True):
    """Show a key result in the notebook and hand it to the report index.

    Parameters
    ----------
    name : str
        Identifier of the value, unique within the notebook (letters, digits, ``_``).
        Publishing the same name again replaces the earlier value.
    value : float, int, str, bool, mapping or pandas.DataFrame/Series
        The value. Numbers in SI or in the unit given by ``unit``; a DataFrame carries its
        units in its column names.
    label : str, optional
        Human-readable name shown in the notebook and the index (defaults to ``name``).
    unit : str, optional
        Unit of a scalar value, shown after it (e.g. ``"Hz"``, ``"m/s²"``).
    fmt : str, optional
        Format specification for numbers (e.g. ``".3f"``); default four significant digits.
    note : str, optional
        One sentence shown under the value in the index (e.g. what it is compared with).
    headline : bool
        Also list the value in the index's "At a glance" table at the top of the page.
    display : bool
        Also display the value in the running notebook (default True).

    Returns
    -------
    None
        Nothing, so that a call ending a cell does not display the value a second time.
    """
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        raise UsageError(f"publish: name {name!r} must be an identifier (letters, digits, _)")
    kind, payload = _encode(value)
    label = label or name
    if display:
        _display(kind, value, payload, label, unit, fmt, note)
    target = os.environ.get(PUBLISH_ENV)
    if target:
        path = Path(target)
        doc = read_published(path) if path.exists() else {"items": []}
        item = {"name": name, "label": label, "kind": kind, "value": payload,
                "unit": unit, "fmt": fmt, "note": note, "headline": bool(headline)}
        items = [it for it in doc.get("items", []) if it.get("name") != name]
        # keep publication order, but a re-published value stays where it first appeared
        old = [i for i, it in enumerate(doc.get("items", [])) if it.get("name") == name]
        items.insert(old[0] if old else len(items), item)
        doc["items"] = items
        write_json(path, doc)
    return None


def _display(kind, value, payload, label, unit, fmt, note) -> None:
    try:
        from IPython import get_ipython
        from IPython.display import Markdown, display
    except ImportError:  # pragma: no cover - IPython ships with ipykernel
        get_ipython = None
    in_kernel = get_ipython is not None and get_ipython() is not None
    if kind == "scalar":
        text = f"**{label}:** {format_value(payload, fmt)}" + (f" {unit}" if unit else "")
        if note:
            text += f" — {note}"
        if in_kernel:
            display(Markdown(text))
        else:
            print(text.replace("**", ""))
        return
    if in_kernel:
        import pandas as pd

        display(Markdown(f"**{label}**" + (f" — {note}" if note else "")))
        if kind == "mapping":
            frame = pd.DataFrame({"value": list(payload.values())}, index=list(payload))
        elif kind == "table":
            frame = value.to_frame() if isinstance(value, pd.Series) else value
        else:
            display(value)
            return
        # the same number formatting as the index, so notebook and index read alike
        display(frame.style.format(lambda v: format_value(_plain(v), fmt)))
    else:
        print(f"{label}:\n{value}")


def read_published(path: str | os.PathLike) -> dict:
    """Read a side file written by :func:`publish` (``{"items": [...]}``).

    Parameters
    ----------
    path : path-like
        The JSON side file.
    """
    with open(path, encoding="utf-8") as fh:
        doc = json.load(fh)
    if not isinstance(doc, dict) or not isinstance(doc.get("items"), list):
        raise UsageError(f"{path}: not a pamident published-values file")
    return doc


def published_frame(item: Mapping):
    """Rebuild the pandas DataFrame of a published ``table`` item.

    Parameters
    ----------
    item : mapping
        One entry of the side file's ``items`` with ``kind == "table"``.
    """
    import pandas as pd

    v = item["value"]
    frame = pd.DataFrame(v["data"], columns=v["columns"], index=v["index"])
    frame.index.name = v.get("index_name")
    return frame


# ---------------------------------------------------------------------------------------
# cached
# ---------------------------------------------------------------------------------------

_LIBRARY_FINGERPRINT: str | None = None


def library_fingerprint() -> str:
    """SHA-256 (hex) of the source of the installed ``pamident`` package.

    Part of every cache key, so results computed by older library code are never reused.
    """
    global _LIBRARY_FINGERPRINT
    if _LIBRARY_FINGERPRINT is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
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
                os.utime(path)  # mark as used by this build (see _prune_cache)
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


def _prune_cache(folder: Path, since: float) -> None:
    """Remove cache entries not written or used since ``since`` (a time.time() value)."""
    if not folder.is_dir():
        return
    for entry in folder.glob("*.pkl"):
        with contextlib.suppress(OSError):
            if entry.stat().st_mtime < since - 1.0:
                entry.unlink()
                entry.with_suffix(".lock").unlink(missing_ok=True)


# ---------------------------------------------------------------------------------------
# results shared by the notebooks
# ---------------------------------------------------------------------------------------

#: The paper's excitation classes (Fig. 13-15) and the controllers compared in Fig. 14/15.
PAPER_CLASSES = ("EM3", "EM5", "EM6")
PAPER_CONTROLLERS = ("atmega328p", "crio9074", "passive")


def _fit_muscle_file(path, model: str, seed: int):
    from pamident.identification.muscle import fit_muscle
    from pamident.muscle.forcedata import read_pam_forces

    return fit_muscle(read_pam_forces(path), model=model, seed=seed).muscle


def fitted_muscle(path: str | os.PathLike, *, model: str = "exponential", seed: int = 0):
    """The muscle identified from a force-data file, fitted once per report build.

    Notebooks 03 and later need the muscle that notebook 02 identifies; under the runner
    the fit is computed once and shared through :func:`cached` (keyed by the file's
    contents), interactively it is simply fitted.

    Parameters
    ----------
    path : path-like
        Force data (:func:`pamident.muscle.forcedata.read_pam_forces`).
    model : str
        Muscle model name.
    seed : int
        Seed of the fit's multi-start stage.

    Returns
    -------
    pamident.muscle.models.Muscle
    """
    return cached(_fit_muscle_file, Path(path), model, int(seed))


def paper_simulations(muscle=None, passive=None, *, classes: Sequence[str] = PAPER_CLASSES,
                      controllers: Sequence[str] = PAPER_CONTROLLERS, duration: float = 180.0,
                      fs: float = 1000.0, seed: int = 0, gains=None) -> dict:
    """The paper's experiment: every excitation class driving the seat under every controller.

    The same excitation record (seed ``seed + k`` for the k-th class) drives every
    controller, and every controller gets the same noise seed, so differences between
    controllers come from the controllers alone. Not cached: a 180 s run takes ≈ 0.3 s
    (numba kernel), while its pickled time series take ≈ 22 MB.

    Parameters
    ----------
    muscle : pamident.muscle.models.Muscle, optional
        Muscle model (the simulator's default otherwise).
    passive : pamident.seat.passive.PassiveParams, optional
        Passive sub-system (the simulator's default otherwise).
    classes : sequence of str
        Excitation classes (:data:`pamident.signals.excitation.CLASSES`).
    controllers : sequence of str
        Controller profiles (:data:`pamident.seat.controller.PROFILES`).
    duration : float
        Record length [s].
    fs : float
        Sampling rate of the excitation [Hz].
    seed : int
        Base seed of the excitations and of the controllers' noise.
    gains : pamident.seat.control_law.ControlGains, optional
        Control gains (the paper's by default).

    Returns
    -------
    dict
        ``{class: {controller: SimulationResult}}`` (``result.source`` records the
        excitation, its seed and band).
    """
    from pamident.signals.excitation import synthesize
    from pamident.seat.plant import simulate

    out: dict = {}
    for k, name in enumerate(classes):
        exc = synthesize(name, duration=duration, fs=fs, seed=seed + k)
        out[name] = {}
        for ctrl in controllers:
            out[name][ctrl] = simulate(exc, muscle=muscle, passive=passive, controller=ctrl,
                                       gains=gains, seed=seed)
    return out


# ---------------------------------------------------------------------------------------
# running notebooks
# ---------------------------------------------------------------------------------------

@dataclass
class CellFailure:
    """Where and why a notebook stopped.

    Parameters
    ----------
    cell : int
        1-based number of the failing cell, counting every cell (0: before any cell ran).
    ename : str
        Exception class name (``CellTimeoutError``, ``DeadKernelError`` for the runner's own).
    evalue : str
        Last line of the error message.
    """

    cell: int
    ename: str
    evalue: str

    def line(self, notebook: str) -> str:
        """One line naming the notebook, the cell and the error."""
        where = f"cell {self.cell}" if self.cell else "before the first cell"
        return f"{notebook} {where}: {self.ename}: {self.evalue}".rstrip(": ")


@dataclass
class FigureRef:
    """One figure of a notebook as written by the report.

    Parameters
    ----------
    number : int
        1-based number of the figure within its notebook.
    png : pathlib.Path
        The full-size PNG file.
    thumb : pathlib.Path
        The thumbnail PNG file.
    page : pathlib.Path
        The notebook's HTML page.
    anchor : str
        Id of the figure on its page (``fig-K``).
    caption : str
        The nearest Markdown heading above the figure.
    """

    number: int
    png: Path
    thumb: Path
    page: Path
    anchor: str
    caption: str


@dataclass
class NotebookRun:
    """The outcome of executing one notebook.

    Parameters
    ----------
    source : pathlib.Path
        The notebook file executed (never modified).
    name : str
        Its stem, e.g. ``02_muscle_identification``.
    title : str
        The first Markdown heading of the notebook.
    n_cells : int
        Number of cells.
    elapsed : float
        Wall time of the execution [s].
    failure : CellFailure or None
        Where it failed, or None.
    page : pathlib.Path or None
        The HTML page written.
    figures : list of FigureRef
        The figures written.
    published : list of dict
        The values the notebook published (side-file items).
    """

    source: Path
    name: str
    title: str
    n_cells: int = 0
    elapsed: float = 0.0
    failure: CellFailure | None = None
    page: Path | None = None
    figures: list[FigureRef] = field(default_factory=list)
    published: list[dict] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every cell ran."""
        return self.failure is None

    def to_dict(self) -> dict:
        """JSON-ready summary (paths as strings)."""
        return {
            "source": str(self.source), "name": self.name, "title": self.title,
            "n_cells": self.n_cells, "elapsed_s": round(self.elapsed, 3), "ok": self.ok,
            "failure": None if self.failure is None else {
                "cell": self.failure.cell, "ename": self.failure.ename,
                "evalue": self.failure.evalue},
            "page": None if self.page is None else self.page.name,
            "figures": [f"figures/{f.png.name}" for f in self.figures],
            "published": self.published,
        }


@dataclass
class ReportResult:
    """Everything :func:`build_report` produced.

    Parameters
    ----------
    out_dir : pathlib.Path
        The output folder.
    runs : list of NotebookRun
        One per notebook, in file-name order.
    elapsed : float
        Wall time of the whole build [s].
    jobs : int
        Notebooks executed at the same time.
    cache : bool
        Whether :func:`cached` was enabled.
    """

    out_dir: Path
    runs: list[NotebookRun]
    elapsed: float
    jobs: int
    cache: bool

    @property
    def ok(self) -> bool:
        """True when every notebook ran to the end."""
        return all(r.ok for r in self.runs)

    @property
    def index(self) -> Path:
        """The index page."""
        return self.out_dir / "index.html"

    def failure_lines(self) -> list[str]:
        """One line per failed notebook (notebook file, cell, error)."""
        return [r.failure.line(r.source.name) for r in self.runs if r.failure]

    def summary(self) -> str:
        """Human-readable table of the build."""
        width = max([len(r.name) for r in self.runs] + [8])
        statuses = ["ok" if r.ok else f"FAILED at cell {r.failure.cell}" for r in self.runs]
        sw = max(len(s) for s in statuses + ["status"])
        lines = [f"{'notebook':<{width}}  {'status':<{sw}}  time [s]  figures  values"]
        for r, status in zip(self.runs, statuses):
            lines.append(f"{r.name:<{width}}  {status:<{sw}}  {r.elapsed:8.1f}  {len(r.figures):7d}"
                         f"  {len(r.published):6d}")
        n_fig = sum(len(r.figures) for r in self.runs)
        lines.append(f"{len(self.runs)} notebooks, {n_fig} figures in {self.elapsed:.1f} s "
                     f"({self.jobs} at a time, cache {'on' if self.cache else 'off'}) → {self.index}")
        return "\n".join(lines)

    __str__ = summary

    def to_dict(self) -> dict:
        """JSON-ready summary of the build."""
        return {"ok": self.ok, "elapsed_s": round(self.elapsed, 3), "jobs": self.jobs,
                "cache": self.cache, "notebooks": [r.to_dict() for r in self.runs]}


class ConsoleProgress:
    """Progress of a build on a text stream: which notebook, cell k/n, elapsed time.

    On a terminal one status line is redrawn in place; otherwise (CI logs) one line is
    printed per cell started.

    Parameters
    ----------
    stream : file-like, optional
        Where to write (default ``sys.stderr``).
    """

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self.state: dict[str, str] = {}

    def _emit(self, text: str, final: bool = False) -> None:
        stamp = f"[{time.perf_counter() - self.t0:6.1f} s] "
        if self.tty:
            self.stream.write("\r\033[K" + stamp + text + ("\n" if final else ""))
        else:
            self.stream.write(stamp + text + "\n")
        self.stream.flush()

    def cell(self, name: str, k: int, n: int) -> None:
        """Cell ``k`` of ``n`` of notebook ``name`` starts."""
        self.state[name] = f"{name} cell {k}/{n}"
        self._emit(" | ".join(self.state.values()) if self.tty else self.state[name])

    def done(self, run: NotebookRun) -> None:
        """Notebook finished (or failed)."""
        self.state.pop(run.name, None)
        status = "done" if run.ok else "FAILED: " + run.failure.line(run.source.name)
        self._emit(f"{run.name} {status} in {run.elapsed:.1f} s", final=True)
        if self.tty and self.state:
            self._emit(" | ".join(self.state.values()))


def find_notebooks(folder: str | os.PathLike) -> list[Path]:
    """The notebooks a report runs: ``folder/[0-9]*.ipynb`` in name order.

    Parameters
    ----------
    folder : path-like
        The notebook folder.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise UsageError(f"{folder}: no such notebook folder")
    found = sorted(p for p in folder.glob("[0-9]*.ipynb") if p.is_file())
    if not found:
        raise UsageError(f"{folder}: no notebooks named [0-9]*.ipynb")
    return found


def _kernel_manager_class():
    """An AsyncKernelManager whose ``python3`` is this very interpreter.

    A ``python3`` kernelspec found on the Jupyter path (for example a user's own, pointing
    at another Python) would otherwise win, and the notebooks would import whatever
    ``pamident`` that interpreter has.
    """
    from ipykernel.kernelspec import RESOURCES, get_kernel_dict
    from jupyter_client.kernelspec import KernelSpec, KernelSpecManager
    from jupyter_client.manager import AsyncKernelManager
    from traitlets import default

    class _ThisPythonSpecs(KernelSpecManager):
        def get_kernel_spec(self, kernel_name, *args, **kwargs):
            if kernel_name == "python3":
                spec = get_kernel_dict()
                spec["argv"][0] = sys.executable
                return KernelSpec(resource_dir=RESOURCES, **spec)
            return super().get_kernel_spec(kernel_name, *args, **kwargs)

    class _ThisPythonKernelManager(AsyncKernelManager):
        @default("kernel_spec_manager")
        def _default_ksm(self):
            return _ThisPythonSpecs(parent=self)

    return _ThisPythonKernelManager


def _title(nb, fallback: str) -> str:
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("#"):
                    return line.lstrip("#").strip()
    return fallback


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in re.sub(r"\x1b\[[0-9;]*m", "", text or "").splitlines() if ln.strip()]
    return lines[-1] if lines else ""


async def _execute(path: Path, out_dir: Path, *, timeout: float, env: dict,
                   progress: ConsoleProgress | None, kernel_manager_class) -> tuple[NotebookRun, Any]:
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    name = path.stem
    t0 = time.perf_counter()
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:
        run = NotebookRun(path, name, name, failure=CellFailure(0, "NotebookReadError", _last_line(str(exc))))
        return run, None
    run = NotebookRun(path, name, _title(nb, name), n_cells=len(nb.cells))
    current = {"index": -1}

    def on_cell_start(cell, cell_index, **_):
        current["index"] = cell_index
        if progress is not None and cell.cell_type == "code":
            progress.cell(name, cell_index + 1, len(nb.cells))

    client = NotebookClient(
        nb, timeout=timeout, kernel_name="python3", kernel_manager_class=kernel_manager_class,
        resources={"metadata": {"path": str(path.parent)}}, on_cell_start=on_cell_start,
        record_timing=False,
        # the kernel's own log (e.g. ipykernel 7's "running over TCP without encryption" on a
        # local socket) is noise in a build log; cell errors arrive as messages regardless
        extra_arguments=["--IPKernelApp.log_level=ERROR"],
    )
    try:
        await client.async_execute(env=env)
    except CellExecutionError as exc:
        run.failure = CellFailure(current["index"] + 1, exc.ename, _last_line(exc.evalue) or _last_line(str(exc)))
    except CellTimeoutError:
        run.failure = CellFailure(current["index"] + 1, "CellTimeoutError",
                                  f"cell ran longer than {timeout:g} s (raise --timeout)")
    except DeadKernelError as exc:
        run.failure = CellFailure(current["index"] + 1, "DeadKernelError",
                                  _last_line(str(exc)) or "kernel died (out of memory?)")
    except Exception as exc:  # kernel failed to start, zmq trouble, ...
        run.failure = CellFailure(current["index"] + 1, type(exc).__name__, _last_line(str(exc)))
    run.elapsed = time.perf_counter() - t0
    return run, nb


_PAGE_TEMPLATE = r"""{%- extends 'lab/index.html.j2' -%}
{%- block html_head_js_requirejs -%}{%- endblock html_head_js_requirejs -%}
{% block extra_css %}
<style type="text/css">
  main { max-width: 1100px; margin: 0 auto; }
  nav.pam-nav { font: 14px/1.4 system-ui, sans-serif; padding: 8px 0 14px; color: #555;
                border-bottom: 1px solid #ddd; margin-bottom: 12px; }
  nav.pam-nav a { color: #1f5fa8; text-decoration: none; }
  nav.pam-nav .pam-failed { color: #b00020; font-weight: 600; }
  details.pam-code > summary { cursor: pointer; color: #777; font: 12px system-ui, sans-serif;
                               padding: 2px 0 2px 4px; list-style-position: inside; }
  details.pam-code[open] > summary { color: #444; }
  .jp-RenderedImage img { max-width: 100%; height: auto; }
</style>
{% endblock extra_css %}
{%- block body_header -%}
{{ super() }}
<nav class="pam-nav"><a href="index.html">&larr; report index</a>
&nbsp;·&nbsp; {{ resources.pamident.source | e }}
&nbsp;·&nbsp; executed {{ resources.pamident.when | e }} in {{ resources.pamident.elapsed | e }}
{%- if resources.pamident.failure %} &nbsp;·&nbsp; <span class="pam-failed">{{ resources.pamident.failure | e }}</span>{% endif %}
</nav>
{%- endblock body_header -%}
{% block input_group -%}
{%- set tags = cell.metadata.get('tags', []) -%}
<details class="pam-code"{% if 'parameters' in tags %} open{% endif %}><summary>{{ 'parameters' if 'parameters' in tags else 'code' }}</summary>
{{ super() }}
</details>
{%- endblock input_group %}
{% block data_png scoped %}
{%- set anchor = output.metadata.get('pamident', {}).get('anchor') -%}
{%- if anchor %}<a id="{{ anchor }}"></a>{% endif -%}
{{ super() }}
{%- endblock data_png %}
"""


def _exporter():
    import jinja2
    from nbconvert import HTMLExporter

    return HTMLExporter(template_name="lab", template_file="pamident_page.html.j2",
                        extra_loaders=[jinja2.DictLoader({"pamident_page.html.j2": _PAGE_TEMPLATE})],
                        exclude_input_prompt=True, exclude_output_prompt=True)


def _thumbnail(png: bytes) -> bytes:
    from PIL import Image  # Pillow is a dependency of matplotlib

    with Image.open(io.BytesIO(png)) as img:
        img = img.convert("RGBA")
        img.thumbnail(THUMB_SIZE, Image.Resampling.LANCZOS)
        buf = io.BytesIO()
        img.save(buf, format="PNG")
    return buf.getvalue()


def _write_outputs(run: NotebookRun, nb, out_dir: Path, published_path: Path) -> None:
    """Figures, thumbnails and the HTML page of one executed (or failed) notebook."""
    import base64

    fig_dir = out_dir / "figures"
    thumb_dir = fig_dir / "thumbs"
    page = out_dir / f"{run.name}.html"
    wanted: set[str] = set()
    if nb is not None:
        heading = run.title
        for cell in nb.cells:
            if cell.cell_type == "markdown":
                heads = [ln.lstrip("#").strip() for ln in cell.source.splitlines() if ln.startswith("#")]
                if heads:
                    heading = heads[-1]
                continue
            for output in cell.get("outputs", []):
                data = output.get("data", {})
                if "image/png" not in data:
                    continue
                k = len(run.figures) + 1
                png = base64.b64decode(data["image/png"])
                target = fig_dir / f"{run.name}-{k}.png"
                thumb = thumb_dir / f"{run.name}-{k}.png"
                write_bytes(target, png)
                write_bytes(thumb, _thumbnail(png))
                wanted.update({target.name})
                output.setdefault("metadata", {})["pamident"] = {"anchor": f"fig-{k}"}
                run.figures.append(FigureRef(k, target, thumb, page, f"fig-{k}", heading))
        resources = {"pamident": {
            "source": f"notebooks/{run.source.name}",
            "when": time.strftime("%Y-%m-%d %H:%M"),
            "elapsed": f"{run.elapsed:.1f} s",
            "failure": run.failure.line(run.source.name) if run.failure else "",
        }}
        body, _ = _exporter().from_notebook_node(nb, resources=resources)
        write_text(page, body)
        run.page = page
    # figures a previous build wrote for this notebook and this one did not
    for folder in (fig_dir, thumb_dir):
        for old in folder.glob(f"{run.name}-*.png") if folder.is_dir() else ():
            if old.name not in wanted:
                old.unlink(missing_ok=True)
    if published_path.exists():
        run.published = read_published(published_path).get("items", [])


async def _run_all(paths: Sequence[Path], out_dir: Path, *, jobs: int, timeout: float,
                   cache_dir: Path | None, progress: ConsoleProgress | None) -> list[NotebookRun]:
    kmc = _kernel_manager_class()
    gate = asyncio.Semaphore(jobs)
    pub_dir = out_dir / "published"
    pub_dir.mkdir(parents=True, exist_ok=True)

    async def one(path: Path) -> NotebookRun:
        async with gate:
            published_path = pub_dir / f"{path.stem}.json"
            published_path.unlink(missing_ok=True)  # values come from this run only
            env = dict(os.environ)
            env[PUBLISH_ENV] = str(published_path.resolve())
            env.pop(CACHE_ENV, None)
            if cache_dir is not None:
                env[CACHE_ENV] = str(cache_dir.resolve())
            # figures must reach the notebook, whatever backend the caller runs with
            # (tests and CI export MPLBACKEND=Agg, under which plt.show() displays nothing)
            env["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"
            env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # quiets a debugpy warning
            run, nb = await _execute(path, out_dir, timeout=timeout, env=env, progress=progress,
                                     kernel_manager_class=kmc)
            # HTML export is CPU work in this process: keep the event loop responsive
            await asyncio.get_running_loop().run_in_executor(
                None, _write_outputs, run, nb, out_dir, published_path)
            if progress is not None:
                progress.done(run)
            return run

    return list(await asyncio.gather(*(one(p) for p in paths)))


def build_report(notebooks: str | os.PathLike | Sequence[str | os.PathLike] = "notebooks",
                 out_dir: str | os.PathLike = "reports", *, jobs: int | None = None,
                 timeout: float = DEFAULT_TIMEOUT, cache: bool = True,
                 progress: ConsoleProgress | None = None) -> ReportResult:
    """Execute the notebooks and write the report (see the module docstring).

    Parameters
    ----------
    notebooks : path-like or sequence of path-like
        A folder (its ``[0-9]*.ipynb`` are run) or an explicit list of notebooks.
    out_dir : path-like
        Output folder, created if missing.
    jobs : int, optional
        Notebooks executed at the same time (default: ``min(2, CPU count)``).
    timeout : float
        Per-cell time limit [s].
    cache : bool
        Share expensive results between notebooks through :func:`cached` (``out_dir/.cache``).
    progress : ConsoleProgress, optional
        Progress reporter; None for silence.

    Returns
    -------
    result : ReportResult
        Status, timings, figures and published values of every notebook; ``result.ok`` is
        False when a cell failed (the other pages are still written).
    """
    t0 = time.perf_counter()
    started = time.time()
    if isinstance(notebooks, (str, os.PathLike)):
        paths = find_notebooks(notebooks)
    else:
        paths = [Path(p) for p in notebooks]
        missing = [str(p) for p in paths if not p.is_file()]
        if missing:
            raise UsageError(f"{missing[0]}: no such notebook")
        if not paths:
            raise UsageError("no notebooks given")
    if not timeout > 0:
        raise UsageError(f"timeout must be positive, got {timeout}")
    jobs = jobs or min(2, os.cpu_count() or 1)
    if jobs < 1:
        raise UsageError(f"jobs must be at least 1, got {jobs}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cache_dir = out_dir / ".cache" if cache else None
    runs = asyncio.run(_run_all(paths, out_dir, jobs=jobs, timeout=timeout,
                                cache_dir=cache_dir, progress=progress))
    if cache_dir is not None and all(r.ok for r in runs):
        _prune_cache(cache_dir, started)
    result = ReportResult(out_dir, runs, time.perf_counter() - t0, jobs, cache)
    write_text(result.index, render_index(result))
    write_json(out_dir / "report.json", result.to_dict())
    return result


# ---------------------------------------------------------------------------------------
# the index page
# ---------------------------------------------------------------------------------------

_INDEX_CSS = """
body { font: 15px/1.5 system-ui, -apple-system, "Segoe UI", sans-serif; color: #222;
       margin: 0; background: #fafafa; }
main { max-width: 1200px; margin: 0 auto; padding: 24px 32px 60px; background: #fff; }
h1 { font-size: 26px; margin: 0 0 4px; } h2 { font-size: 20px; margin: 34px 0 8px;
     border-bottom: 1px solid #e3e3e3; padding-bottom: 4px; }
h3 { font-size: 16px; margin: 22px 0 6px; } h3 a { color: inherit; }
.sub { color: #666; margin: 0 0 18px; } a { color: #1f5fa8; text-decoration: none; }
a:hover { text-decoration: underline; }
table { border-collapse: collapse; margin: 6px 0 14px; font-size: 14px; }
th, td { padding: 3px 10px; border-bottom: 1px solid #eee; text-align: right; }
th { background: #f3f5f8; font-weight: 600; } td:first-child, th:first-child { text-align: left; }
td.txt { text-align: left; }
.ok { color: #1b7f3b; font-weight: 600; } .failed { color: #b00020; font-weight: 600; }
.banner { background: #fdecee; border: 1px solid #f5c2c7; color: #842029; padding: 10px 14px;
          border-radius: 6px; margin: 10px 0; }
dl.values { display: grid; grid-template-columns: max-content auto; gap: 2px 18px; margin: 6px 0 12px; }
dl.values dt { color: #555; } dl.values dd { margin: 0; font-variant-numeric: tabular-nums; }
.note { color: #666; font-size: 13px; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(300px, 1fr)); gap: 14px;
           margin: 8px 0 12px; }
h4 { font-size: 14px; margin: 14px 0 4px; }
figure { margin: 0; border: 1px solid #e5e5e5; border-radius: 6px; padding: 8px; background: #fff; }
figure img { width: 100%; height: auto; display: block; }
figcaption { font-size: 13px; color: #444; margin-top: 6px; }
"""


def _cell_html(value: Any, fmt: str | None = None) -> str:
    text = html.escape(format_value(value, fmt))
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    return f"<td>{text}</td>" if numeric else f'<td class="txt">{text}</td>'


def _item_html(item: Mapping) -> str:
    label = html.escape(str(item.get("label") or item.get("name")))
    unit = item.get("unit")
    fmt = item.get("fmt")
    note = f'<div class="note">{html.escape(item["note"])}</div>' if item.get("note") else ""
    kind, value = item.get("kind"), item.get("value")
    if kind == "table":
        head = "".join(f"<th>{html.escape(str(c))}</th>" for c in
                       [value.get("index_name") or ""] + list(value["columns"]))
        rows = "".join(
            "<tr>" + _cell_html(idx) + "".join(_cell_html(v, fmt) for v in row) + "</tr>"
            for idx, row in zip(value["index"], value["data"]))
        return f"<h4>{label}</h4>{note}<table><tr>{head}</tr>{rows}</table>"
    if kind == "mapping":
        rows = "".join(f"<tr><td>{html.escape(str(k))}</td>{_cell_html(v, fmt)}</tr>"
                       for k, v in value.items())
        return f"<h4>{label}</h4>{note}<table>{rows}</table>"
    if kind == "list":
        text = ", ".join(html.escape(format_value(v, fmt)) for v in value)
    else:
        text = html.escape(format_value(value, fmt))
    text += f" {html.escape(unit)}" if unit else ""
    return f"<dt>{label}</dt><dd>{text}{note}</dd>"


def render_index(result: ReportResult) -> str:
    """The HTML text of the index page of a build.

    Parameters
    ----------
    result : ReportResult
        The build.
    """
    from pamident import __version__

    out = result.out_dir
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>pamident report</title><style>{_INDEX_CSS}</style></head><body><main>",
             "<h1>pamident — reproduction report</h1>",
             "<p class='sub'>I. Maciejewski et al., <i>Controller of Pneumatic Muscles Implemented in "
             "Active Seat Suspension</i>, Appl. Sci. 14(14) 6385, 2024 "
             "(<a href='https://doi.org/10.3390/app14146385'>doi:10.3390/app14146385</a>). "
             "All data shipped with pamident are synthetic; every number below was computed by "
             f"the notebooks in this build ({time.strftime('%Y-%m-%d %H:%M')}, pamident {__version__}, "
             f"{result.elapsed:.0f} s).</p>"]
    if not result.ok:
        lines = "<br>".join(html.escape(s) for s in result.failure_lines())
        parts.append(f"<div class='banner'><b>Build failed.</b><br>{lines}</div>")
    glance = [(r, it) for r in result.runs for it in r.published
              if it.get("headline") and it.get("kind") in ("scalar", "list")]
    if glance:
        parts.append("<h2>At a glance</h2><table><tr><th>quantity</th><th>value</th>"
                     "<th>compare with</th><th>from</th></tr>")
        for r, it in glance:
            href = r.page.relative_to(out).as_posix() if r.page else "#"
            value = format_value(it["value"], it.get("fmt")) + (f" {it['unit']}" if it.get("unit") else "")
            parts.append(f"<tr><td>{html.escape(str(it.get('label') or it['name']))}</td>"
                         f"<td>{html.escape(value)}</td><td class='txt'>{html.escape(it.get('note') or '')}</td>"
                         f"<td class='txt'><a href='{html.escape(href)}'>{html.escape(r.name[:2])}</a></td></tr>")
        parts.append("</table>")
    parts.append("<h2>Notebooks</h2><table><tr><th>notebook</th><th>status</th><th>time [s]</th>"
                 "<th>figures</th></tr>")
    for r in result.runs:
        link = (f"<a href='{html.escape(r.page.relative_to(out).as_posix())}'>{html.escape(r.title)}</a>"
                if r.page else html.escape(r.title))
        status = ("<span class='ok'>ok</span>" if r.ok else
                  f"<span class='failed'>failed at cell {r.failure.cell}</span>")
        parts.append(f"<tr><td>{link}<div class='note'>{html.escape(r.source.name)}</div></td>"
                     f"<td class='txt'>{status}</td><td>{r.elapsed:.1f}</td><td>{len(r.figures)}</td></tr>")
    parts.append("</table>")
    parts.append("<h2>Figures and key numbers</h2>")
    for r in result.runs:
        if not (r.figures or r.published):
            continue
        href = r.page.relative_to(out).as_posix() if r.page else "#"
        parts.append(f"<h3><a href='{html.escape(href)}'>{html.escape(r.title)}</a></h3>")
        if r.figures:
            parts.append("<div class='gallery'>")
            for f in r.figures:
                target = f"{f.page.relative_to(out).as_posix()}#{f.anchor}"
                parts.append(
                    f"<figure><a href='{html.escape(target)}'><img loading='lazy' "
                    f"alt='{html.escape(f.caption)}' src='{html.escape(f.thumb.relative_to(out).as_posix())}'>"
                    f"</a><figcaption>{f.number}. {html.escape(f.caption)} · "
                    f"<a href='{html.escape(f.png.relative_to(out).as_posix())}'>PNG</a></figcaption></figure>")
            parts.append("</div>")
        scalars = [it for it in r.published if it.get("kind") in ("scalar", "list")]
        if scalars:
            parts.append("<dl class='values'>" + "".join(_item_html(it) for it in scalars) + "</dl>")
        parts.extend(_item_html(it) for it in r.published if it.get("kind") in ("table", "mapping"))
    parts.append("</main></body></html>\n")
    return "\n".join(parts)

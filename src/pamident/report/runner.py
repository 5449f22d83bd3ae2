"""The report runner: execute the notebooks, write one HTML page each and a summary index.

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
    published/NN_name.json  the values the notebook published
                            (:mod:`pamident.report.published`)
    report.json             the build as a result (:class:`ReportResult`: status, timings,
                            published values, provenance, the key numbers with their
                            source, the recordings used)
    .cache/                 results shared between notebooks (:mod:`pamident.report.cache`)

With ``recordings`` (``pamident report --recordings DIR``) a researcher's files feed the
notebooks (:mod:`pamident.report.recordings`): each notebook gets, in an
``injected-parameters`` cell after its parameters cell (as papermill injects them), the
recordings its parameters cell declares; roles without a file stay simulated, and a file
the checks refuse is named on the index and in ``report.json`` while the rest builds.
``parameters`` sets any parameter a notebook declares (``DURATION_S`` ...) the same way.

Every file is written atomically (:mod:`pamident.io.outputs`); the pages and the index are
made by :mod:`pamident.report.html`. A failing cell does not stop the other notebooks: the
page of the failing notebook is still written (with the traceback where the cell failed),
and the build ends with one line per failure naming the notebook, the cell number (1-based,
counting every cell as JupyterLab shows them) and the last line of the error;
:func:`build_report` returns a result whose ``ok`` is False and the command line exits
with status 1.

References
----------
.. [1] nbclient — executing Jupyter notebooks from Python, https://nbclient.readthedocs.io
"""

from __future__ import annotations

import asyncio
import os
import re
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pamident.errors import UsageError
from pamident.io.outputs import ensure_folder, write_bytes, write_json, write_text
from pamident.report import html
from pamident.report.cache import CACHE_ENV, prune_cache
from pamident.report.measured import KEY_NUMBERS_ITEM
from pamident.report.published import PUBLISH_ENV, read_published
from pamident.results import Provenance, Result

__all__ = ["DEFAULT_TIMEOUT", "CellFailure", "FigureRef", "NotebookRun", "ReportResult",
           "ConsoleProgress", "find_notebooks", "build_report"]

#: Default per-cell time limit of the runner [s].
DEFAULT_TIMEOUT = 600.0


# ---------------------------------------------------------------------------------------
# what a build produced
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


def _figure_files(out_dir: Path, name: str, k: int) -> tuple[Path, Path]:
    """Where the K-th figure of notebook ``name`` and its thumbnail are written."""
    png = out_dir / "figures" / f"{name}-{k}.png"
    return png, out_dir / "figures" / "thumbs" / png.name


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
        """JSON-ready summary (paths as strings, pages and figures relative to the report)."""
        return {
            "source": str(self.source), "name": self.name, "title": self.title,
            "n_cells": self.n_cells, "elapsed_s": float(self.elapsed), "ok": self.ok,
            "failure": None if self.failure is None else {
                "cell": self.failure.cell, "ename": self.failure.ename,
                "evalue": self.failure.evalue},
            "page": None if self.page is None else self.page.name,
            "figures": [f"figures/{f.png.name}" for f in self.figures],
            "figure_captions": [f.caption for f in self.figures],
            "published": self.published,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], out_dir: str | os.PathLike) -> NotebookRun:
        """Inverse of ``to_dict()``.

        Parameters
        ----------
        data : mapping
            What ``to_dict()`` wrote.
        out_dir : path-like
            The report folder the pages and figures are relative to.
        """
        out_dir = Path(out_dir)
        failure = data.get("failure")
        page = out_dir / data["page"] if data.get("page") else None
        captions = list(data.get("figure_captions") or [""] * len(data.get("figures", ())))
        run = cls(Path(data["source"]), str(data["name"]), str(data["title"]),
                  n_cells=int(data.get("n_cells", 0)), elapsed=float(data.get("elapsed_s", 0.0)),
                  failure=None if failure is None else CellFailure(**failure), page=page,
                  published=list(data.get("published", [])))
        for k, caption in enumerate(captions if page is not None else [], start=1):
            png, thumb = _figure_files(out_dir, run.name, k)
            assert page is not None  # figures are written with their notebook's page
            run.figures.append(FigureRef(k, png, thumb, page, f"fig-{k}", caption))
        return run


@dataclass
class ReportResult(Result):
    """Everything :func:`build_report` produced: the build, as a pamident result.

    It follows :mod:`pamident.results`: :meth:`summary` counts notebooks, failures,
    figures and seconds; :meth:`report` is the table ``pamident report`` prints;
    ``to_dict()`` is what ``report.json`` holds; ``provenance`` names every notebook
    with its sha256 (as it was before it ran) and the settings of the build; :meth:`plot`
    shows the time each notebook took (``pamident.plotting.reportplot.timing_plot``).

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
        Whether :func:`pamident.report.cache.cached` was enabled.
    _provenance : pamident.results.Provenance, optional
        What produced the build (set by :func:`build_report` and by reading it back).
    recordings : list of dict, optional
        The recordings folder's files (:meth:`pamident.report.recordings.RecordingSet.to_dict`).
    recordings_folder : str, optional
        The recordings folder, None when every series is simulated.
    ignored : list of str, optional
        One line per file of the folder that has no role.
    """

    kind = "report"
    version = 1

    out_dir: Path
    runs: list[NotebookRun]
    elapsed: float
    jobs: int
    cache: bool
    _provenance: Provenance | None = field(default=None, repr=False, compare=False)
    recordings: list = field(default_factory=list)
    recordings_folder: str | None = None
    ignored: list = field(default_factory=list)

    @property
    def key_numbers(self) -> list[dict]:
        """The key numbers the notebooks published (:data:`pamident.report.measured.KEY_NUMBERS_ITEM`),
        one per quantity, class and controller (the first notebook to publish one wins)."""
        seen, out = set(), []
        for r in self.runs:
            for it in r.published:
                if it.get("name") != KEY_NUMBERS_ITEM or it.get("kind") != "list":
                    continue
                for row in it["value"]:
                    key = (row.get("quantity"), row.get("class"), row.get("controller"))
                    if key not in seen:
                        seen.add(key)
                        out.append(row)
        return out

    def unusable_lines(self) -> list[str]:
        """One line per recording the figures could not use."""
        return [f["check"] for f in self.recordings if not f.get("usable", True)]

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

    def summary(self) -> dict[str, Any]:
        """Counts and time of the build: notebooks ok and failed, figures, values, seconds."""
        n_ok = sum(r.ok for r in self.runs)
        return {"ok": self.ok, "notebooks": len(self.runs), "notebooks_ok": n_ok,
                "notebooks_failed": len(self.runs) - n_ok,
                "figures": sum(len(r.figures) for r in self.runs),
                "published_values": sum(len(r.published) for r in self.runs),
                "elapsed_s": float(self.elapsed), "jobs": self.jobs, "cache": self.cache,
                "recordings": len(self.recordings),
                "recordings_unusable": len(self.unusable_lines())}

    def report(self) -> str:
        """Table of the build: one line per notebook (status, time, figures, values)."""
        width = max([len(r.name) for r in self.runs] + [8])
        statuses = ["ok" if r.failure is None else f"FAILED at cell {r.failure.cell}"
                    for r in self.runs]
        sw = max(len(s) for s in [*statuses, "status"])
        lines = [f"{'notebook':<{width}}  {'status':<{sw}}  time [s]  figures  values"]
        for r, status in zip(self.runs, statuses):
            lines.append(f"{r.name:<{width}}  {status:<{sw}}  {r.elapsed:8.1f}  {len(r.figures):7d}"
                         f"  {len(r.published):6d}")
        n_fig = sum(len(r.figures) for r in self.runs)
        if self.recordings_folder:
            n_used = len(self.recordings) - len(self.unusable_lines())
            lines.append(f"recordings {self.recordings_folder}: {n_used} used, "
                         f"{len(self.unusable_lines())} unusable")
            lines.extend(f"  unusable: {line}" for line in self.unusable_lines())
        lines.append(f"{len(self.runs)} notebooks, {n_fig} figures in {self.elapsed:.1f} s "
                     f"({self.jobs} at a time, cache {'on' if self.cache else 'off'}) → {self.index}")
        return "\n".join(lines)

    def plot(self, ax=None, **style):
        """Time per notebook as horizontal bars, failed ones marked.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Draw there instead of a new figure.
        **style
            Passed to ``pamident.plotting.reportplot.timing_plot``.
        """
        from pamident.plotting.reportplot import timing_plot

        return timing_plot(self, ax=ax, **style)

    def _payload(self) -> dict[str, Any]:
        # the keys report.json has always had first; out_dir lets the runs be read back
        return {"ok": self.ok, "elapsed_s": float(self.elapsed), "jobs": self.jobs,
                "cache": self.cache, "notebooks": [r.to_dict() for r in self.runs],
                "out_dir": str(self.out_dir), "key_numbers": self.key_numbers,
                "recordings_folder": self.recordings_folder, "recordings": self.recordings,
                "unusable_recordings": [f["file"] for f in self.recordings
                                        if not f.get("usable", True)],
                "ignored_files": list(self.ignored)}

    @classmethod
    def _from_payload(cls, payload: Mapping[str, Any], provenance: Provenance) -> ReportResult:
        out_dir = Path(payload["out_dir"])
        runs = [NotebookRun.from_dict(n, out_dir) for n in payload["notebooks"]]
        return cls(out_dir, runs, float(payload["elapsed_s"]), int(payload["jobs"]),
                   bool(payload["cache"]), _provenance=provenance,
                   recordings=list(payload.get("recordings", [])),
                   recordings_folder=payload.get("recordings_folder"),
                   ignored=list(payload.get("ignored_files", [])))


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
        status = ("done" if run.failure is None
                  else "FAILED: " + run.failure.line(run.source.name))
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

        # (jupyter_client types the synchronous manager's start_kernel on the async one)
        async def start_kernel(self, **kw):  # type: ignore[override]
            # The kernel's own log (e.g. the ZMQ traceback of a cell interrupted at its
            # timeout) is not the user's business: what a cell prints is captured in the
            # notebook, and a failure is reported in one line by the runner.
            kw.setdefault("stderr", subprocess.DEVNULL)
            return await super().start_kernel(**kw)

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


def _inject(nb, parameters: Mapping[str, Any], recordings) -> None:
    """Put the build's parameters and recordings into the notebook (in memory only)."""
    from pamident.report.recordings import declared_parameters, inject_parameters

    declared = declared_parameters(nb)
    values = {k: v for k, v in parameters.items() if k in declared}
    if recordings is not None:
        values.update(recordings.parameters(nb))
    inject_parameters(nb, values)


async def _execute(path: Path, out_dir: Path, *, timeout: float, env: dict,
                   progress: ConsoleProgress | None, kernel_manager_class,
                   parameters: Mapping[str, Any] | None = None,
                   recordings=None) -> tuple[NotebookRun, Any]:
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
    _inject(nb, parameters or {}, recordings)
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



def _write_outputs(run: NotebookRun, nb, out_dir: Path, published_path: Path) -> None:
    """Figures, thumbnails and the HTML page of one executed (or failed) notebook."""
    import base64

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
                target, thumb = _figure_files(out_dir, run.name, k)
                write_bytes(target, png)
                write_bytes(thumb, html.thumbnail(png))
                wanted.update({target.name})
                output.setdefault("metadata", {})["pamident"] = {"anchor": f"fig-{k}"}
                run.figures.append(FigureRef(k, target, thumb, page, f"fig-{k}", heading))
        write_text(page, html.render_page(
            nb, source=f"notebooks/{run.source.name}", when=time.strftime("%Y-%m-%d %H:%M"),
            elapsed=run.elapsed, failure=run.failure.line(run.source.name) if run.failure else ""))
        run.page = page
    # figures a previous build wrote for this notebook and this one did not
    fig_dir = _figure_files(out_dir, run.name, 1)[0].parent
    for folder in (fig_dir, fig_dir / "thumbs"):
        for old in folder.glob(f"{run.name}-*.png") if folder.is_dir() else ():
            if old.name not in wanted:
                old.unlink(missing_ok=True)
    if published_path.exists():
        run.published = read_published(published_path).get("items", [])


async def _run_all(paths: Sequence[Path], out_dir: Path, *, jobs: int, timeout: float,
                   cache_dir: Path | None, progress: ConsoleProgress | None,
                   parameters: Mapping[str, Any] | None = None,
                   recordings=None) -> list[NotebookRun]:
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
                                     kernel_manager_class=kmc, parameters=parameters,
                                     recordings=recordings)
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
                 progress: ConsoleProgress | None = None,
                 recordings: str | os.PathLike | None = None,
                 parameters: Mapping[str, Any] | None = None) -> ReportResult:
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
        Share expensive results between notebooks through
        :func:`pamident.report.cache.cached` (``out_dir/.cache``).
    progress : ConsoleProgress, optional
        Progress reporter; None for silence.
    recordings : path-like, optional
        A researcher's recordings folder (:func:`pamident.report.recordings.scan_recordings`):
        its files replace the simulated series of the roles they fill.
    parameters : mapping, optional
        ``{NAME: value}`` set in every notebook whose parameters cell assigns NAME
        (Python literals, e.g. ``{"DURATION_S": 60.0}``).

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
    recset = None
    if recordings is not None:
        from pamident.report.recordings import scan_recordings

        recset = scan_recordings(recordings)  # a bad folder or map.json: one line, no build
    ensure_folder(out_dir)  # a read-only or blocked --out is one line, before any work
    # the notebooks as they were when the build started (nbclient never writes them back)
    inputs = list(paths) + ([f.path for f in recset.files] if recset is not None else [])
    provenance = Provenance.of(inputs, {"out_dir": str(out_dir), "jobs": jobs,
                                        "timeout_s": float(timeout), "cache": bool(cache),
                                        "recordings": None if recset is None else str(recordings),
                                        "parameters": dict(parameters or {})})
    cache_dir = out_dir / ".cache" if cache else None
    runs = asyncio.run(_run_all(paths, out_dir, jobs=jobs, timeout=timeout,
                                cache_dir=cache_dir, progress=progress,
                                parameters=parameters, recordings=recset))
    if cache_dir is not None and all(r.ok for r in runs):
        prune_cache(cache_dir, started)
    result = ReportResult(out_dir, runs, time.perf_counter() - t0, jobs, cache,
                          _provenance=provenance,
                          recordings=[] if recset is None else recset.to_dict(),
                          recordings_folder=None if recset is None else str(recordings),
                          ignored=[] if recset is None else list(recset.ignored))
    write_text(result.index, html.render_index(result))
    write_json(out_dir / "report.json", result.to_dict())
    return result

"""Design sweeps: the full factorial of seat parameters on excitation classes.

:func:`run_sweep` simulates every point of a grid (:mod:`pamident.design.grid`) on every
excitation class asked for and gives one row per point and class
(:class:`SweepResult`): the grid values as given, the class, SEAT, the body's weighted
rms, the travel, the end-stop contacts and the air power. The runs go to an executor
(:mod:`pamident.design.executors`: this process, local processes or a dask cluster) in
batches of the compiled kernel; every random input is seeded, so a point gives the same
row wherever it is computed.

A sweep written to a file is resumable: the file starts with a record of the settings
that produced it (:meth:`SweepSpec.settings`); run again with the same settings it skips
the points already there, and a file written with other settings is refused rather than
mixed (:func:`read_results`). CSV, or Parquet for a path ending in ``.parquet``
(``docs/design.md``).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pamident.design.executors import METRICS, evaluate, make_tasks, open_executor
from pamident.design.grid import grid_points, point_changes
from pamident.errors import DataError, UsageError
from pamident.results import Provenance, Result

__all__ = ["SweepSpec", "SweepResult", "run_sweep", "read_results", "write_results",
           "pareto_front", "SETTINGS_KEY", "CHECKPOINT_S"]

#: Key of the settings record in a results file (CSV comment line, Parquet metadata).
SETTINGS_KEY = "pamident-sweep"
#: A resumable sweep rewrites its file at most this often while it runs [s].
CHECKPOINT_S = 5.0


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes.

    Parameters
    ----------
    axes : tuple of GridAxis
        The grid (full factorial, the last axis varying fastest).
    excitations : tuple of str
        ISO 7096 classes, each point runs on each.
    duration : float
        Record length [s].
    seed : int
        Seed of the excitations and of the controller's jitter and noise (the same for
        every point: the points differ by their parameters only).
    base : Seat
        The seat the grid changes (``--set`` overrides applied).
    internal_rate : float
        Internal integration rate [Hz].
    """

    axes: tuple
    excitations: tuple
    duration: float = 60.0
    seed: int = 0
    base: Any = None
    internal_rate: float = 10_000.0

    def __post_init__(self):
        from pamident.seat.seat import Seat
        from pamident.signals.excitation import get_class

        if self.base is None:
            object.__setattr__(self, "base", Seat())
        object.__setattr__(self, "axes", tuple(self.axes))
        names = tuple(get_class(e).name for e in self.excitations)
        if not names:
            raise UsageError("a sweep needs at least one excitation class")
        if len(set(names)) != len(names):
            raise UsageError(f"excitation classes given twice: {', '.join(names)}")
        object.__setattr__(self, "excitations", names)
        if not (isinstance(self.duration, (int, float)) and math.isfinite(self.duration)
                and self.duration > 0):
            raise UsageError(f"duration must be a positive number of seconds, got "
                             f"{self.duration!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise UsageError(f"seed must be a whole number ≥ 0, got {self.seed!r}")
        if not self.axes:
            raise UsageError("a sweep needs at least one --grid axis")
        columns = [a.name for a in self.axes]
        reserved = {"point", "excitation", *METRICS}
        clash = sorted(set(columns) & reserved)
        if clash:
            raise UsageError(f"--grid {clash[0]}: the name clashes with a result column; "
                             "use the dotted name")
        grid_points(self.axes)  # refuses a parameter given twice

    @property
    def points(self) -> list[tuple]:
        """Every grid point (indices of its values)."""
        return grid_points(self.axes)

    @property
    def columns(self) -> list[str]:
        """The columns of a row, in order."""
        return ["point", *(a.name for a in self.axes), "excitation", *METRICS]

    def settings(self) -> dict[str, Any]:
        """Everything the rows depend on, JSON-ready (the record that guards a resume)."""
        from pamident import __version__

        return {"grid": [a.to_dict() for a in self.axes],
                "excitation": list(self.excitations), "duration_s": float(self.duration),
                "seed": int(self.seed), "internal_rate_Hz": float(self.internal_rate),
                "seat": _plain(self.base.to_dict()), "pamident_version": __version__}

    def point_inputs(self) -> list[tuple]:
        """Per point: its index, its columns (JSON units) and its seat changes (SI)."""
        out = []
        for index, point in enumerate(self.points):
            columns = {a.name: a.values[i] for a, i in zip(self.axes, point)}
            out.append((index, columns, point_changes(self.axes, point)))
        return out


@dataclass
class SweepResult(Result):
    """The rows of a sweep: one per grid point and excitation class.

    Parameters
    ----------
    settings : dict
        :meth:`SweepSpec.settings` of the sweep.
    rows : list of dict
        The rows, by class then point (see :attr:`SweepSpec.columns`).
    elapsed : float
        Wall time of the run that completed it [s] (0 when read back).
    skipped : int
        Rows found in the file and not computed again.
    _provenance : pamident.results.Provenance, optional
        Set when the result is read back from its JSON.
    """

    settings: dict
    rows: list
    elapsed: float = 0.0
    skipped: int = 0
    _provenance: Provenance | None = field(default=None, repr=False, compare=False)

    kind = "sweep"

    @property
    def provenance(self) -> Provenance:
        """The sweep's settings and seed."""
        return self._provenance or Provenance((), self.settings, self.settings.get("seed"))

    @property
    def grid_names(self) -> list[str]:
        """The grid's column names, as given."""
        return [g["name"] for g in self.settings.get("grid", [])]

    def to_frame(self):
        """The rows as a DataFrame (the columns of the results file)."""
        import pandas as pd

        columns = ["point", *self.grid_names, "excitation", *METRICS]
        return pd.DataFrame(self.rows, columns=columns)

    def best(self, excitation: str) -> dict[str, Any]:
        """The row of lowest SEAT on one class (ties: lowest point index).

        Parameters
        ----------
        excitation : str
            Class name.
        """
        rows = [r for r in self.rows if r["excitation"] == excitation
                and math.isfinite(r["seat"])]
        if not rows:
            raise DataError(f"the sweep has no finite row on {excitation}")
        return min(rows, key=lambda r: (r["seat"], r["point"]))

    def summary(self) -> dict[str, Any]:
        """Counts, and per class the lowest SEAT and where (flat, JSON scalars)."""
        out: dict[str, Any] = {"points": len({r["point"] for r in self.rows}),
                               "excitations": len(self.settings.get("excitation", [])),
                               "rows": len(self.rows), "skipped": self.skipped,
                               "duration_s": self.settings.get("duration_s"),
                               "seed": self.settings.get("seed"),
                               "elapsed_s": round(self.elapsed, 3)}
        for name in self.settings.get("excitation", []):
            try:
                best = self.best(name)
            except DataError:
                continue
            out[f"best_seat_{name}"] = best["seat"]
            for g in self.grid_names:
                out[f"best_{g}_{name}"] = best[g]
        return out

    def report(self) -> str:
        """The sweep in a few lines: the grid, and the lowest SEAT per class."""
        grid = ", ".join(f"{g['name']} {g['values'][0]:g}…{g['values'][-1]:g} "
                         f"({len(g['values'])})" for g in self.settings["grid"])
        lines = [f"sweep: {grid} on {', '.join(self.settings['excitation'])}, "
                 f"{self.settings['duration_s']:g} s, seed {self.settings['seed']}",
                 f"  {len(self.rows)} rows ({self.skipped} from the file, "
                 f"{len(self.rows) - self.skipped} computed in {self.elapsed:.1f} s)"]
        for name in self.settings["excitation"]:
            try:
                b = self.best(name)
            except DataError:
                lines.append(f"  {name}: no finite row")
                continue
            at = ", ".join(f"{g} = {b[g]:g}" for g in self.grid_names)
            lines.append(f"  {name}: lowest SEAT {b['seat']:.3f} at {at} (max |z| "
                         f"{b['max_abs_z_mm']:.1f} mm, {b['endstop_contacts']} end-stop "
                         f"contacts, peak air {b['peak_air_power_W']:.1f} W)")
        return "\n".join(lines)

    def plot(self, ax=None, **style):
        """Pareto fronts of comfort against travel and air power
        (:func:`pamident.plotting.designplot.pareto_plot`).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Draw there.
        **style
            Passed to the plot function.
        """
        from pamident.plotting.designplot import pareto_plot

        return pareto_plot(self.to_frame(), ax=ax, **style)

    def _payload(self) -> dict[str, Any]:
        return {"summary": self.summary(), "settings": self.settings, "rows": self.rows,
                "elapsed_s": self.elapsed, "skipped": self.skipped}

    @classmethod
    def _from_payload(cls, payload, provenance):
        return cls(dict(payload["settings"]), [dict(r) for r in payload["rows"]],
                   float(payload.get("elapsed_s", 0.0)), int(payload.get("skipped", 0)),
                   _provenance=provenance)


def pareto_front(frame, objectives: Sequence[str] = ("seat", "max_abs_z_mm",
                                                      "peak_air_power_W")):
    """Which rows no other row beats in every objective (all minimised).

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows of one class (NaN objectives are never on the front).
    objectives : sequence of str
        Columns to minimise.

    Returns
    -------
    numpy.ndarray of bool
        True for the non-dominated rows.
    """
    import numpy as np

    values = frame[list(objectives)].to_numpy(dtype=float)
    finite = np.all(np.isfinite(values), axis=1)
    front = np.zeros(len(values), dtype=bool)
    candidates = values[finite]
    for i in np.flatnonzero(finite):
        v = values[i]
        dominated = np.any(np.all(candidates <= v, axis=1) & np.any(candidates < v, axis=1))
        front[i] = not dominated
    return front


# -- files ------------------------------------------------------------------------------

def _plain(obj):
    from pamident.io.outputs import to_json_text

    return json.loads(to_json_text(obj))


def _is_parquet(path) -> bool:
    return Path(path).suffix.lower() == ".parquet"


def write_results(path, settings: dict, rows: list, columns: Sequence[str]) -> Path:
    """Write the rows with their settings record, atomically (CSV or Parquet).

    Parameters
    ----------
    path : path-like
        Destination (``.parquet``: Parquet, else CSV).
    settings : dict
        :meth:`SweepSpec.settings`.
    rows : list of dict
        The rows.
    columns : sequence of str
        Column order.
    """
    import pandas as pd

    from pamident.io.outputs import atomic_path

    frame = pd.DataFrame(rows, columns=list(columns))
    record = json.dumps(_plain(settings), separators=(",", ":"), sort_keys=True)
    with atomic_path(path) as tmp:
        if _is_parquet(path):
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.Table.from_pandas(frame, preserve_index=False)
            meta = dict(table.schema.metadata or {})
            meta[SETTINGS_KEY.encode()] = record.encode()
            pq.write_table(table.replace_schema_metadata(meta), tmp)
        else:
            with open(tmp, "w", encoding="utf-8", newline="") as fh:
                fh.write(f"# {SETTINGS_KEY}: {record}\n")
                frame.to_csv(fh, index=False)
    return Path(path)


def read_results(path) -> tuple[dict, list]:
    """The settings record and the rows of a results file.

    Parameters
    ----------
    path : path-like
        A file written by :func:`write_results`.

    Raises
    ------
    DataError
        Not a sweep results file (no settings record), or unreadable.
    """
    import pandas as pd

    path = Path(path)
    try:
        if _is_parquet(path):
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            raw = (table.schema.metadata or {}).get(SETTINGS_KEY.encode())
            if raw is None:
                raise DataError(f"{path}: not a pamident sweep file (no settings record)")
            settings = json.loads(raw.decode())
            frame = table.to_pandas()
        else:
            with open(path, encoding="utf-8") as fh:
                first = fh.readline()
                prefix = f"# {SETTINGS_KEY}: "
                if not first.startswith(prefix):
                    raise DataError(f"{path}: not a pamident sweep file (its first line is not "
                                    f"the '{prefix.strip()}' settings record)")
                settings = json.loads(first[len(prefix):])
                frame = pd.read_csv(fh)
    except (OSError, ValueError) as exc:
        if isinstance(exc, DataError):
            raise
        raise DataError(f"{path}: cannot be read as sweep results ({exc})") from None
    return settings, frame.to_dict("records")


def _differences(old: dict, new: dict) -> list[str]:
    keys = sorted(set(old) | set(new))
    return [k for k in keys if old.get(k) != new.get(k)]


def _resume(path, spec: SweepSpec) -> list:
    """Rows of an earlier run of the same sweep (refusing a file of another sweep)."""
    if path is None or not Path(path).exists():
        return []
    settings, rows = read_results(path)
    wanted = _plain(spec.settings())
    differ = _differences(settings, wanted)
    if differ:
        raise UsageError(f"{path} holds a sweep with other settings ({', '.join(differ)} "
                         "differ); give another -o, or delete the file to start again")
    columns = spec.columns
    if rows and set(rows[0]) != set(columns):
        raise DataError(f"{path}: its columns are not those of this sweep; delete it to start "
                        "again")
    return [_typed(r, spec) for r in rows]


def _typed(row: dict, spec: SweepSpec) -> dict:
    """A row read back with the types the sweep writes (ints stay ints)."""
    out = dict(row)
    out["point"] = int(out["point"])
    out["endstop_contacts"] = int(out["endstop_contacts"])
    for axis in spec.axes:
        kind = type(axis.values[0])
        out[axis.name] = kind(out[axis.name])
    return out


def run_sweep(spec: SweepSpec, *, output=None, workers: int = 1, scheduler=None,
              progress: Callable | None = None, task_size: int | None = None) -> SweepResult:
    """Run a sweep (resuming from ``output`` if it holds part of it).

    Parameters
    ----------
    spec : SweepSpec
        What to compute.
    output : path-like, optional
        Results file, rewritten (atomically) as rows arrive, at most every
        :data:`CHECKPOINT_S` seconds, and at the end; rows already in it are not computed
        again.
    workers : int
        Local processes (1: this process).
    scheduler : str or distributed.Client, optional
        Run on this dask cluster instead.
    progress : callable, optional
        ``progress(done, total)`` as runs complete.
    task_size : int, optional
        Seats per task (default :data:`pamident.design.executors.TASK_SIZE`).

    Returns
    -------
    SweepResult
    """
    from pamident.design.executors import TASK_SIZE

    t0 = time.perf_counter()
    settings = spec.settings()
    old = _resume(output, spec)
    done = {(r["excitation"], r["point"]) for r in old}
    inputs = spec.point_inputs()
    todo = {e: [p for p in inputs if (e, p[0]) not in done] for e in spec.excitations}
    tasks = make_tasks(spec.base, spec.excitations, todo, spec.duration, spec.seed,
                       spec.internal_rate, task_size or TASK_SIZE)
    rows = list(old)
    last = [time.perf_counter()]

    def checkpoint(chunk):
        rows.extend(chunk)
        if output is not None and time.perf_counter() - last[0] >= CHECKPOINT_S:
            write_results(output, settings, _ordered(rows, spec), spec.columns)
            last[0] = time.perf_counter()

    if tasks:
        with open_executor(workers, scheduler) as executor:
            evaluate(tasks, executor, progress=progress, on_rows=checkpoint)
    rows = _ordered(rows, spec)
    if output is not None and (tasks or not Path(output).exists()):
        write_results(output, settings, rows, spec.columns)
    return SweepResult(settings, rows, time.perf_counter() - t0, len(old))


def _ordered(rows: list, spec: SweepSpec) -> list:
    order = {e: i for i, e in enumerate(spec.excitations)}
    return sorted(rows, key=lambda r: (order[r["excitation"]], r["point"]))

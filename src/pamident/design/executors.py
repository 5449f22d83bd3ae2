"""Where the runs of a design study are computed: in this process, in local worker
processes, or on a dask.distributed cluster.

A study (a sweep, a tuning, a Monte Carlo) is cut into *tasks* — one excitation class
and a batch of seats each, simulated together by
:func:`pamident.seat.batch.simulate_batch` — and :func:`evaluate` hands them to an
executor (:func:`open_executor`). Every task is a pure function of its inputs (the seat,
the class, the seed, the duration), and the batched kernel gives every seat the run it
has alone, so the rows do not depend on the executor, the number of workers or how the
seats were batched: a sweep on a laptop and on a cluster agree to the last digit
(``docs/design.md``).
"""

from __future__ import annotations

import contextlib
import functools
import os
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from pamident.errors import PamidentError, RunError, UsageError

__all__ = ["Task", "run_task", "make_tasks", "evaluate", "open_executor", "SerialExecutor",
           "LocalExecutor", "DaskExecutor", "TASK_SIZE", "METRICS"]

#: Seats per task: enough to amortise the excitation and the task overhead and to fill
#: the batched kernel, few enough that the workers stay balanced.
TASK_SIZE = 16

#: The figures of a run that become columns of a row (see
#: :func:`pamident.seat.metrics.run_summaries`).
METRICS = ("seat", "body_aw_mps2", "platform_aw_mps2", "max_abs_z_mm", "endstop_contacts",
           "time_in_contact_s", "peak_air_power_W", "peak_air_exergy_W",
           "mean_air_power_W", "max_pressure_bar")


@dataclass(frozen=True)
class Task:
    """A batch of seats on one excitation class.

    Parameters
    ----------
    base : Seat
        The seat every point changes.
    excitation : str
        ISO 7096 class (``EM5``).
    duration : float
        Record length [s].
    seed : int
        Seed of the excitation and of the controller's jitter and noise.
    internal_rate : float
        Internal integration rate [Hz].
    points : tuple of (int, dict, dict)
        Per seat: its index, its columns (name → value in JSON units, as given) and its
        :meth:`~pamident.seat.seat.Seat.with_` changes (SI).
    """

    base: Any
    excitation: str
    duration: float
    seed: int
    internal_rate: float
    points: tuple = field(default_factory=tuple)


@functools.lru_cache(maxsize=8)
def _excitation(name: str, duration: float, seed: int):
    """The platform motion of a class, synthesised once per process.

    At the class's horizontal level, as ``pamident simulate --excitation CLASS`` applies it,
    so that a swept point reproduces the simulation of the same seat.
    """
    from pamident.signals.excitation import synthesize
    from pamident.signals.iso7096 import horizontal_level

    return synthesize(name, duration, seed=seed, scale=horizontal_level(name))


def run_task(task: Task) -> list[dict[str, Any]]:
    """Simulate a task's seats together and return one row per seat.

    Parameters
    ----------
    task : Task
        The task.

    Returns
    -------
    list of dict
        Per seat: ``point``, its columns, ``excitation`` and :data:`METRICS`.
    """
    from pamident.seat.batch import simulate_batch

    motion = _excitation(task.excitation, float(task.duration), int(task.seed))
    seats = [task.base.with_(**changes) for _, _, changes in task.points]
    runs = simulate_batch(motion, seats, internal_rate=task.internal_rate, seed=task.seed,
                          batch_size=len(seats))
    rows = []
    for (index, columns, _), run in zip(task.points, runs):
        summary = run.summary()
        rows.append({"point": index, **columns, "excitation": task.excitation,
                     **{k: summary[k] for k in METRICS}})
    return rows


class SerialExecutor:
    """Runs the tasks one after the other in this process."""

    name = "serial"

    def map_unordered(self, func: Callable, tasks: Sequence) -> Iterator:
        """Results of ``func`` on each task, as they complete.

        Parameters
        ----------
        func : callable
            The task function.
        tasks : sequence
            Its inputs.
        """
        for task in tasks:
            yield func(task)


class LocalExecutor:
    """Runs the tasks in ``workers`` local processes.

    Processes are forked when this process runs no other thread (fast: the compiled
    kernel is inherited), else started from a fork server.

    Parameters
    ----------
    workers : int
        Number of processes.
    """

    name = "local"

    def __init__(self, workers: int):
        import concurrent.futures
        import multiprocessing

        method = "fork" if threading.active_count() == 1 and os.name == "posix" else "spawn"
        if method == "spawn" and "forkserver" in multiprocessing.get_all_start_methods():
            method = "forkserver"
        self.workers = int(workers)
        self._pool = concurrent.futures.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=multiprocessing.get_context(method))

    def map_unordered(self, func: Callable, tasks: Sequence) -> Iterator:
        """Results of ``func`` on each task, as they complete.

        Parameters
        ----------
        func : callable
            The task function (importable: it is sent to the workers by name).
        tasks : sequence
            Its inputs.
        """
        import concurrent.futures

        futures = [self._pool.submit(func, t) for t in tasks]
        try:
            for future in concurrent.futures.as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        """Stop the worker processes."""
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    """Runs the tasks on an existing dask.distributed cluster.

    Parameters
    ----------
    scheduler : str or distributed.Client
        The scheduler's address (``tcp://host:8786``) or a connected client.
    """

    name = "dask"

    def __init__(self, scheduler):
        try:
            import distributed
        except ImportError:
            raise UsageError("--scheduler needs dask.distributed: pip install distributed") \
                from None
        if isinstance(scheduler, distributed.Client):
            self.client, self._own = scheduler, False
        else:
            try:
                self.client = distributed.Client(str(scheduler), timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise UsageError(f"cannot reach the dask scheduler at {scheduler}: {exc}") \
                    from None
            self._own = True

    def map_unordered(self, func: Callable, tasks: Sequence) -> Iterator:
        """Results of ``func`` on each task, as they complete.

        Parameters
        ----------
        func : callable
            The task function (the workers must have pamident installed).
        tasks : sequence
            Its inputs.
        """
        import distributed

        futures = self.client.map(func, list(tasks), pure=False)
        try:
            for future in distributed.as_completed(futures):
                yield future.result()
        finally:
            self.client.cancel(futures)

    def close(self) -> None:
        """Disconnect (a client passed in is left connected)."""
        if self._own:
            self.client.close()


@contextlib.contextmanager
def open_executor(workers: int = 1, scheduler=None):
    """The executor asked for: serial, local processes or a dask cluster.

    Parameters
    ----------
    workers : int
        Local processes (1: this process).
    scheduler : str or distributed.Client, optional
        A dask scheduler's address or client; overrides ``workers``.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise UsageError(f"workers must be a whole number ≥ 1, got {workers!r}")
    executor: SerialExecutor | LocalExecutor | DaskExecutor
    if scheduler is not None:
        executor = DaskExecutor(scheduler)
    elif workers > 1:
        executor = LocalExecutor(workers)
    else:
        executor = SerialExecutor()
    try:
        yield executor
    finally:
        close = getattr(executor, "close", None)
        if close is not None:
            close()


def make_tasks(base, excitations: Iterable[str], points: Sequence | dict[str, list],
               duration: float,
               seed: int, internal_rate: float, task_size: int = TASK_SIZE) -> list[Task]:
    """Cut (class, point) runs into tasks of at most ``task_size`` seats of one class.

    Parameters
    ----------
    base : Seat
        The seat every point changes.
    excitations : iterable of str
        Classes.
    points : sequence of (int, dict, dict)
        Per point: index, columns, changes (see :class:`Task`); per class, the points to
        run.
    duration : float
        Record length [s].
    seed : int
        Seed.
    internal_rate : float
        Internal rate [Hz].
    task_size : int
        Most seats per task.
    """
    tasks = []
    for name in excitations:
        chosen = points[name] if isinstance(points, dict) else points
        for start in range(0, len(chosen), task_size):
            tasks.append(Task(base, name, float(duration), int(seed), float(internal_rate),
                              tuple(chosen[start:start + task_size])))
    return tasks


def evaluate(tasks: Sequence[Task], executor, progress: Callable | None = None,
             on_rows: Callable | None = None) -> list[dict[str, Any]]:
    """Run tasks on an executor and collect their rows (in task order, not arrival order).

    Parameters
    ----------
    tasks : sequence of Task
        The tasks.
    executor : SerialExecutor, LocalExecutor or DaskExecutor
        Where to run them (:func:`open_executor`).
    progress : callable, optional
        Called as ``progress(runs_done, runs_total)`` after each task.
    on_rows : callable, optional
        Called with each finished task's rows (checkpoints).

    Raises
    ------
    RunError
        A task failed (its error in one line).
    """
    total = sum(len(t.points) for t in tasks)
    done = 0
    rows: list[dict[str, Any]] = []
    if progress is not None:
        progress(0, total)
    try:
        for chunk in executor.map_unordered(run_task, tasks):
            rows.extend(chunk)
            done += len(chunk)
            if on_rows is not None:
                on_rows(chunk)
            if progress is not None:
                progress(done, total)
    except PamidentError:
        raise
    except Exception as exc:  # a worker's failure: say what, not where
        raise RunError(f"a simulation task failed on the {executor.name} executor: "
                       f"{type(exc).__name__}: {exc}") from None
    order = {t.excitation: i for i, t in enumerate(tasks)}
    rows.sort(key=lambda r: (order.get(r["excitation"], 0), r["point"]))
    return rows

"""Wall-clock timing shared by the benchmark scripts (medians, never single runs)."""

from __future__ import annotations

import statistics
import time


def timings(func, repeat: int, warmup: bool = False) -> list[float]:
    """Wall times [s] of ``repeat`` calls of ``func()`` (after one untimed call if ``warmup``)."""
    if warmup:
        func()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        out.append(time.perf_counter() - t0)
    return out


def median_time(func, repeat: int, warmup: bool = False) -> float:
    """Median wall time [s] of ``func()`` over ``repeat`` calls (see :func:`timings`)."""
    return statistics.median(timings(func, repeat, warmup))

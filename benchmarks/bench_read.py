"""Benchmark of the time-series reader (target: at most 1.3x ``pandas.read_csv(usecols=...)``).

The record is what ``pamident simulate -o`` writes for 600 s at 1 kHz: 600 000 rows of the
13 time-series columns at 8 significant digits behind a ``# key: value`` header. ``analyze``
needs three of them (time, platform and body acceleration). Medians of repeated runs:

* baseline: ``pandas.read_csv(path, comment="#", usecols=[the three columns])`` — parsing
  only the needed columns, nothing checked;
* the reader: :func:`pamident.io.timeseries.read_timeseries` with ``usecols`` — header,
  parse, numeric checks, clock fit (rate and jitter), plausibility ranges;
* the reader reading every column (what a caller that does not say which it needs gets).

A second record, printed to 1 ms at 400 Hz for 600 s, times the clock's slow path (stamps
that are uniform only within their printed resolution).

Run: ``.venv/bin/python benchmarks/bench_read.py`` (or ``make bench``).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from _timing import median_time  # benchmarks/_timing.py

DURATION, FS = 600.0, 1000.0
TARGET = 1.3
NEEDED = ["time_s", "platform_acc_mps2", "body_acc_mps2"]


def _record(fs: float, duration: float, decimals: int | None = None) -> pd.DataFrame:
    from pamident.io.timeseries import COLUMNS

    n = int(duration * fs)
    t = np.arange(n) / fs
    if decimals is not None:
        t = np.round(t, decimals)
    rng = np.random.default_rng(0)
    cols = {c: (t if c == "time_s" else rng.standard_normal(n) * 0.5) for c in COLUMNS
            if c != "platform_disp_mm"}
    cols["p1_bar"] = 3.0 + 0.1 * cols["p1_bar"]
    cols["p2_bar"] = 3.0 + 0.1 * cols["p2_bar"]
    return pd.DataFrame(cols)


def main() -> int:
    from pamident.io.timeseries import read_timeseries, write_timeseries

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.csv"
        write_timeseries(path, _record(FS, DURATION), {"source": "benchmark", "seed": 0})
        size = path.stat().st_size / 1e6
        require = NEEDED[1:]

        def baseline():
            return pd.read_csv(path, comment="#", usecols=NEEDED)

        def reader():
            return read_timeseries(path, require=require, usecols=require)

        def reader_all():
            return read_timeseries(path, require=require)

        baseline(), reader()  # warm the page cache and imports
        t_base, t_read, t_base2, t_all = [], [], [], []
        for _ in range(5):  # interleaved, so that load on the machine hits both alike
            t_base.append(median_time(baseline, 1))
            t_read.append(median_time(reader, 1))
            t_base2.append(median_time(baseline, 1))
        t_all = median_time(reader_all, 3)
        base = float(np.median(t_base + t_base2))
        read = float(np.median(t_read))

        slow = Path(tmp) / "ms.csv"
        write_timeseries(slow, _record(400.0, DURATION, decimals=3))
        t_slow_base = median_time(lambda: pd.read_csv(slow, comment="#", usecols=NEEDED), 5,
                                  warmup=True)
        t_slow = median_time(lambda: read_timeseries(slow, require=require, usecols=require), 5,
                             warmup=True)

    ratio = read / base
    print(f"read a {DURATION:g} s, {FS:g} Hz record ({size:.0f} MB, 13 columns; 3 needed)")
    print(f"  baseline read_csv(usecols=3 columns)   {base * 1e3:8.1f} ms")
    print(f"  read_timeseries(usecols=needed)        {read * 1e3:8.1f} ms  = {ratio:5.2f} x baseline"
          f"   [target <= {TARGET:g}: {'met' if ratio <= TARGET else 'MISSED'}]")
    print(f"  read_timeseries (every column)         {t_all * 1e3:8.1f} ms  = {t_all / base:5.2f} x baseline")
    print(f"  400 Hz printed to 1 ms: read_csv       {t_slow_base * 1e3:8.1f} ms")
    print(f"  400 Hz printed to 1 ms: read_timeseries{t_slow * 1e3:8.1f} ms  = "
          f"{t_slow / t_slow_base:5.2f} x its read_csv (clock within the printed resolution)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

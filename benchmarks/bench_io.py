"""Speed of the time-series I/O: ``simulate -o`` of 600 s, and ``analyze`` of a 600 s record.

One run measures (wall-time medians; the machine is shared, so the load is printed):

* the writers of one 600 s simulation's §5.1 frame (600 001 rows, 13 columns, ``%.8g``):
  ``DataFrame.to_csv(float_format="%.8g")`` (what was used), ``np.savetxt(fmt="%.8g")``
  and :func:`pamident.io.timeseries.csv_text` (block-wise printf, what is used), all giving
  the same text;
* ``pamident simulate --duration 600 -o run.csv`` in process, end to end (target ≤ 3 s),
  and its parts: ``simulate``, ``summary()``, ``to_frame()``, the write;
* ``pamident analyze`` of a 600 s, 1 kHz record in process, end to end, against the
  baseline of reading its two columns (``read_timeseries(usecols=...)``) plus SciPy's
  ``welch`` ×2 and ``csd`` (target ≤ 1.3×).

Run: ``.venv/bin/python benchmarks/bench_io.py`` (``--quick``: 3 repeats instead of 5).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from _timing import median_time  # benchmarks/_timing.py


def _quiet(func):
    def run():
        with contextlib.redirect_stdout(io.StringIO()):
            return func()
    return run


def main(argv=None) -> int:
    import pandas as pd
    import scipy.signal as ss

    from pamident.cli import main as cli_main
    from pamident.io.timeseries import csv_text, read_timeseries, write_timeseries
    from pamident.seat import plant
    from pamident.signals import spectral
    from pamident.signals.excitation import synthesize

    repeat = 3 if "--quick" in (argv or sys.argv[1:]) else 5
    print(f"load average before: {os.getloadavg()}")
    em5 = synthesize("EM5", 600.0, seed=0)
    plant.simulate(synthesize("EM5", 2.0, seed=0))           # compile or load the kernel
    t_sim = median_time(lambda: plant.simulate(em5), repeat)
    run = plant.simulate(em5)
    t_sum = median_time(lambda: (run.__dict__.pop("air_power", None),
                                 setattr(run, "_summary", None), run.summary()), repeat)
    t_frame = median_time(run.to_frame, repeat)
    frame = run.to_frame()
    print(f"\nsimulate 600 s EM5: {t_sim:.2f} s; summary() {t_sum:.2f} s; to_frame() "
          f"{t_frame:.2f} s ({len(frame)} rows x {frame.shape[1]} columns)")

    reference = frame.to_csv(index=False, float_format="%.8g", lineterminator="\n")
    assert csv_text(frame) == reference

    def savetxt():
        buf = io.StringIO()
        np.savetxt(buf, frame.to_numpy(), fmt="%.8g", delimiter=",",
                   header=",".join(frame.columns), comments="")
        return buf.getvalue()

    assert savetxt() == reference
    t_pd = median_time(lambda: frame.to_csv(index=False, float_format="%.8g",
                                            lineterminator="\n"), max(1, repeat - 2))
    t_np = median_time(savetxt, max(1, repeat - 2))
    t_ct = median_time(lambda: csv_text(frame), repeat)
    print(f"writers of that frame (same text, {len(reference) / 1e6:.0f} MB): pandas to_csv "
          f"{t_pd:.2f} s, np.savetxt {t_np:.2f} s, csv_text {t_ct:.2f} s "
          f"({t_pd / t_ct:.1f}x faster than pandas)")

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.csv"
        t_write = median_time(lambda: write_timeseries(out, frame, run.header()), repeat)
        t_cmd = median_time(_quiet(lambda: cli_main(["simulate", "--duration", "600", "-o",
                                                     str(out)])), repeat)
        print(f"write_timeseries (header + text + atomic write): {t_write:.2f} s")
        print(f"simulate --duration 600 -o run.csv, in process: {t_cmd:.2f} s (target 3 s)")

        # analyze a 600 s, 1 kHz record: the command against reading + welch x2 + csd
        n = 600_001
        rng = np.random.default_rng(0)
        sos = ss.butter(4, [0.5, 20.0], btype="bandpass", fs=1000.0, output="sos")
        x = ss.sosfilt(sos, rng.standard_normal(n))
        y = ss.sosfilt(ss.butter(2, 4.0, fs=1000.0, output="sos"), x)
        rec = Path(tmp) / "rec.csv"
        write_timeseries(rec, pd.DataFrame({"time_s": np.arange(n) / 1000.0,
                                            "platform_acc_mps2": x, "body_acc_mps2": y,
                                            "p1_bar": x + 2.0, "p2_bar": y + 2.0,
                                            "displacement_mm": 3 * y}))
        nperseg = spectral.segment_length(1000.0, spectral.default_resolution(600.0))

        def baseline():
            _, f = read_timeseries(rec, require=["platform_acc_mps2", "body_acc_mps2"],
                                   usecols=[])
            a = f["platform_acc_mps2"].to_numpy()
            b = f["body_acc_mps2"].to_numpy()
            ss.welch(a, 1000.0, nperseg=nperseg)
            ss.welch(b, 1000.0, nperseg=nperseg)
            ss.csd(a, b, 1000.0, nperseg=nperseg)

        js = Path(tmp) / "rec.json"
        t_base = median_time(baseline, repeat, warmup=True)
        t_an = median_time(_quiet(lambda: cli_main(["analyze", str(rec), "--json", str(js)])),
                           repeat, warmup=True)
        print(f"\nanalyze 600 s at 1 kHz, in process: {t_an:.2f} s; read 2 columns + welch x2 "
              f"+ csd: {t_base:.2f} s; ratio {t_an / t_base:.2f} (target 1.3)")
    print(f"load average after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Benchmark of ``pamident analyze`` (target: 60 s at 1 kHz under 0.2 s of compute).

Prints medians, and ratios to a baseline measured in the same run on the same signals, so
that the numbers mean something on a loaded 2-core machine:

* baseline: plain SciPy, ``welch(platform)``, ``welch(body)`` and ``csd(platform, body)``
  with the same segment length — what Tp and H1 need without bands, coherence or metrics;
* :func:`pamident.signals.spectral.transmissibility` (one FFT pass for all three spectra, chi-square
  bands, H1, H2, coherence, mask);
* :func:`pamident.signals.spectral.analyze` (the above plus the ISO 2631-1 metrics of both signals
  and SEAT both ways) — the number the target is about;
* the command in process, ``pamident.cli.main(["analyze", CSV, "--json", ...])`` (CSV read,
  analysis, JSON write).

Run: ``.venv/bin/python benchmarks/bench_analyze.py`` (or ``make bench``).
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

import numpy as np

from _timing import median_time  # benchmarks/_timing.py

DURATION, FS = 60.0, 1000.0
TARGET_S = 0.2


def _record(seed: int = 0):
    """Band-limited platform noise and a 2 Hz, 15 %-damped 1-DOF seat response."""
    import scipy.signal as ss

    n = int(DURATION * FS)
    rng = np.random.default_rng(seed)
    sos = ss.butter(4, [0.5, 20.0], btype="bandpass", fs=FS, output="sos")
    platform = ss.sosfilt(sos, rng.standard_normal(n))
    wn, zeta = 2 * np.pi * 2.0, 0.15
    b, a = ss.bilinear([2 * zeta * wn, wn ** 2], [1, 2 * zeta * wn, wn ** 2], FS)
    body = ss.lfilter(b, a, platform) + 1e-3 * rng.standard_normal(n)
    return np.arange(n) / FS, platform, body


def main() -> int:
    import pandas as pd
    import scipy.signal as ss

    from pamident.cli import main as cli_main
    from pamident.io.timeseries import write_timeseries
    from pamident.signals import spectral

    t, x, y = _record()
    ok = True
    print(f"analyze, {DURATION:g} s at {FS:g} Hz ({x.size} samples)")
    for resolution in (None, 0.05):
        res = resolution or spectral.default_resolution(DURATION)
        nperseg = spectral.segment_length(FS, res)

        def baseline():
            ss.welch(x, FS, nperseg=nperseg)
            ss.welch(y, FS, nperseg=nperseg)
            ss.csd(x, y, FS, nperseg=nperseg)

        t_base = median_time(baseline, 15, warmup=True)
        t_tr = median_time(lambda: spectral.transmissibility(x, y, FS, resolution=resolution), 15, warmup=True)
        t_an = median_time(lambda: spectral.analyze(t, x, y, resolution=resolution), 15, warmup=True)
        label = "default" if resolution is None else "given"
        print(f"  resolution {res:.3g} Hz ({label}; nperseg {nperseg})")
        print(f"    baseline welch x2 + csd        {t_base * 1e3:8.1f} ms")
        print(f"    transmissibility               {t_tr * 1e3:8.1f} ms  = "
              f"{t_tr / t_base:5.2f} x baseline")
        print(f"    analyze (spectra + metrics)    {t_an * 1e3:8.1f} ms  = "
              f"{t_an / t_base:5.2f} x baseline   target < {TARGET_S * 1e3:.0f} ms: "
              f"{'met' if t_an < TARGET_S else 'MISSED'}")
        ok &= t_an < TARGET_S

    with tempfile.TemporaryDirectory() as tmp:
        csv, js = Path(tmp) / "run.csv", Path(tmp) / "run.json"
        write_timeseries(csv, pd.DataFrame({"time_s": t, "platform_acc_mps2": x,
                                            "body_acc_mps2": y}))

        def command():
            with contextlib.redirect_stdout(io.StringIO()):
                assert cli_main(["analyze", str(csv), "--json", str(js)]) == 0

        t_cli = median_time(command, 5, warmup=True)
    print(f"  command in process (CSV + JSON)  {t_cli * 1e3:8.1f} ms")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

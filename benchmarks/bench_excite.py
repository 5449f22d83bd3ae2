"""Benchmark of ``pamident excite`` (target: 180 s at 1 kHz under 0.2 s of compute).

Prints medians, and ratios to a baseline measured in the same run so that the numbers
mean something on a loaded 2-core machine:

* compute: :func:`pamident.signals.excitation.synthesize` (acceleration, velocity, displacement)
  against one ``numpy.fft.irfft`` of the same length — the floor of any FFT synthesis;
* summary: rms, strokes and the Welch tolerance check the command prints;
* command line, in process: ``pamident.cli.main(["excite", ...])`` (synthesis, summary,
  CSV of 180 000 rows);
* command line, end to end: a fresh ``pamident excite`` process against a bare
  ``python -c "import numpy"`` start.

Run: ``.venv/bin/python benchmarks/bench_excite.py`` (or ``make bench``).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from _timing import median_time  # benchmarks/_timing.py

DURATION, FS, CLASS = 180.0, 1000.0, "EM5"
TARGET_S = 0.2


def main() -> int:
    from pamident.cli import main as cli_main
    from pamident.signals import excitation

    n = int(DURATION * FS)
    rng = np.random.default_rng(0)
    spec = rng.standard_normal(n // 2 + 1) + 1j * rng.standard_normal(n // 2 + 1)

    t_fft = median_time(lambda: np.fft.irfft(spec, n), 21, warmup=True)
    t_syn = median_time(lambda: excitation.synthesize(CLASS, DURATION, FS, seed=1), 11, warmup=True)
    t_gau = median_time(lambda: excitation.synthesize(CLASS, DURATION, FS, seed=1,
                                                      method="gaussian"), 11, warmup=True)
    rec = excitation.synthesize(CLASS, DURATION, FS, seed=1)
    t_sum = median_time(rec.summary, 7, warmup=True)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "em.csv"
        args = ["excite", CLASS, "--duration", str(DURATION), "--fs", str(FS), "-o", str(out)]

        def in_process():
            import contextlib
            import io

            with contextlib.redirect_stdout(io.StringIO()):
                assert cli_main(args) == 0

        t_cli = median_time(in_process, 3, warmup=True)
        script = Path(sys.executable).with_name("pamident")
        exe = ([str(script)] if script.exists() else
               [sys.executable, "-c", "import sys; from pamident.cli import main; "
                                      "sys.exit(main(sys.argv[1:]))"]) + args
        t_proc = median_time(lambda: subprocess.run(exe, check=True, capture_output=True), 3, warmup=True)
        t_bare = median_time(lambda: subprocess.run([sys.executable, "-c", "import numpy"],
                                                    check=True, capture_output=True), 3, warmup=True)

    print(f"excite {CLASS}, {DURATION:g} s at {FS:g} Hz ({n} samples)")
    print(f"  baseline one irfft                 {t_fft * 1e3:8.2f} ms")
    print(f"  synthesize (random_phase)          {t_syn * 1e3:8.2f} ms  = {t_syn / t_fft:6.1f} x irfft"
          f"   [target < {TARGET_S * 1e3:.0f} ms: {'met' if t_syn < TARGET_S else 'MISSED'}]")
    print(f"  synthesize (gaussian)              {t_gau * 1e3:8.2f} ms  = {t_gau / t_fft:6.1f} x irfft")
    print(f"  summary (rms, strokes, Welch check){t_sum * 1e3:8.2f} ms  = {t_sum / t_fft:6.1f} x irfft")
    print(f"  CLI in process (incl. CSV write)   {t_cli * 1e3:8.2f} ms  = {t_cli / t_syn:6.1f} x synthesize")
    print(f"  CLI end to end (new process)       {t_proc * 1e3:8.2f} ms  = {t_proc / t_bare:6.1f} x bare python+numpy start")
    print(f"  baseline python -c 'import numpy'  {t_bare * 1e3:8.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())

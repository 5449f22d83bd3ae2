"""Wall time of a full report from recordings of another seat (target: ≤ 3 minutes).

Writes a recordings folder of 180 s synthetic runs of a seat that is not the shipped one
(:func:`pamident.report.example.write_example_recordings`: EM3/EM5/EM6 with the
Atmega328p board and the passive seat, as CSV, TDMS + map.json and MATLAB files, with its
force tests), then builds the whole report from it with ``pamident report --recordings``
(cache on, a fresh output folder). ``--baseline`` also builds the report without
recordings in the same run, so the cost of the recordings reads as a ratio. The machine
is shared: the load average is printed beside the times. Nothing is asserted.

    .venv/bin/python benchmarks/bench_report.py [--baseline] [--only 05,06]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _build(out: Path, extra: list[str]) -> float:
    cmd = [sys.executable, "-m", "pamident.cli", "report", "--out", str(out), "--quiet",
           "--notebooks", str(REPO / "notebooks"), *extra]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t0
    print(done.stdout.strip())
    if done.returncode:
        print(done.stderr.strip(), file=sys.stderr)
    return elapsed


def main(argv=None) -> int:
    from pamident.report.example import write_example_recordings

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--baseline", action="store_true", help="also build without recordings")
    p.add_argument("--only", default=None, help="notebook prefixes, e.g. 05,06")
    p.add_argument("--duration", type=float, default=180.0, help="length of each run [s]")
    args = p.parse_args(argv)
    only = ["--only", args.only] if args.only else []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        folder = write_example_recordings(tmp / "rig", duration=args.duration)
        print(f"example recordings ({args.duration:g} s runs) written in "
              f"{time.perf_counter() - t0:.1f} s")
        t_rec = _build(tmp / "with", ["--recordings", str(folder), *only])
        print(f"report from recordings: {t_rec:.1f} s wall (load {os.getloadavg()[0]:.1f})")
        if args.baseline:
            t_sim = _build(tmp / "without", only)
            print(f"report without recordings: {t_sim:.1f} s wall; ratio {t_rec / t_sim:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Run every benchmark script in this folder (``make bench``).

Each ``bench_*.py`` is standalone and prints medians and ratios against a baseline it
measures in the same run; this runner just executes them in turn with the same
interpreter. Nothing here is asserted: speed is reported, not tested.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def main(argv=None) -> int:
    here = Path(__file__).parent
    scripts = sorted(here.glob("bench_*.py"))
    wanted = set(argv or sys.argv[1:])
    failed = 0
    for script in scripts:
        if wanted and script.stem not in wanted and script.stem.removeprefix("bench_") not in wanted:
            continue
        print(f"\n=== {script.name} ===", flush=True)
        failed += subprocess.call([sys.executable, str(script)]) != 0
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

"""Wall time of ``pamident fit data/pam_forces.csv`` against baselines measured in the same run.

Medians of repeated runs (the machine is shared, so single timings are noise):

* ``cli``      — the whole command in a fresh interpreter (start-up included), the 2 s target;
* ``cli_auto`` — ``pamident fit FILE --model auto`` (every model, the best by BIC) in a fresh
  interpreter, the 3 s target; ``cli_auto_iso`` the same on ``data/pam_isometric.csv``;
* ``imports``  — ``python -c "import numpy, scipy.optimize, pandas, lmfit"`` in a fresh
  interpreter: what any lmfit-based command must pay before doing anything;
* ``fit``      — :func:`pamident.identification.muscle.fit_muscle` in-process (global stage,
  identifiability analysis, final fit);
* ``lsq``      — one :func:`scipy.optimize.least_squares` on the same residual from the
  default start: the bare cost of one local fit;
* ``auto``     — :func:`pamident.identification.selection.select_model` in-process.

The ratios say where the time goes: cli/imports near 1 means start-up dominates; fit/lsq
is the price of the multi-start and the identifiability analysis.

Run: ``.venv/bin/python benchmarks/bench_fit.py [--repeat N] [FILE]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from _timing import median_time  # benchmarks/_timing.py

HERE = Path(__file__).resolve().parent
DEFAULT_FILE = HERE.parent / "data" / "pam_forces.csv"
ISOMETRIC_FILE = HERE.parent / "data" / "pam_isometric.csv"


def _run(cmd: list[str]) -> None:
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main(argv=None) -> int:
    """Measure and print medians and ratios; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", nargs="?", type=Path, default=DEFAULT_FILE)
    parser.add_argument("--repeat", type=int, default=7, help="runs per measurement (median)")
    args = parser.parse_args(argv)

    import numpy as np
    from scipy.optimize import least_squares

    from pamident.identification.muscle import fit_muscle
    from pamident.identification.problem import MuscleProblem
    from pamident.identification.selection import select_model
    from pamident.muscle.forcedata import read_pam_forces
    from pamident.muscle.models import get_model

    exe = Path(sys.executable)
    cli = exe.with_name("pamident")
    cli_cmd = [str(cli), "fit", str(args.file)] if cli.exists() else \
        [str(exe), "-m", "pamident.cli", "fit", str(args.file)]
    imports_cmd = [str(exe), "-c", "import numpy, scipy.optimize, pandas, lmfit"]
    auto_cmd = [*cli_cmd, "--model", "auto"]
    auto_iso_cmd = [*cli_cmd[:-1], str(ISOMETRIC_FILE), "--model", "auto"]

    data = read_pam_forces(args.file)
    model = get_model("exponential")
    problem = MuscleProblem(data, model, data.geometry, "relative")
    names = list(model.param_names)
    x0 = np.array([s.default for s in model.specs])
    lo = np.array([s.min for s in model.specs])
    hi = np.array([s.max for s in model.specs])

    def lsq():
        least_squares(lambda x: problem.residual(dict(zip(names, x))), x0, bounds=(lo, hi),
                      x_scale="jac")

    fit_muscle(data)  # warm the lazy imports
    results = {
        "cli": median_time(lambda: _run(cli_cmd), args.repeat),
        "imports": median_time(lambda: _run(imports_cmd), args.repeat),
        "cli_auto": median_time(lambda: _run(auto_cmd), args.repeat),
        "cli_auto_iso": median_time(lambda: _run(auto_iso_cmd), args.repeat),
        "fit": median_time(lambda: fit_muscle(data), args.repeat),
        "lsq": median_time(lsq, args.repeat),
        "auto": median_time(lambda: select_model(data), args.repeat),
    }
    print(f"pamident fit {args.file.name}: median of {args.repeat} runs on this machine")
    for k, v in results.items():
        print(f"  {k:<8} {v * 1e3:8.0f} ms")
    print(f"  cli / imports = {results['cli'] / results['imports']:.2f}   "
          f"(target: cli ≤ 2000 ms, now {results['cli'] * 1e3:.0f} ms)")
    print(f"  cli_auto / imports = {results['cli_auto'] / results['imports']:.2f}, "
          f"cli_auto_iso / imports = {results['cli_auto_iso'] / results['imports']:.2f}   "
          f"(target: cli_auto ≤ 3000 ms, now {results['cli_auto'] * 1e3:.0f} ms and "
          f"{results['cli_auto_iso'] * 1e3:.0f} ms)")
    print(f"  fit / lsq     = {results['fit'] / results['lsq']:.1f}   "
          "(multi-start + identifiability vs one local least-squares fit)")
    print(f"  auto / fit    = {results['auto'] / results['fit']:.1f}   "
          "(six models against the default one)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

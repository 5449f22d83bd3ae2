"""Wall time of identifying the seat from a 100 s shaker test, against baselines of the same run.

Medians of repeated runs (the machine is shared, so single timings are noise):

* ``identify``  — :func:`pamident.identification.dynamic.identify_seat` on a 100 s, 200 Hz
  synthetic test of the vented seat (the target: at most 30 s);
* ``simulate``  — one simulation of the same seat over the same record at the same internal
  rate (:func:`pamident.seat.plant.simulate`): the cost of one function evaluation of an
  output-error fit that simulates the whole record;
* ``equation``  — the equation-error stage alone (smoother, variable projection, bumper test).

identify/simulate says how many whole-record simulations the identification costs (the
Jacobian's columns, the optimiser's steps, the uncertainty checks and the validation);
equation/identify what the robust start costs of the whole.

The machine is shared: a BLAS (OpenBLAS) that starts a thread per core competes with the
other processes, and on two busy cores it made the equation-error stage 25 times slower
(7–11 s instead of 0.3 s on the 100 s record). ``--blas-threads 1`` sets
``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` and ``MKL_NUM_THREADS`` before numpy is
imported; the line ``blas threads`` says what ran.

Run: ``.venv/bin/python benchmarks/bench_identify.py [--repeat N] [--duration S]
[--blas-threads N]``.
"""

from __future__ import annotations

import argparse
import os
import warnings

from _timing import median_time  # benchmarks/_timing.py


def main(argv=None) -> int:
    """Measure and print medians and ratios; returns 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement (median)")
    parser.add_argument("--duration", type=float, default=100.0, help="record length [s]")
    parser.add_argument("--blas-threads", type=int, default=None,
                        help="threads of the BLAS (default: its own choice)")
    args = parser.parse_args(argv)
    if args.blas_threads is not None:
        for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ[name] = str(args.blas_threads)

    from pamident.identification.dynamic import equation_error, identify_seat, prepare
    from pamident.seat.plant import simulate
    from pamident.seat.shaker import synthesize_shaker_test, truth_seat
    from pamident.signals.excitation import synthesize

    seat = truth_seat("vented")
    frame, truth = synthesize_shaker_test(seat, duration=args.duration, seed=51)
    exc = synthesize("EM5", args.duration, 400.0, scale=0.45, seed=51)
    identify_seat(frame.iloc[:3000], mass=70.0)        # compile the kernel first
    results = []

    def identify():
        results.append(identify_seat(frame, mass=70.0))

    def equation():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            equation_error(prepare(frame, mass=70.0))

    t_id = median_time(identify, args.repeat)
    t_sim = median_time(lambda: simulate(exc, seat, internal_rate=10_000.0), args.repeat,
                        warmup=True)
    t_ee = median_time(equation, args.repeat)
    fit = results[-1]
    print(f"record: {args.duration:g} s at 200 Hz, {frame.shape[0]} samples; "
          f"{fit.statistics['nfev']} kernel runs (segments × evaluations) in the fit")
    print(f"blas threads: {os.environ.get('OPENBLAS_NUM_THREADS', 'default')}; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"identify  median {t_id:8.2f} s   (target ≤ 30 s)")
    print(f"simulate  median {t_sim:8.3f} s   identify/simulate = {t_id / t_sim:6.1f}")
    print(f"equation  median {t_ee:8.2f} s   equation/identify = {t_ee / t_id:6.3f}")
    for k in ("kc", "zb", "kb", "cb"):
        print(f"  {k}: {fit.values[k]:.5g} (truth {truth['params'][k]:.5g}, "
              f"{100 * (fit.values[k] / truth['params'][k] - 1):+.2f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Speed of the design sweeps and of the batched kernel, against a baseline in the same run.

One run measures (thread CPU-time minima for the kernels and the sosfilt they are set
against — process CPU time also counts idle library threads —, wall-time medians for the
sweep, with the workers' CPU time beside it):

* the batched kernel per run-step for K = 1, 4, 16 seats sharing a schedule (atmega328p,
  60 s of EM5 at the 10 kHz internal rate), against ``scipy.signal.sosfilt`` of ONE
  second-order section per sample over the same number of samples (target: ≤ 2×);
* a single ``simulate`` of 60 s EM5, its marginal cost (60 s minus 30 s, scaled to 60 s)
  with and without ``summary()``, against the same sosfilt (target: ≤ 5×);
* what a run's summary costs and how much of it is the air power (whose gradient on a
  non-uniform time axis belongs to ``seat/airpower.py``);
* VDV's ∑a⁴ as ``x ** 4`` against a dot product of squares;
* the sweep target: 400 gain pairs × 3 classes × 60 s with ``--workers 2`` (``--quick``:
  a 100-pair, 20 s version scaled up), wall time and the machine's load average.

The machine is shared: read the ratios, and the load printed with them. Nothing is asserted.
"""

from __future__ import annotations

import os
import resource
import statistics
import sys
import time

import numpy as np

from _timing import median_time  # benchmarks/_timing.py


def _cpu_min(func, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.thread_time()
        func()
        best = min(best, time.thread_time() - t0)
    return best


def main(argv=None) -> int:
    import scipy.signal as ss

    from pamident.seat import kernel as K
    from pamident.seat import plant
    from pamident.seat.seat import Seat
    from pamident.signals.excitation import synthesize

    quick = "--quick" in (argv or sys.argv[1:])
    print(f"load average before: {os.getloadavg()}")
    em5 = synthesize("EM5", 60.0, seed=1)
    em5_half = synthesize("EM5", 30.0, seed=1)
    captured = {}
    original = K.run_kernel_batch

    def grab(*args):
        captured["args"] = args
        return original(*args)

    plant.simulate(em5)                      # compile or load the kernel
    import pamident.seat.batch as batch_module

    batch_module.run_kernel_batch = grab
    plant.simulate(em5)
    batch_module.run_kernel_batch = original
    # the shipped muscle is linear in pressure: its elastic tables (the last three) are unused
    (engine, acc, vel, r, g1, g2, goff, glast, params, samp, appl, applv, nz, nv) = \
        captured["args"][:14]
    n = (len(acc) - 1) * r
    x = np.random.default_rng(0).standard_normal(n + 1)
    sos = ss.butter(2, 10.0, fs=10_000.0, output="sos")
    t_sos = _cpu_min(lambda: ss.sosfilt(sos, x), 7)
    print(f"\nsosfilt, one section: {t_sos / n * 1e9:.2f} ns per sample ({n} samples)")
    for k in (1, 4, 16):
        t = _cpu_min(lambda: K.run_kernel_batch(engine, acc, vel, r, g1, g2, [0] * k,
                                                [glast[0]] * k, [params[0]] * k, samp, appl,
                                                applv, nz, nv), 5)
        print(f"batched kernel K={k:2d}: {t / (n * k) * 1e9:6.2f} ns per run-step = "
              f"{t / k / t_sos:5.2f} x sosfilt")

    sim60 = median_time(lambda: plant.simulate(em5), 7)
    sim30 = median_time(lambda: plant.simulate(em5_half), 7)
    end60 = median_time(lambda: plant.simulate(em5).summary(), 7)
    end30 = median_time(lambda: plant.simulate(em5_half).summary(), 7)
    sos_wall = median_time(lambda: ss.sosfilt(sos, x), 7)
    print(f"\nsimulate 60 s EM5: {sim60 * 1e3:.1f} ms; marginal (60 s − 30 s, x2) "
          f"{2 * (sim60 - sim30) / sos_wall:.1f} x sosfilt; with summary() "
          f"{end60 * 1e3:.1f} ms, marginal {2 * (end60 - end30) / sos_wall:.1f} x sosfilt "
          f"(sosfilt {sos_wall * 1e3:.1f} ms, wall medians)")
    res = plant.simulate(em5)

    def fresh_summary():
        res.__dict__.pop("air_power", None)      # computed again, as for a new run
        res._compute_summary()

    t_air = median_time(lambda: plant.SimulationResult.air_power.func(res), 5)
    t_sum = median_time(fresh_summary, 5)
    print(f"summary of one 60 s run: {t_sum * 1e3:.1f} ms, of which air power "
          f"{t_air * 1e3:.1f} ms")
    aw = np.random.default_rng(1).standard_normal(600_001)
    t_pow = _cpu_min(lambda: np.sum(aw ** 4), 9)
    t_dot = _cpu_min(lambda: (lambda s: np.dot(s, s))(np.square(aw)), 9)
    print(f"VDV sum of a^4 over 600k samples: x**4 {t_pow * 1e3:.2f} ms, dot of squares "
          f"{t_dot * 1e3:.2f} ms")

    from pamident.design import SweepSpec, grid_axis, run_sweep

    pairs, duration = (100, 20.0) if quick else (400, 60.0)
    side = int(round(pairs ** 0.5))
    spec = SweepSpec((grid_axis("ka1", 0.0, 4800.0, side), grid_axis("ka2", 0.0, 3600.0, side)),
                     ("EM3", "EM5", "EM6"), duration, 0, Seat())
    loads = [os.getloadavg()[0]]
    times, cpu = [], []
    for _ in range(1 if not quick else 2):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        run_sweep(spec, workers=2)
        times.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
        loads.append(os.getloadavg()[0])
    t = statistics.median(times)
    scale = (400 * 60.0) / (side * side * duration)
    # the workers' CPU time does not grow with other users of the machine: half of it is
    # what two free cores would take
    c = statistics.median(cpu)
    print(f"\nsweep {side * side} pairs x 3 classes x {duration:g} s, 2 workers: {t:.1f} s "
          f"(median of {len(times)}; scaled to 400 x 3 x 60 s: {t * scale:.1f} s; target 20 s); "
          f"workers' CPU {c:.1f} s (scaled {c * scale:.1f} s, / 2 cores = {c * scale / 2:.1f} s); "
          f"load average {', '.join(f'{l:.1f}' for l in loads)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

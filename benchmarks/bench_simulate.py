"""Speed of the closed-loop seat simulator against the cost floors and the alternatives.

One run measures, on the same machine and interleaved (medians of ≥ 5 runs):

* ``pamident.seat.plant.simulate`` — 60 s of EM5 at the 10 kHz internal rate, atmega328p profile,
  warm numba kernel; the whole call (input checks, schedule, kernel, result) and the
  kernel alone;
* (a) ``scipy.signal.sosfilt`` of ONE second-order section over the same number of samples
  (600 001): the cost floor of any compiled recursion; ``scipy.signal.lsim`` of the
  linear 1-DOF seat over the same samples;
* (b) python-control ``input_output_response`` on the same nonlinear plant (passive law,
  both muscles, valve lags, the continuous controller) with its default solver (RK45), on
  a shorter record scaled to 60 s (it is too slow to run 60 s five times);
* the interpreted fallback (``engine="numpy"``), on a shorter record scaled to 60 s;
* the first call in a fresh process: with an empty numba cache (compilation) and with a
  warm one (import and cache load), in subprocesses.

Timings on a shared 2-core machine are noisy: read the ratios. Nothing is asserted.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

from _timing import median_time  # benchmarks/_timing.py


def _nonlinear_iosys():
    """The simulator's plant as a python-control NonlinearIOSystem (continuous controller)."""
    import control

    from pamident.muscle.models import Muscle
    from pamident.seat.control_law import (
        ControlGains,
        command_pressures,
        desired_force,
        split_force,
    )
    from pamident.seat.passive import PassiveParams, passive_force_scalar
    from pamident.seat.valves import ValveParams, pressure_to_voltage, valve_target

    muscle, passive, gains, valve = Muscle(), PassiveParams(), ControlGains(), ValveParams()
    args = passive.force_args()

    def updfcn(t, x, u, params):
        z, zd, p1, p2 = x
        acc_p, vel_p = u
        fstar = desired_force(zd + vel_p, z, gains)
        split = split_force(fstar)
        cmd = command_pressures(split.fax1, split.fax2, z, muscle)
        t1 = valve_target(pressure_to_voltage(cmd.p1, valve), valve)
        t2 = valve_target(pressure_to_voltage(cmd.p2, valve), valve)
        l1, l2 = muscle.lengths(z)
        f = (passive_force_scalar(z, zd, *args) + max(p1, 0.0) * float(muscle.gain(l1))
             - max(p2, 0.0) * float(muscle.gain(l2)))
        return [zd, f / passive.m1 - acc_p, (float(t1) - p1) / valve.tau, (float(t2) - p2) / valve.tau]

    def outfcn(t, x, u, params):
        return [x[0]]

    return control.nlsys(updfcn, outfcn, inputs=2, outputs=1, states=4, name="seat")


_FRESH = textwrap.dedent("""
    import time
    t0 = time.perf_counter()
    from pamident.seat import kernel as kernel_module
    from pamident.seat import kernel as kernel_module
    from pamident.seat import plant
    m = plant.band_limited_noise(1.0, 1000.0, (0.5, 20.0), 1.0, seed=0)
    t1 = time.perf_counter()
    plant.simulate(m, engine="numba")
    t2 = time.perf_counter()
    print(f"{t1 - t0:.4f} {t2 - t1:.4f}")
""")


def _fresh_process(cache_dir: str) -> tuple[float, float]:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", _FRESH], env=env, capture_output=True, text=True,
                         check=True)
    imp, first = (float(x) for x in out.stdout.split())
    return imp, first


def main(argv=None) -> int:
    import scipy.signal as ss

    from pamident.seat import kernel as kernel_module
    from pamident.seat import plant
    from pamident.seat.passive import PassiveParams
    from pamident.signals.excitation import synthesize

    runs = 7
    duration = 60.0
    em5 = synthesize("EM5", duration, seed=1)
    n_internal = (em5.time.size - 1) * 10 + 1
    print(f"60 s of EM5 at 1 kHz, internal rate 10 kHz: {n_internal} internal steps; "
          f"medians of {runs} runs\n")

    plant.simulate(em5)  # compile or load the kernel
    kernel = kernel_module._numba_kernel()
    kernel_times = []

    def timed_kernel(*a):
        t = time.perf_counter()
        out = kernel(*a)
        kernel_times.append(time.perf_counter() - t)
        return out

    x = np.random.default_rng(0).standard_normal(n_internal)
    sos = ss.butter(2, 10.0, fs=10_000.0, output="sos")
    p = PassiveParams()
    k_lin = p.kc + 5000.0
    lin = ([p.c + 600.0, k_lin], [p.m1, p.c + 600.0, k_lin])
    t_int = np.arange(n_internal) / 10_000.0
    acc_int = np.interp(t_int, em5.time, em5.acceleration)

    sim_t, sos_t, lsim_t = [], [], []
    kernel_module._NUMBA_KERNEL = timed_kernel
    try:
        for _ in range(runs):  # interleaved, so that machine load hits all alike
            sim_t.append(median_time(lambda: plant.simulate(em5), 1))
            sos_t.append(median_time(lambda: ss.sosfilt(sos, x), 1))
            lsim_t.append(median_time(lambda: ss.lsim(lin, acc_int, t_int), 1))
    finally:
        kernel_module._NUMBA_KERNEL = kernel
    t_sim, t_kernel = float(np.median(sim_t)), float(np.median(kernel_times))
    t_sos, t_lsim = float(np.median(sos_t)), float(np.median(lsim_t))

    # python-control on the same nonlinear plant, shorter record
    import control

    short = 3.0
    sysnl = _nonlinear_iosys()
    n_s = int(short * 1000) + 1
    u = np.vstack([em5.acceleration[:n_s], em5.velocity[:n_s]])
    x0 = [0.0, 0.0, 101325.0, 101325.0]
    t_ct = median_time(lambda: control.input_output_response(sysnl, em5.time[:n_s], u, x0), 3)
    t_ct *= duration / short
    # accuracy cross-check: the same plant with the continuous controller
    ref = control.input_output_response(sysnl, em5.time[:n_s], u, x0).outputs
    ours = plant.simulate(plant.PlatformMotion(em5.time[:n_s], em5.acceleration[:n_s],
                                               em5.velocity[:n_s], em5.fs), controller="ideal").z
    z_err = float(np.sqrt(np.mean((ours - np.ravel(ref)) ** 2)) / np.sqrt(np.mean(ours**2)))

    # interpreted fallback, shorter record
    fb = plant.band_limited_noise(6.0, 1000.0, (0.5, 12.5), 1.0, seed=1)
    t_np = median_time(lambda: plant.simulate(fb, engine="numpy"), 3)
    t_np *= duration / fb.duration

    with tempfile.TemporaryDirectory() as cache:
        cold_imp, cold_first = _fresh_process(cache)
        warm_imp, warm_first = _fresh_process(cache)

    rows = [
        ("simulate(), numba, warm (whole call)", t_sim, f"{runs}"),
        ("  of which the kernel", t_kernel, f"{runs}"),
        ("sosfilt, one SOS, same samples", t_sos, f"{runs}"),
        ("lsim, linear 1-DOF, same samples", t_lsim, f"{runs}"),
        (f"python-control input_output_response (RK45), {short:g} s x{duration / short:g}", t_ct, "3"),
        (f"simulate(engine='numpy'), {fb.duration:g} s x{duration / fb.duration:g}", t_np, "3"),
    ]
    print(f"{'case':64s} {'median [s]':>11s} {'runs':>5s} {'/ sosfilt':>10s} {'/ simulate':>11s}")
    for name, t, n in rows:
        print(f"{name:64s} {t:11.4f} {n:>5s} {t / t_sos:10.1f} {t / t_sim:11.2f}")
    print(f"\nreal-time factor of simulate(): {duration / t_sim:.0f}x "
          f"(target: <= 0.1 s, i.e. >= 600x; within 10x of sosfilt: {t_sim / t_sos:.1f}x, "
          f"kernel alone {t_kernel / t_sos:.1f}x)")
    print(f"z of simulate(controller='ideal') vs python-control over {short:g} s: rms difference "
          f"{z_err:.2%} of rms z")
    print(f"first call in a fresh process, empty numba cache: import {cold_imp:.2f} s + "
          f"first simulate {cold_first:.2f} s (compilation)")
    print(f"first call in a fresh process, warm numba cache:  import {warm_imp:.2f} s + "
          f"first simulate {warm_first:.2f} s (numba import and cache load)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

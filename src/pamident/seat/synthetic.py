"""Seeded synthetic test data of the passive seat, with documented ground truth.

The paper's recordings are not public, so the project ships a passive force–displacement
test (``data/passive_forces.csv``) produced here from a known passive sub-system
(:data:`SYNTHETIC_TRUTH`, ``docs/model/equation-of-motion.md#passive-forces``):
:func:`synthesize_passive_loop` simulates the test machine and the load cell,
:func:`write_passive_dataset` writes the table and its ``<stem>.truth.json``
(:func:`pamident.io.truth.write_with_truth`). ``pamident synth passive`` is the
command-line face of both; the muscle force tests come from
:mod:`pamident.muscle.synthetic`.
"""

from __future__ import annotations

import math
import os

import numpy as np

from pamident.errors import UsageError
from pamident.io.truth import write_with_truth
from pamident.seat.passive import PassiveParams, load_cell_force

__all__ = ["SYNTHETIC_TRUTH", "synthesize_passive_loop", "write_passive_dataset"]

#: Ground truth of the shipped synthetic passive test (``data/passive_forces.csv``): the
#: default seat with linear 100 kN/m buffers (kb3 = 0). Kept apart from the
#: :class:`~pamident.seat.passive.PassiveParams` defaults, whose buffers are progressive
#: (kb3 inferred from the paper's text, docs/model/calibration.md), so that the shipped
#: data stay what they are; a test of the progressive buffers at the default 25 mm
#: amplitude would reach ≈ 35 kN (≈ 20 mm would be the amplitude for them).
SYNTHETIC_TRUTH = PassiveParams(kb3=0.0)


def synthesize_passive_loop(params: PassiveParams | None = None, *, seed: int = 1,
                            amplitude: float = 0.025,
                            speeds=(0.002, 0.006, 0.020, 0.060), cycles: int = 1,
                            fs: float = 50.0, noise: float = 0.01,
                            displacement_noise: float = 2e-6):
    """A seeded synthetic slow-cycle force–displacement test of the passive sub-system.

    Protocol (the data behind paper Fig. 2): the body is driven from z = 0 through
    +A, −A and back to 0 along a triangle wave, i.e. at *constant speed*, once (or
    ``cycles`` times) at each of a few speeds, slowest first. Why this protocol:

    * constant speed separates the velocity dependence from the displacement dependence: on
      each branch the friction is one constant, so the spring, the bumper law and the
      friction level are read off one loop;
    * the speeds straddle the friction velocity scale v0 (default 2, 6, 20, 60 mm/s for
      v0 = 10 mm/s: tanh(v/v0) = 0.20, 0.54, 0.96, 1.00), so the friction–velocity curve
      Fd0·tanh(v/v0) + c·v is sampled below, at and well above v0 — that pins Fd0, v0 and
      c separately (one speed determines only their sum at that speed);
    * the amplitude goes beyond the free stroke (default A = 25 mm against zb = 18 mm), so
      the bumper penetration spans 0–7 mm at every speed: the shape over penetration fixes
      kb and kb3, and the loop width in contact at several speeds fixes cb;
    * it stays quasi-static: the speed is constant except at the reversals, so the inertial
      force m1·z̈ is zero on the branches (the generator leaves it out, as an ideal
      test machine would compensate it).

    Parameters
    ----------
    params : PassiveParams, optional
        Ground truth (:data:`SYNTHETIC_TRUTH` when omitted).
    seed : int
        Seed of the noise generator.
    amplitude : float
        Displacement amplitude A [m].
    speeds : sequence of float
        Test speeds [m/s], each run as ``cycles`` triangle cycles.
    cycles : int
        Cycles per speed.
    fs : float
        Sampling rate [Hz].
    noise : float
        Standard deviation of the load-cell noise as a fraction of the largest |force| [-]
        (0.01 = 1 %).
    displacement_noise : float
        Standard deviation of the displacement transducer noise [m].

    Returns
    -------
    frame : pandas.DataFrame
        Columns ``time_s``, ``displacement_mm``, ``velocity_mps`` (the commanded speed),
        ``force_N`` (load-cell force, = −F_p) and ``branch`` (``loading`` while |z| grows,
        ``unloading`` while it shrinks).
    truth : dict
        Ground truth (SI, :class:`~pamident.seat.passive.PassiveParams` fields) and the protocol.
    """
    import pandas as pd

    params = SYNTHETIC_TRUTH if params is None else params
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    if not (np.all(speeds > 0) and np.all(np.isfinite(speeds)) and speeds.size):
        raise UsageError("speeds must be positive numbers [m/s]")
    if not (amplitude > 0 and fs > 0 and noise >= 0 and displacement_noise >= 0):
        raise UsageError("amplitude and fs must be > 0, noise levels ≥ 0")
    if int(cycles) < 1:
        raise UsageError("cycles must be ≥ 1")
    # Breakpoints of the triangle path: per cycle 0 → +A → −A → 0 at the segment's speed.
    knots_t, knots_z, seg_v = [0.0], [0.0], []
    for v in speeds:
        for _ in range(int(cycles)):
            for target in (amplitude, -amplitude, 0.0):
                dz = target - knots_z[-1]
                knots_t.append(knots_t[-1] + abs(dz) / v)
                knots_z.append(target)
                seg_v.append(math.copysign(v, dz))
    knots = np.asarray(knots_t)
    t = np.arange(0.0, knots[-1], 1.0 / fs)
    z = np.interp(t, knots, knots_z)
    seg = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(seg_v) - 1)
    v = np.asarray(seg_v)[seg]
    force = load_cell_force(z, v, params)
    rng = np.random.default_rng(seed)
    sigma_f = noise * float(np.max(np.abs(force)))
    force_meas = force + rng.normal(0.0, sigma_f, t.size) if sigma_f > 0 else force
    z_meas = z + rng.normal(0.0, displacement_noise, t.size) if displacement_noise > 0 else z
    branch = np.where(z * v >= 0, "loading", "unloading")
    frame = pd.DataFrame({
        "time_s": t,
        "displacement_mm": z_meas * 1e3,
        "velocity_mps": v,
        "force_N": force_meas,
        "branch": branch,
    })
    truth = {
        "params": params.as_dict(),
        "units": {spec.name: spec.unit for spec in PassiveParams.specs()},
        "protocol": {
            "kind": "triangle displacement cycles at constant speed, slowest first",
            "amplitude_m": float(amplitude),
            "speeds_mps": speeds.tolist(),
            "cycles_per_speed": int(cycles),
            "fs_Hz": float(fs),
            "duration_s": float(knots[-1]),
        },
        "noise": {
            "force_fraction_of_peak": float(noise),
            "force_std_N": sigma_f,
            "displacement_std_m": float(displacement_noise),
        },
        "seed": int(seed),
    }
    return frame, truth


def write_passive_dataset(path: str | os.PathLike = "data/passive_forces.csv", *,
                          seed: int = 1, params: PassiveParams | None = None):
    """Write the shipped synthetic passive test and its ground truth.

    Parameters
    ----------
    path : path-like
        Destination CSV; the truth goes to ``<stem>.truth.json`` beside it.
    seed : int
        Noise seed.
    params : PassiveParams, optional
        Ground truth (:data:`SYNTHETIC_TRUTH` when omitted).

    Returns
    -------
    (csv_path, truth_path) : tuple of Path
    """
    frame, truth = synthesize_passive_loop(params, seed=seed)
    meta = {
        "source": "synthetic (pamident.seat.synthetic.synthesize_passive_loop); not a measurement",
        "generator": f"pamident.seat.synthetic.write_passive_dataset(seed={seed})",
        "test": truth["protocol"]["kind"],
        "force_N": "load-cell force holding the body at z (= -F_p of docs/model/equation-of-motion.md#passive-forces)",
        "truth": "passive_forces.truth.json",
    }
    return write_with_truth(path, frame, truth, meta)

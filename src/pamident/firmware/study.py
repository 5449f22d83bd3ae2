"""The controller's arithmetic compared: accuracy, flash, cycles, loop rate; table resolution.

Functions behind notebook 09: every number comes from the committed simavr measurement
(:mod:`pamident.firmware.timing`) or from the twin (:mod:`pamident.firmware.twin`), so the
notebook runs without the AVR toolchain.
"""

from __future__ import annotations

import numpy as np

from pamident.units import BAR

from .twin import ADC_MAX, Twin, lookup_table, model_codes

__all__ = ["CRIO_NOTE", "all_readings", "code_errors", "accuracy", "comparison",
           "resolution_study"]

#: The cRIO-9074's arithmetic for comparison: LabVIEW FPGA/RT double precision, 2 kHz loop
#: (the profile), 16-bit output module; no flash budget to speak of.
CRIO_NOTE = "cRIO-9074: float64 arithmetic, 16-bit 0-10 V outputs, 2 kHz loop (profile, assumed)"


def all_readings():
    """Every pair of 10-bit ADC codes (1024 × 1024), as two flat arrays."""
    z, v = np.meshgrid(np.arange(ADC_MAX + 1), np.arange(ADC_MAX + 1), indexing="ij")
    return z.ravel(), v.ravel()


def code_errors(twin: Twin, muscle=None) -> np.ndarray:
    """|twin − float64 model| in DAC codes over every reading (the larger of both muscles).

    Parameters
    ----------
    twin : Twin
        The arithmetic to judge.
    muscle : Muscle, optional
        The muscle of the float64 model (default: the twin's).
    """
    z, v = all_readings()
    d1, d2 = twin.step(z, v)
    m1, m2 = model_codes(z, v, muscle or twin.muscle, mounting=twin.mounting)
    return np.maximum(np.abs(m1 - d1.astype(int)), np.abs(m2 - d2.astype(int)))


def accuracy(twin: Twin) -> dict:
    """Pressure error of the chip's arithmetic against the float64 model [bar].

    One DAC code is ``dac_lsb`` volts at the valve, i.e. km·dac_lsb of pressure
    (2.44 mbar on the Atmega board).

    Parameters
    ----------
    twin : Twin
        The arithmetic.

    Returns
    -------
    dict
        ``max_code_error``, ``rms_code_error``, ``p99_code_error``, ``share_exact``, and
        the same as pressure: ``max_error_bar``, ``rms_error_bar``, ``p99_error_bar``.
    """
    err = code_errors(twin).astype(float)
    bar_per_code = twin.valve.km * twin.profile.dac_lsb / BAR
    out = {"max_code_error": float(err.max()), "rms_code_error": float(np.sqrt(np.mean(err**2))),
           "p99_code_error": float(np.percentile(err, 99)),
           "share_exact": float(np.mean(err == 0))}
    for k in ("max", "rms", "p99"):
        out[f"{k}_error_bar"] = out[f"{k}_code_error"] * bar_per_code
    return out


def comparison(timing_data: dict, accuracies: dict, crio_rate_hz: float):
    """One row per arithmetic: accuracy, flash, RAM, cycles, loop rate (a DataFrame).

    Parameters
    ----------
    timing_data : dict
        :func:`pamident.firmware.timing.load_timing`.
    accuracies : dict
        :func:`accuracy` per variant (``expf``, ``table``).
    crio_rate_hz : float
        The cRIO profile's loop rate [Hz].
    """
    import pandas as pd

    rows = []
    for v in ("expf", "table"):
        t = timing_data["variants"][v]
        a = accuracies[v]
        rows.append({"arithmetic": f"Atmega328p, {v}", "max_error_mbar": 1e3 * a["max_error_bar"],
                     "rms_error_mbar": 1e3 * a["rms_error_bar"], "flash_bytes": t["flash_bytes"],
                     "ram_bytes": t["ram_bytes"], "cycles_per_step": t["cycles_per_step"],
                     "max_loop_rate_Hz": t["max_loop_rate_Hz"]})
    rows.append({"arithmetic": "cRIO-9074, float64", "max_error_mbar": 0.0, "rms_error_mbar": 0.0,
                 "flash_bytes": np.nan, "ram_bytes": np.nan, "cycles_per_step": np.nan,
                 "max_loop_rate_Hz": crio_rate_hz})
    return pd.DataFrame(rows).set_index("arithmetic")


def resolution_study(grids, platform, *, profile, reference=None, muscle=None, seed: int = 0):
    """What the table's resolution costs the seat: accuracy and a co-simulated run per grid.

    Parameters
    ----------
    grids : sequence of TableSpec
        Table grids to compare.
    platform : Excitation or PlatformMotion
        Platform motion of every run.
    profile : ControllerProfile
        Controller profile of the co-simulation (no jitter).
    reference : SimulationResult, optional
        The run to compare with (default: the ``expf`` twin co-simulated).
    muscle : Muscle, optional
        The muscle (default: the shipped one).
    seed : int
        Seed of the sensor noise.

    Returns
    -------
    pandas.DataFrame
        One row per grid: ``n_force``, ``n_z``, ``table_bytes``, ``max_code_error``,
        ``rms_code_error``, ``body_aw_mps2``, ``body_aw_change_pct`` (against the reference),
        ``max_abs_z_mm``, ``rms_dz_mm``.
    """
    import pandas as pd

    from .pil import cosimulate

    if reference is None:
        reference = cosimulate(platform, Twin("expf", muscle), muscle=muscle, profile=profile,
                               seed=seed)
    ref_aw = reference.summary()["body_aw_mps2"]
    rows = []
    for spec in grids:
        twin = Twin("table", muscle, table=lookup_table(spec, muscle))
        acc = accuracy(twin)
        run = cosimulate(platform, twin, muscle=muscle, profile=profile, seed=seed)
        s = run.summary()
        rows.append({"grid": f"{spec.n_force}×{spec.n_z}", "n_force": spec.n_force,
                     "n_z": spec.n_z, "table_bytes": spec.flash_bytes,
                     "max_code_error": acc["max_code_error"], "rms_code_error": acc["rms_code_error"],
                     "body_aw_mps2": s["body_aw_mps2"],
                     "body_aw_change_pct": 100 * (s["body_aw_mps2"] / ref_aw - 1),
                     "max_abs_z_mm": s["max_abs_z_mm"],
                     "rms_dz_mm": 1e3 * float(np.sqrt(np.mean((run.z - reference.z) ** 2)))})
    return pd.DataFrame(rows).set_index("grid")

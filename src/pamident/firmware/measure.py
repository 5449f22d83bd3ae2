"""``pamident firmware``: build, run in simavr, compare with the twin, time, close the loop.

``measure()`` is the whole processor-in-the-loop check of the issue: it builds both
variants, runs each on the same test vector in simavr, compares every DAC code with the
Python twin (and with the float64 model), and turns the cycle counts into the loop rate the
board can sustain. :func:`closed_loop` runs a few seconds of the seat with the firmware
itself in simavr computing the commands, against the same run on the twin.
:func:`timing_record` is what ``--timing`` writes: the file the ``atmega328p`` profile
reads (:mod:`pamident.firmware.timing`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pamident.errors import UsageError

from .build import DEFAULT_RATE_HZ, F_CPU_HZ, FirmwareBuild, build
from .pil import SimavrController, cosimulate, run_vector, test_vector
from .twin import VARIANTS, TableSpec, Twin, model_codes

__all__ = ["PROFILE_VARIANT", "variant_report", "closed_loop", "FirmwareReport",
           "timing_record", "measure"]

#: The variant the ``atmega328p`` profile stands for: the paper's board computes the
#: inverse model with float exp() in the loop.
PROFILE_VARIANT = "expf"


def _compare(chip1, chip2, ref1, ref2) -> tuple[np.ndarray, np.ndarray]:
    e = np.maximum(np.abs(np.asarray(chip1, int) - np.asarray(ref1, int)),
                   np.abs(np.asarray(chip2, int) - np.asarray(ref2, int)))
    return e, np.flatnonzero(e)


def variant_report(fw: FirmwareBuild, variant: str, adc_z, adc_v, muscle=None) -> dict:
    """Run one variant in simavr on a vector and compare it with its twin and the model.

    Parameters
    ----------
    fw : FirmwareBuild
        The build.
    variant : {"expf", "table"}
        Which firmware.
    adc_z, adc_v : ndarray of int
        The test vector.
    muscle : Muscle, optional
        The muscle the firmware was built for (default: the shipped one).

    Returns
    -------
    dict
        ``steps``, ``mismatches`` (steps where a DAC code differs from the twin's),
        ``max_dac_code_error`` (against the twin), ``mismatch_detail`` (up to 10: codes and
        the twin's unrounded value), ``model_max_code_error`` and ``model_rms_code_error``
        (against the float64 model), the timing of ``PILRun.timing()``, ``flash_bytes``,
        ``ram_bytes``.
    """
    run = run_vector(fw, variant, adc_z, adc_v)
    twin = Twin(variant, muscle, table=fw.table_header if variant == "table" else None)
    t1, t2 = twin.step(adc_z, adc_v)
    err, bad = _compare(run.dac1, run.dac2, t1, t2)
    u1, u2 = twin.unrounded(adc_z[bad], adc_v[bad]) if bad.size else ([], [])
    detail = [{"step": int(k), "adc_z": int(adc_z[k]), "adc_v": int(adc_v[k]),
               "chip": [int(run.dac1[k]), int(run.dac2[k])], "twin": [int(t1[k]), int(t2[k])],
               "twin_unrounded": [None if math.isnan(a) else float(a),
                                  None if math.isnan(b) else float(b)]}
              for k, a, b in zip(bad[:10].tolist(), list(u1)[:10], list(u2)[:10])]
    m1, m2 = model_codes(adc_z, adc_v, muscle)
    merr, _ = _compare(run.dac1, run.dac2, m1, m2)
    return {"variant": variant, "steps": int(adc_z.size), "mismatches": int(bad.size),
            "max_dac_code_error": int(err.max()), "mismatch_detail": detail,
            "model_max_code_error": int(merr.max()),
            "model_rms_code_error": float(np.sqrt(np.mean(merr.astype(float) ** 2))),
            **run.timing(), "flash_bytes": fw.flash_bytes[variant],
            "ram_bytes": fw.ram_bytes[variant], "twin": twin.describe()}


def closed_loop(fw: FirmwareBuild, seconds: float = 3.0, *, variant: str = PROFILE_VARIANT,
                excitation: str = "EM5", seed: int = 1, muscle=None) -> dict:
    """A few seconds of the seat with the firmware in simavr computing the commands.

    The plant runs in Python (:func:`~pamident.firmware.pil.cosimulate`); the same run is
    repeated with the twin in the loop. The ``atmega328p`` profile is used with its input
    noise (the same seed for both) and without timing jitter, which the co-simulation does
    not resolve.

    Parameters
    ----------
    fw : FirmwareBuild
        A build with the harness.
    seconds : float
        Duration [s].
    variant : {"expf", "table"}
        Which firmware.
    excitation : str
        ISO 7096 class (default EM5).
    seed : int
        Seed of the excitation and of the sensor noise.
    muscle : Muscle, optional
        The muscle the firmware was built for.

    Returns
    -------
    dict
        ``duration_s``, ``samples`` (controller steps), ``dac_steps_differing``,
        ``max_dac_code_difference``, ``max_abs_dz_mm``, ``body_aw_mps2`` (chip, twin),
        ``max_abs_z_mm`` (chip, twin), ``cycles_per_step`` (max on the chip in the loop).
    """
    from pamident.seat.controller import get_profile
    from pamident.signals.excitation import synthesize

    exc = synthesize(excitation, duration=float(seconds), fs=1000.0, seed=seed)
    profile = get_profile("atmega328p", jitter=0.0)
    twin = Twin(variant, muscle, table=fw.table_header if variant == "table" else None)
    with SimavrController(fw, variant) as chip:
        on_chip = cosimulate(exc, chip, muscle=muscle, profile=profile, seed=seed)
        steps = np.array(chip.steps, dtype=np.int64)
    on_twin = cosimulate(exc, twin, muscle=muscle, profile=profile, seed=seed)
    du = np.maximum(np.abs(on_chip.u1 - on_twin.u1), np.abs(on_chip.u2 - on_twin.u2))
    lsb = profile.dac_lsb
    s_chip, s_twin = on_chip.summary(), on_twin.summary()
    return {
        "excitation": excitation, "seed": seed, "variant": variant,
        "duration_s": float(seconds), "samples": int(steps.shape[0]),
        "dac_steps_differing": int(np.count_nonzero(du > 0.5 * lsb)),
        "max_dac_code_difference": int(np.rint(du.max() / lsb)),
        "max_abs_dz_mm": float(np.max(np.abs(on_chip.z - on_twin.z))) * 1e3,
        "body_aw_mps2": {"chip": s_chip["body_aw_mps2"], "twin": s_twin["body_aw_mps2"]},
        "max_abs_z_mm": {"chip": s_chip["max_abs_z_mm"], "twin": s_twin["max_abs_z_mm"]},
        "cycles_per_step": int((steps[:, 5] - steps[:, 4]).max()),
        "profile": profile.name + " (jitter off)",
    }


@dataclass
class FirmwareReport:
    """Everything ``pamident firmware`` measured (see ``to_dict()`` for the JSON).

    Parameters
    ----------
    variants : dict
        :func:`variant_report` per variant.
    rate_hz : float
        Loop rate the firmware's timer was built for [Hz].
    profile_rate_hz : float
        Rate of the ``atmega328p`` profile in use [Hz].
    profile_latency : int
        Its latency [loop samples].
    vector : dict
        How the test vector was made (steps, seed).
    tools : dict
        avr-gcc and simavr versions.
    table : TableSpec
        The lookup table's grid.
    closed_loop : dict, optional
        :func:`closed_loop`, when asked for.
    notes : list of str
        Remarks on the measurement (e.g. why a variant mismatches the twin).
    """

    variants: dict
    rate_hz: float
    profile_rate_hz: float
    profile_latency: int
    vector: dict
    tools: dict
    table: TableSpec
    closed_loop: dict | None = None
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The JSON of ``pamident firmware --json`` (top level: the profile's variant)."""
        main = self.variants[PROFILE_VARIANT]
        from pamident import __version__

        return {
            "steps": main["steps"], "mismatches": main["mismatches"],
            "max_dac_code_error": main["max_dac_code_error"],
            "cycles_per_step": main["cycles_per_step"], "f_cpu_Hz": F_CPU_HZ,
            "max_loop_rate_Hz": main["max_loop_rate_Hz"], "flash_bytes": main["flash_bytes"],
            "ram_bytes": main["ram_bytes"], "profile_rate_Hz": self.profile_rate_hz,
            "variant": PROFILE_VARIANT,
            "variants": {v: r for v, r in self.variants.items() if v != PROFILE_VARIANT},
            "variant_details": self.variants,
            "firmware_rate_Hz": self.rate_hz, "profile_latency_samples": self.profile_latency,
            "profile_feasible": self.profile_rate_hz <= main["max_loop_rate_Hz"],
            "timing_sources": {
                "adc": "measured in simavr (13 ADC clocks of F_CPU/128 per conversion)",
                "compute": "measured in simavr (cycles between the edges of PB1)",
                "i2c": "CPU cycles measured in simavr; bus time added from the datasheet "
                       "(29 SCL periods per 3-byte write at 400 kHz: simavr 1.6 does not "
                       "model the TWI bus time)"},
            "table": {"force_max_N": self.table.force_max, "n_force": self.table.n_force,
                      "z_max_mm": self.table.z_max_mm, "n_z": self.table.n_z,
                      "table_bytes": self.table.flash_bytes},
            "vector": self.vector, "closed_loop": self.closed_loop,
            "produced_by": {"pamident": __version__, **self.tools}, "notes": self.notes,
        }

    def __str__(self) -> str:
        lines = [f"firmware: Atmega328p at {F_CPU_HZ / 1e6:g} MHz, loop timer {self.rate_hz:g} Hz, "
                 f"{self.vector['steps']} steps in simavr (seed {self.vector['seed']})"]
        for v, r in self.variants.items():
            lines.append(
                f"  {v:5s}: {r['mismatches']} mismatches against the twin (max {r['max_dac_code_error']} "
                f"code), {r['model_max_code_error']} codes max from the float64 model; "
                f"{r['cycles_per_step']} cycles per step (max), loop {r['loop_cycles_max']} cycles "
                f"→ max {r['max_loop_rate_Hz']:.0f} Hz; flash {r['flash_bytes']} B, RAM {r['ram_bytes']} B")
        main = self.variants[PROFILE_VARIANT]
        ok = "within" if self.profile_rate_hz <= main["max_loop_rate_Hz"] else "ABOVE"
        lines.append(f"  profile atmega328p: {self.profile_rate_hz:g} Hz, latency "
                     f"{self.profile_latency} sample(s): {ok} what the {PROFILE_VARIANT} firmware can run")
        if self.closed_loop:
            c = self.closed_loop
            lines.append(f"  closed loop, {c['duration_s']:g} s of {c['excitation']} on the chip: "
                         f"{c['dac_steps_differing']} of {c['samples']} commands differ from the twin "
                         f"(max {c['max_dac_code_difference']} code), max |Δz| {c['max_abs_dz_mm']:.3g} mm, "
                         f"body aw {c['body_aw_mps2']['chip']:.4f} vs {c['body_aw_mps2']['twin']:.4f} m/s²")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def measure(steps: int = 4096, seed: int = 0, *, muscle_json=None,
            rate_hz: float = DEFAULT_RATE_HZ, table: TableSpec | None = None,
            closed_loop_s: float = 0.0, build_dir=None) -> FirmwareReport:
    """Build, run both variants in simavr on one test vector, compare, time.

    Parameters
    ----------
    steps : int
        Length of the test vector (≥ 1000).
    seed : int
        Seed of the test vector.
    muscle_json : path-like, optional
        Muscle from ``pamident fit --json`` (default: the shipped muscle).
    rate_hz : float
        Loop rate of the firmware's timer [Hz].
    table : TableSpec, optional
        Grid of the lookup table.
    closed_loop_s : float
        Also run this many seconds of EM5 with the firmware in the loop (0: no).
    build_dir : path-like, optional
        Keep the build there (default: a temporary folder, removed afterwards).

    Returns
    -------
    FirmwareReport
    """
    from pamident.muscle.models import Muscle
    from pamident.seat.controller import get_profile

    muscle = Muscle.from_json(muscle_json) if muscle_json is not None else Muscle()
    if muscle.model.name != "exponential":
        raise UsageError(f"the expf firmware computes the exponential muscle model; "
                         f"{muscle_json} holds a {muscle.model.name!r} muscle")
    adc_z, adc_v = test_vector(steps, seed)
    fw = build(build_dir, muscle_json=muscle_json, rate_hz=rate_hz, table=table)
    try:
        variants = {v: variant_report(fw, v, adc_z, adc_v, muscle) for v in VARIANTS}
        notes = []
        if variants["expf"]["mismatches"]:
            notes.append("expf: avr-libc's expf is not correctly rounded; where a command lies "
                         "within a few float32 ulp of a code boundary the chip lands on the "
                         "neighbouring code (mismatch_detail: twin_unrounded is then within "
                         "~1e-3 of an integer)")
        loop = closed_loop(fw, closed_loop_s, muscle=muscle, seed=seed + 1) if closed_loop_s > 0 else None
        prof = get_profile("atmega328p")
        return FirmwareReport(variants=variants, rate_hz=fw.rate_hz, profile_rate_hz=prof.rate,
                              profile_latency=prof.latency,
                              vector={"steps": int(steps), "seed": int(seed),
                                      "kind": "pamident.firmware.pil.test_vector"},
                              tools=fw.tools, table=fw.table, closed_loop=loop, notes=notes)
    finally:
        if build_dir is None:
            fw.cleanup()


def timing_record(report: FirmwareReport, command: str) -> dict:
    """The content of the timing file the ``atmega328p`` profile reads.

    The profile's rate is the loop rate measured in simavr (the timer's period in CPU
    cycles); its latency the measured worst step (tick to the end of the second DAC write,
    I²C bus time included) in whole loop samples, at least one: the simulator applies an
    output at a loop instant, so a step that ends within the period reaches the valves at
    the next tick.

    Parameters
    ----------
    report : FirmwareReport
        A measurement.
    command : str
        The command line that produced it.
    """
    from pamident import __version__

    main = report.variants[PROFILE_VARIANT]
    rate = float(main["measured_rate_Hz"])
    latency = max(1, math.ceil(main["step_time_max_s"] * rate - 1e-9))
    keep = ("steps", "cycles_per_step", "cycles_per_step_mean", "adc_cycles", "i2c_cpu_cycles",
            "i2c_bus_cycles", "tick_to_step_cycles_max", "loop_cycles_max", "step_time_max_s",
            "max_loop_rate_Hz", "tick_period_cycles", "measured_rate_Hz",
            "sampling_jitter_s_rms", "overruns", "mismatches", "max_dac_code_error",
            "flash_bytes", "ram_bytes")
    return {
        "description": ("Timing of the Atmega328p firmware measured cycle by cycle in simavr; "
                        "the atmega328p controller profile takes rate_Hz and latency_samples "
                        "from 'profile' (docs/firmware.md)."),
        "produced_by": {"command": command, "pamident": __version__, **report.tools,
                        "vector": report.vector},
        "f_cpu_Hz": F_CPU_HZ,
        "firmware_rate_Hz": report.rate_hz,
        "profile": {"variant": PROFILE_VARIANT, "rate_Hz": rate, "latency_samples": latency},
        "variants": {v: {k: r[k] for k in keep} for v, r in report.variants.items()},
    }

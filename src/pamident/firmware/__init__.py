"""The Atmega328p controller as firmware: build, Python twin, processor in the loop, timing.

Modules (docs/firmware.md):

* :mod:`~pamident.firmware.params` — the constants the C code is compiled with, derived
  from the controller profile, muscle, gains and valve, and written as ``pam_params.h``;
* :mod:`~pamident.firmware.twin` — the Python twin: the firmware's arithmetic repeated in
  numpy float32, step for step;
* :mod:`~pamident.firmware.build` — avr-gcc/avr-size (``firmware/Makefile``) and the host
  and simavr builds;
* :mod:`~pamident.firmware.pil` — the firmware run cycle-counted in simavr on a test vector,
  and the seat co-simulated with the twin or with the firmware itself in the loop;
* :mod:`~pamident.firmware.timing` — the committed measurement the ``atmega328p`` profile
  takes its loop rate and latency from (light: no numpy, imported by the profiles).

Nothing is imported here until it is used (the profiles import only
:mod:`~pamident.firmware.timing`), so that importing the profiles stays cheap."""

from pamident._lazy import attach

_EXPORTS = {
    "DEBIAN_PACKAGES": "build",
    "F_CPU_HZ": "build",
    "DEFAULT_RATE_HZ": "build",
    "SOURCE_ENV": "build",
    "source_dir": "build",
    "missing_tools": "build",
    "check_toolchain": "build",
    "FirmwareBuild": "build",
    "avr_size": "build",
    "tool_versions": "build",
    "run_host": "build",
    "PROFILE_VARIANT": "measure",
    "variant_report": "measure",
    "closed_loop": "measure",
    "FirmwareReport": "measure",
    "timing_record": "measure",
    "FLOAT_NAMES": "params",
    "firmware_constants": "params",
    "as_float32": "params",
    "params_header_text": "params",
    "TWI_HZ": "pil",
    "TWI_PERIODS_PER_DAC_WRITE": "pil",
    "DAC_WRITES_PER_STEP": "pil",
    "i2c_bus_cycles": "pil",
    "test_vector": "pil",
    "PILRun": "pil",
    "run_vector": "pil",
    "SimavrController": "pil",
    "KernelController": "pil",
    "cosimulate": "pil",
    "quiet_profile": "pil",
    "CRIO_NOTE": "study",
    "all_readings": "study",
    "code_errors": "study",
    "accuracy": "study",
    "comparison": "study",
    "resolution_study": "study",
    "TIMING_FILE": "timing",
    "TIMING_ENV": "timing",
    "timing_path": "timing",
    "load_timing": "timing",
    "atmega328p_rate_latency": "timing",
    "VARIANTS": "twin",
    "DAC_MAX": "twin",
    "ADC_MAX": "twin",
    "TableSpec": "twin",
    "LookupTable": "twin",
    "table_header": "twin",
    "lookup_table": "twin",
    "Twin": "twin",
    "model_codes": "twin",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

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

Only :mod:`~pamident.firmware.timing` is imported here, so that importing the profiles
stays cheap.
"""

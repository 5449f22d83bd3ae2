"""The measured timing of the Atmega328p firmware, from which its profile takes rate and latency.

``pamident firmware --timing src/pamident/firmware/atmega328p_timing.json`` runs the firmware cycle-counted
in simavr and writes this file; it is committed, and the ``atmega328p`` controller profile
(:mod:`pamident.seat.controller`) reads its loop rate and latency from here rather than assuming
them (docs/firmware.md, "The profile from the measurement"). This module imports nothing
heavy: the profiles are built at import time.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from pamident.errors import DataError

__all__ = ["TIMING_FILE", "TIMING_ENV", "timing_path", "load_timing",
           "atmega328p_rate_latency"]

#: The committed measurement, shipped inside the package (so an installed pamident finds it).
TIMING_FILE = Path(__file__).with_name("atmega328p_timing.json")
#: Environment variable naming another timing file (tests, other boards).
TIMING_ENV = "PAMIDENT_ATMEGA_TIMING"


def timing_path() -> Path:
    """The timing file in use: ``$PAMIDENT_ATMEGA_TIMING`` or the committed one."""
    return Path(os.environ.get(TIMING_ENV) or TIMING_FILE)


def load_timing(path=None) -> dict:
    """Read and check a timing file written by ``pamident firmware --timing``.

    Parameters
    ----------
    path : path-like, optional
        The file (default :func:`timing_path`).

    Returns
    -------
    dict
        The file's content; ``profile`` holds ``rate_Hz`` [Hz], ``latency_samples`` and
        ``variant``; ``variants`` the measurement of each build.

    Raises
    ------
    DataError
        Missing or unreadable file, or a profile the measurement contradicts: a rate above
        what the firmware can run, or a latency shorter than the measured step.
    """
    path = Path(path) if path is not None else timing_path()
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        prof = data["profile"]
        rate = float(prof["rate_Hz"])
        latency = int(prof["latency_samples"])
        meas = data["variants"][prof["variant"]]
        max_rate = float(meas["max_loop_rate_Hz"])
        step_s = float(meas["step_time_max_s"])
    except FileNotFoundError:
        raise DataError(f"{path}: missing; the atmega328p profile takes its loop rate from it "
                        "(write it with `pamident firmware --timing PATH`)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataError(f"{path}: not a firmware timing file ({exc.__class__.__name__}: {exc})") from None
    if not (math.isfinite(rate) and 0 < rate <= max_rate):
        raise DataError(f"{path}: profile rate {rate:g} Hz is above the {max_rate:g} Hz the "
                        "firmware can run")
    if latency < max(1, math.ceil(step_s * rate - 1e-9)):
        raise DataError(f"{path}: latency {latency} samples is shorter than the measured step "
                        f"({step_s * 1e3:.3g} ms at {rate:g} Hz)")
    return data


def atmega328p_rate_latency(path=None) -> tuple[float, int]:
    """Loop rate [Hz] and latency [loop samples] of the ``atmega328p`` profile, as measured.

    Parameters
    ----------
    path : path-like, optional
        The timing file (default :func:`timing_path`).
    """
    prof = load_timing(path)["profile"]
    return float(prof["rate_Hz"]), int(prof["latency_samples"])

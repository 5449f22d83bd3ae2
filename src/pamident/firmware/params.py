"""The constants the firmware is compiled with, and the ``pam_params.h`` that carries them.

One function, :func:`firmware_constants`, derives every number the control step uses from
the library's own objects (controller profile, muscle, gains, valve) in float64; the header
writes each as a float32 literal and the twin (:mod:`pamident.firmware.twin`) rounds the
same float64 values to float32, so chip and twin start from identical constants.

Run as ``python -m pamident.firmware.params -o pam_params.h [--muscle FIT.json]`` (the
firmware Makefile does this).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from pamident.errors import PamidentError, UsageError
from pamident.muscle.models import Muscle
from pamident.seat.control_law import ControlGains
from pamident.seat.controller import ControllerProfile, get_profile
from pamident.seat.mounting import Mounting
from pamident.seat.seat import default_valve
from pamident.seat.valves import ValveParams

__all__ = ["FLOAT_NAMES", "firmware_constants", "as_float32", "params_header_text"]

#: Names of the float constants in ``pam_params.h``, in the order they are written.
FLOAT_NAMES = ("PAM_Z_LO_M", "PAM_Z_PER_CODE_M", "PAM_V_LO_MPS", "PAM_V_PER_CODE_MPS",
               "PAM_MINUS_KA1", "PAM_KA2", "PAM_L_C_M", "PAM_L_MIN_M", "PAM_INV_NU_PER_M",
               "PAM_GAIN_PA", "PAM_P0_PA", "PAM_P_MAX_PA", "PAM_CODE_PER_PA")


def firmware_constants(profile: ControllerProfile | str = "atmega328p",
                       muscle: Muscle | None = None, gains: ControlGains | None = None,
                       valve: ValveParams | None = None,
                       mounting: Mounting | None = None) -> dict[str, float]:
    """Every constant of the control step, in float64 (SI units, see the names).

    The mounting is folded into ``PAM_L_C_M``, the length of each muscle with the seat
    centred, lm0·(1 − ε0): the chip computes l1 = PAM_L_C_M − z and l2 = PAM_L_C_M + z,
    the lengths of the simulator's forward model and inverse.

    Parameters
    ----------
    profile : ControllerProfile or str
        The controller: sensor ranges and span, divider, ADC and DAC scaling, amplifier.
    muscle : Muscle, optional
        The muscle model (default: the shipped muscle). The ``expf`` variant needs the
        ``exponential`` model; the constants of its gain are NaN for other models.
    gains : ControlGains, optional
        ka1 [N·s/m], ka2 [N/m] (default: the paper's).
    valve : ValveParams, optional
        Eq. 6 gain and input range (default: as the simulator's).
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133).

    Returns
    -------
    dict
        ``PAM_*`` name → value; see ``docs/firmware.md`` for each.
    """
    profile = get_profile(profile)
    muscle = muscle or Muscle()
    gains = gains or ControlGains()
    valve = valve or default_valve(muscle)
    mounting = mounting or Mounting()
    if profile.mode != "sampled" or not profile.adc_bits or not profile.dac_bits:
        raise UsageError(f"controller {profile.name!r} has no ADC and DAC to build firmware for")
    s0, s1 = profile.sensor_span
    sspan = s1 - s0
    adc_lsb = profile.adc_ref / 2**profile.adc_bits  # [V at the ADC pin]
    volts_per_code = adc_lsb / profile.divider       # [V on the sensor line]

    def front(value_range):
        lo, hi = value_range
        per_code = volts_per_code * (hi - lo) / sspan
        return lo - s0 * (hi - lo) / sspan, per_code

    z_lo, z_per = front(profile.z_range)
    v_lo, v_per = front(profile.vel_range)
    geom = muscle.geometry
    if muscle.model.name == "exponential":
        p = muscle.params
        gain = geom.area * (2.0 / math.tan(p["beta_m"]) ** 2 - 1.0) / p["mu_m"]
        l_min = p["eta_m"] * geom.l_m0
        inv_nu = 1.0 / p["nu_m"]
    else:
        gain = l_min = inv_nu = float("nan")
    dac_lsb = profile.dac_range / 2**profile.dac_bits
    return {
        "PAM_Z_LO_M": z_lo, "PAM_Z_PER_CODE_M": z_per,
        "PAM_V_LO_MPS": v_lo, "PAM_V_PER_CODE_MPS": v_per,
        "PAM_MINUS_KA1": -gains.ka1, "PAM_KA2": gains.ka2,
        "PAM_L_C_M": mounting.centre_length(muscle), "PAM_L_MIN_M": l_min,
        "PAM_INV_NU_PER_M": inv_nu,
        "PAM_GAIN_PA": gain,
        "PAM_P0_PA": geom.p0,
        # the inverse model clips to the muscle's rating; Eq. 6 cannot command beyond u_max
        "PAM_P_MAX_PA": min(geom.p_max, valve.km * valve.u_max),
        "PAM_CODE_PER_PA": 1.0 / (valve.km * profile.amp_gain * dac_lsb),
    }


def as_float32(constants: dict[str, float]) -> dict[str, np.float32]:
    """The constants as the chip holds them (round to nearest binary32).

    Parameters
    ----------
    constants : dict
        ``PAM_*`` name → value [SI], from :func:`firmware_constants`.
    """
    return {k: np.float32(v) for k, v in constants.items()}


def _c_literal(value: float) -> str:
    f = float(np.float32(value))
    if not math.isfinite(f):
        return "(0.0f / 0.0f)"  # only for the expf constants of a non-exponential muscle
    text = f"{f:.9g}"  # 9 significant digits round-trip any binary32
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return f"({text}f)" if text.startswith("-") else f"{text}f"


def params_header_text(constants: dict[str, float], source: str = "") -> str:
    """The text of ``pam_params.h`` for ``constants`` (from :func:`firmware_constants`).

    Parameters
    ----------
    constants : dict
        ``PAM_*`` name → value [SI].
    source : str
        One line saying what produced the values (muscle, profile).
    """
    from pamident import __version__

    lines = ["/* Constants of the control step, generated by pamident "
             f"{__version__} (pamident.firmware.params) -- do not edit.",
             f" * {source}" if source else " *",
             " * Units are SI and in the names (docs/firmware.md). */",
             "#ifndef PAM_PARAMS_H", "#define PAM_PARAMS_H", ""]
    for name in FLOAT_NAMES:
        lines.append(f"#define {name} {_c_literal(constants[name])}")
    lines += ["", "#endif /* PAM_PARAMS_H */", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    """``python -m pamident.firmware.params -o PATH [--muscle FIT.json]``; returns the exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line).
    """
    from pamident.io.outputs import write_text

    parser = argparse.ArgumentParser(prog="python -m pamident.firmware.params",
                                     description="write the firmware's pam_params.h")
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--muscle", type=Path, help="muscle from `pamident fit --json`")
    args = parser.parse_args(argv)
    try:
        muscle = Muscle.from_json(args.muscle) if args.muscle else Muscle()
        source = f"muscle: {args.muscle or 'the shipped muscle'} ({muscle.model.name}); controller atmega328p"
        write_text(args.output, params_header_text(firmware_constants("atmega328p", muscle), source))
    except PamidentError as exc:
        print(f"pamident.firmware.params: error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

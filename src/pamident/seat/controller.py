"""Controller hardware profiles: what distinguishes the Atmega328p board from the cRIO-9074.

The paper [1]_ drives the same seat with a custom Atmega328p board and an NI
CompactRIO-9074 (its §3, Table 1, Fig. 14). A :class:`ControllerProfile` describes one
controller's signal chain explicitly (docs/model/controllers.md):

1. sensors: displacement z and absolute body velocity mapped linearly onto 0–10 V
   (ranges configurable), saturating outside;
2. electrical noise on the sensor lines (the paper blames the electromagnetic exciter);
3. a resistive divider (Atmega: 0–10 V → 0–5 V) and an ADC of ``adc_bits`` bits over
   0–``adc_ref`` volts (code = ⌊v/LSB⌋, read back as code·LSB);
4. the control law (:mod:`pamident.seat.control_law`) and Eq. 6 (:mod:`pamident.seat.valves`),
   computed once per loop period, applied ``latency`` periods later, held in between;
5. a DAC of ``dac_bits`` bits over 0–``dac_range`` volts (code rounded to nearest),
   followed by an amplifier of gain ``amp_gain`` (Atmega: 12-bit 0–5 V I2C DAC, ×2).

Assumptions (the paper gives no loop rates, latencies, jitter or noise levels; these are
the documented defaults of docs/model/controllers.md#assumptions and may be edited with :func:`get_profile`):

* ``atmega328p``: loop rate and latency are not assumed but measured on the firmware
  (``firmware/``) run cycle by cycle in simavr and read from ``src/pamident/firmware/atmega328p_timing.json``
  (docs/firmware.md): 1 kHz, one sample; 20 µs rms loop jitter (assumed);
  ``crio9074`` runs its real-time loop at 2 kHz, one sample of latency, 1 µs jitter.
* Input noise [V rms at the 0–10 V sensor lines, white per loop sample]: 2 mV on the
  Atmega board (its inputs sit behind the on-board analog filtering, paper Figs. 6 and 9),
  10 mV on the cRIO (laboratory wiring near the exciter, unfiltered modules).

How the profiles reproduce the paper's qualitative findings:

* cRIO "slightly faster": a 2 kHz loop and half the latency give it half the mean
  input-to-output delay (:attr:`ControllerProfile.mean_delay`: 0.75 ms vs 1.5 ms).
* cRIO "more resilient to disturbances": with the shorter delay and 16-bit inputs its body
  response departs less from the ``ideal`` controller's on the same excitation.
* Atmega "control signals less noisy": less noise reaches its inputs, so the
  high-frequency content of its voltages u1, u2 (above the valve bandwidth) is lower, even
  with its coarse 10-bit quantisation (visible as distinct levels of the measured z).

Other profiles: ``ideal`` (continuous: the true state, no noise, no quantisation, evaluated
at the simulator's internal rate), ``passive`` (no controller: both valves held at the
set level, the command u = p0/km of a zero force demand, ≈1.013 bar gauge — the seat as a
pneumatic spring, the paper's comparison), ``vented`` (muscles at atmospheric pressure).

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pamident.errors import UsageError
from pamident.firmware.timing import atmega328p_rate_latency
from pamident.params import ParamSet, param
from pamident.units import P_ATM

__all__ = ["MODES", "ControllerProfile", "PROFILES", "get_profile", "sensor_voltage",
           "adc_read", "reading_to_value", "measure", "dac_output"]

# Measured, not assumed: the firmware's loop rate and latency (docs/firmware.md).
_ATMEGA_RATE_HZ, _ATMEGA_LATENCY = atmega328p_rate_latency()

#: Operating modes of a profile.
MODES = ("sampled", "continuous", "hold")


@dataclass(frozen=True)
class ControllerProfile(ParamSet):
    """The signal chain of one controller (docs/model/controllers.md); every number is an assumption.

    Parameters
    ----------
    name : str
        Profile name.
    mode : str
        ``"sampled"`` (a digital controller with the chain below), ``"continuous"``
        (the true state, no sensors/ADC/DAC/noise/latency, at the simulator's internal
        rate) or ``"hold"`` (no controller: both valves held at ``hold_pressure``).
    rate : float
        Control loop rate [Hz] (``sampled`` only).
    latency : int
        Computation latency [loop samples]: the output computed from the sample at t_k is
        applied at t_{k+latency}.
    jitter : float
        Timing jitter of the loop instants [s rms] (the simulator resolves it to its
        internal step).
    z_range : tuple of float
        Displacement mapped onto the sensor's output span (min, max) [m].
    vel_range : tuple of float
        Absolute body velocity mapped onto the sensor's output span (min, max) [m/s].
    sensor_span : tuple of float
        Output span of both sensors [V] (0–10 V); outputs saturate outside it.
    divider : float
        Ratio of the resistive divider in front of the ADC [-] (Atmega 0.5: 0–10 V → 0–5 V).
    adc_bits : int
        ADC resolution [bits] (0: no quantisation).
    adc_ref : float
        ADC reference, the full-scale input [V].
    dac_bits : int
        DAC resolution [bits] (0: no quantisation).
    dac_range : float
        DAC full-scale output [V].
    amp_gain : float
        Gain of the amplifier between DAC and valve [-] (Atmega ×2: 0–5 V → 0–10 V).
    input_noise : float
        Electrical noise on each sensor line [V rms], white, one value per loop sample.
    hold_pressure : float
        Absolute pressure commanded through Eq. 6 in ``hold`` mode [Pa]
        (``passive``: p0, the set level; ``vented``: 0).
    description : str
        One line shown in reports.
    """

    family = "controller"
    what = "controller"
    derived_keys = ("mean_delay_s", "z_resolution_m", "vel_resolution_mps", "dac_lsb_V")

    name: str = param("custom", description="profile name")
    mode: str = param("sampled", choices=MODES,
                      description="sampled (digital chain), continuous (true state) or hold")
    rate: float = param(1000.0, "Hz", symbol="fc", min=0.0, description="control loop rate")
    latency: int = param(1, "samples", min=0, max=32,
                         description="computation latency in loop samples")
    jitter: float = param(0.0, "s", min=0.0, description="timing jitter of the loop instants (rms)")
    z_range: tuple[float, float] = param((-0.05, 0.05), "m",
                                         description="displacement mapped onto the sensor span")
    vel_range: tuple[float, float] = param((-1.0, 1.0), "m/s",
                                           description="body velocity mapped onto the sensor span")
    sensor_span: tuple[float, float] = param((0.0, 10.0), "V", description="sensor output span")
    divider: float = param(1.0, "1", min=0.0, description="ratio of the divider before the ADC")
    adc_bits: int = param(16, "bit", min=0, max=32, description="ADC resolution (0: none)")
    adc_ref: float = param(10.0, "V", min=0.0, description="ADC full-scale input")
    dac_bits: int = param(16, "bit", min=0, max=32, description="DAC resolution (0: none)")
    dac_range: float = param(10.0, "V", min=0.0, description="DAC full-scale output")
    amp_gain: float = param(1.0, "1", min=0.0, description="gain of the amplifier after the DAC")
    input_noise: float = param(0.0, "V", min=0.0,
                               description="electrical noise on each sensor line (rms)")
    hold_pressure: float = param(P_ATM, "Pa", min=0.0,
                                 description="absolute pressure commanded in hold mode")
    description: str = param("", description="one line shown in reports")

    def __post_init__(self):
        super().__post_init__()
        if self.mode == "sampled":
            for name in ("rate", "divider", "adc_ref", "dac_range", "amp_gain"):
                if not getattr(self, name) > 0:
                    raise UsageError(f"controller {name} must be a positive number, got "
                                     f"{getattr(self, name)!r}")
            if self.jitter >= 0.5 / self.rate:
                raise UsageError(f"controller jitter {self.jitter:g} s must be below half a "
                                 "loop period")

    # -- derived quantities ------------------------------------------------------------
    @property
    def period(self) -> float:
        """Loop period [s] (0 for a continuous controller)."""
        return 1.0 / self.rate if self.mode == "sampled" else 0.0

    @property
    def mean_delay(self) -> float:
        """Mean input-to-output delay [s]: latency plus half a period of zero-order hold."""
        return (self.latency + 0.5) * self.period if self.mode == "sampled" else 0.0

    @property
    def adc_lsb(self) -> float:
        """ADC step referred to the sensor line [V] (0 without quantisation)."""
        return self.adc_ref / 2**self.adc_bits / self.divider if self.adc_bits else 0.0

    @property
    def z_resolution(self) -> float:
        """Smallest displacement step the controller can see [m]."""
        return self.adc_lsb * (self.z_range[1] - self.z_range[0]) / _span(self.sensor_span)

    @property
    def vel_resolution(self) -> float:
        """Smallest velocity step the controller can see [m/s]."""
        return self.adc_lsb * (self.vel_range[1] - self.vel_range[0]) / _span(self.sensor_span)

    @property
    def dac_lsb(self) -> float:
        """Step of the valve voltage after the amplifier [V] (0 without quantisation)."""
        return self.dac_range / 2**self.dac_bits * self.amp_gain if self.dac_bits else 0.0

    @property
    def uses_air(self) -> bool:
        """Whether the controller modulates the muscle pressures (and so draws air)."""
        return self.mode != "hold"

    def to_dict(self) -> dict:
        """All fields as a plain dict (JSON-ready), plus the derived resolutions."""
        d = super().to_dict()
        d.update(mean_delay_s=self.mean_delay, z_resolution_m=self.z_resolution,
                 vel_resolution_mps=self.vel_resolution, dac_lsb_V=self.dac_lsb)
        return d

    def __str__(self) -> str:
        if self.mode == "hold":
            return f"{self.name}: no control, valves held at {self.hold_pressure / 1e5:.4g} bar (commanded)"
        if self.mode == "continuous":
            return f"{self.name}: continuous, noise-free controller at the internal rate"
        return (f"{self.name}: {self.rate:g} Hz, latency {self.latency}, jitter "
                f"{self.jitter * 1e6:g} µs, ADC {self.adc_bits} bit "
                f"(z step {self.z_resolution * 1e3:.3g} mm, v step {self.vel_resolution * 1e3:.3g} mm/s), "
                f"DAC {self.dac_bits} bit (u step {self.dac_lsb * 1e3:.3g} mV), "
                f"noise {self.input_noise * 1e3:g} mV rms")


def _span(span) -> float:
    return float(span[1] - span[0])


#: The shipped profiles (see the module docstring for the assumptions behind them).
PROFILES: dict[str, ControllerProfile] = {
    "atmega328p": ControllerProfile(
        name="atmega328p", mode="sampled", rate=_ATMEGA_RATE_HZ, latency=_ATMEGA_LATENCY, jitter=20e-6,
        divider=0.5, adc_bits=10, adc_ref=5.0, dac_bits=12, dac_range=5.0, amp_gain=2.0,
        input_noise=0.002,
        description="custom Atmega328p board: 10-bit ADC behind a 1:2 divider, 12-bit I2C DACs ×2, ~1 kHz"),
    "crio9074": ControllerProfile(
        name="crio9074", mode="sampled", rate=2000.0, latency=1, jitter=1e-6,
        divider=1.0, adc_bits=16, adc_ref=10.0, dac_bits=16, dac_range=10.0, amp_gain=1.0,
        input_noise=0.010,
        description="NI CompactRIO-9074: 16-bit 0-10 V input and output modules, 2 kHz loop"),
    "ideal": ControllerProfile(
        name="ideal", mode="continuous", latency=0, adc_bits=0, dac_bits=0,
        description="continuous, noise-free controller evaluated at the internal rate"),
    "passive": ControllerProfile(
        name="passive", mode="hold", latency=0, hold_pressure=P_ATM,
        description="no control: both muscles held at the set level (u = p0/km)"),
    "vented": ControllerProfile(
        name="vented", mode="hold", latency=0, hold_pressure=0.0,
        description="no control: both muscles vented to atmosphere"),
}


def get_profile(profile: str | ControllerProfile = "atmega328p", **overrides) -> ControllerProfile:
    """A shipped profile by name, with fields overridden.

    Parameters
    ----------
    profile : str or ControllerProfile
        A name from :data:`PROFILES` or a profile to modify.
    **overrides
        Fields to replace, e.g. ``get_profile("atmega328p", adc_bits=12, rate=2000.0)``
        answers "what if the board had a 12-bit ADC and ran at 2 kHz?".

    Returns
    -------
    ControllerProfile

    Examples
    --------
    >>> board = get_profile("atmega328p", adc_bits=12, rate=2000.0)   # what if ...?
    >>> board.name, board.adc_bits, board.rate
    ('atmega328p*', 12, 2000.0)
    """
    if isinstance(profile, ControllerProfile):
        base = profile
    else:
        try:
            base = PROFILES[str(profile)]
        except KeyError:
            raise UsageError(f"unknown controller {profile!r}; choose one of "
                             f"{', '.join(PROFILES)}") from None
    known = set(ControllerProfile.names())
    bad = sorted(set(overrides) - known)
    if bad:
        raise UsageError(f"controller profiles have no field(s) {', '.join(bad)}; "
                         f"they have {', '.join(sorted(known))}")
    if overrides and "name" not in overrides:
        overrides["name"] = f"{base.name}*"
    return replace(base, **overrides) if overrides else base


# -- the measurement and output chain, as functions of arrays ---------------------------

def sensor_voltage(value, value_range, profile: ControllerProfile) -> np.ndarray:
    """Output of a sensor mapping ``value_range`` linearly onto the profile's span [V].

    Parameters
    ----------
    value : array_like
        Measured quantity (displacement [m] or velocity [m/s]).
    value_range : tuple of float
        (min, max) of the quantity mapped onto the span.
    profile : ControllerProfile
        Provides ``sensor_span``.

    Returns
    -------
    ndarray
        Sensor voltage [V], not yet saturated (see :func:`adc_read`).
    """
    lo, hi = value_range
    v0, v1 = profile.sensor_span
    return v0 + (np.asarray(value, dtype=float) - lo) * (v1 - v0) / (hi - lo)


def adc_read(voltage, profile: ControllerProfile) -> np.ndarray:
    """What the controller reads from a sensor line: saturation, divider, ADC codes.

    Parameters
    ----------
    voltage : array_like
        Sensor-line voltage including noise [V].
    profile : ControllerProfile
        Provides ``sensor_span``, ``divider``, ``adc_bits``, ``adc_ref``.

    Returns
    -------
    ndarray
        The reading referred back to the sensor line [V]: code·LSB/divider with
        code = ⌊divider·v/LSB⌋ clipped to 0..2^bits − 1 (continuous when ``adc_bits`` is 0).
    """
    v = np.clip(np.asarray(voltage, dtype=float), *profile.sensor_span)
    if not profile.adc_bits:
        return v
    lsb = profile.adc_ref / 2**profile.adc_bits
    code = np.clip(np.floor(v * profile.divider / lsb), 0, 2**profile.adc_bits - 1)
    return code * lsb / profile.divider


def reading_to_value(voltage, value_range, profile: ControllerProfile) -> np.ndarray:
    """Convert a reading [V, sensor line] back to the physical quantity (the controller's view).

    Parameters
    ----------
    voltage : array_like
        Reading from :func:`adc_read` [V].
    value_range : tuple of float
        (min, max) of the quantity mapped onto the sensor span.
    profile : ControllerProfile
        Provides ``sensor_span``.

    Returns
    -------
    ndarray
        The measured quantity in SI units.
    """
    lo, hi = value_range
    v0, v1 = profile.sensor_span
    return lo + (np.asarray(voltage, dtype=float) - v0) * (hi - lo) / (v1 - v0)


def measure(value, value_range, profile: ControllerProfile, noise=0.0) -> np.ndarray:
    """The whole input chain: sensor, noise, saturation, divider, ADC, back to SI units.

    Parameters
    ----------
    value : array_like
        True value of the quantity (z [m] or body velocity [m/s]).
    value_range : tuple of float
        (min, max) mapped onto the sensor span.
    profile : ControllerProfile
        The controller.
    noise : array_like, optional
        Noise added to the sensor line [V] (broadcasts with ``value``).

    Returns
    -------
    ndarray
        What the controller believes the value is [SI].
    """
    if profile.mode != "sampled":
        return np.asarray(value, dtype=float) + 0.0 * np.asarray(noise, dtype=float)
    v = sensor_voltage(value, value_range, profile) + noise
    return reading_to_value(adc_read(v, profile), value_range, profile)


def dac_output(voltage, profile: ControllerProfile, u_max: float = 10.0) -> np.ndarray:
    """Valve voltage after the DAC and amplifier for a computed command.

    Parameters
    ----------
    voltage : array_like
        Command from Eq. 6 [V] (0–10 V).
    profile : ControllerProfile
        Provides ``dac_bits``, ``dac_range``, ``amp_gain``.
    u_max : float
        Input range limit of the valve [V]; the command is clipped to 0–u_max first.

    Returns
    -------
    ndarray
        Voltage reaching the valve [V]: amp_gain·LSB·code, code = round(u/amp_gain/LSB)
        clipped to 0..2^bits − 1 (continuous when ``dac_bits`` is 0).
    """
    u = np.clip(np.asarray(voltage, dtype=float), 0.0, u_max)
    if profile.mode != "sampled" or not profile.dac_bits:
        return u
    lsb = profile.dac_range / 2**profile.dac_bits
    code = np.clip(np.floor(u / profile.amp_gain / lsb + 0.5), 0, 2**profile.dac_bits - 1)
    return code * lsb * profile.amp_gain

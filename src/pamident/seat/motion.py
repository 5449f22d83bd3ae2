"""Platform (floor) motion: the input of the seat simulation.

:func:`platform_motion` turns what a user has — an ISO 7096 excitation
(:func:`pamident.signals.excitation.synthesize`), a recorded or simulated time series
with the columns of ``docs/formats.md``, or a :class:`PlatformMotion` — into the
uniformly sampled acceleration and velocity :func:`pamident.seat.plant.simulate` needs;
:func:`band_limited_noise` makes a seeded flat-spectrum motion for tests and demos.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pamident.errors import DataError, UsageError

__all__ = ["PlatformMotion", "band_limited_noise", "platform_motion", "VELOCITY_F_LO"]

#: Lower frequency limit used to integrate a platform velocity from acceleration [Hz].
VELOCITY_F_LO = 0.2


@dataclass(frozen=True)
class PlatformMotion:
    """Uniformly sampled platform (floor) motion, the input of :func:`pamident.seat.plant.simulate`.

    Parameters
    ----------
    time : numpy.ndarray
        Time [s].
    acceleration : numpy.ndarray
        Platform acceleration [m/s²].
    velocity : numpy.ndarray
        Platform velocity [m/s].
    fs : float
        Sampling rate [Hz].
    source : dict
        Where the motion came from (class, file, seed, integration limit ...).
    """

    time: np.ndarray
    acceleration: np.ndarray
    velocity: np.ndarray
    fs: float
    source: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Record length [s]."""
        return float(self.time[-1] - self.time[0])


def band_limited_noise(duration: float = 60.0, fs: float = 1000.0, band=(0.5, 20.0),
                       rms: float = 1.0, seed: int = 0) -> PlatformMotion:
    """A seeded, flat-spectrum, band-limited random platform motion (for tests and demos).

    Parameters
    ----------
    duration : float
        Record length [s].
    fs : float
        Sampling rate [Hz].
    band : tuple of float
        (lo, hi) [Hz]: the acceleration has equal power on every FFT bin inside, none outside.
    rms : float
        Acceleration rms [m/s²].
    seed : int
        Seed of the random phases.

    Returns
    -------
    PlatformMotion
        Acceleration and its exact velocity (the same spectrum divided by jω), so the
        motion is periodic and bounded. The ISO classes come from
        :func:`pamident.signals.excitation.synthesize`.
    """
    n = int(round(duration * fs)) + 1
    lo, hi = (float(b) for b in band)
    if not (n >= 4 and 0 < lo < hi <= fs / 2 and rms >= 0):
        raise UsageError(f"band_limited_noise needs duration·fs ≥ 3, 0 < lo < hi ≤ fs/2 and "
                         f"rms ≥ 0; got duration={duration}, fs={fs}, band={band}, rms={rms}")
    f = np.fft.rfftfreq(n, 1.0 / fs)
    inside = (f >= lo) & (f <= hi)
    rng = np.random.default_rng(seed)
    spec = np.zeros(f.size, complex)
    spec[inside] = np.exp(2j * np.pi * rng.random(int(inside.sum())))
    acc = np.fft.irfft(spec, n)
    acc *= rms / max(float(np.sqrt(np.mean(acc**2))), 1e-300)
    a_spec = np.fft.rfft(acc)
    v_spec = np.zeros_like(a_spec)
    v_spec[inside] = a_spec[inside] / (2j * np.pi * f[inside])
    return PlatformMotion(np.arange(n) / fs, acc, np.fft.irfft(v_spec, n), float(fs),
                          {"kind": "band_limited_noise", "band_Hz": [lo, hi], "rms_mps2": rms,
                           "seed": seed})


def platform_motion(platform) -> PlatformMotion:
    """Normalise the input of :func:`pamident.seat.plant.simulate` to a :class:`PlatformMotion`.

    Parameters
    ----------
    platform : PlatformMotion, Excitation-like or pandas.DataFrame
        An object with ``time``, ``acceleration`` and ``velocity`` arrays (an
        :class:`pamident.signals.excitation.Excitation`), or a §5.1 time-series frame with
        ``time_s`` and ``platform_acc_mps2`` (``platform_vel_mps`` optional: without it
        the velocity is integrated in the frequency domain above :data:`VELOCITY_F_LO`).

    Returns
    -------
    PlatformMotion
    """
    from pamident.io.timeseries import sampling_rate

    vel: np.ndarray | None
    if isinstance(platform, PlatformMotion):
        t, acc, vel = platform.time, platform.acceleration, platform.velocity
        source = dict(platform.source)
    elif hasattr(platform, "columns"):
        if "platform_acc_mps2" not in platform.columns or "time_s" not in platform.columns:
            raise DataError("the time series needs time_s and platform_acc_mps2 columns")
        t = platform["time_s"].to_numpy(dtype=float)
        acc = platform["platform_acc_mps2"].to_numpy(dtype=float)
        vel = (platform["platform_vel_mps"].to_numpy(dtype=float)
               if "platform_vel_mps" in platform.columns else None)
        source = {"kind": "time series", **{k: str(v) for k, v in platform.attrs.items()
                                            if k in ("path", "source")}}
    elif all(hasattr(platform, a) for a in ("time", "acceleration")):
        t = np.asarray(platform.time, dtype=float)
        acc = np.asarray(platform.acceleration, dtype=float)
        vel = getattr(platform, "velocity", None)
        vel = None if vel is None else np.asarray(vel, dtype=float)
        source = {"kind": type(platform).__name__}
        for key in ("name", "seed", "scale", "band", "target_rms"):
            if hasattr(platform, key):
                source[key] = getattr(platform, key)
    else:
        raise UsageError("platform must be an Excitation, a PlatformMotion or a time-series "
                         f"DataFrame, got {type(platform).__name__}")
    t = np.asarray(t, dtype=float)
    acc = np.asarray(acc, dtype=float)
    if t.ndim != 1 or t.size < 2 or acc.shape != t.shape:
        raise DataError(f"platform time and acceleration must be 1-D of equal length ≥ 2, "
                        f"got {t.shape} and {acc.shape}")
    if not (np.all(np.isfinite(acc)) and np.all(np.isfinite(t))):
        raise DataError("platform acceleration has non-finite values; fill or drop them first")
    fs = sampling_rate(t, "platform motion")
    declared = getattr(platform, "fs", None) or getattr(platform, "attrs", {}).get("fs")
    if declared and abs(float(declared) - fs) <= 1e-6 * fs:
        fs = float(declared)  # the exact rate the record was made at, not a median of steps
    if vel is None:
        from pamident.signals.excitation import integrate_acceleration

        vel, _ = integrate_acceleration(acc, fs, VELOCITY_F_LO)
        source["velocity"] = f"integrated in the frequency domain above {VELOCITY_F_LO} Hz"
    vel = np.asarray(vel, dtype=float)
    if vel.shape != t.shape or not np.all(np.isfinite(vel)):
        raise DataError("platform velocity must be finite and as long as the time axis")
    return PlatformMotion(t, acc, vel, fs, source)

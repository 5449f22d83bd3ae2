"""ISO 7096 excitation signals: target PSDs of the nine input spectral classes and
synthesis of platform acceleration, velocity and displacement that match them
(docs/model/excitation.md, paper Fig. 13).

ISO 7096 [1]_ defines each input spectral class EM1–EM9 by a target acceleration PSD

    G(f) = G0 · |H_HP(f)|² · |H_LP(f)|²

with analog Butterworth high- and low-pass filters, and by an rms target measured through
a band-pass (the *measuring band*). The table :data:`~pamident.signals.iso7096.CLASSES` (defined, with the filters
and bands, in :mod:`pamident.signals.iso7096` and importable from here) keeps the values
as the public HVLab toolbox implements them [2]_ (``hvtestspectrum.m`` for the PSDs,
``hvtestsignal.m`` for the rms targets and measuring bands); both files agree with the table of
docs/model/excitation.md#iso-7096-classes row by row (HVLab's time-domain generator builds the order-1 low-pass of EM5
as a second-order section with a zero at its pole and Q = 0.5, which reduces to the same
first-order magnitude). The standard's own table is not public and could not be checked
directly. The paper [3]_ uses EM3, EM5 and EM6 in the horizontal direction, band-limited
to 0.5–5, 0.5–12.5 and 0.5–20 Hz (:data:`~pamident.signals.iso7096.PAPER_BANDS`).

Synthesis is by random-phase inverse FFT: every FFT bin gets the amplitude that gives
exactly the target PSD on that bin, ``A_k = sqrt(G(f_k)·N·fs/2)·exp(jφ_k)``, so there is
no filter start transient and no need for a taper (docs/model/excitation.md#synthesis). The Gaussian
option draws a complex normal number per bin instead (random amplitude as well as phase),
which is a sample of a stationary Gaussian process with the target PSD: it matches the
target only on average. Velocity and displacement are the same bins divided by jω and −ω²,
so the three signals are consistent and the stroke is bounded (no bin below the band's
lower edge carries energy).

The seat's response to such an input is judged by ISO 10326-1 [4]_ (SEAT). A record is an
:class:`Excitation`, a result of :mod:`pamident.results` (kind ``"excitation"``) whose
figure :mod:`pamident.plotting.timeplot` draws.

References
----------
.. [1] ISO 7096:2020, Earth-moving machinery — Laboratory evaluation of operator seat
   vibration (input spectral classes; tolerance of the input PSD).
.. [2] C. Lewis, HVLab HRV Toolbox, ISVR, University of Southampton: ``hvtestspectrum.m``
   (issue 1.1, 2009) and ``hvtestsignal.m`` (issue 2.1, 2010).
.. [3] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 2024, 14(14), 6385, doi:10.3390/app14146385 — §4 and Fig. 13.
.. [4] ISO 10326-1:2016, Mechanical vibration — Laboratory method for evaluating vehicle
   seat vibration — Part 1: Basic requirements.
"""

from __future__ import annotations

import math
import operator
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pamident._payload import reading, with_provenance
from pamident.errors import DataError, UsageError, positive_number
from pamident.results import Provenance, Result

# the class table lives in pamident.signals.iso7096; its names stay importable here
from pamident.signals.iso7096 import (  # noqa: F401
    _BUTTERWORTH_Q,
    _MEASURING_ORDER,
    CLASSES,
    DEFAULT_BAND_FRACTION,
    DEFAULT_BAND_LO,
    HORIZONTAL_LEVELS,
    PAPER_BANDS,
    PSD_TOLERANCE,
    ExcitationClass,
    butterworth_gain2,
    butterworth_q,
    get_class,
    horizontal_level,
    resolve_band,
)

__all__ = ["Excitation", "METHODS", "LEVELS", "MAX_SAMPLES", "CHECK_RESOLUTION",
           "CHECK_OVERLAP", "target_psd", "measuring_band_rms", "synthesize",
           "integrate_acceleration"]


#: Largest record :func:`synthesize` makes [samples]: its spectra and the three signals take
#: about 100 bytes a sample, so this bound keeps a mistyped fs or duration from exhausting
#: memory (2**26 samples is 18 h at 1 kHz).
MAX_SAMPLES = 2 ** 26

#: Resolution [Hz] and overlap of the Welch estimate used by :meth:`Excitation.psd_check`.
CHECK_RESOLUTION = 0.2
CHECK_OVERLAP = 0.75

METHODS = ("random_phase", "gaussian")
LEVELS = ("rms", "psd")


def target_psd(name, f, *, band=None, level: str = "rms") -> np.ndarray:
    """PSD [(m/s²)²/Hz] that :func:`synthesize` aims at (for ``scale=1``).

    Parameters
    ----------
    name : str or ExcitationClass
        The class.
    f : array_like
        Frequency [Hz].
    band : tuple of float, optional
        ``(lo, hi)`` [Hz]; default :meth:`~pamident.signals.iso7096.ExcitationClass.default_band`. G is zero outside.
    level : {"rms", "psd"}
        ``"rms"``: G scaled so that the band-limited signal has the class's rms target
        through the measuring band; ``"psd"``: G0 as tabulated (see :func:`synthesize`).

    Returns
    -------
    numpy.ndarray
        The target, same shape as ``f``.

    Notes
    -----
    The scaling uses the integral of G over the band (:meth:`~pamident.signals.iso7096.ExcitationClass.computed_rms`);
    :func:`synthesize` uses the sum over its FFT bins, which differs by O(1/duration).
    """
    cls = get_class(name)
    lo, hi = resolve_band(cls, band)
    gain2 = _level_gain2(cls, level, cls.computed_rms((lo, hi)))
    f = np.asarray(f, dtype=float)
    return np.where((f >= lo) & (f <= hi), gain2 * cls.psd(f), 0.0)


def _level_gain2(cls: ExcitationClass, level: str, band_rms: float) -> float:
    if level not in LEVELS:
        raise UsageError(f"level must be one of {', '.join(LEVELS)}, got {level!r}")
    return (cls.rms_target / band_rms) ** 2 if level == "rms" else 1.0


def _rfft_weights(n: int) -> np.ndarray:
    """Parseval weights of the one-sided spectrum: bins other than DC and Nyquist count twice."""
    w = np.full(n // 2 + 1, 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    return w


def _record(acc, fs):
    """An acceleration record as a finite 1-D float array, and its checked sampling rate."""
    acc = np.asarray(acc, dtype=float)
    if acc.ndim != 1 or acc.size < 2:
        raise DataError(f"acceleration must be a 1-D record of ≥ 2 samples, got shape {acc.shape}")
    if not np.all(np.isfinite(acc)):
        raise DataError("acceleration has non-finite values; fill or drop them first")
    return acc, positive_number(fs, "sampling rate")


def measuring_band_rms(acc, fs: float, band) -> float:
    """Rms [m/s²] of an acceleration record through an 8-pole Butterworth band-pass.

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²], uniformly sampled.
    fs : float
        Sampling rate [Hz].
    band : tuple of float
        ``(lo, hi)`` [Hz]: the 8th-order high-pass and 8th-order low-pass cut-offs (the
        measuring band of ISO 7096 / HVLab [2], e.g. :meth:`~pamident.signals.iso7096.ExcitationClass.measuring_band`).

    Notes
    -----
    The analog magnitude is applied to the record's DFT (circular filtering, no start
    transient). That is exact for the periodic records :func:`synthesize` makes; a recorded
    signal is treated as one period, as any DFT-based estimate does.
    """
    acc, fs = _record(acc, fs)
    lo, hi = band
    spec = np.fft.rfft(acc)
    f = np.fft.rfftfreq(acc.size, 1.0 / fs)
    gain2 = (butterworth_gain2(f, _MEASURING_ORDER, lo, "high")
             * butterworth_gain2(f, _MEASURING_ORDER, hi, "low"))
    power = _rfft_weights(acc.size) * (spec.real ** 2 + spec.imag ** 2) * gain2
    return float(np.sqrt(power.sum()) / acc.size)


def _integrate_spectrum(spec: np.ndarray, f: np.ndarray, f_lo: float, n: int):
    """Velocity and displacement spectra of an acceleration spectrum (bins < f_lo zeroed)."""
    keep = f >= f_lo
    omega = 2.0 * np.pi * f[keep]
    vel = np.zeros_like(spec)
    disp = np.zeros_like(spec)
    vel[keep] = spec[keep] / (1j * omega)
    disp[keep] = -spec[keep] / (omega * omega)
    if n % 2 == 0:
        # a Nyquist-bin cosine is sampled at its peaks; its derivative (a sine) is sampled at
        # its zeros and cannot be represented, so it is dropped rather than aliased
        vel[-1] = 0.0
    return vel, disp


def integrate_acceleration(acc, fs: float, f_lo: float) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and displacement of an acceleration record, integrated in the frequency domain.

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²], uniformly sampled.
    fs : float
        Sampling rate [Hz].
    f_lo : float
        Lower frequency limit [Hz] (> 0): bins below it, and the mean, are set to zero so
        that velocity and displacement stay bounded (a time-domain integrator drifts).

    Returns
    -------
    vel : numpy.ndarray
        Velocity [m/s], zero mean.
    disp : numpy.ndarray
        Displacement [m], zero mean.

    Notes
    -----
    The record is treated as one period of a periodic signal, which the records of
    :func:`synthesize` are exactly; a recording whose ends do not match should be tapered or
    high-passed first.
    """
    acc, fs = _record(acc, fs)
    f_lo = positive_number(f_lo, "integration lower limit f_lo")
    n = acc.size
    f = np.fft.rfftfreq(n, 1.0 / fs)
    vel, disp = _integrate_spectrum(np.fft.rfft(acc), f, f_lo, n)
    return np.fft.irfft(vel, n), np.fft.irfft(disp, n)


def synthesize(name, duration: float = 180.0, fs: float = 1000.0, *, band=None,
               scale: float = 1.0, seed: int = 0, method: str = "random_phase",
               level: str = "rms") -> Excitation:
    """Synthesise a platform acceleration record of an ISO 7096 class.

    Parameters
    ----------
    name : str or ExcitationClass
        The class (``"EM1"`` … ``"EM9"``, case-insensitive).
    duration : float
        Record length [s]; the frequency resolution of the synthesis is 1/duration.
    fs : float
        Sampling rate [Hz].
    band : tuple of float, optional
        ``(lo, hi)`` [Hz] outside which the signal has no content; default the paper's band
        for EM3/EM5/EM6 and :meth:`~pamident.signals.iso7096.ExcitationClass.default_band` for the others.
    scale : float
        User factor on the amplitude (the rms and the square root of the PSD) [-].
    seed : int
        Seed of the ``numpy.random.Generator`` (≥ 0); same seed, same record.
    method : {"random_phase", "gaussian"}
        ``"random_phase"``: the exact amplitude on every FFT bin with a uniform random
        phase — the PSD is the target per bin and the rms hits the target exactly.
        ``"gaussian"``: a complex normal number per bin (random amplitude), i.e. a sample
        of a stationary Gaussian process; PSD and rms match the target on average only.
    level : {"rms", "psd"}
        ``"rms"`` (default): scale G so that the rms through the class's measuring band
        equals the tabulated rms target (times ``scale``), as the standard's test procedure
        and HVLab's generator do; a band outside the measuring band is refused there.
        ``"psd"``: keep G0 as tabulated; the rms is then whatever the band-limited G gives.

    Returns
    -------
    Excitation
        Time, acceleration, velocity and displacement, with everything that produced them.

    Notes
    -----
    The paper's band-limited signals are not the full-band standard signals: cutting EM5
    at 12.5 Hz removes 4.1 % of the rms its G0 gives, so with ``level="rms"`` its PSD lies
    9.4 % above the tabulated G0 (``params["psd_gain"]`` = 1.094); for EM3 and EM6 the gain
    is under 2 %, for the full-band EM7 it is 1.098 (see :class:`~pamident.signals.iso7096.ExcitationClass`). The rms
    scaling uses the sum over the synthesised bins, so the random-phase rms is exact to
    rounding. Phases (or normal numbers) are drawn for every FFT bin, so records with the
    same seed, duration and fs share their phases on the bins common to two bands.

    Examples
    --------
    >>> em5 = synthesize("EM5", 60.0, seed=1)
    >>> round(em5.summary()["rms_mps2"], 2)       # the ISO 7096 rms target
    1.94
    """
    cls, duration, fs, scale, seed, (lo, hi) = _checked(name, duration, fs, band, scale, seed,
                                                        method, level)
    n = int(round(duration * fs))
    df = fs / n if n else math.inf
    f = np.fft.rfftfreq(n, 1.0 / fs) if n >= 2 else np.zeros(0)
    inband = (f >= lo) & (f <= hi)
    if not inband.any():
        raise UsageError(f"a {duration:g} s record (resolution {df:.3g} Hz) has no frequency "
                         f"bin in the band {lo:g}–{hi:g} Hz; make it longer")

    g = cls.psd(f[inband])
    base_ms = float(np.sum(g * cls.measuring_gain2(f[inband])) * df)
    m_lo, m_hi = cls.measuring_band()
    if level == "rms" and (hi < m_lo or lo > m_hi):
        # the rms target is measured through that band: scaling a signal that lies outside
        # it would multiply G by the inverse of the filter's stop-band attenuation
        raise UsageError(
            f"band {lo:g}–{hi:g} Hz lies outside {cls.name}'s measuring band {m_lo:g}–{m_hi:g} "
            f"Hz: scaling it to the rms target would multiply the PSD by "
            f"{cls.rms_target ** 2 / base_ms if base_ms > 0 else math.inf:.3g}; choose a band "
            f"that overlaps it or use level 'psd'")
    gain2 = _level_gain2(cls, level, math.sqrt(base_ms))
    # stated exactly rather than through the gain, so that it is the tabulated number
    target_rms = scale * (cls.rms_target if level == "rms" else math.sqrt(base_ms))
    amp = np.sqrt(g * (gain2 * scale * scale * n * fs / 2.0))
    if not (math.isfinite(target_rms) and np.all(np.isfinite(amp))
            and float(np.max(amp)) * math.sqrt(amp.size) < 1e300):
        raise UsageError(f"scale {scale:g} makes the amplitudes overflow; use a smaller one")

    rng = np.random.default_rng(seed)
    spec = np.zeros(f.size, dtype=complex)
    if method == "random_phase":
        phase = rng.uniform(0.0, 2.0 * np.pi, f.size)
        spec[inband] = amp * np.exp(1j * phase[inband])
    else:
        z = rng.standard_normal((2, f.size))
        spec[inband] = amp * (z[0, inband] + 1j * z[1, inband]) / math.sqrt(2.0)
    vel_spec, disp_spec = _integrate_spectrum(spec, f, lo, n)

    params = {
        "class": cls.to_dict(),
        "duration_s": n / fs,
        "fs_Hz": fs,
        "n_samples": n,
        "band_Hz": [lo, hi],
        "measuring_band_Hz": list(cls.measuring_band()),
        "scale": scale,
        "seed": seed,
        "method": method,
        "level": level,
        "psd_gain": gain2,
        "integration_f_lo_Hz": lo,
        "resolution_Hz": df,
        "generator": "numpy.random.default_rng",
    }
    record = Excitation(
        name=cls.name, time=np.arange(n) / fs, acceleration=np.fft.irfft(spec, n),
        velocity=np.fft.irfft(vel_spec, n), displacement=np.fft.irfft(disp_spec, n),
        fs=fs, band=(lo, hi), scale=scale, seed=seed, method=method,
        target_rms=target_rms, params=params,
    )
    settings = {"class": cls.name, "duration_s": duration, "fs_Hz": fs,
                "band_Hz": None if band is None else [lo, hi], "scale": scale,
                "method": method, "level": level}
    return with_provenance(record, Provenance(parameters=settings, seed=seed))


def _checked(name, duration, fs, band, scale, seed, method, level):
    """The arguments of :func:`synthesize`, checked: class, duration, fs, scale, seed, band."""
    cls = get_class(name)
    duration = positive_number(duration, "duration")
    fs = positive_number(fs, "sampling rate")
    scale = positive_number(scale, "scale")
    if method not in METHODS:
        raise UsageError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if level not in LEVELS:
        raise UsageError(f"level must be one of {', '.join(LEVELS)}, got {level!r}")
    try:
        seed = operator.index(seed)
    except TypeError:
        raise UsageError(f"seed must be an integer, got {seed!r}") from None
    if seed < 0:
        raise UsageError(f"seed must be ≥ 0, got {seed}")
    band = resolve_band(cls, band, fs)
    if duration * fs > MAX_SAMPLES:
        raise UsageError(f"{duration:g} s at {fs:g} Hz would be {duration * fs:.3g} samples, "
                         f"more than the {MAX_SAMPLES:.3g} pamident synthesises; shorten the "
                         f"record or lower the sampling rate")
    return cls, duration, fs, scale, seed, band


def _welch(x, fs: float, resolution: float, overlap: float):
    """Welch PSD with a Hann window sized for ``resolution`` [Hz] (one-sided density)."""
    from scipy.signal import welch

    nperseg = min(x.size, max(2, int(round(fs / resolution))))
    return welch(x, fs=fs, window="hann", nperseg=nperseg,
                 noverlap=int(round(overlap * nperseg)), detrend="constant")


@dataclass(frozen=True, eq=False)
class Excitation(Result):
    """A synthesised platform excitation and everything that produced it.

    Parameters
    ----------
    name : str
        Class name.
    time : numpy.ndarray
        Time [s], starting at 0.
    acceleration : numpy.ndarray
        Platform acceleration [m/s²].
    velocity : numpy.ndarray
        Platform velocity [m/s] (frequency-domain integral, zero mean).
    displacement : numpy.ndarray
        Platform displacement [m] (frequency-domain integral, zero mean).
    fs : float
        Sampling rate [Hz].
    band : tuple of float
        ``(lo, hi)`` [Hz] outside which the signal has no content.
    scale : float
        User amplitude factor [-].
    seed : int
        Seed of the random generator.
    method : str
        ``"random_phase"`` or ``"gaussian"``.
    target_rms : float
        Scaled rms target through the measuring band [m/s²].
    params : dict
        Everything that produced the record (class row, band, level, psd gain, ...).

    Notes
    -----
    A result (:mod:`pamident.results`, kind ``"excitation"``). ``to_dict`` (the
    ``excite --json`` document) holds the scalar results and the recipe, ``params``;
    ``from_dict`` synthesises the record again from it. :meth:`to_csv` writes the samples.
    """

    kind = "excitation"

    name: str
    time: np.ndarray
    acceleration: np.ndarray
    velocity: np.ndarray
    displacement: np.ndarray
    fs: float
    band: tuple[float, float]
    scale: float
    seed: int
    method: str
    target_rms: float
    params: dict = field(default_factory=dict)

    @property
    def excitation_class(self) -> ExcitationClass:
        """The class row that produced the record."""
        return ExcitationClass(**self.params["class"])

    @property
    def rms(self) -> float:
        """Rms acceleration through the class's measuring band [m/s²]."""
        return measuring_band_rms(self.acceleration, self.fs, self.params["measuring_band_Hz"])

    @property
    def peak_displacement(self) -> float:
        """Peak platform displacement |x|max [m] (half the stroke the exciter needs)."""
        return float(np.max(np.abs(self.displacement)))

    def target(self, f) -> np.ndarray:
        """The PSD this record was synthesised to [(m/s²)²/Hz] (zero outside the band).

        Parameters
        ----------
        f : array_like
            Frequency [Hz].
        """
        f = np.asarray(f, dtype=float)
        lo, hi = self.band
        gain2 = self.params["psd_gain"] * self.scale ** 2
        return np.where((f >= lo) & (f <= hi), gain2 * self.excitation_class.psd(f), 0.0)

    def psd_check(self, resolution: float = CHECK_RESOLUTION,
                  overlap: float = CHECK_OVERLAP) -> dict:
        """Compare the Welch PSD of the record with the target ± 0.1·max(target).

        Parameters
        ----------
        resolution : float
            Frequency resolution of the Welch estimate [Hz] (Hann window).
        overlap : float
            Segment overlap as a fraction of the segment.

        Returns
        -------
        dict
            ``frequency_Hz``, ``psd``, ``target`` (arrays over the band), ``max_deviation``
            (max |psd − target| / max(target)), ``inside`` (≤ 0.1), ``resolution_Hz``.

        Notes
        -----
        Defaults: 0.2 Hz with 75 % overlap. A random-phase record has the exact PSD per
        FFT bin, yet a Welch estimate still scatters, because segments overlap coherently:
        with 50 % overlap, bin pairs 2/T_seg apart sit inside the Hann main lobe and do not
        average out (10–30 % of Gmax at 0.05–0.1 Hz on 180 s records). At 75 % overlap
        they are 4/T_seg apart, in the side lobes; at 0.2 Hz the scatter is 2–5 % of Gmax
        and the smoothing bias on the sharpest class (EM7) under 5 %.
        """
        f, p = _welch(self.acceleration, self.fs, resolution, overlap)
        lo, hi = self.band
        sel = (f >= lo) & (f <= hi)
        target = self.target(f[sel])
        g_max = float(np.max(self.target(np.linspace(lo, hi, 4001))))
        dev = float(np.max(np.abs(p[sel] - target)) / g_max) if sel.any() else math.nan
        return {"frequency_Hz": f[sel], "psd": p[sel], "target": target,
                "max_deviation": dev, "inside": bool(dev <= PSD_TOLERANCE),
                "resolution_Hz": float(f[1] - f[0]), "overlap": overlap}

    def _figures(self) -> dict:
        """The scalar results in the layout of the JSON (bands as ``[lo, hi]`` lists)."""
        cls = self.excitation_class
        check = self.psd_check()
        return {
            "class": self.name,
            "machines": cls.machines,
            "method": self.method,
            "level": self.params["level"],
            "seed": self.seed,
            "duration_s": self.params["duration_s"],
            "fs_Hz": self.fs,
            "n_samples": self.params["n_samples"],
            "band_Hz": list(self.band),
            "measuring_band_Hz": list(self.params["measuring_band_Hz"]),
            "scale": self.scale,
            "psd_gain": self.params["psd_gain"],
            "target_rms_mps2": self.target_rms,
            "rms_mps2": self.rms,
            "peak_acc_mps2": float(np.max(np.abs(self.acceleration))),
            "rms_velocity_mps": float(np.sqrt(np.mean(self.velocity ** 2))),
            "peak_velocity_mps": float(np.max(np.abs(self.velocity))),
            "rms_displacement_mm": 1e3 * float(np.sqrt(np.mean(self.displacement ** 2))),
            "peak_displacement_mm": 1e3 * self.peak_displacement,
            "psd_max_deviation": check["max_deviation"],
            "psd_inside_tolerance": check["inside"],
            "psd_check_resolution_Hz": check["resolution_Hz"],
        }

    def summary(self) -> dict:
        """Scalar results with units in the keys; bands as ``band_lo_Hz``/``band_hi_Hz``
        and ``measuring_band_lo_Hz``/``measuring_band_hi_Hz`` (``to_dict`` keeps them as
        ``band_Hz``/``measuring_band_Hz`` lists)."""
        out = {}
        for key, value in self._figures().items():
            if isinstance(value, list):
                stem = key[:-len("_Hz")]
                out[f"{stem}_lo_Hz"], out[f"{stem}_hi_Hz"] = value
            else:
                out[key] = value
        return out

    def report(self) -> str:
        """Class, synthesis, rms against the target, stroke and the PSD check, in words."""
        s = self.summary()
        verdict = "inside" if s["psd_inside_tolerance"] else "OUTSIDE"
        return "\n".join([
            f"excitation {s['class']} ({s['machines']}), {s['method']}, seed {s['seed']}",
            f"  {s['duration_s']:g} s at {s['fs_Hz']:g} Hz, band {s['band_lo_Hz']:g}–"
            f"{s['band_hi_Hz']:g} Hz, scale {s['scale']:g}, level {s['level']} "
            f"(PSD gain {s['psd_gain']:.4f})",
            f"  rms through {s['measuring_band_lo_Hz']:g}–{s['measuring_band_hi_Hz']:g} Hz: "
            f"{s['rms_mps2']:.4f} m/s² (target {s['target_rms_mps2']:.4f} m/s²), peak "
            f"{s['peak_acc_mps2']:.3f} m/s²",
            f"  platform displacement: {s['rms_displacement_mm']:.2f} mm rms, "
            f"peak {s['peak_displacement_mm']:.2f} mm; velocity peak "
            f"{s['peak_velocity_mps']:.3f} m/s",
            f"  Welch PSD at {s['psd_check_resolution_Hz']:g} Hz: max |G − target| = "
            f"{s['psd_max_deviation']:.3f}·Gmax, {verdict} the ±{PSD_TOLERANCE:g}·Gmax band",
        ])

    def _payload(self) -> dict:
        """The scalar results and ``params``: the recipe, not the samples (see
        :meth:`_from_payload`), so that ``excite --json`` stays small."""
        return {**self._figures(), "params": self.params}

    @classmethod
    def _from_payload(cls, payload, provenance) -> Excitation:
        """Synthesise the record again from its ``params``: the synthesis is deterministic
        in its seed, so this gives the same samples (checked against the stored rms)."""
        with reading(cls.kind):
            p = payload["params"]
            row = ExcitationClass(**p["class"])
            try:
                record = synthesize(row, p["duration_s"], p["fs_Hz"], band=p["band_Hz"],
                                    scale=p["scale"], seed=p["seed"], method=p["method"],
                                    level=p["level"])
            except UsageError as exc:
                raise DataError(f"excitation result with bad parameters: {exc}") from None
            stored = float(payload["rms_mps2"])
        if not math.isclose(record.rms, stored, rel_tol=1e-9):
            raise DataError(f"excitation result: its parameters give an rms of "
                            f"{record.rms:.6g} m/s², the file says {stored:.6g} m/s²")
        return with_provenance(record, provenance)

    def to_frame(self):
        """The §5.1 platform columns as a DataFrame.

        Returns
        -------
        pandas.DataFrame
            ``time_s``, ``platform_acc_mps2``, ``platform_vel_mps``, ``platform_disp_mm``.
        """
        import pandas as pd

        return pd.DataFrame({
            "time_s": self.time,
            "platform_acc_mps2": self.acceleration,
            "platform_vel_mps": self.velocity,
            "platform_disp_mm": 1e3 * self.displacement,
        })

    def header(self) -> dict:
        """``# key: value`` metadata written above the CSV table."""
        s = self.summary()
        return {
            "source": "pamident excite (synthetic ISO 7096 excitation)",
            "class": f"{s['class']} ({s['machines']})",
            "method": s["method"],
            "level": s["level"],
            "seed": s["seed"],
            "duration_s": s["duration_s"],
            "fs_Hz": s["fs_Hz"],
            "band_Hz": f"{s['band_lo_Hz']:g} {s['band_hi_Hz']:g}",
            "measuring_band_Hz": f"{s['measuring_band_lo_Hz']:g} {s['measuring_band_hi_Hz']:g}",
            "scale": s["scale"],
            "psd_gain": f"{s['psd_gain']:.6g}",
            "target_rms_mps2": f"{s['target_rms_mps2']:.6g}",
            "rms_mps2": f"{s['rms_mps2']:.6g}",
            "peak_displacement_mm": f"{s['peak_displacement_mm']:.4g}",
        }

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write the §5.1 time series (atomically), with the parameters in the header.

        Parameters
        ----------
        path : path-like
            Destination CSV file.
        """
        from pamident.io.timeseries import write_timeseries

        return write_timeseries(path, self.to_frame(), self.header())

    def plot(self, ax=None, *, resolution: float = 0.05, **style):
        """Time history, displacement and PSD against the target and its ±0.1·Gmax
        tolerance (:func:`pamident.plotting.timeplot.excitation_plot`).

        Parameters
        ----------
        ax : sequence of 3 matplotlib.axes.Axes, optional
            Axes for acceleration, displacement and PSD (a new figure otherwise).
        resolution : float
            Resolution of the Welch PSD shown [Hz] (Hann, 75 % overlap). At 0.05 Hz the
            estimate of even an exact random-phase record scatters beyond the tolerance
            band (see :meth:`psd_check`, which the PSD panel's title reports at 0.2 Hz).
        **style
            Passed to the plot function.

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.timeplot import excitation_plot

        return excitation_plot(self, ax=ax, resolution=resolution, **style)

"""ISO 7096 excitation signals: target PSDs of the nine input spectral classes and
synthesis of platform acceleration, velocity and displacement that match them
(DESIGN §3.5, paper Fig. 13).

ISO 7096 [1]_ defines each input spectral class EM1–EM9 by a target acceleration PSD

    G(f) = G0 · |H_HP(f)|² · |H_LP(f)|²

with analog Butterworth high- and low-pass filters, and by an rms target measured through
a band-pass (the *measuring band*). The table :data:`CLASSES` keeps the values as the
public HVLab toolbox implements them [2]_ (``hvtestspectrum.m`` for the PSDs,
``hvtestsignal.m`` for the rms targets and measuring bands); both files agree with the
DESIGN table row by row (HVLab's time-domain generator builds the order-1 low-pass of EM5
as a second-order section with a zero at its pole and Q = 0.5, which reduces to the same
first-order magnitude). The standard's own table is not public and could not be checked
directly. The paper [3]_ uses EM3, EM5 and EM6 in the horizontal direction, band-limited
to 0.5–5, 0.5–12.5 and 0.5–20 Hz (:data:`PAPER_BANDS`).

Synthesis is by random-phase inverse FFT: every FFT bin gets the amplitude that gives
exactly the target PSD on that bin, ``A_k = sqrt(G(f_k)·N·fs/2)·exp(jφ_k)``, so there is
no filter start transient and no need for a taper (FIELD-NOTES "Spectra"). The Gaussian
option draws a complex normal number per bin instead (random amplitude as well as phase),
which is a sample of a stationary Gaussian process with the target PSD: it matches the
target only on average. Velocity and displacement are the same bins divided by jω and −ω²,
so the three signals are consistent and the stroke is bounded (no bin below the band's
lower edge carries energy).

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
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from pamident.errors import DataError, UsageError, positive_number

__all__ = [
    "ExcitationClass", "Excitation", "CLASSES", "PAPER_BANDS", "METHODS", "LEVELS",
    "butterworth_q", "butterworth_gain2", "get_class", "resolve_band", "target_psd",
    "measuring_band_rms", "synthesize", "integrate_acceleration",
]

#: Q of the second-order sections of the analog Butterworth filters, as DESIGN §3.5 and
#: HVLab list them (rounded to 3–4 digits; other orders are computed exactly).
_BUTTERWORTH_Q = {2: (0.7071,), 4: (0.541, 1.306), 8: (0.510, 0.601, 0.900, 2.563)}

#: Order of the measuring band-pass: an 8-pole high-pass and an 8-pole low-pass [2].
_MEASURING_ORDER = 8

#: Lower edge of the measuring band [Hz], and its upper edge for classes whose low-pass is
#: of order 4 or more / of order 1–2 [2].
_MEASURING_LO = 0.89
_MEASURING_HI_STEEP = 11.22
_MEASURING_HI_GENTLE = 17.78

#: Default band of the classes the paper does not use: from 0.5 Hz (the paper's lower
#: edge for all three of its signals) to where G falls below this fraction of its maximum.
DEFAULT_BAND_LO = 0.5
DEFAULT_BAND_FRACTION = 0.01

#: Tolerance of the input PSD: G ± this fraction of max(G) [1, 2].
PSD_TOLERANCE = 0.1

#: Largest record :func:`synthesize` makes [samples]: its spectra and the three signals take
#: about 100 bytes a sample, so this bound keeps a mistyped fs or duration from exhausting
#: memory (2**26 samples is 18 h at 1 kHz).
MAX_SAMPLES = 2 ** 26

#: Resolution [Hz] and overlap of the Welch estimate used by :meth:`Excitation.psd_check`.
CHECK_RESOLUTION = 0.2
CHECK_OVERLAP = 0.75

METHODS = ("random_phase", "gaussian")
LEVELS = ("rms", "psd")


def butterworth_q(order: int) -> tuple[float, ...]:
    """Quality factors of the second-order sections of an analog Butterworth filter.

    Parameters
    ----------
    order : int
        Filter order (≥ 1). An odd order adds one first-order section, which has no Q.

    Returns
    -------
    tuple of float
        One Q [-] per second-order section. Orders 2, 4 and 8 return the rounded values of
        DESIGN §3.5 (those HVLab uses); other orders the exact
        Q_k = 1 / (2·sin((2k − 1)·π / (2n))).
    """
    order = operator.index(order)
    if order < 1:
        raise UsageError(f"Butterworth order must be at least 1, got {order}")
    if order in _BUTTERWORTH_Q:
        return _BUTTERWORTH_Q[order]
    return tuple(1.0 / (2.0 * math.sin((2 * k - 1) * math.pi / (2 * order)))
                 for k in range(1, order // 2 + 1))


def butterworth_gain2(f, order: int, fc: float, kind: str) -> np.ndarray:
    """Squared magnitude of an analog Butterworth filter built from its sections.

    Parameters
    ----------
    f : array_like
        Frequency [Hz].
    order : int
        Filter order; second-order sections with the Q of :func:`butterworth_q`, plus one
        first-order section when the order is odd (the EM5 low-pass is of order 1).
    fc : float
        Cut-off frequency [Hz].
    kind : {"low", "high"}
        Low-pass or high-pass.

    Returns
    -------
    numpy.ndarray
        |H(j·2πf)|² [-], same shape as ``f``.
    """
    if kind not in ("low", "high"):
        raise UsageError(f"filter kind must be 'low' or 'high', got {kind!r}")
    x2 = (np.asarray(f, dtype=float) / float(fc)) ** 2
    # the section gains in real arithmetic: |s²+ω s/Q+ω²|² = ω⁴·((1−x²)² + x²/Q²)
    gain = np.ones_like(x2)
    for q in butterworth_q(order):
        den = (1.0 - x2) ** 2 + x2 / (q * q)
        gain = gain * ((x2 * x2) / den if kind == "high" else 1.0 / den)
    if order % 2:
        gain = gain * (x2 / (1.0 + x2) if kind == "high" else 1.0 / (1.0 + x2))
    return gain


@dataclass(frozen=True)
class ExcitationClass:
    """One ISO 7096 input spectral class (one row of the DESIGN §3.5 table), kept as data.

    Parameters
    ----------
    name : str
        Class name (``"EM1"`` … ``"EM9"``).
    machines : str
        The machines the class stands for.
    hp_order : int
        Order of the Butterworth high-pass.
    hp_fc : float
        Cut-off of the high-pass [Hz].
    lp_order : int
        Order of the Butterworth low-pass.
    lp_fc : float
        Cut-off of the low-pass [Hz].
    g0 : float
        PSD level G0 [(m/s²)²/Hz].
    rms_target : float
        Target rms acceleration through the measuring band [m/s²].
    confirmed : bool
        True when the paper confirms the machine name (EM3, EM5, EM6); the others come
        from the HVLab toolbox and the list of machines in the standard's scope only.

    Notes
    -----
    The rms target and G0 are independent columns of the table. For eight classes the
    rms that G0 implies through the measuring band agrees with the target within 0.4 %;
    EM7 does not: its G0 = 9.25 gives 2.255 m/s², not 2.36 (:meth:`computed_rms`). In the
    HVLab toolbox the EM7 PSD is identical, filter for filter and in G0, to that of the
    agricultural class ``ag1`` (ISO 5007), whose rms target is 2.26 m/s²; the EM7 G0 is
    probably a copy of it, and G0 ≈ 10.1 would be consistent with 2.36 m/s². The table is
    kept as published; synthesis scales to the rms target by default (``level="rms"``).
    """

    name: str
    machines: str
    hp_order: int
    hp_fc: float
    lp_order: int
    lp_fc: float
    g0: float
    rms_target: float
    confirmed: bool

    def psd(self, f) -> np.ndarray:
        """Target PSD G(f) of the class, full band [(m/s²)²/Hz].

        Parameters
        ----------
        f : array_like
            Frequency [Hz] (≥ 0).
        """
        f = np.asarray(f, dtype=float)
        return (self.g0 * butterworth_gain2(f, self.hp_order, self.hp_fc, "high")
                * butterworth_gain2(f, self.lp_order, self.lp_fc, "low"))

    def measuring_band(self) -> tuple[float, float]:
        """Band [Hz] of the 8-pole band-pass through which the rms target is measured.

        0.89–11.22 Hz for classes with a low-pass of order 4 or more, 0.89–17.78 Hz for
        the others (the rule of HVLab's ``hvtestsignal.m`` [2]).
        """
        hi = _MEASURING_HI_STEEP if self.lp_order >= 4 else _MEASURING_HI_GENTLE
        return (_MEASURING_LO, hi)

    def measuring_gain2(self, f) -> np.ndarray:
        """Squared magnitude of the measuring band-pass at ``f`` [Hz] [-]."""
        lo, hi = self.measuring_band()
        return (butterworth_gain2(f, _MEASURING_ORDER, lo, "high")
                * butterworth_gain2(f, _MEASURING_ORDER, hi, "low"))

    def peak(self) -> tuple[float, float]:
        """Frequency [Hz] and value [(m/s²)²/Hz] of the maximum of G."""
        from scipy.optimize import minimize_scalar

        # the filters are unimodal in log f between the cut-offs, so a bounded search on a
        # bracket found by a coarse grid is enough
        grid = np.geomspace(0.1, 200.0, 2001)
        i = int(np.argmax(self.psd(grid)))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(lambda lf: -float(self.psd(math.exp(lf))),
                              bounds=(math.log(lo), math.log(hi)), method="bounded",
                              options={"xatol": 1e-10})
        f_peak = math.exp(res.x)
        return f_peak, float(self.psd(f_peak))

    def default_band(self) -> tuple[float, float]:
        """Band [Hz] used when none is given.

        The paper's band for EM3, EM5 and EM6 (:data:`PAPER_BANDS`); for the other classes
        from 0.5 Hz to where G falls below 1 % of its maximum above the peak, rounded up to
        0.5 Hz and capped at the measuring band's upper edge. The paper defines no band for
        them; this rule keeps ≥ 99.9 % of the rms while bounding the stroke.
        """
        if self.name in PAPER_BANDS:
            return PAPER_BANDS[self.name]
        from scipy.optimize import brentq

        f_peak, g_max = self.peak()
        level = DEFAULT_BAND_FRACTION * g_max
        f_top = f_peak
        while self.psd(f_top) > level:
            f_top *= 2.0
        f_cross = brentq(lambda f: float(self.psd(f)) - level, f_peak, f_top, xtol=1e-9)
        hi = min(math.ceil(f_cross * 2.0) / 2.0, self.measuring_band()[1])
        return (DEFAULT_BAND_LO, hi)

    def computed_rms(self, band=None) -> float:
        """Rms acceleration [m/s²] that G0 implies through the measuring band.

        Parameters
        ----------
        band : tuple of float, optional
            Restrict G to ``(lo, hi)`` [Hz] first (a band-limited signal); default the
            full band, which is what the table's rms target refers to.
        """
        from scipy.integrate import quad

        lo, hi = (0.0, 20.0 * self.measuring_band()[1]) if band is None else band
        breaks = sorted(p for p in (self.hp_fc, self.lp_fc, *self.measuring_band())
                        if lo < p < hi)
        edges = [lo, *breaks, hi]
        total = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            value, _ = quad(lambda f: float(self.psd(f) * self.measuring_gain2(f)), a, b,
                            limit=200, epsabs=0.0, epsrel=1e-10)
            total += value
        return math.sqrt(total)

    def to_dict(self) -> dict:
        """The row as a JSON-ready dict (units: Hz, (m/s²)²/Hz, m/s²)."""
        return asdict(self)


def _row(name, machines, hp, lp, g0, rms, confirmed):
    return ExcitationClass(name, machines, hp[0], hp[1], lp[0], lp[1], g0, rms, confirmed)


#: The nine ISO 7096 input spectral classes (DESIGN §3.5; values as in HVLab [2]).
CLASSES: dict[str, ExcitationClass] = {c.name: c for c in (
    _row("EM1", "articulated dumpers", (4, 1.5), (4, 2.5), 2.82, 1.71, False),
    _row("EM2", "scrapers", (4, 1.5), (4, 3.0), 2.72, 2.05, False),
    _row("EM3", "wheel loaders > 4500 kg", (4, 1.5), (4, 3.0), 1.93, 1.73, True),
    _row("EM4", "graders", (4, 1.5), (4, 3.0), 0.60, 0.96, False),
    _row("EM5", "wheel dozers", (4, 1.5), (1, 3.5), 1.11, 1.94, True),
    _row("EM6", "crawler dozers / loaders", (2, 6.5), (2, 9.0), 0.79, 1.65, True),
    _row("EM7", "compact loaders", (8, 3.0), (8, 3.5), 9.25, 2.36, False),
    _row("EM8", "compact dumpers", (4, 3.0), (2, 3.0), 1.45, 1.05, False),
    _row("EM9", "skid-steer loaders", (4, 3.5), (2, 4.0), 2.10, 1.63, False),
)}

#: Bands [Hz] to which the paper limits its three signals (§4, Fig. 13 and 15).
PAPER_BANDS = {"EM3": (0.5, 5.0), "EM5": (0.5, 12.5), "EM6": (0.5, 20.0)}


def get_class(name) -> ExcitationClass:
    """The :class:`ExcitationClass` called ``name`` (case-insensitive).

    Parameters
    ----------
    name : str or ExcitationClass
        A class name such as ``"EM5"``, or a class (returned as is, so that custom classes
        built by the caller go through the same code).
    """
    if isinstance(name, ExcitationClass):
        return name
    key = str(name).strip().upper()
    if key not in CLASSES:
        raise UsageError(f"unknown excitation class {name!r}; choose one of "
                         f"{', '.join(CLASSES)}")
    return CLASSES[key]


def resolve_band(name, band=None, fs: float | None = None) -> tuple[float, float]:
    """Check a band or pick the class's default one.

    Parameters
    ----------
    name : str or ExcitationClass
        The class (its :meth:`~ExcitationClass.default_band` is used when ``band`` is None).
    band : tuple of float, optional
        ``(lo, hi)`` [Hz] with 0 < lo < hi.
    fs : float, optional
        Sampling rate [Hz]; when given, hi must lie below fs/2.

    Returns
    -------
    tuple of float
        ``(lo, hi)`` [Hz].
    """
    cls = get_class(name)
    if band is None:
        lo, hi = cls.default_band()
    else:
        try:
            lo, hi = (float(v) for v in band)
        except (TypeError, ValueError):
            raise UsageError(f"band must be two numbers LO HI in Hz, got {band!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise UsageError(f"band edges must be finite, got {lo:g}–{hi:g} Hz")
        if lo <= 0:
            raise UsageError(f"band lower edge must be > 0 Hz (the stroke is unbounded "
                             f"otherwise), got {lo:g} Hz")
        if lo >= hi:
            raise UsageError(f"band lower edge {lo:g} Hz must be below its upper edge "
                             f"{hi:g} Hz")
    if fs is not None and hi >= fs / 2:
        raise UsageError(f"band upper edge {hi:g} Hz must be below fs/2 = {fs / 2:g} Hz; "
                         f"raise the sampling rate or lower the band")
    return (lo, hi)


def target_psd(name, f, *, band=None, level: str = "rms") -> np.ndarray:
    """PSD [(m/s²)²/Hz] that :func:`synthesize` aims at (for ``scale=1``).

    Parameters
    ----------
    name : str or ExcitationClass
        The class.
    f : array_like
        Frequency [Hz].
    band : tuple of float, optional
        ``(lo, hi)`` [Hz]; default :meth:`ExcitationClass.default_band`. G is zero outside.
    level : {"rms", "psd"}
        ``"rms"``: G scaled so that the band-limited signal has the class's rms target
        through the measuring band; ``"psd"``: G0 as tabulated (see :func:`synthesize`).

    Returns
    -------
    numpy.ndarray
        The target, same shape as ``f``.

    Notes
    -----
    The scaling uses the integral of G over the band (:meth:`ExcitationClass.computed_rms`);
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
        measuring band of ISO 7096 / HVLab [2], e.g. :meth:`ExcitationClass.measuring_band`).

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
               level: str = "rms") -> "Excitation":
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
        for EM3/EM5/EM6 and :meth:`ExcitationClass.default_band` for the others.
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
    is under 2 %, for the full-band EM7 it is 1.098 (see :class:`ExcitationClass`). The rms
    scaling uses the sum over the synthesised bins, so the random-phase rms is exact to
    rounding. Phases (or normal numbers) are drawn for every FFT bin, so records with the
    same seed, duration and fs share their phases on the bins common to two bands.
    """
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
    lo, hi = resolve_band(cls, band, fs)
    if duration * fs > MAX_SAMPLES:
        raise UsageError(f"{duration:g} s at {fs:g} Hz would be {duration * fs:.3g} samples, "
                         f"more than the {MAX_SAMPLES:.3g} pamident synthesises; shorten the "
                         f"record or lower the sampling rate")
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
    return Excitation(
        name=cls.name, time=np.arange(n) / fs, acceleration=np.fft.irfft(spec, n),
        velocity=np.fft.irfft(vel_spec, n), displacement=np.fft.irfft(disp_spec, n),
        fs=fs, band=(lo, hi), scale=scale, seed=seed, method=method,
        target_rms=target_rms, params=params,
    )


def _welch(x, fs: float, resolution: float, overlap: float):
    """Welch PSD with a Hann window sized for ``resolution`` [Hz] (one-sided density)."""
    from scipy.signal import welch

    nperseg = min(x.size, max(2, int(round(fs / resolution))))
    return welch(x, fs=fs, window="hann", nperseg=nperseg,
                 noverlap=int(round(overlap * nperseg)), detrend="constant")


@dataclass(frozen=True, eq=False)
class Excitation:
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
    """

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

    def summary(self) -> dict:
        """Scalar results with units in the keys (JSON-ready)."""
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

    def to_dict(self) -> dict:
        """:meth:`summary` plus the parameters that produced the record (JSON-ready)."""
        return {**self.summary(), "params": self.params}

    def __str__(self) -> str:
        s = self.summary()
        lo, hi = s["band_Hz"]
        mlo, mhi = s["measuring_band_Hz"]
        verdict = "inside" if s["psd_inside_tolerance"] else "OUTSIDE"
        return "\n".join([
            f"excitation {s['class']} ({s['machines']}), {s['method']}, seed {s['seed']}",
            f"  {s['duration_s']:g} s at {s['fs_Hz']:g} Hz, band {lo:g}–{hi:g} Hz, "
            f"scale {s['scale']:g}, level {s['level']} (PSD gain {s['psd_gain']:.4f})",
            f"  rms through {mlo:g}–{mhi:g} Hz: {s['rms_mps2']:.4f} m/s² "
            f"(target {s['target_rms_mps2']:.4f} m/s²), peak {s['peak_acc_mps2']:.3f} m/s²",
            f"  platform displacement: {s['rms_displacement_mm']:.2f} mm rms, "
            f"peak {s['peak_displacement_mm']:.2f} mm; velocity peak "
            f"{s['peak_velocity_mps']:.3f} m/s",
            f"  Welch PSD at {s['psd_check_resolution_Hz']:g} Hz: max |G − target| = "
            f"{s['psd_max_deviation']:.3f}·Gmax, {verdict} the ±{PSD_TOLERANCE:g}·Gmax band",
        ])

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
            "band_Hz": " ".join(f"{v:g}" for v in s["band_Hz"]),
            "measuring_band_Hz": " ".join(f"{v:g}" for v in s["measuring_band_Hz"]),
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

    def plot(self, resolution: float = 0.05):
        """Time history and PSD against the target and its ±0.1·Gmax tolerance band.

        Parameters
        ----------
        resolution : float
            Resolution of the Welch PSD shown [Hz] (Hann, 75 % overlap). At 0.05 Hz the
            estimate of even an exact random-phase record scatters beyond the tolerance
            band (see :meth:`psd_check`, which the title reports at 0.2 Hz).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=(8, 8), layout="constrained")
        ax_t, ax_d, ax_f = fig.subplots(3, 1, height_ratios=(1, 1, 1.6))
        ax_d.sharex(ax_t)
        ax_t.plot(self.time, self.acceleration, lw=0.4, color="C0")
        ax_t.set_ylabel("acceleration [m/s²]")
        ax_t.set_xlim(self.time[0], self.time[-1])
        ax_t.tick_params(labelbottom=False)
        ax_t.set_title(f"{self.name} ({self.method}, seed {self.seed}): rms {self.rms:.3f} "
                       f"m/s² (target {self.target_rms:.3f}), peak displacement "
                       f"{1e3 * self.peak_displacement:.1f} mm", fontsize=9)
        ax_d.plot(self.time, 1e3 * self.displacement, lw=0.6, color="C3")
        ax_d.set_ylabel("displacement [mm]")
        ax_d.set_xlabel("time [s]")

        lo, hi = self.band
        f, p = _welch(self.acceleration, self.fs, resolution, CHECK_OVERLAP)
        fg = np.linspace(0.0, min(1.5 * hi, self.fs / 2), 3001)
        g = self.target(fg)
        tol = PSD_TOLERANCE * float(np.max(g))
        inband = (fg >= lo) & (fg <= hi)
        ax_f.fill_between(fg[inband], np.maximum(g[inband] - tol, 0.0), g[inband] + tol,
                          color="0.85", label="target ± 0.1·Gmax")
        ax_f.plot(fg, g, color="k", lw=1.2, label="target G(f)")
        if abs(self.params["psd_gain"] * self.scale ** 2 - 1.0) > 1e-3:
            # show how far the rms scaling moved the level from the tabulated G0
            ax_f.plot(fg, self.excitation_class.psd(fg), color="k", lw=0.8, ls="--",
                      label="G with G0 as tabulated")
        ax_f.plot(f, p, color="C0", lw=0.9, label=f"Welch PSD ({f[1] - f[0]:.3g} Hz)")
        for edge in (lo, hi):
            ax_f.axvline(edge, color="0.5", ls=":", lw=0.8)
        check = self.psd_check()
        ax_f.set_title(f"band {lo:g}–{hi:g} Hz; at {check['resolution_Hz']:g} Hz the PSD "
                       f"deviates by ≤ {check['max_deviation']:.3f}·Gmax", fontsize=9)
        ax_f.set_xlim(fg[0], fg[-1])
        ax_f.set_xlabel("frequency [Hz]")
        ax_f.set_ylabel("acceleration PSD [(m/s²)²/Hz]")
        ax_f.legend(fontsize=8)
        return fig

"""Spectral analysis of seat vibration records (DESIGN §3.6, paper Fig. 15).

* :func:`welch_psd` — Welch's averaged periodogram [1] with the resolution given in Hz, and
  chi-square confidence bands whose degrees of freedom are corrected for the overlap of the
  windowed segments (:func:`welch_dof`, the equivalent degrees of freedom of [1] in the form of
  Percival & Walden [2], eq. 292b). SciPy has no such bands (scipy issue #6363).
* :func:`transmissibility` — the paper's Tp = sqrt(G_body/G_platform), which loses phase and
  tends to infinity outside the excited band, together with the H1 = P_xy/P_xx (unbiased by
  output noise) and H2 = P_yy/P_yx (unbiased by input noise) estimators and the ordinary
  coherence [3]. Cross spectra follow SciPy's convention P_xy = E[conj(X)·Y], so H1 with
  x = platform, y = body has the phase of body relative to platform.
* :func:`analyze` — everything ``pamident analyze`` reports: both PSDs with bands, Tp, H1, H2,
  coherence, the excited band, and the ISO 2631-1 metrics of :mod:`pamident.signals.comfort`.

One set of segment FFTs serves the auto and cross spectra, so a transmissibility costs one
pass over the data instead of the three of ``welch(x)``, ``welch(y)``, ``csd(x, y)``. The
estimates equal SciPy's ``welch``/``csd`` (same periodic window, per-segment detrending,
density scaling, one-sided doubling, trailing samples that do not fill a segment dropped).

References
----------
.. [1] P. D. Welch, "The use of fast Fourier transform for the estimation of power spectra:
       a method based on time averaging over short, modified periodograms", IEEE Trans.
       Audio Electroacoust. AU-15(2), 70–73, 1967.
.. [2] D. B. Percival, A. T. Walden, *Spectral Analysis for Physical Applications*,
       Cambridge University Press, 1993, §6.17, eq. (292b).
.. [3] J. S. Bendat, A. G. Piersol, *Random Data: Analysis and Measurement Procedures*,
       4th ed., Wiley, 2010, §9.1–9.2 (H1, H2, coherence).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pamident.errors import DataError, UsageError, positive_number
from pamident.signals import comfort

#: Records at least this long [s] get the finest default resolution (DESIGN §3.6).
LONG_RECORD_S = 180.0
#: Finest default resolution [Hz]: at 0.25 Hz the 2 Hz Tp peak comes out ~8 % low.
FINE_RESOLUTION_HZ = 0.05
#: Default excited band: where G_platform exceeds this fraction of its maximum (−20 dB).
MASK_FRACTION = 0.01

#: Segments processed per FFT batch (bounds memory on long records).
_BATCH = 64


def default_resolution(duration: float) -> float:
    """Default frequency resolution [Hz] for a record of ``duration`` seconds.

    0.05 Hz for records of 180 s or more (DESIGN §3.6); shorter records get the resolution
    that keeps the same number of averages as 180 s at 0.05 Hz (17 half-overlapping
    segments, ≈ 32 degrees of freedom with a Hann window): ``max(0.05, 9/duration)``.

    Parameters
    ----------
    duration : float
        Record length [s].
    """
    duration = float(duration)
    if not duration > 0:
        raise DataError(f"record duration must be positive, got {duration} s")
    return max(FINE_RESOLUTION_HZ, FINE_RESOLUTION_HZ * LONG_RECORD_S / duration)


def segment_length(fs: float, resolution: float) -> int:
    """Welch segment length ``nperseg`` = round(fs/resolution) for a resolution in Hz.

    The actual resolution is then ``fs/nperseg``.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    resolution : float
        Wanted frequency resolution [Hz].
    """
    fs = positive_number(fs, "sampling rate")
    resolution = positive_number(resolution, "resolution [Hz]")
    nperseg = int(round(fs / resolution))
    if nperseg < 4:
        raise UsageError(f"resolution {resolution:g} Hz is too coarse for fs = {fs:g} Hz "
                         f"(segments of {nperseg} samples); use at most {fs / 4:g} Hz")
    return nperseg


def _window(window, nperseg: int) -> np.ndarray:
    from scipy.signal import get_window

    if isinstance(window, np.ndarray) or isinstance(window, (list, tuple)) and \
            all(isinstance(v, (int, float)) for v in window):
        w = np.asarray(window, dtype=float)
        if w.shape != (nperseg,):
            raise UsageError(f"window array has {w.size} values, the segment {nperseg}")
        return w
    try:
        return get_window(window, nperseg)
    except (ValueError, TypeError) as exc:
        raise UsageError(f"unknown window {window!r}: {exc}") from None


def welch_dof(n_segments: int, nperseg: int, noverlap: int, window="hann") -> float:
    """Equivalent degrees of freedom of a Welch PSD estimate (interior frequency bins).

    ν = 2K / (1 + 2·Σ_{m=1}^{K−1} (1 − m/K)·ρ(m)²), with ρ(m) = Σ w[n]·w[n + mD] / Σ w[n]²
    the overlap correlation of the window at a shift of m segment steps D = nperseg − noverlap
    (Welch [1]; Percival & Walden [2], eq. 292b). Without overlap ν = 2K; for a Hann window
    at 50 % overlap ρ(1) = 1/6 and ν → 36K/19 ≈ 1.89K. The bins at 0 Hz and at the Nyquist
    frequency have half as many.

    Parameters
    ----------
    n_segments : int
        Number K of averaged segments.
    nperseg : int
        Segment length [samples].
    noverlap : int
        Overlap between consecutive segments [samples].
    window : str, tuple or array_like
        Window (as for :func:`scipy.signal.get_window`) or its values.
    """
    n_segments, nperseg, noverlap = int(n_segments), int(nperseg), int(noverlap)
    if n_segments < 1:
        raise DataError("no complete segment: the record is shorter than one segment")
    w = _window(window, nperseg)
    w = w / math.sqrt(float(np.sum(w * w)))
    step = nperseg - noverlap
    total = 0.0
    for m in range(1, n_segments):
        lag = m * step
        if lag >= nperseg:
            break
        rho = float(np.dot(w[:nperseg - lag], w[lag:]))
        total += (1.0 - m / n_segments) * rho * rho
    return 2.0 * n_segments / (1.0 + 2.0 * total)


def chi2_band(psd, dof, confidence: float = 0.95):
    """Two-sided chi-square confidence band of a PSD estimate with ``dof`` degrees of freedom.

    ν·Ĝ/G is taken as χ²_ν, so G lies in [ν·Ĝ/χ²_ν(1 − α/2), ν·Ĝ/χ²_ν(α/2)] with
    probability 1 − α = ``confidence``.

    Parameters
    ----------
    psd : array_like
        PSD estimate Ĝ [(unit)²/Hz].
    dof : float or array_like
        Degrees of freedom ν (per bin or one value).
    confidence : float
        Confidence level, 0 < confidence < 1.

    Returns
    -------
    lower, upper : numpy.ndarray
        Band limits, in the units of ``psd``.
    """
    from scipy.special import chdtri

    confidence = float(confidence)
    if not 0 < confidence < 1:
        raise UsageError(f"confidence level must lie between 0 and 1, got {confidence}")
    alpha = 1.0 - confidence
    psd = np.asarray(psd, dtype=float)
    dof = np.broadcast_to(np.asarray(dof, dtype=float), psd.shape)
    # a Welch estimate has one or two distinct dof values: invert the chi-square per value.
    # chdtri(v, p) is the upper-tail inverse: chi2.ppf(q, v) == chdtri(v, 1 - q)
    values, index = np.unique(dof, return_inverse=True)
    lo_q, hi_q = chdtri(values, alpha / 2), chdtri(values, 1 - alpha / 2)
    lower = dof * psd / lo_q[index].reshape(psd.shape)
    upper = dof * psd / hi_q[index].reshape(psd.shape)
    return lower, upper


@dataclass(frozen=True)
class _Setup:
    fs: float
    nperseg: int
    noverlap: int
    window: object
    win: np.ndarray
    overlap: float
    detrend: object
    confidence: float
    n_samples: int

    @property
    def step(self) -> int:
        return self.nperseg - self.noverlap

    @property
    def n_segments(self) -> int:
        return (self.n_samples - self.nperseg) // self.step + 1

    @property
    def freqs(self) -> np.ndarray:
        return np.fft.rfftfreq(self.nperseg, 1.0 / self.fs)

    @property
    def resolution(self) -> float:
        return self.fs / self.nperseg


def _setup(n_samples, fs, resolution, window, overlap, detrend, confidence) -> _Setup:
    fs = positive_number(fs, "sampling rate")
    if n_samples < 4:
        raise DataError(f"record of {n_samples} samples is too short for a spectrum (needs at "
                        f"least 4, and 32 for the default resolution)")
    if resolution is None:
        resolution = default_resolution(n_samples / fs)
        if round(fs / resolution) < 4:  # the default's 17 segments of ≥ 4 samples: n ≥ 32
            raise DataError(
                f"record of {n_samples} samples is too short for a spectrum at the default "
                f"resolution (17 averaged segments need at least 32 samples); record longer, "
                f"or give a resolution between {fs / n_samples:.3g} and {fs / 4:g} Hz")
    nperseg = segment_length(fs, resolution)
    if nperseg > n_samples:
        raise DataError(
            f"record of {n_samples / fs:.4g} s is too short for a resolution of "
            f"{float(resolution):g} Hz (needs at least {nperseg / fs:.4g} s); "
            f"use a resolution of at least {fs / n_samples:.3g} Hz")
    try:
        overlap = float(overlap)
    except (TypeError, ValueError):
        raise UsageError(f"overlap {overlap!r} is not a number") from None
    if not 0 <= overlap < 1:
        raise UsageError(f"overlap must be a fraction in [0, 1), got {overlap}")
    noverlap = min(int(round(overlap * nperseg)), nperseg - 1)
    if detrend not in ("constant", "linear", False, None, "none") and not callable(detrend):
        raise UsageError(f"detrend must be 'constant', 'linear' or none, got {detrend!r}")
    confidence = float(confidence)
    if not 0 < confidence < 1:
        raise UsageError(f"confidence level must lie between 0 and 1, got {confidence}")
    win = _window(window, nperseg)
    return _Setup(fs, nperseg, noverlap, window if isinstance(window, (str, tuple)) else "custom",
                  win, overlap, detrend, confidence, int(n_samples))


def _signal(x, name: str) -> np.ndarray:
    return comfort._check_signal(x, name)


def _segment_ffts(setup: _Setup, x: np.ndarray, start: int, stop: int) -> np.ndarray:
    """FFTs of segments ``start:stop`` of ``x``, detrended and windowed."""
    from numpy.lib.stride_tricks import sliding_window_view

    seg = sliding_window_view(x, setup.nperseg)[start * setup.step:(stop - 1) * setup.step + 1:
                                                 setup.step]
    if setup.detrend == "constant":
        seg = seg - seg.mean(axis=1, keepdims=True)
    elif setup.detrend == "linear":
        from scipy.signal import detrend as _detrend

        seg = _detrend(seg, type="linear", axis=1)
    elif callable(setup.detrend):
        seg = np.asarray(setup.detrend(np.array(seg)), dtype=float)
    return np.fft.rfft(seg * setup.win, axis=1)


def _averaged(setup: _Setup, x: np.ndarray, y: np.ndarray | None = None):
    """Welch-averaged (Pxx, Pyy, Pxy), density-scaled and one-sided; Pyy, Pxy None without y."""
    k = setup.n_segments
    nf = setup.nperseg // 2 + 1
    sxx = np.zeros(nf)
    syy = np.zeros(nf) if y is not None else None
    sxy = np.zeros(nf, dtype=complex) if y is not None else None
    for start in range(0, k, _BATCH):
        stop = min(start + _BATCH, k)
        fx = _segment_ffts(setup, x, start, stop)
        sxx += np.sum(fx.real ** 2 + fx.imag ** 2, axis=0)
        if y is not None:
            fy = _segment_ffts(setup, y, start, stop)
            syy += np.sum(fy.real ** 2 + fy.imag ** 2, axis=0)
            sxy += np.sum(np.conj(fx) * fy, axis=0)
    scale = np.full(nf, 2.0 / (setup.fs * float(np.sum(setup.win ** 2)) * k))
    scale[0] /= 2
    if setup.nperseg % 2 == 0:
        scale[-1] /= 2
    return (sxx * scale, None if y is None else syy * scale, None if y is None else sxy * scale)


def _bin_dof(setup: _Setup) -> tuple[float, np.ndarray]:
    dof = welch_dof(setup.n_segments, setup.nperseg, setup.noverlap, setup.win)
    per_bin = np.full(setup.nperseg // 2 + 1, dof)
    per_bin[0] /= 2  # real-valued DC (and Nyquist) bins: one chi-square dof per segment
    if setup.nperseg % 2 == 0:
        per_bin[-1] /= 2
    return dof, per_bin


@dataclass(frozen=True, eq=False)
class Spectrum:
    """A one-sided Welch PSD estimate with its chi-square confidence band.

    Parameters
    ----------
    f : numpy.ndarray
        Frequencies [Hz].
    psd : numpy.ndarray
        Power spectral density [(unit)²/Hz], e.g. [(m/s²)²/Hz] for acceleration.
    lower : numpy.ndarray
        Lower limit of the confidence band [(unit)²/Hz].
    upper : numpy.ndarray
        Upper limit of the confidence band [(unit)²/Hz].
    dof : float
        Equivalent degrees of freedom of the interior bins (overlap-corrected,
        :func:`welch_dof`); the 0 Hz and Nyquist bins have half.
    resolution : float
        Actual frequency resolution fs/nperseg [Hz].
    nperseg : int
        Segment length [samples].
    window : str or tuple
        Window name (``"custom"`` for an array).
    overlap : float
        Fraction of a segment shared by consecutive segments.
    confidence : float
        Confidence level of the band.
    n_segments : int
        Number of averaged segments.
    fs : float
        Sampling rate [Hz].
    detrend : str or None
        Per-segment detrending.
    noverlap : int
        Overlap [samples].
    """

    f: np.ndarray
    psd: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    dof: float
    resolution: float
    nperseg: int
    window: object
    overlap: float
    confidence: float
    n_segments: int = 0
    fs: float = math.nan
    detrend: object = "constant"
    noverlap: int = 0

    def variance(self) -> float:
        """Variance of the signal from the PSD, ∫G df (Parseval) [(unit)²]."""
        return float(np.sum(self.psd) * self.resolution)

    def params(self) -> dict:
        """The settings that produced the estimate."""
        return {"fs_Hz": self.fs, "resolution_Hz": self.resolution, "nperseg": self.nperseg,
                "noverlap": self.noverlap, "n_segments": self.n_segments,
                "window": str(self.window), "overlap": self.overlap,
                "detrend": str(self.detrend), "confidence": self.confidence, "dof": self.dof}

    def to_dict(self) -> dict:
        """JSON-ready dict: ``frequency_Hz``, ``psd``, ``lower``, ``upper`` and the settings."""
        return {"frequency_Hz": self.f, "psd": self.psd, "lower": self.lower,
                "upper": self.upper, **self.params()}

    def __str__(self) -> str:
        return (f"Welch PSD: resolution {self.resolution:.4g} Hz (nperseg {self.nperseg}), "
                f"{self.window} window, {self.overlap:.0%} overlap, {self.n_segments} segments, "
                f"{self.dof:.1f} dof, {self.confidence:.0%} band; variance {self.variance():.4g}")

    def plot(self, ax=None, label: str | None = None, color=None):
        """Plot the PSD with its confidence band on a log axis; returns the Figure.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (a new figure otherwise).
        label : str, optional
            Legend label.
        color : optional
            Line colour.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 3.5))
        line, = ax.semilogy(self.f, self.psd, label=label, color=color, lw=1.2)
        ax.fill_between(self.f, self.lower, self.upper, color=line.get_color(), alpha=0.2,
                        lw=0, label=f"{self.confidence:.0%} band" if label else None)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("PSD [(m/s²)²/Hz]")
        ax.grid(True, alpha=0.3)
        return ax.figure


def _spectrum(setup: _Setup, psd: np.ndarray) -> Spectrum:
    dof, per_bin = _bin_dof(setup)
    lower, upper = chi2_band(psd, per_bin, setup.confidence)
    return Spectrum(setup.freqs, psd, lower, upper, dof, setup.resolution, setup.nperseg,
                    setup.window, setup.overlap, setup.confidence, setup.n_segments, setup.fs,
                    setup.detrend if setup.detrend is not None else "none", setup.noverlap)


def welch_psd(x, fs: float, *, resolution: float | None = None, window="hann",
              overlap: float = 0.5, detrend="constant", confidence: float = 0.95) -> Spectrum:
    """Welch PSD of ``x`` with the resolution given in Hz and an overlap-corrected band.

    Parameters
    ----------
    x : array_like
        Uniformly sampled signal (1-D, finite).
    fs : float
        Sampling rate [Hz].
    resolution : float, optional
        Wanted resolution [Hz]; ``nperseg = round(fs/resolution)`` and the actual
        resolution is reported. Default :func:`default_resolution` of the record length.
    window : str, tuple or array_like
        Segment window (periodic, as :func:`scipy.signal.get_window`), default Hann.
    overlap : float
        Overlap of consecutive segments as a fraction, 0 ≤ overlap < 1 (default 0.5).
    detrend : {'constant', 'linear', None} or callable
        Per-segment detrending (default: remove the segment mean).
    confidence : float
        Level of the chi-square confidence band (default 0.95).

    Returns
    -------
    Spectrum
        One-sided PSD [(unit)²/Hz] with band, degrees of freedom and settings.
    """
    x = _signal(x, "signal")
    setup = _setup(x.size, fs, resolution, window, overlap, detrend, confidence)
    pxx, _, _ = _averaged(setup, x)
    return _spectrum(setup, pxx)


def cross_spectrum(x, y, fs: float, *, resolution: float | None = None, window="hann",
                   overlap: float = 0.5, detrend="constant"):
    """Welch cross spectral density P_xy = E[conj(X)·Y] (SciPy's ``csd`` convention).

    Parameters
    ----------
    x, y : array_like
        Signals of equal length (1-D, finite).
    fs : float
        Sampling rate [Hz].
    resolution : float, optional
        Wanted resolution [Hz] (default :func:`default_resolution`).
    window : str, tuple or array_like
        Segment window (default Hann).
    overlap : float
        Overlap fraction, 0 ≤ overlap < 1.
    detrend : {'constant', 'linear', None} or callable
        Per-segment detrending.

    Returns
    -------
    f : numpy.ndarray
        Frequencies [Hz].
    pxy : numpy.ndarray of complex
        Cross spectral density [(unit_x·unit_y)/Hz].
    """
    x, y = _pair(x, y)
    setup = _setup(x.size, fs, resolution, window, overlap, detrend, 0.95)
    _, _, pxy = _averaged(setup, x, y)
    return setup.freqs, pxy


def _pair(x, y, names=("x", "y")):
    x, y = _signal(x, names[0]), _signal(y, names[1])
    if x.size != y.size:
        raise DataError(f"{names[0]} and {names[1]} differ in length ({x.size} vs {y.size} "
                        f"samples)")
    return x, y


def _ratio(num, den):
    """num/den with NaN where den is 0 (no warning: 0/0 outside the excited band is normal)."""
    num = np.asarray(num)
    out = np.full(np.broadcast(num, den).shape, np.nan, dtype=np.result_type(num, den, float))
    np.divide(num, den, out=out, where=np.asarray(den) != 0)
    return out


@dataclass(frozen=True, eq=False)
class Transmissibility:
    """Transmissibility of the suspension, platform (input) to body (output).

    Parameters
    ----------
    f : numpy.ndarray
        Frequencies [Hz].
    tp : numpy.ndarray
        The paper's Tp = sqrt(G_body/G_platform) [-] (NaN where G_platform = 0).
    h1 : numpy.ndarray of complex
        H1 = P_xy/P_xx [-], x = platform, y = body.
    h2 : numpy.ndarray of complex
        H2 = P_yy/P_yx [-].
    coherence : numpy.ndarray
        Ordinary coherence |P_xy|²/(P_xx·P_yy) [-].
    psd_platform : Spectrum
        PSD of the platform acceleration.
    psd_body : Spectrum
        PSD of the body acceleration.
    band : tuple of float
        Excited band (lo, hi) [Hz]: the one given, or the extent of ``mask``.
    mask : numpy.ndarray of bool
        Bins of the excited band: inside the given band, or where G_platform is at least
        ``mask_fraction`` of its maximum.
    mask_fraction : float or None
        Fraction used for ``mask`` (None when a band was given).
    """

    f: np.ndarray
    tp: np.ndarray
    h1: np.ndarray
    h2: np.ndarray
    coherence: np.ndarray
    psd_platform: Spectrum
    psd_body: Spectrum
    band: tuple
    mask: np.ndarray
    mask_fraction: float | None = MASK_FRACTION

    @property
    def h1_mag(self) -> np.ndarray:
        """|H1| [-]."""
        return np.abs(self.h1)

    @property
    def h1_phase_deg(self) -> np.ndarray:
        """Phase of H1 [deg], body relative to platform."""
        return np.degrees(np.angle(self.h1))

    def peak(self) -> tuple[float, float]:
        """(frequency [Hz], Tp) of the largest Tp inside the excited band."""
        if not self.mask.any():
            return math.nan, math.nan
        tp = np.where(self.mask, np.nan_to_num(self.tp, nan=-np.inf), -np.inf)
        i = int(np.argmax(tp))
        return float(self.f[i]), float(self.tp[i])

    def to_dict(self) -> dict:
        """JSON-ready dict of the curves and the excited band."""
        return {"frequency_Hz": self.f, "transmissibility": self.tp, "h1_mag": self.h1_mag,
                "h1_phase_deg": self.h1_phase_deg, "h2_mag": np.abs(self.h2),
                "coherence": self.coherence, "excited": self.mask,
                "band_Hz": list(self.band), "mask_fraction": self.mask_fraction}

    def plot(self, axes=None):
        """Tp and |H1| (log), H1 phase and coherence against frequency; returns the Figure.

        Parameters
        ----------
        axes : sequence of 3 matplotlib.axes.Axes, optional
            Axes for magnitude, phase and coherence (a new figure otherwise).
        """
        import matplotlib.pyplot as plt

        if axes is None:
            fig, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True,
                                     gridspec_kw={"height_ratios": [2, 1, 1]})
        ax_m, ax_p, ax_c = axes
        ax_m.semilogy(self.f, self.tp, label="Tp = √(G_body/G_platform)", lw=1.4)
        ax_m.semilogy(self.f, self.h1_mag, "--", label="|H1|", lw=1.0)
        ax_m.axhline(1.0, color="0.5", lw=0.8)
        ax_m.set_ylabel("transmissibility [-]")
        ax_m.legend(fontsize=8)
        ax_p.plot(self.f, self.h1_phase_deg, lw=1.0)
        ax_p.set_ylabel("H1 phase [°]")
        ax_p.set_yticks([-180, -90, 0, 90, 180])
        ax_c.plot(self.f, self.coherence, lw=1.0)
        ax_c.set_ylim(0, 1.05)
        ax_c.set_ylabel("coherence [-]")
        ax_c.set_xlabel("frequency [Hz]")
        for ax in axes:
            _shade(ax, self.band)
            ax.grid(True, alpha=0.3)
        _limit_x(axes[0], self.f, self.mask)
        return ax_m.figure


def _shade(ax, band) -> None:
    """Shade the excited band."""
    if all(math.isfinite(v) for v in band):
        ax.axvspan(band[0], band[1], color="tab:green", alpha=0.08, lw=0)


def _limit_x(ax, f, mask) -> None:
    """Show the excited band and some of what lies above it, and fit log y-axes to that."""
    top = f[np.flatnonzero(mask)[-1]] * 1.5 if np.any(mask) else f[-1]
    hi = min(float(top), float(f[-1]))
    ax.set_xlim(0, hi)
    for a in [ax, *ax.get_shared_x_axes().get_siblings(ax)]:
        if a.get_yscale() != "log":
            continue
        ys = [np.asarray(line.get_ydata(), float)[np.asarray(line.get_xdata(), float) <= hi]
              for line in a.get_lines()]
        ys = np.concatenate([y[np.isfinite(y) & (y > 0)] for y in ys] or [np.array([])])
        if ys.size:
            lo_y, hi_y = np.percentile(ys, 0.5), ys.max()
            a.set_ylim(lo_y / 3, hi_y * 3)


def _mask(f, pxx, band, fraction):
    if band is not None:
        lo, hi = _check_band(band)
        mask = (f >= lo) & (f <= hi)
        if not mask.any():
            raise UsageError(f"band {lo:g}–{hi:g} Hz holds no frequency of the spectrum "
                             f"(0–{f[-1]:g} Hz in steps of {f[1] - f[0]:.3g} Hz)")
        return mask, (lo, hi), None
    fraction = float(fraction)
    if not 0 < fraction < 1:
        raise UsageError(f"mask fraction must lie between 0 and 1, got {fraction}")
    ref = np.max(pxx[1:]) if pxx.size > 1 else np.max(pxx)
    mask = pxx >= fraction * ref
    mask[0] = False  # the detrended DC bin carries no excitation
    if ref <= 0 or not mask.any():
        return np.zeros_like(mask), (math.nan, math.nan), fraction
    idx = np.flatnonzero(mask)
    return mask, (float(f[idx[0]]), float(f[idx[-1]])), fraction


def _check_band(band) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise UsageError(f"band must be two frequencies (lo, hi) in Hz, got {band!r}") from None
    if not (0 <= lo < hi and math.isfinite(hi)):
        raise UsageError(f"band must satisfy 0 ≤ lo < hi, got {lo:g}–{hi:g} Hz")
    return lo, hi


def transmissibility(platform, body, fs: float, *, resolution: float | None = None,
                     band=None, window="hann", overlap: float = 0.5, detrend="constant",
                     confidence: float = 0.95,
                     mask_fraction: float = MASK_FRACTION) -> Transmissibility:
    """Tp, H1, H2 and coherence from platform (input) and body (output) accelerations.

    Parameters
    ----------
    platform : array_like
        Platform acceleration [m/s²].
    body : array_like
        Body acceleration [m/s²], same length and sampling.
    fs : float
        Sampling rate [Hz].
    resolution : float, optional
        Wanted resolution [Hz] (default :func:`default_resolution`).
    band : tuple of float, optional
        Excited band (lo, hi) [Hz]; default: where G_platform ≥ ``mask_fraction``·max.
    window : str, tuple or array_like
        Segment window (default Hann).
    overlap : float
        Overlap fraction, 0 ≤ overlap < 1 (default 0.5).
    detrend : {'constant', 'linear', None} or callable
        Per-segment detrending.
    confidence : float
        Level of the PSD confidence bands.
    mask_fraction : float
        Fraction of the platform PSD maximum that delimits the excited band.

    Returns
    -------
    Transmissibility
    """
    x, y = _pair(platform, body, ("platform acceleration", "body acceleration"))
    setup = _setup(x.size, fs, resolution, window, overlap, detrend, confidence)
    pxx, pyy, pxy = _averaged(setup, x, y)
    f = setup.freqs
    mask, band_used, fraction = _mask(f, pxx, band, mask_fraction)
    return Transmissibility(
        f=f, tp=np.sqrt(_ratio(pyy, pxx)), h1=_ratio(pxy, pxx), h2=_ratio(pyy, np.conj(pxy)),
        coherence=_ratio(np.abs(pxy) ** 2, pxx * pyy), psd_platform=_spectrum(setup, pxx),
        psd_body=_spectrum(setup, pyy), band=band_used, mask=mask, mask_fraction=fraction)


@dataclass
class Analysis:
    """Everything ``pamident analyze`` reports on one record (DESIGN §5.2).

    Parameters
    ----------
    transmissibility : Transmissibility
        Tp, H1, H2, coherence, both PSDs with bands, excited band.
    metrics : dict
        ``platform`` and ``body``: ISO 2631-1 metrics (:func:`pamident.signals.comfort.comfort_metrics`),
        ``seat`` (time domain), ``seat_psd`` and ``weighting``.
    seat_time : float
        SEAT from the weighted time histories [-].
    seat_psd : float
        SEAT from the two PSDs and |W|² [-].
    params : dict
        The settings and record facts that produced the result.
    platform_acc : numpy.ndarray, optional
        The analysed platform acceleration [m/s²].
    body_acc : numpy.ndarray, optional
        The analysed body acceleration [m/s²].
    """

    transmissibility: Transmissibility
    metrics: dict
    seat_time: float
    seat_psd: float
    params: dict
    platform_acc: np.ndarray | None = field(default=None, repr=False)
    body_acc: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """The ``analyze --json`` document (DESIGN §5.2, plus phase, bands and settings)."""
        t = self.transmissibility
        pp, pb = t.psd_platform, t.psd_body
        return {
            "frequency_Hz": t.f,
            "psd_platform": pp.psd, "psd_platform_lower": pp.lower,
            "psd_platform_upper": pp.upper,
            "psd_body": pb.psd, "psd_body_lower": pb.lower, "psd_body_upper": pb.upper,
            "transmissibility": t.tp, "h1_mag": t.h1_mag, "h1_phase_deg": t.h1_phase_deg,
            "h2_mag": np.abs(t.h2), "coherence": t.coherence, "excited": t.mask,
            "band_Hz": list(t.band), "resolution_Hz": pp.resolution,
            "confidence": pp.confidence, "dof": pp.dof,
            "metrics": self.metrics,
            "params": self.params,
            "units": {"frequency_Hz": "Hz", "psd": "(m/s^2)^2/Hz", "transmissibility": "-",
                      "h1_phase_deg": "deg", "aw_mps2": "m/s^2", "vdv": "m/s^1.75",
                      "mtvv": "m/s^2", "crest_factor": "-", "seat": "-"},
        }

    def __str__(self) -> str:
        p, t = self.params, self.transmissibility
        m = self.metrics
        f_pk, tp_pk = t.peak()
        coh = float(np.nanmean(t.coherence[t.mask])) if t.mask.any() else math.nan
        band = ("given" if t.mask_fraction is None
                else f"platform PSD ≥ {t.mask_fraction:.0%} of its maximum")
        rows = [("a_w [m/s²]", "aw_mps2", "{:.4g}"), ("VDV [m/s^1.75]", "vdv", "{:.4g}"),
                ("MTVV [m/s²]", "mtvv", "{:.4g}"), ("crest factor [-]", "crest_factor", "{:.3g}")]
        lines = [
            f"record: {p['n_samples']} samples, {p['duration_s']:.4g} s at {p['fs_Hz']:.6g} Hz",
            f"Welch: {p['window']} window, {p['overlap']:.0%} overlap, resolution "
            f"{p['resolution_Hz']:.4g} Hz (nperseg {p['nperseg']}, {p['n_segments']} segments, "
            f"{p['dof']:.1f} dof, {p['confidence']:.0%} chi-square bands)",
            f"excited band: {t.band[0]:.3g}–{t.band[1]:.3g} Hz ({band})",
            f"Tp peak {tp_pk:.3g} at {f_pk:.3g} Hz; mean coherence in band {coh:.3f}",
            f"ISO 2631-1 {m['weighting']} weighting (k = {m['platform']['k']:g}):",
            f"  {'':18s}{'platform':>12s}{'body':>12s}",
        ]
        for label, key, fmt in rows:
            lines.append(f"  {label:18s}{fmt.format(m['platform'][key]):>12s}"
                         f"{fmt.format(m['body'][key]):>12s}")
        lines.append(f"SEAT: {self.seat_time:.4g} (time domain), {self.seat_psd:.4g} (from PSDs)")
        return "\n".join(lines)

    def plot(self):
        """PSDs with confidence bands, Tp and |H1|, H1 phase, coherence; returns the Figure."""
        import matplotlib.pyplot as plt

        t = self.transmissibility
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        ax_psd, ax_m, ax_p, ax_c = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
        t.psd_platform.plot(ax_psd, label="platform")
        t.psd_body.plot(ax_psd, label="body")
        ax_psd.legend(fontsize=8)
        ax_psd.set_title("acceleration PSD")
        ax_psd.set_xlabel("")
        t.plot(axes=(ax_m, ax_p, ax_c))
        ax_m.set_title("transmissibility")
        ax_p.set_xlabel("frequency [Hz]")
        _shade(ax_psd, t.band)
        _limit_x(ax_psd, t.f, t.mask)
        m = self.metrics
        fig.suptitle(f"{m['weighting']}: a_w platform {m['platform']['aw_mps2']:.3g}, body "
                     f"{m['body']['aw_mps2']:.3g} m/s²; SEAT {self.seat_time:.3g}", fontsize=10)
        fig.tight_layout()
        return fig


def analyze(time_or_frame, platform=None, body=None, *, fs: float | None = None,
            resolution: float | None = None, weighting="Wd", band=None, window="hann",
            overlap: float = 0.5, detrend="constant", confidence: float = 0.95,
            mask_fraction: float = MASK_FRACTION, k: float = 1.0) -> Analysis:
    """Spectral and comfort analysis of a platform/body acceleration record.

    Parameters
    ----------
    time_or_frame : pandas.DataFrame or array_like or None
        A §5.1 time series (columns ``platform_acc_mps2``, ``body_acc_mps2`` and
        ``time_s``; ``attrs['fs']`` is used if set), or the time axis [s] of ``platform``
        and ``body``, or None with ``fs`` given.
    platform : array_like, optional
        Platform acceleration [m/s²] (when ``time_or_frame`` is not a frame).
    body : array_like, optional
        Body acceleration [m/s²] (when ``time_or_frame`` is not a frame).
    fs : float, optional
        Sampling rate [Hz]; taken from the time axis when omitted.
    resolution : float, optional
        Wanted PSD resolution [Hz] (default :func:`default_resolution`).
    weighting : str or WeightingParams
        ISO 2631-1 weighting for the metrics: ``"Wd"`` (horizontal, default) or ``"Wk"``.
    band : tuple of float, optional
        Excited band (lo, hi) [Hz]; default from the platform PSD.
    window : str, tuple or array_like
        Welch segment window (default Hann).
    overlap : float
        Welch overlap fraction (default 0.5).
    detrend : {'constant', 'linear', None} or callable
        Per-segment detrending.
    confidence : float
        Level of the PSD confidence bands.
    mask_fraction : float
        Fraction of the platform PSD maximum that delimits the excited band.
    k : float
        ISO 2631-1 multiplying factor for a_w, VDV, MTVV (1 for comfort; see
        :func:`pamident.signals.comfort.k_factor` for health).

    Returns
    -------
    Analysis
    """
    from pamident.io.timeseries import sampling_rate

    if hasattr(time_or_frame, "columns"):
        frame = time_or_frame
        missing = [c for c in ("platform_acc_mps2", "body_acc_mps2") if c not in frame.columns]
        if missing:
            raise DataError(f"time series lacks column(s) {', '.join(missing)}")
        platform = frame["platform_acc_mps2"].to_numpy(dtype=float)
        body = frame["body_acc_mps2"].to_numpy(dtype=float)
        if fs is None:
            fs = frame.attrs.get("fs") or sampling_rate(frame["time_s"].to_numpy(dtype=float))
    else:
        if platform is None or body is None:
            raise UsageError("analyze needs a time-series frame, or time, platform and body")
        if fs is None:
            if time_or_frame is None:
                raise UsageError("analyze needs the time axis or fs")
            fs = sampling_rate(time_or_frame)
    fs = positive_number(fs, "sampling rate")
    x, y = _pair(platform, body, ("platform acceleration", "body acceleration"))
    w = comfort.get_weighting(weighting)
    tr = transmissibility(x, y, fs, resolution=resolution, band=band, window=window,
                          overlap=overlap, detrend=detrend, confidence=confidence,
                          mask_fraction=mask_fraction)
    m_platform = comfort.comfort_metrics(x, fs, w, k=k)
    m_body = comfort.comfort_metrics(y, fs, w, k=k)
    seat_time = comfort.seat_from_weighted_rms(m_platform["aw_mps2"], m_body["aw_mps2"])
    seat_psd = comfort.seat_from_psd(tr.f, tr.psd_platform.psd, tr.psd_body.psd, w)
    sp = tr.psd_platform
    params = {
        "fs_Hz": fs, "n_samples": int(x.size), "duration_s": x.size / fs,
        "resolution_requested_Hz": resolution, "resolution_Hz": sp.resolution,
        "nperseg": sp.nperseg, "noverlap": sp.noverlap, "n_segments": sp.n_segments,
        "dof": sp.dof, "window": str(sp.window), "overlap": sp.overlap,
        "detrend": str(sp.detrend), "confidence": sp.confidence, "weighting": w.name,
        "band_requested_Hz": None if band is None else list(_check_band(band)),
        "mask_fraction": tr.mask_fraction, "k": float(k),
    }
    metrics = {"weighting": w.name, "platform": m_platform, "body": m_body,
               "seat": seat_time, "seat_psd": seat_psd}
    return Analysis(tr, metrics, seat_time, seat_psd, params, x, y)

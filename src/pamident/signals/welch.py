"""Welch's averaged periodogram with the resolution given in Hz, and its confidence.

The machinery under :func:`pamident.signals.spectral.welch_psd` and
:func:`~pamident.signals.spectral.transmissibility`: the default resolution for a record
length, the segment length for a resolution, one pass of segment FFTs that serves the
auto and cross spectra, and the chi-square confidence band whose degrees of freedom are
corrected for the overlap of the windowed segments (:func:`welch_dof`, the equivalent
degrees of freedom of Welch [1]_ in the form of Percival & Walden [2]_, eq. 292b). SciPy
has no such bands (scipy issue #6363). The estimates equal SciPy's ``welch``/``csd``
(same periodic window, per-segment detrending, density scaling, one-sided doubling,
trailing samples that do not fill a segment dropped).

References
----------
.. [1] P. D. Welch, "The use of fast Fourier transform for the estimation of power spectra:
       a method based on time averaging over short, modified periodograms", IEEE Trans.
       Audio Electroacoust. AU-15(2), 70–73, 1967.
.. [2] D. B. Percival, A. T. Walden, *Spectral Analysis for Physical Applications*,
       Cambridge University Press, 1993, §6.17, eq. (292b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pamident.errors import DataError, UsageError, positive_number
from pamident.signals import comfort

__all__ = ["LONG_RECORD_S", "FINE_RESOLUTION_HZ", "default_resolution", "segment_length",
           "welch_dof", "chi2_band"]

#: Records at least this long [s] get the finest default resolution.
LONG_RECORD_S = 180.0
#: Finest default resolution [Hz]: at 0.25 Hz the 2 Hz Tp peak comes out ~8 % low.
FINE_RESOLUTION_HZ = 0.05

#: Segments processed per FFT batch (bounds memory on long records).
_BATCH = 64


def default_resolution(duration: float) -> float:
    """Default frequency resolution [Hz] for a record of ``duration`` seconds.

    0.05 Hz for records of 180 s or more (at 0.25 Hz the 2 Hz Tp peak comes out ~8 %
    low); shorter records get the resolution that keeps the same number of averages as
    180 s at 0.05 Hz (17 half-overlapping segments, ≈ 32 degrees of freedom with a Hann
    window): ``max(0.05, 9/duration)``.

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

    if isinstance(window, np.ndarray) or (isinstance(window, (list, tuple)) and \
            all(isinstance(v, (int, float)) for v in window)):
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

"""Spectral analysis of seat vibration records (docs/model/analysis.md, paper Fig. 15).

* :func:`welch_psd` — Welch's averaged periodogram [1]_ with the resolution given in Hz, and
  chi-square confidence bands whose degrees of freedom are corrected for the overlap of the
  windowed segments (:func:`~pamident.signals.welch.welch_dof`, the equivalent degrees of
  freedom of [1]_ in the form of Percival & Walden [2]_, eq. 292b). SciPy has no such bands
  (scipy issue #6363). The machinery (resolution, segments, FFT pass, dof, bands) is in
  :mod:`pamident.signals.welch`; ``default_resolution``, ``segment_length``, ``welch_dof``
  and ``chi2_band`` stay importable from here.
* :func:`transmissibility` — the paper's Tp = sqrt(G_body/G_platform), which loses phase and
  tends to infinity outside the excited band, together with the H1 = P_xy/P_xx (unbiased by
  output noise) and H2 = P_yy/P_yx (unbiased by input noise) estimators and the ordinary
  coherence [3]_. Cross spectra follow SciPy's convention P_xy = E[conj(X)·Y], so H1 with
  x = platform, y = body has the phase of body relative to platform.
* :func:`analyze` — everything ``pamident analyze`` reports: both PSDs with bands, Tp, H1, H2,
  coherence, the excited band, and the ISO 2631-1 metrics of :mod:`pamident.signals.comfort`.

One set of segment FFTs serves the auto and cross spectra, so a transmissibility costs one
pass over the data instead of the three of ``welch(x)``, ``welch(y)``, ``csd(x, y)``. The
estimates equal SciPy's ``welch``/``csd`` (same periodic window, per-segment detrending,
density scaling, one-sided doubling, trailing samples that do not fill a segment dropped).

The three results — :class:`Spectrum`, :class:`Transmissibility`, :class:`Analysis` —
follow the result protocol of :mod:`pamident.results`; their figures are drawn by
:mod:`pamident.plotting.specplot`.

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
from typing import ClassVar

import numpy as np

from pamident._payload import as_array, as_complex, as_float, nan_for_none, reading, with_provenance
from pamident.errors import DataError, UsageError, positive_number
from pamident.results import Provenance, Result
from pamident.signals import comfort

# the Welch machinery lives in pamident.signals.welch; its public names stay importable here
from pamident.signals.welch import (  # noqa: F401
    FINE_RESOLUTION_HZ,
    LONG_RECORD_S,
    _averaged,
    _bin_dof,
    _Setup,
    _setup,
    _signal,
    chi2_band,
    default_resolution,
    segment_length,
    welch_dof,
)

__all__ = ["MASK_FRACTION", "Spectrum", "Transmissibility", "Analysis", "welch_psd",
           "cross_spectrum", "transmissibility", "analyze"]

#: Default excited band: where G_platform exceeds this fraction of its maximum (−20 dB).
MASK_FRACTION = 0.01


@dataclass(frozen=True, eq=False)
class Spectrum(Result):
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
        :func:`~pamident.signals.welch.welch_dof`); the 0 Hz and Nyquist bins have half.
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

    Notes
    -----
    A result (:mod:`pamident.results`, kind ``"spectrum"``): :meth:`summary`,
    :meth:`report`, ``to_dict``/``from_dict`` (keys ``frequency_Hz``, ``psd``, ``lower``,
    ``upper`` and the settings of :meth:`params`), :meth:`plot`.
    """

    kind = "spectrum"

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

    def summary(self) -> dict:
        """Settings, variance and rms [(unit)², unit] and the frequency of the largest PSD."""
        above_dc = self.psd[1:] if self.psd.size > 1 else self.psd
        i = int(np.argmax(above_dc)) + (1 if self.psd.size > 1 else 0)
        variance = self.variance()
        return {**self.params(), "variance": variance, "rms": math.sqrt(max(variance, 0.0)),
                "peak_frequency_Hz": float(self.f[i])}

    def report(self) -> str:
        """One line: resolution, window, overlap, segments, dof, band level, variance."""
        return (f"Welch PSD: resolution {self.resolution:.4g} Hz (nperseg {self.nperseg}), "
                f"{self.window} window, {self.overlap:.0%} overlap, {self.n_segments} segments, "
                f"{self.dof:.1f} dof, {self.confidence:.0%} band; variance {self.variance():.4g}")

    def _payload(self) -> dict:
        return {"frequency_Hz": self.f, "psd": self.psd, "lower": self.lower,
                "upper": self.upper, **self.params()}

    @classmethod
    def _from_settings(cls, f, psd, lower, upper, settings) -> Spectrum:
        """Rebuild from the curves and the :meth:`params` dict."""
        return cls(as_array(f), as_array(psd), as_array(lower), as_array(upper),
                   as_float(settings["dof"]), as_float(settings["resolution_Hz"]),
                   int(settings["nperseg"]), settings["window"], as_float(settings["overlap"]),
                   as_float(settings["confidence"]), int(settings["n_segments"]),
                   as_float(settings["fs_Hz"]), settings["detrend"], int(settings["noverlap"]))

    @classmethod
    def _from_payload(cls, payload, provenance) -> Spectrum:
        with reading(cls.kind):
            spec = cls._from_settings(payload["frequency_Hz"], payload["psd"], payload["lower"],
                                      payload["upper"], payload)
        return with_provenance(spec, provenance)

    def plot(self, ax=None, label: str | None = None, color=None, **style):
        """The PSD with its confidence band on a log axis
        (:func:`pamident.plotting.specplot.spectrum_plot`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (a new figure otherwise).
        label : str, optional
            Legend label.
        color : optional
            Line colour.
        **style
            Passed to the plot function (``confidence=False``, ``ls``, ``lw`` ...).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.specplot import spectrum_plot

        return spectrum_plot(self, ax=ax, label=label, color=color, **style)


def _settings(fs, resolution, window, overlap, detrend, confidence, **more) -> dict:
    """The requested settings of an estimate, for its provenance."""
    return {"fs_Hz": fs, "resolution_requested_Hz": resolution,
            "window": window if isinstance(window, (str, tuple)) else "custom",
            "overlap": overlap, "detrend": str(detrend), "confidence": confidence, **more}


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
        resolution is reported. Default :func:`~pamident.signals.welch.default_resolution` of the record length.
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

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal(60_000)   # unit variance at 100 Hz
    >>> spectrum = welch_psd(x, 100.0, resolution=0.5)
    >>> round(float(np.mean(spectrum.psd[1:-1])), 3)           # one-sided 2σ²/fs
    0.02
    """
    x = _signal(x, "signal")
    setup = _setup(x.size, fs, resolution, window, overlap, detrend, confidence)
    pxx, _, _ = _averaged(setup, x)
    settings = _settings(setup.fs, resolution, window, overlap, detrend, confidence)
    return with_provenance(_spectrum(setup, pxx), Provenance(parameters=settings))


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
        Wanted resolution [Hz] (default :func:`~pamident.signals.welch.default_resolution`).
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
class Transmissibility(Result):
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
    csd : numpy.ndarray of complex, optional
        Cross spectral density P_xy [(m/s²)²/Hz] from which ``tp``, ``h1``, ``h2`` and
        ``coherence`` were computed (with the two PSDs); :func:`transmissibility` keeps it.

    Notes
    -----
    A result (:mod:`pamident.results`, kind ``"transmissibility"``). Its ``to_dict`` has
    the curves under the keys of the ``analyze --json`` document (``frequency_Hz``,
    ``transmissibility``, ``h1_mag``, ``h1_phase_deg``, ``h2_mag``, ``coherence``,
    ``excited``, ``band_Hz``, ``psd_platform``/``psd_body`` with ``_lower``/``_upper``),
    the Welch settings shared by both spectra under ``spectrum``, and the real and
    imaginary parts of P_xy (``csd_real``, ``csd_imag``; of H1 and H2 when ``csd`` is
    None): reading back recomputes Tp, H1, H2 and the coherence from the spectra by the
    estimator's own formulas, so the result is exact.
    """

    kind = "transmissibility"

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
    csd: np.ndarray | None = field(default=None, repr=False)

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

    def mean_coherence(self) -> float:
        """Mean coherence over the excited band [-] (NaN without one)."""
        inside = self.coherence[self.mask]
        return float(np.nanmean(inside)) if np.isfinite(inside).any() else math.nan

    def summary(self) -> dict:
        """Excited band [Hz], Tp peak and its frequency, mean coherence, Welch settings."""
        f_pk, tp_pk = self.peak()
        sp = self.psd_platform
        return {"band_lo_Hz": float(self.band[0]), "band_hi_Hz": float(self.band[1]),
                "mask_fraction": self.mask_fraction, "tp_peak": tp_pk,
                "tp_peak_frequency_Hz": f_pk, "mean_coherence": self.mean_coherence(),
                "fs_Hz": sp.fs, "resolution_Hz": sp.resolution, "n_segments": sp.n_segments,
                "dof": sp.dof, "confidence": sp.confidence}

    def _report_lines(self) -> list[str]:
        sp = self.psd_platform
        f_pk, tp_pk = self.peak()
        band = ("given" if self.mask_fraction is None
                else f"platform PSD ≥ {self.mask_fraction:.0%} of its maximum")
        return [
            f"Welch: {sp.window} window, {sp.overlap:.0%} overlap, resolution "
            f"{sp.resolution:.4g} Hz (nperseg {sp.nperseg}, {sp.n_segments} segments, "
            f"{sp.dof:.1f} dof, {sp.confidence:.0%} chi-square bands)",
            f"excited band: {self.band[0]:.3g}–{self.band[1]:.3g} Hz ({band})",
            f"Tp peak {tp_pk:.3g} at {f_pk:.3g} Hz; mean coherence in band "
            f"{self.mean_coherence():.3f}",
        ]

    def report(self) -> str:
        """Welch settings, excited band, Tp peak and coherence, one line each."""
        return "\n".join(["transmissibility", *("  " + line for line in self._report_lines())])

    def _payload(self) -> dict:
        pp, pb = self.psd_platform, self.psd_body
        return {
            "frequency_Hz": self.f,
            "psd_platform": pp.psd, "psd_platform_lower": pp.lower, "psd_platform_upper": pp.upper,
            "psd_body": pb.psd, "psd_body_lower": pb.lower, "psd_body_upper": pb.upper,
            "transmissibility": self.tp, "h1_mag": self.h1_mag, "h1_phase_deg": self.h1_phase_deg,
            "h2_mag": np.abs(self.h2), "coherence": self.coherence, "excited": self.mask,
            "band_Hz": list(self.band), "mask_fraction": self.mask_fraction,
            "resolution_Hz": pp.resolution, "confidence": pp.confidence, "dof": pp.dof,
            **({"csd_real": self.csd.real, "csd_imag": self.csd.imag} if self.csd is not None
               else {"h1_real": self.h1.real, "h1_imag": self.h1.imag,
                     "h2_real": self.h2.real, "h2_imag": self.h2.imag}),
            "spectrum": pp.params(),
        }

    @classmethod
    def _from_payload(cls, payload, provenance) -> Transmissibility:
        with reading(cls.kind):
            f, settings = payload["frequency_Hz"], payload["spectrum"]
            spectra = [Spectrum._from_settings(f, payload[k], payload[f"{k}_lower"],
                                               payload[f"{k}_upper"], settings)
                       for k in ("psd_platform", "psd_body")]
            fraction = payload["mask_fraction"]
            if "csd_real" in payload:
                curves = _estimates(spectra[0].psd, spectra[1].psd,
                                    as_complex(payload["csd_real"], payload["csd_imag"]))
            else:
                curves = {"tp": as_array(payload["transmissibility"]),
                          "h1": as_complex(payload["h1_real"], payload["h1_imag"]),
                          "h2": as_complex(payload["h2_real"], payload["h2_imag"]),
                          "coherence": as_array(payload["coherence"])}
            tr = cls(f=as_array(f), **curves, psd_platform=spectra[0], psd_body=spectra[1],
                     band=tuple(as_float(v) for v in payload["band_Hz"]),
                     mask=as_array(payload["excited"], bool),
                     mask_fraction=None if fraction is None else float(fraction))
        return with_provenance(tr, provenance)

    def plot(self, ax=None, *, axes=None, **style):
        """Tp and |H1| (log), H1 phase and coherence against frequency
        (:func:`pamident.plotting.specplot.transmissibility_plot`).

        Parameters
        ----------
        ax : sequence of 3 matplotlib.axes.Axes, optional
            Axes for magnitude, phase and coherence (a new figure otherwise).
        axes : sequence of 3 matplotlib.axes.Axes, optional
            Former spelling of ``ax``, still accepted.
        **style
            Passed to the plot function (``color`` ...).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.specplot import transmissibility_plot

        return transmissibility_plot(self, ax=ax if ax is not None else axes, **style)


def _estimates(pxx, pyy, pxy) -> dict:
    """Tp, H1, H2 and coherence from the averaged auto and cross spectra (and P_xy itself)."""
    return {"tp": np.sqrt(_ratio(pyy, pxx)), "h1": _ratio(pxy, pxx),
            "h2": _ratio(pyy, np.conj(pxy)), "coherence": _ratio(np.abs(pxy) ** 2, pxx * pyy),
            "csd": pxy}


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
        Wanted resolution [Hz] (default :func:`~pamident.signals.welch.default_resolution`).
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

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal(60_000)
    >>> tr = transmissibility(x, 0.5 * x, 100.0, resolution=0.5)
    >>> round(float(np.median(tr.tp)), 3)
    0.5
    """
    x, y = _pair(platform, body, ("platform acceleration", "body acceleration"))
    setup = _setup(x.size, fs, resolution, window, overlap, detrend, confidence)
    pxx, pyy, pxy = _averaged(setup, x, y)
    f = setup.freqs
    mask, band_used, fraction = _mask(f, pxx, band, mask_fraction)
    settings = _settings(setup.fs, resolution, window, overlap, detrend, confidence)
    spectra = [with_provenance(_spectrum(setup, p), Provenance(parameters=settings))
               for p in (pxx, pyy)]
    tr = Transmissibility(f=f, **_estimates(pxx, pyy, pxy), psd_platform=spectra[0],
                          psd_body=spectra[1], band=band_used, mask=mask,
                          mask_fraction=fraction)
    band_requested = None if band is None else list(_check_band(band))
    return with_provenance(tr, Provenance(parameters={
        **settings, "band_requested_Hz": band_requested, "mask_fraction": float(mask_fraction)}))


@dataclass
class Analysis(Result):
    """Everything ``pamident analyze`` reports on one record (docs/cli.md#pamident-analyze).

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

    Notes
    -----
    A result (:mod:`pamident.results`, kind ``"analysis"``); ``to_dict`` is the
    ``analyze --json`` document. The two records are not part of it: a result read back
    has ``platform_acc`` and ``body_acc`` None.
    """

    kind = "analysis"

    transmissibility: Transmissibility
    metrics: dict
    seat_time: float
    seat_psd: float
    params: dict
    platform_acc: np.ndarray | None = field(default=None, repr=False)
    body_acc: np.ndarray | None = field(default=None, repr=False)

    #: Units of the quantities of the JSON document.
    UNITS: ClassVar[dict[str, str]] = {"frequency_Hz": "Hz", "psd": "(m/s^2)^2/Hz", "transmissibility": "-",
             "h1_phase_deg": "deg", "aw_mps2": "m/s^2", "vdv": "m/s^1.75",
             "mtvv": "m/s^2", "crest_factor": "-", "seat": "-"}

    def summary(self) -> dict:
        """Record, Welch settings, band, Tp peak, and the ISO 2631-1 metrics of both sides."""
        p, m = self.params, self.metrics
        out = {"fs_Hz": p["fs_Hz"], "n_samples": p["n_samples"], "duration_s": p["duration_s"],
               "weighting": m["weighting"], "k": m["platform"]["k"],
               **self.transmissibility.summary()}
        for side in ("platform", "body"):
            s = m[side]
            out.update({f"{side}_aw_mps2": s["aw_mps2"], f"{side}_vdv_mps1_75": s["vdv"],
                        f"{side}_mtvv_mps2": s["mtvv"], f"{side}_crest_factor": s["crest_factor"]})
        out.update({"seat": self.seat_time, "seat_psd": self.seat_psd})
        return out

    def report(self) -> str:
        """Record, Welch settings, excited band, Tp peak, ISO 2631-1 table and SEAT."""
        p, m = self.params, self.metrics
        rows = [("a_w [m/s²]", "aw_mps2", "{:.4g}"), ("VDV [m/s^1.75]", "vdv", "{:.4g}"),
                ("MTVV [m/s²]", "mtvv", "{:.4g}"), ("crest factor [-]", "crest_factor", "{:.3g}")]
        lines = [
            f"record: {p['n_samples']} samples, {p['duration_s']:.4g} s at {p['fs_Hz']:.6g} Hz",
            *self.transmissibility._report_lines(),
            f"ISO 2631-1 {m['weighting']} weighting (k = {m['platform']['k']:g}):",
            f"  {'':18s}{'platform':>12s}{'body':>12s}",
        ]
        for label, key, fmt in rows:
            lines.append(f"  {label:18s}{fmt.format(m['platform'][key]):>12s}"
                         f"{fmt.format(m['body'][key]):>12s}")
        lines.append(f"SEAT: {self.seat_time:.4g} (time domain), {self.seat_psd:.4g} (from PSDs)")
        return "\n".join(lines)

    def _payload(self) -> dict:
        """The ``analyze --json`` document: curves, bands, metrics, settings and units."""
        return {**self.transmissibility._payload(), "metrics": self.metrics,
                "params": self.params, "units": dict(self.UNITS)}

    @classmethod
    def _from_payload(cls, payload, provenance) -> Analysis:
        tr = Transmissibility._from_payload(payload, Provenance())
        with reading(cls.kind):
            metrics = nan_for_none(payload["metrics"])
            result = cls(tr, metrics, metrics["seat"], metrics["seat_psd"],
                         dict(payload["params"]))
        return with_provenance(result, provenance)

    def plot(self, ax=None, **style):
        """PSDs with confidence bands, Tp and |H1|, H1 phase, coherence
        (:func:`pamident.plotting.specplot.analysis_plot`).

        Parameters
        ----------
        ax : sequence of 4 matplotlib.axes.Axes, optional
            Axes for the PSDs, magnitude, phase and coherence (a new figure otherwise).
        **style
            Passed to the plot function.

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.specplot import analysis_plot

        return analysis_plot(self, ax=ax, **style)


def analyze(time_or_frame, platform=None, body=None, *, fs: float | None = None,
            resolution: float | None = None, weighting="Wd", band=None, window="hann",
            overlap: float = 0.5, detrend="constant", confidence: float = 0.95,
            mask_fraction: float = MASK_FRACTION, k: float = 1.0, inputs=()) -> Analysis:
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
        Wanted PSD resolution [Hz] (default :func:`~pamident.signals.welch.default_resolution`).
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
    inputs : sequence of path-like
        Files the record was read from, recorded (with their sha256) in the result's
        provenance.

    Returns
    -------
    Analysis

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal(60_000)
    >>> result = analyze(None, x, 0.5 * x, fs=100.0, resolution=0.5)
    >>> round(result.summary()["seat"], 3)
    0.5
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
    provenance = Provenance.of(inputs, {**tr.provenance.parameters, "weighting": w.name,
                                        "k": float(k)})
    return with_provenance(Analysis(tr, metrics, seat_time, seat_psd, params, x, y), provenance)

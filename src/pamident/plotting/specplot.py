"""Figures of the spectral results: PSDs with confidence bands, transmissibility, analysis.

Each function has the form ``f(data, *, ax=None, **style) -> PamPlot`` (see
:mod:`pamident.plotting.style`); the results' ``plot`` methods
(:meth:`pamident.signals.spectral.Spectrum.plot`, ``Transmissibility.plot``,
``Analysis.plot``) call them, and so does the paper's Fig. 15
(``pamident.plotting.figures.fig15_spectra``).

=============================  =========================================================
function                       draws
=============================  =========================================================
:func:`spectrum_plot`          one PSD on a log axis with its chi-square confidence band
:func:`tp_plot`                Tp = sqrt(G_body/G_platform), optionally only in the band
:func:`transmissibility_plot`  Tp and |H1|, H1 phase, coherence; excited band shaded
:func:`analysis_plot`          both PSDs next to the transmissibility panels
=============================  =========================================================

The excited band is shaded in light green on every frequency axis: outside it the
platform carries (almost) no power and Tp, H1 and the coherence are not defined — the
paper's "tends to infinity", where Tp = sqrt(G_body/G_platform) of leakage runs to 1e5.
:func:`transmissibility_plot` and :func:`analysis_plot` therefore draw them only inside
the band (``excited_only``), and the PSD axis spans six decades below its largest value
shown, so that what lies outside the band does not set the scales.
"""

from __future__ import annotations

import math

import numpy as np

from pamident.plotting.style import PamPlot, new_figure, styled

__all__ = ["spectrum_plot", "tp_plot", "transmissibility_plot", "analysis_plot", "shade_band",
           "limit_to_band"]

#: Colour of the excited-band shading, of the platform (input) PSD, and of |H1|
#: (dashed, over Tp).
BAND_COLOR = "tab:green"
PLATFORM_COLOR = "0.55"
H1_COLOR = "#e08214"

_PSD_LABEL = "PSD [(m/s²)²/Hz]"


def shade_band(ax, band, alpha: float = 0.08) -> None:
    """Shade the excited band on a frequency axis (nothing when the band is undefined).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes with frequency [Hz] on x.
    band : tuple of float
        ``(lo, hi)`` [Hz]; NaN edges (no excited band found) draw nothing.
    alpha : float
        Opacity of the shading.
    """
    if all(math.isfinite(v) for v in band):
        ax.axvspan(band[0], band[1], color=BAND_COLOR, alpha=alpha, lw=0)


def limit_to_band(ax, f, mask) -> None:
    """Show the excited band and some of what lies above it, and fit log y-axes to that.

    The x-limit is 1.5 × the band's top (capped at the last frequency); every log-scaled
    axis sharing x with ``ax`` gets y-limits from the curves it shows in that span, so the
    near-zero stop band does not squash the plot.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes with frequency [Hz] on x.
    f : numpy.ndarray
        Frequencies [Hz] of the curves.
    mask : numpy.ndarray of bool
        Bins of the excited band.
    """
    top = f[np.flatnonzero(mask)[-1]] * 1.5 if np.any(mask) else f[-1]
    hi = min(float(top), float(f[-1]))
    ax.set_xlim(0, hi)
    for a in [ax, *ax.get_shared_x_axes().get_siblings(ax)]:
        if a.get_yscale() != "log":
            continue
        ys = [np.asarray(line.get_ydata(), float)[np.asarray(line.get_xdata(), float) <= hi]
              for line in a.get_lines()]
        y_all = np.concatenate([y[np.isfinite(y) & (y > 0)] for y in ys] or [np.array([])])
        if y_all.size:
            a.set_ylim(np.percentile(y_all, 0.5) / 3, y_all.max() * 3)


def _six_decades(ax, spectra) -> None:
    """Lower the PSD axis to six decades below the largest value shown, at most."""
    hi = ax.get_xlim()[1]
    top = max(float(np.nanmax(s.psd[(s.f > 0) & (s.f <= hi)], initial=0.0)) for s in spectra)
    if top > 0 and math.isfinite(top):
        lo, _ = ax.get_ylim()
        ax.set_ylim(max(lo, top * 1e-6), top * 3)


def spectrum_plot(spectrum, *, ax=None, label: str | None = None, color=None,
                  confidence: bool = True, **style) -> PamPlot:
    """A PSD on a log axis with its confidence band.

    Parameters
    ----------
    spectrum : pamident.signals.spectral.Spectrum
        The estimate (``f`` [Hz], ``psd``, ``lower``, ``upper`` [(unit)²/Hz]).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    label : str, optional
        Legend label of the PSD; the band is then labelled with its confidence level.
    color : optional
        Colour of the line and the band (next in the cycle by default).
    confidence : bool
        Shade the chi-square confidence band.
    **style
        Passed to the PSD line (``ls``, ``lw``, ``zorder`` ...).

    Returns
    -------
    PamPlot
        ``lines["psd"]`` the line, ``lines["band"]`` the band (empty without it).
    """
    style.setdefault("lw", 1.2)
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(6.0, 3.5))
        line, = ax.semilogy(spectrum.f, spectrum.psd, label=label, color=color, **style)
        band = []
        if confidence:
            band.append(ax.fill_between(
                spectrum.f, spectrum.lower, spectrum.upper, color=line.get_color(), alpha=0.2,
                lw=0, label=f"{spectrum.confidence:.0%} band" if label else None))
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(_PSD_LABEL)
    return PamPlot(fig, (ax,), lines={"psd": [line], "band": band})


def tp_plot(transmissibility, *, ax=None, label: str | None = "Tp = √(G_body/G_platform)",
            color=None, excited_only: bool = False, **style) -> PamPlot:
    """The transmissibility Tp = sqrt(G_body/G_platform) on a log axis.

    Parameters
    ----------
    transmissibility : pamident.signals.spectral.Transmissibility
        The estimate (``f`` [Hz], ``tp`` [-], ``mask``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    label : str, optional
        Legend label.
    color : optional
        Line colour.
    excited_only : bool
        Draw Tp only inside the excited band (where it is defined), as the paper's Fig. 15.
    **style
        Passed to the line (``ls``, ``lw``, ``zorder`` ...).

    Returns
    -------
    PamPlot
        ``lines["tp"]`` the line.
    """
    tr = transmissibility
    tp = np.where(tr.mask, tr.tp, np.nan) if excited_only else tr.tp
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(6.0, 3.5))
        line, = ax.semilogy(tr.f, tp, label=label, color=color, **style)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("Tp [-]")
    return PamPlot(fig, (ax,), lines={"tp": [line]})


def transmissibility_plot(transmissibility, *, ax=None, color=None, excited_only: bool = True,
                          **style) -> PamPlot:
    """Tp and |H1| (log), the H1 phase and the coherence against frequency.

    Parameters
    ----------
    transmissibility : pamident.signals.spectral.Transmissibility
        The estimate.
    ax : sequence of 3 matplotlib.axes.Axes, optional
        Axes for magnitude, phase and coherence (a new figure otherwise).
    color : optional
        Colour of Tp, the phase and the coherence (|H1| is drawn dashed in
        ``H1_COLOR``).
    excited_only : bool
        Draw the four curves only inside the excited band (shaded), where they are
        defined; outside it they are the ratios of leakage.
    **style
        Passed to the Tp line.

    Returns
    -------
    PamPlot
        ``lines``: ``tp``, ``h1``, ``phase``, ``coherence``.
    """
    tr = transmissibility
    style.setdefault("lw", 1.4)

    def shown(y):
        return np.where(tr.mask, y, np.nan) if excited_only else y

    with styled():
        fig, axes = new_figure(3, 1, ax=ax, figsize=(6.0, 7.0), sharex=True,
                               gridspec_kw={"height_ratios": [2, 1, 1]})
        ax_m, ax_p, ax_c = axes
        tp = tp_plot(tr, ax=ax_m, color=color, excited_only=excited_only, **style).lines["tp"]
        h1 = ax_m.semilogy(tr.f, shown(tr.h1_mag), "--", color=H1_COLOR, label="|H1|", lw=1.0)
        ax_m.axhline(1.0, color="0.5", lw=0.8)
        ax_m.set_ylabel("transmissibility [-]")
        ax_m.set_xlabel("")
        legend = ax_m.legend(title="shaded: excited band" if excited_only else None,
                             title_fontsize=7)
        phase = ax_p.plot(tr.f, shown(tr.h1_phase_deg), lw=1.0, color=tp[0].get_color())
        ax_p.set_ylabel("H1 phase [°]")
        ax_p.set_yticks([-180, -90, 0, 90, 180])
        coherence = ax_c.plot(tr.f, shown(tr.coherence), lw=1.0, color=tp[0].get_color())
        ax_c.set_ylim(0, 1.05)
        ax_c.set_ylabel("coherence [-]")
        ax_c.set_xlabel("frequency [Hz]")
        for a in axes:
            shade_band(a, tr.band)
        limit_to_band(ax_m, tr.f, tr.mask)
    return PamPlot(fig, tuple(axes), legend=legend,
                   lines={"tp": tp, "h1": h1, "phase": phase, "coherence": coherence})


def analysis_plot(analysis, *, ax=None, **style) -> PamPlot:
    """Both PSDs with confidence bands, Tp and |H1|, H1 phase and coherence (2 × 2).

    Parameters
    ----------
    analysis : pamident.signals.spectral.Analysis
        What :func:`pamident.signals.spectral.analyze` returned.
    ax : sequence of 4 matplotlib.axes.Axes, optional
        Axes for the PSDs, the magnitude, the phase and the coherence, in that order
        (a new figure otherwise; its title then gives a_w and SEAT).
    **style
        Passed to the Tp line (see :func:`transmissibility_plot`).

    Returns
    -------
    PamPlot
        ``lines``: ``psd_platform``, ``psd_body`` and those of :func:`transmissibility_plot`.
    """
    tr = analysis.transmissibility
    with styled():
        fig, axes = new_figure(2, 2, ax=ax, figsize=(11.0, 7.0), sharex=True)
        ax_psd, ax_m, ax_p, ax_c = axes
        plat = spectrum_plot(tr.psd_platform, ax=ax_psd, label="platform", color=PLATFORM_COLOR)
        body = spectrum_plot(tr.psd_body, ax=ax_psd, label="body", color="C0")
        ax_psd.set_title("acceleration PSD")
        ax_psd.set_xlabel("")
        legend = ax_psd.legend()
        trp = transmissibility_plot(tr, ax=(ax_m, ax_p, ax_c), color="C0", **style)
        ax_m.set_title("transmissibility")
        ax_p.set_xlabel("frequency [Hz]")
        shade_band(ax_psd, tr.band)
        limit_to_band(ax_psd, tr.f, tr.mask)
        _six_decades(ax_psd, (tr.psd_platform, tr.psd_body))
        if ax is None:
            m = analysis.metrics
            fig.suptitle(f"{m['weighting']}: a_w platform {m['platform']['aw_mps2']:.3g}, body "
                         f"{m['body']['aw_mps2']:.3g} m/s²; SEAT {analysis.seat_time:.3g}",
                         fontsize=10)
    return PamPlot(fig, tuple(axes), legend=legend,
                   lines={"psd_platform": plat.lines["psd"] + plat.lines["band"],
                          "psd_body": body.lines["psd"] + body.lines["band"], **trp.lines})

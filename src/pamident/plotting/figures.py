"""One function per figure of the paper [1]_: data in, matplotlib Figure out.

============================  ===========================================================
function                      paper
============================  ===========================================================
:func:`fig2_passive`          Fig. 2 — passive force characteristics (loop + fitted model)
:func:`fig3_active`           Fig. 3 — active sub-system, 1–8 bar, measured vs fitted
:func:`fig4_pressure_maps`    Fig. 4 — pm1, pm2 over demanded force and displacement
:func:`fig13_excitations`     Fig. 13 — EM3/EM5/EM6 time histories and PSDs
:func:`fig14_time_histories`  Fig. 14 — body acceleration and z, Atmega328p vs cRIO
:func:`fig15_spectra`         Fig. 15 — body PSD and Tp, both controllers and passive seats
:func:`table1_controllers`    Table 1 — the two controller profiles the simulator uses
:func:`model_vs_measurement`  Fig. 15 of a user's own seat: recorded Tp and body PSD vs model
============================  ===========================================================

and, beyond the paper, :func:`model_errors`, :func:`gain_map`, :func:`what_if` and
:func:`calibration_physics` (the calibrated mounting and buffers, notebook 08).

**Convention.** A figure function composes a whole figure and returns the
:class:`matplotlib.figure.Figure` (ready for ``savefig`` or a notebook), not a
:class:`~pamident.plotting.style.PamPlot`: its panels are built by the plot functions of
:mod:`pamident.plotting.specplot`, :mod:`~pamident.plotting.timeplot` and
:mod:`~pamident.plotting.mapplot` — the very functions the results' ``plot`` methods call —
so a paper figure and a result's own figure cannot drift apart; this module only lays the
panels out in the paper's rows and adds what the paper's figure has on top (titles per
class, the overlay of controllers). Table 1 is a :class:`pandas.DataFrame`.

Every figure uses the same look (:data:`~pamident.plotting.style.STYLE`) and the same colour,
line style and width per controller (:data:`~pamident.plotting.style.CONTROLLERS`: Atmega328p dark blue and dashed on top,
CompactRIO light red, solid and wide underneath, as the paper's blue and red of Fig. 14;
passive grey, vented purple dotted) and per excitation class (:data:`~pamident.plotting.style.CLASS_COLORS`);
overlaid controllers are drawn in :func:`pamident.plotting.style.draw_order`, and a
figure with several panels has one legend below them, so that no curve is hidden under it.

Simulation results are read by attribute: ``time`` [s], ``platform_acc`` and ``body_acc``
[m/s²], ``z`` [m] (anything with those, e.g. :class:`pamident.seat.plant.SimulationResult`).
A ``results`` argument is a mapping ``{class name: {controller name: result}}``.

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from pamident.errors import UsageError
from pamident.paper import PAPER_TABLE1
from pamident.plotting.mapplot import pressure_map_plot
from pamident.plotting.paperplot import buffer_plot, mounting_plot
from pamident.plotting.specplot import shade_band, spectrum_plot, tp_plot
from pamident.plotting.style import (  # noqa: F401
    CLASS_COLORS,
    CONTROLLERS,
    STYLE,
    PamPlot,
    controller_style,
    draw_order,
    new_figure,
    source_label,
    styled,
)
from pamident.plotting.timeplot import (
    _series,
    excitation_history_plot,
    excitation_psd_plot,
    histories_plot,
)

__all__ = ["PAPER_TABLE1", "fig2_passive", "fig3_active", "model_errors", "fig4_pressure_maps",
           "fig13_excitations", "fig14_time_histories", "spectra_of", "fig15_spectra",
           "model_vs_measurement",
           "gain_map", "what_if", "calibration_physics", "table1_controllers"]


def _check_results(results) -> list[tuple[str, dict]]:
    if not isinstance(results, Mapping) or not results:
        raise UsageError("results must be a non-empty mapping {class: {controller: result}}")
    out = []
    for cls, per in results.items():
        if not isinstance(per, Mapping) or not per:
            raise UsageError(f"results[{cls!r}] must map controller names to results")
        out.append((str(cls), dict(per)))
    return out


def _figure_of(handle):
    """The matplotlib Figure of a plot's return value (a PamPlot or a Figure)."""
    return handle.figure if isinstance(handle, PamPlot) else handle


def _fs(result) -> float:
    fs = getattr(result, "fs", None)
    if fs:
        return float(fs)
    t = _series(result, "time")
    return float((t.size - 1) / (t[-1] - t[0]))


# ---------------------------------------------------------------------------------------
# Fig. 2, 3, 4
# ---------------------------------------------------------------------------------------

def fig2_passive(fit):
    """Paper Fig. 2: the passive sub-system's force loop, measured and fitted.

    Parameters
    ----------
    fit : pamident.identification.passive.PassiveFit
        Result of :func:`pamident.identification.passive.fit_passive`.

    Returns
    -------
    matplotlib.figure.Figure
        ``PassiveFit.plot``: the loop coloured by speed with the fitted model, the
        residuals, and the friction part against velocity.
    """
    if not hasattr(fit, "plot") or not hasattr(fit, "passive"):
        raise UsageError("fig2_passive needs a PassiveFit (pamident.identification.passive.fit_passive)")
    with styled():
        fig = _figure_of(fit.plot())
        p = fit.passive
        fig.suptitle(f"Passive sub-system (paper Fig. 2): kc = {p.kc / 1e3:.3g} kN/m, "
                     f"bumpers beyond ±{p.zb * 1e3:.3g} mm, friction {p.fd0:.3g} N; "
                     f"rms error {fit.rms_error:.3g} N", fontsize=10)
    return fig


def fig3_active(fit, *, limit: float = 0.10):
    """Paper Fig. 3: active sub-system force at each pressure, measured vs fitted.

    Parameters
    ----------
    fit : pamident.identification.muscle.MuscleFit
        Result of :func:`pamident.identification.muscle.fit_muscle`.
    limit : float
        The paper's bound on the relative error [-] (drawn as a line; 10 %).

    Returns
    -------
    matplotlib.figure.Figure
        Left: ``MuscleFit.plot`` (curves per pressure, fitted lines, residuals). Right:
        the largest relative error per pressure (normalised by each curve's force range,
        docs/model/muscle.md#fit-error) and the rms error [N], against the paper's bound.
    """
    import matplotlib.pyplot as plt

    if not hasattr(fit, "per_pressure") or not hasattr(fit, "plot"):
        raise UsageError("fig3_active needs a MuscleFit (pamident.identification.muscle.fit_muscle)")
    rows = sorted(fit.per_pressure, key=lambda r: r["pressure_bar"])
    with styled():
        n_groups = 2 if np.any(np.asarray(fit.data.muscle) != 0) else 1
        fig = plt.figure(figsize=(5.0 * n_groups + 3.6, 6.2), layout="constrained")
        # (matplotlib's stubs do not tell one subfigure from an array of them)
        left, right = fig.subfigures(1, 2, width_ratios=[5.0 * n_groups, 3.6])  # type: ignore[misc]
        fit.plot(fig=left)
        ax_e, ax_r = right.subplots(2, 1, sharex=True)
        p = np.array([r["pressure_bar"] for r in rows])
        rel = 100 * np.array([r["max_relative_error"] for r in rows])
        rms = np.array([r["rms_error_N"] for r in rows])
        width = 0.7 * (np.min(np.diff(p)) if p.size > 1 else 1.0)
        ax_e.bar(p, rel, width=width, color="#1f5fa8")
        ax_e.axhline(100 * limit, color="#c62828", ls="--", lw=1.0,
                     label=f"paper: < {100 * limit:g} %")
        ax_e.set_ylabel("max relative error [%]")
        ax_e.set_title("error per pressure")
        ax_e.legend(loc="upper right")
        if rel.size and rel.max() < 100 * limit / 5:
            ax_e.set_yscale("log")  # at the noise floor the bars would vanish under the line
        ax_r.bar(p, rms, width=width, color="#6a8caf")
        ax_r.set_ylabel("rms error [N]")
        ax_r.set_xlabel("gauge pressure [bar]")
        if p.size <= 10:   # isometric tests have a band every 0.5 bar: leave the default ticks
            ax_r.set_xticks(p)
    return fig


def model_errors(fits, *, limit: float = 0.10):
    """Largest relative error per pressure of several fitted muscle models (beyond the paper).

    Parameters
    ----------
    fits : mapping of str to pamident.identification.muscle.MuscleFit
        Fits of different models to the same data (e.g. ``compare_models(...).attrs["fits"]``).
    limit : float
        The paper's bound on the relative error [-] (drawn as a line).

    Returns
    -------
    matplotlib.figure.Figure
        One line per model: max relative error [%] against gauge pressure, log scale.
    """
    if not isinstance(fits, Mapping) or not fits:
        raise UsageError("model_errors needs a non-empty mapping {model name: MuscleFit}")
    with styled():
        fig, (ax,) = new_figure(figsize=(7.0, 3.2))
        for k, (name, fit) in enumerate(fits.items()):
            rows = sorted(fit.per_pressure, key=lambda r: r["pressure_bar"])
            ax.plot([r["pressure_bar"] for r in rows],
                    [100 * r["max_relative_error"] for r in rows], "o-", ms=4,
                    color=f"C{k}", label=f"{name} (max {100 * fit.max_relative_error:.2g} %)")
        ax.axhline(100 * limit, color="#c62828", ls="--", lw=1.0, label=f"paper: < {100 * limit:g} %")
        ax.set_yscale("log")
        ax.set_xlabel("gauge pressure [bar]")
        ax.set_ylabel("max relative error [%]")
        ax.set_title("Error per pressure of each model form", loc="left")
        ax.legend(loc="best")
    return fig


def fig4_pressure_maps(pmap, *, gauge: bool = False):
    """Paper Fig. 4: pressures pm1 and pm2 over demanded force and displacement.

    Parameters
    ----------
    pmap : pamident.seat.pressure_map.PressureMap or pamident.muscle.models.Muscle
        A pressure map, or a muscle to build the default map of
        (:func:`pamident.seat.pressure_map.pressure_map`).
    gauge : bool
        Show gauge pressure instead of the absolute model pressure.

    Returns
    -------
    matplotlib.figure.Figure
        :func:`~pamident.plotting.mapplot.pressure_map_plot` (as ``PressureMap.plot``):
        filled contours of pm1 (muscle 1, at lm0 − z) and pm2
        (muscle 2, at lm0 + z), saturated or fully contracted cells hatched, the set level
        at zero force in the title.
    """
    from pamident.muscle.models import Muscle

    if isinstance(pmap, Muscle):
        from pamident.seat.pressure_map import pressure_map

        pmap = pressure_map(pmap)
    if not hasattr(pmap, "p1") or not hasattr(pmap, "plot"):
        raise UsageError("fig4_pressure_maps needs a PressureMap or a Muscle")
    return pressure_map_plot(pmap, gauge=gauge).figure


# ---------------------------------------------------------------------------------------
# Fig. 13
# ---------------------------------------------------------------------------------------

def fig13_excitations(excitations, *, resolution: float = 0.2, overlap: float = 0.75,
                      window: tuple[float, float] | None = None):
    """Paper Fig. 13: platform acceleration records and their PSDs against the target.

    Parameters
    ----------
    excitations : sequence or mapping of pamident.signals.excitation.Excitation
        One record per class (EM3, EM5, EM6 in the paper), in display order.
    resolution : float
        Resolution of the Welch PSD [Hz] (Hann window).
    overlap : float
        Segment overlap of the PSD [-]; 0.75 keeps the estimate of an exact-PSD record
        inside the tolerance (see ``Excitation.psd_check``).
    window : tuple of float, optional
        Time span shown in the time histories [s]; the whole record by default.

    Returns
    -------
    matplotlib.figure.Figure
        One row per class: (left) acceleration time history
        (:func:`~pamident.plotting.timeplot.excitation_history_plot`), (right) Welch PSD
        with the target G(f) and the tolerance band G ± 0.1·Gmax (ISO 7096;
        :func:`~pamident.plotting.timeplot.excitation_psd_plot`).
    """
    items = list(excitations.values()) if isinstance(excitations, Mapping) else list(excitations)
    if not items:
        raise UsageError("fig13_excitations needs at least one Excitation")
    with styled():
        fig, axes = new_figure(len(items), 2, figsize=(10.0, 2.6 * len(items)),
                               gridspec_kw={"width_ratios": [1.6, 1.0]})
        for row, exc in enumerate(items):
            ax_t, ax_f = axes[2 * row], axes[2 * row + 1]
            color = CLASS_COLORS.get(exc.name, f"C{row}")
            excitation_history_plot(exc, ax=ax_t, window=window, color=color)
            psd = excitation_psd_plot(exc, ax=ax_f, resolution=resolution, overlap=overlap,
                                      f_max=1.3 * exc.band[1], color=color)
            if row:
                psd.legend.remove()
            if row < len(items) - 1:
                ax_t.set_xlabel("")
                ax_f.set_xlabel("")
    return fig


# ---------------------------------------------------------------------------------------
# Fig. 14, 15
# ---------------------------------------------------------------------------------------

def fig14_time_histories(results, *, controllers: Sequence[str] = ("atmega328p", "crio9074"),
                         window: tuple[float, float] = (20.0, 30.0)):
    """Paper Fig. 14: body acceleration and suspension travel, controller vs controller.

    Parameters
    ----------
    results : mapping
        ``{class: {controller: result}}`` simulation results (``time``, ``body_acc``, ``z``).
    controllers : sequence of str
        Which controllers to overlay (the paper: Atmega328p and cRIO), drawn in
        :func:`pamident.plotting.style.draw_order` with the styles of :data:`~pamident.plotting.style.CONTROLLERS`
        (the cRIO solid and wide underneath, the Atmega dashed on top).
    window : tuple of float
        Time span shown [s] (clipped to the records).

    Returns
    -------
    matplotlib.figure.Figure
        One row per class (:func:`~pamident.plotting.timeplot.histories_plot`): (left)
        body acceleration [m/s²], (right) relative displacement z [mm] with the bumper
        onset ±zb if the results carry their passive parameters; the titles give the rms
        of the difference between the first two controllers; one legend below the panels.
    """
    rows = _check_results(results)
    with styled():
        fig, axes = new_figure(len(rows), 2, figsize=(10.0, 2.5 * len(rows) + 0.4),
                               sharex=True)
        handles = None
        for r, (cls, per) in enumerate(rows):
            pair = axes[2 * r:2 * r + 2]
            try:
                drawn = histories_plot(per, ax=pair, controllers=controllers, window=window,
                                       title=cls, legend="none")
            except UsageError as exc:
                raise UsageError(f"results[{cls!r}]: {exc}") from None
            if handles is None:
                handles = [drawn.lines[n][0] for n in controllers if n in drawn.lines]
            for ax in pair:
                if r < len(rows) - 1:
                    ax.set_xlabel("")
        axes[0].set_xlim(*_window_limits(rows, window))
        # one legend below the panels: inside an axis it would hide the traces
        assert handles is not None  # _check_results refuses results without a class
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles),
                   frameon=False)
    return fig


def _window_limits(rows, window):
    t_end = min(float(_series(res, "time")[-1]) for _, per in rows for res in per.values())
    t_start = max(float(_series(res, "time")[0]) for _, per in rows for res in per.values())
    lo = max(window[0], t_start)
    hi = min(window[1], t_end)
    return (lo, hi) if hi > lo else (t_start, t_end)


def spectra_of(results, *, resolution: float | None = None, band=None) -> dict:
    """Transmissibility (with both PSDs) of every simulation result.

    Parameters
    ----------
    results : mapping
        ``{class: {controller: result}}``; a value that is already a
        :class:`pamident.signals.spectral.Transmissibility` is kept as it is, and a
        recorded run (:class:`pamident.report.measured.RecordedRun`) gives its own
        analysis's, marked ``recorded`` (so the figures label it).
    resolution : float, optional
        Welch resolution [Hz] (default :func:`~pamident.signals.welch.default_resolution`).
    band : tuple of float or mapping, optional
        Excited band [Hz] for the mask, one for all or ``{class: band}``; by default the
        band each result's excitation records (``result.source["band"]``), else the
        bins where the platform PSD is significant.

    Returns
    -------
    dict
        ``{class: {controller: Transmissibility}}``.
    """
    from pamident.signals.spectral import transmissibility

    out: dict = {}
    for cls, per in _check_results(results):
        out[cls] = {}
        for name, res in per.items():
            if hasattr(res, "tp") and hasattr(res, "psd_body"):
                out[cls][name] = res
                continue
            if getattr(res, "recorded", False):  # a recording: its own analysis, marked
                tr = res.transmissibility
                # mark the (frozen) result so the figures label its curves RECORDED
                object.__setattr__(tr, "recorded", True)
                out[cls][name] = tr
                continue
            b = band.get(cls) if isinstance(band, Mapping) else band
            if b is None:  # the band the excitation was synthesised in, if recorded
                b = getattr(res, "band", None) or (getattr(res, "source", None) or {}).get("band")
            out[cls][name] = transmissibility(_series(res, "platform_acc"), _series(res, "body_acc"),
                                              _fs(res), resolution=resolution, band=b)
    return out


def fig15_spectra(results, *, controllers: Sequence[str] = ("atmega328p", "crio9074", "passive",
                                                           "vented"),
                  resolution: float | None = None, band=None, confidence: bool = False):
    """Paper Fig. 15: PSD of the body acceleration and transmissibility Tp per class.

    Parameters
    ----------
    results : mapping
        ``{class: {controller: result or Transmissibility}}`` (see :func:`spectra_of`).
    controllers : sequence of str
        Controllers to overlay (the paper: Atmega328p, cRIO and the passive seat; both
        passive references by default, the muscles held at the set level and vented),
        drawn in :func:`pamident.plotting.style.draw_order`; those a class lacks are left out.
    resolution : float, optional
        Welch resolution [Hz] for results that still need their spectra.
    band : tuple of float or mapping, optional
        Excited band(s) [Hz] (see :func:`spectra_of`).
    confidence : bool
        Shade the PSDs' confidence bands (``Spectrum.plot``).

    Returns
    -------
    matplotlib.figure.Figure
        One row per class: (left) PSD of the body acceleration [(m/s²)²/Hz] with the
        platform's for reference, (right) Tp = sqrt(G_body/G_platform) on a log axis,
        inside the excited band (the shaded span; outside it Tp is undefined, the
        paper's "tends to infinity"). One legend for the figure, below the panels, so
        that no curve is hidden under it.
    """
    spectra = spectra_of(results, resolution=resolution, band=band)
    with styled():
        fig, axes = new_figure(len(spectra), 2, figsize=(10.0, 2.6 * len(spectra) + 0.6))
        for r, (cls, per) in enumerate(spectra.items()):
            ax_p, ax_t = axes[2 * r], axes[2 * r + 1]
            drawn = [n for n in controllers if n in per]
            if not drawn:
                raise UsageError(f"results[{cls!r}] has none of the controllers {list(controllers)}")
            ref = per[drawn[0]]
            spectrum_plot(ref.psd_platform, ax=ax_p, label="platform (input)", color="0.75",
                          confidence=False, lw=1.6)
            curves = []
            for k, name in enumerate(draw_order(drawn)):
                tr, st = per[name], controller_style(name, k)
                curves.append((tr, dict(color=st["color"], ls=st["ls"], lw=st["lw"],
                                        label=source_label(st["label"], tr), zorder=2 + k)))
            _spectra_row(ax_p, ax_t, curves, ref, last=r == len(spectra) - 1,
                         confidence=confidence)
            rec = [n for n in drawn if getattr(per[n], "recorded", False)]
            tag = f" · RECORDED: {', '.join(rec)}" if rec else ""
            ax_p.set_title(f"{cls}: PSD of the isolated body's acceleration{tag}", loc="left")
            ax_t.set_title(f"{cls}: transmissibility Tp = √(G_body/G_platform)", loc="left")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5),
                   frameon=False)
    return fig


def model_vs_measurement(pairs):
    """Recorded body PSD and Tp beside the model's, one row per recording.

    Parameters
    ----------
    pairs : mapping
        ``{class: {controller: (recorded, model)}}`` of
        :class:`pamident.signals.spectral.Transmissibility` at the same Welch settings
        (:meth:`pamident.report.measured.Experiment.model_spectra`).

    Returns
    -------
    matplotlib.figure.Figure
        (left) body PSD [(m/s²)²/Hz] with the recorded platform's, (right) Tp inside the
        recording's excited band; the recording in its controller's colour, solid, marked
        RECORDED, the model black and dashed; the titles give the Tp peaks of both.
    """
    rows = [(cls, name, rec, mod) for cls, per in _check_results(pairs)
            for name, (rec, mod) in per.items()]
    with styled():
        fig, axes = new_figure(len(rows), 2, figsize=(10.0, 2.6 * len(rows) + 0.6))
        for r, (cls, name, rec, mod) in enumerate(rows):
            ax_p, ax_t = axes[2 * r], axes[2 * r + 1]
            st = controller_style(name, r)
            spectrum_plot(rec.psd_platform, ax=ax_p, label="platform (recorded)", color="0.75",
                          confidence=False, lw=1.6)
            _spectra_row(ax_p, ax_t, [
                (rec, dict(color=st["color"], ls="-", lw=1.8, label=f"{st['label']} — RECORDED")),
                (mod, dict(color="k", ls="--", lw=1.2, label="model of the identified seat"))],
                rec, last=r == len(rows) - 1)
            (f_r, p_r), (f_m, p_m) = rec.peak(), mod.peak()
            ax_p.set_title(f"{cls} · {name}: body PSD, recorded vs model", loc="left")
            ax_t.set_title(f"Tp peak {p_r:.3g} at {f_r:.3g} Hz recorded, {p_m:.3g} at "
                           f"{f_m:.3g} Hz model", loc="left")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4),
                   frameon=False)
    return fig


def _spectra_row(ax_p, ax_t, curves, ref, *, last: bool, confidence: bool = False) -> None:
    """One row of a Fig. 15-like figure: body PSDs (left) and Tp (right) of ``curves``
    [(Transmissibility, line style)], limits, excited band and axis labels from ``ref``."""
    f_top = _top_frequency(ref)
    for tr, line in curves:
        spectrum_plot(tr.psd_body, ax=ax_p, confidence=confidence, **line)
        tp_plot(tr, ax=ax_t, excited_only=True, **line)
    for ax in (ax_p, ax_t):
        ax.set_xlim(0, f_top)
        shade_band(ax, ref.band, alpha=0.06)
        ax.set_xlabel("frequency [Hz]" if last else "")
    _psd_ylim(ax_p, [tr.psd_body for tr, _ in curves] + [ref.psd_platform], f_top)
    ax_t.axhline(1.0, color="0.5", lw=0.8)


def _top_frequency(tr) -> float:
    hi = tr.band[1] if math.isfinite(tr.band[1]) else float(tr.f[-1])
    return float(min(1.25 * hi, tr.f[-1]))


def _psd_ylim(ax, spectra, f_top) -> None:
    """Five decades below the largest PSD value shown, so the stop band does not rule."""
    top = max(float(np.nanmax(s.psd[(s.f > 0) & (s.f <= f_top)])) for s in spectra)
    if top > 0 and math.isfinite(top):
        ax.set_ylim(top * 1e-5, top * 3)


# ---------------------------------------------------------------------------------------
# beyond the paper
# ---------------------------------------------------------------------------------------

def gain_map(table, *, x: str = "ka1", y: str = "ka2",
             metrics: Sequence[tuple[str, str]] = (("seat", "SEAT [-]"),
                                                     ("max_abs_z_mm", "max |z| [mm]")),
             mark: tuple[float, float] | None = (600.0, 900.0)):
    """Filled-contour maps of simulation metrics over a grid of two control gains.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per simulated grid point with columns ``x``, ``y`` and each metric.
    x, y : str
        Columns of the two gains (default ka1 [N·s/m] and ka2 [N/m], paper Eq. 2).
    metrics : sequence of (str, str)
        (column, colour-bar label) of each map.
    mark : tuple of float, optional
        A point to mark (the paper's gains by default).

    Returns
    -------
    matplotlib.figure.Figure
        One panel per metric over the grid (axes evenly spaced by grid index and labelled
        with the gains, so a geometric grid reads well); the grid points are dotted, the
        best point of the first metric (its minimum) is ringed.
    """
    missing = [c for c in (x, y, *(m for m, _ in metrics)) if c not in getattr(table, "columns", ())]
    if missing:
        raise UsageError(f"gain_map: table lacks column(s) {missing}")
    xs = np.unique(table[x].to_numpy(float))
    ys = np.unique(table[y].to_numpy(float))
    if xs.size < 2 or ys.size < 2 or len(table) != xs.size * ys.size:
        raise UsageError("gain_map needs a full grid: every combination of at least 2 × 2 gains")
    grid = table.set_index([y, x]).sort_index()
    with styled():
        fig, axes = new_figure(1, len(metrics), figsize=(5.0 * len(metrics), 3.8))
        # grid index coordinates, labelled with the gains: a geometric grid stays readable
        ix_axis, iy_axis = np.arange(xs.size), np.arange(ys.size)
        for ax, (col, label) in zip(axes, metrics):
            values = grid[col].to_numpy(float).reshape(ys.size, xs.size)
            cs = ax.contourf(ix_axis, iy_axis, values, levels=14, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=label)
            gx, gy = np.meshgrid(ix_axis, iy_axis)
            ax.plot(gx.ravel(), gy.ravel(), ".", color="w", ms=3, alpha=0.7)
            if mark is not None:
                ax.plot(np.interp(mark[0], xs, ix_axis), np.interp(mark[1], ys, iy_axis), "*",
                        color="#c62828", ms=12, mec="w", label="paper's gains")
            ax.set_xticks(ix_axis, [f"{v:g}" for v in xs], rotation=45 if xs.size > 6 else 0)
            ax.set_yticks(iy_axis, [f"{v:g}" for v in ys])
            ax.set_xlabel(f"{x} [N·s/m]" if x == "ka1" else x)
            ax.set_ylabel(f"{y} [N/m]" if y == "ka2" else y)
            ax.set_title(label, loc="left")
            ax.grid(False)
        first = grid[metrics[0][0]].to_numpy(float).reshape(ys.size, xs.size)
        iy, ix = np.unravel_index(int(np.nanargmin(first)), first.shape)
        for ax in axes:
            ax.plot(ix, iy, "o", mfc="none", mec="#ff9800", ms=13, mew=2, clip_on=False,
                    label=f"lowest {metrics[0][1]}")
        axes[0].legend(loc="upper right", fontsize=7)
    return fig


def what_if(table, *, metric: str = "seat", label: str = "SEAT [-]", baseline: float | None = None):
    """One panel per hardware change: a simulation metric against the changed value.

    Parameters
    ----------
    table : pandas.DataFrame
        Columns ``change`` (what was varied, e.g. ``"ADC bits"``), ``value`` (its value)
        and ``metric``; rows of one change in the order to draw them.
    metric : str
        Column to plot.
    label : str
        Axis label of the metric.
    baseline : float, optional
        The metric of the unchanged profile (a dashed line in every panel).

    Returns
    -------
    matplotlib.figure.Figure
    """
    for col in ("change", "value", metric):
        if col not in getattr(table, "columns", ()):
            raise UsageError(f"what_if: table lacks column {col!r}")
    changes = list(dict.fromkeys(table["change"]))
    with styled():
        fig, axes = new_figure(1, len(changes), figsize=(3.2 * len(changes), 3.0), sharey=True)
        for ax, change in zip(axes, changes):
            rows = table[table["change"] == change]
            xs = rows["value"].to_numpy(float)
            ax.plot(xs, rows[metric].to_numpy(float), "o-", color="#1f5fa8")
            if baseline is not None:
                ax.axhline(baseline, color="0.4", ls="--", lw=0.8, label="as shipped")
            if np.all(xs > 0) and xs.max() / xs.min() >= 8:
                ax.set_xscale("log", base=2)
                ax.set_xticks(xs, [f"{v:g}" for v in xs])
            ax.set_xlabel(change)
            ax.set_title(change, loc="left")
        axes[0].set_ylabel(label)
        if baseline is not None:
            axes[0].legend(loc="best")
    return fig


def calibration_physics(muscle, mounting, passive, reference=None, *,
                        penetration: float | None = None, stroke: float = 0.022):
    """The two seat laws the calibration sets: the muscles' mounting and the end-stop buffers.

    Parameters
    ----------
    muscle : pamident.muscle.models.Muscle
        Force law (its βm gives the ideal McKibben bound).
    mounting : pamident.seat.mounting.Mounting
        The calibrated mounting.
    passive : pamident.seat.passive.PassiveParams
        The calibrated buffer law.
    reference : pamident.seat.passive.PassiveParams, optional
        The buffer law before the calibration (linear).
    penetration : float, optional
        Deepest buffer penetration of the calibrated seat [m], marked.
    stroke : float
        |z| range of the mounting panel [m].

    Returns
    -------
    matplotlib.figure.Figure
        Left (:func:`~pamident.plotting.paperplot.mounting_plot`): tension at full pressure
        of the stretching muscle (lc + z) against z, with the ideal McKibben bound, mounted
        at rest length and pre-contracted. Right
        (:func:`~pamident.plotting.paperplot.buffer_plot`): buffer force against
        penetration, linear and progressive.
    """
    with styled():
        fig, (ax_m, ax_b) = new_figure(1, 2, figsize=(10.0, 3.6))
        mounting_plot(muscle, ax=ax_m, mounting=mounting, stroke=stroke)
        buffer_plot(passive, ax=ax_b, reference=reference, penetration=penetration)
    return fig


# ---------------------------------------------------------------------------------------
# Table 1
# ---------------------------------------------------------------------------------------

def table1_controllers(atmega=None, crio=None):
    """Paper Table 1 next to the two controller profiles the simulator actually uses.

    Parameters
    ----------
    atmega : pamident.seat.controller.ControllerProfile, optional
        The custom board's profile (``controller.PROFILES["atmega328p"]`` by default).
    crio : pamident.seat.controller.ControllerProfile, optional
        The CompactRIO's profile (``controller.PROFILES["crio9074"]`` by default).

    Returns
    -------
    pandas.DataFrame
        Index ``parameter``; columns ``Atmega328p``, ``CompactRIO-9074`` and ``source``:
        ``"paper Table 1"`` for the paper's facts, ``"... paper §3.1"`` for the
        signal-chain facts the paper states (the board's 10-bit ADC behind a 0–10 → 0–5 V
        divider, 12-bit DAC ×2), ``"simulator (derived)"`` for resolutions and delays
        computed from the profile, ``"simulator (assumed)"`` for what the paper does not give
        (loop rate, latency, jitter, noise, the cRIO's module resolution). The values
        are read from the profiles, so the table shows what the simulation ran with.
    """
    import pandas as pd

    from pamident.seat.controller import PROFILES

    a = PROFILES["atmega328p"] if atmega is None else atmega
    c = PROFILES["crio9074"] if crio is None else crio
    rows: list[tuple[str, str, str, str]] = []
    for key, (va, vc) in PAPER_TABLE1.items():
        rows.append((key, va, vc, "paper Table 1"))

    def chain(p) -> str:
        div = f"divider 1:{1 / p.divider:g} → " if p.divider != 1 else ""
        return f"{p.sensor_span[0]:g}–{p.sensor_span[1]:g} V sensors, {div}{p.adc_bits}-bit ADC"

    def out(p) -> str:
        amp = f", ×{p.amp_gain:g} amplifier" if p.amp_gain != 1 else ""
        return f"{p.dac_bits}-bit DAC 0–{p.dac_range:g} V{amp}"

    sim = [
        ("input chain", chain(a), chain(c), "simulator (Atmega: paper §3.1; cRIO: assumed)"),
        ("output chain", out(a), out(c), "simulator (Atmega: paper §3.1; cRIO: assumed)"),
        ("displacement step seen", f"{a.z_resolution * 1e3:.3g} mm", f"{c.z_resolution * 1e3:.3g} mm",
         "simulator (derived)"),
        ("velocity step seen", f"{a.vel_resolution * 1e3:.3g} mm/s",
         f"{c.vel_resolution * 1e3:.3g} mm/s", "simulator (derived)"),
        ("valve voltage step", f"{a.dac_lsb * 1e3:.3g} mV", f"{c.dac_lsb * 1e3:.3g} mV",
         "simulator (derived)"),
        ("loop rate", f"{a.rate:g} Hz", f"{c.rate:g} Hz", "simulator (assumed)"),
        ("latency", f"{a.latency} sample", f"{c.latency} sample", "simulator (assumed)"),
        ("mean input-to-output delay", f"{a.mean_delay * 1e3:.3g} ms", f"{c.mean_delay * 1e3:.3g} ms",
         "simulator (derived)"),
        ("loop jitter", f"{a.jitter * 1e6:g} µs rms", f"{c.jitter * 1e6:g} µs rms", "simulator (assumed)"),
        ("input noise", f"{a.input_noise * 1e3:g} mV rms", f"{c.input_noise * 1e3:g} mV rms",
         "simulator (assumed)"),
    ]
    rows.extend(sim)
    frame = pd.DataFrame(rows, columns=["parameter", "Atmega328p", "CompactRIO-9074", "source"])
    return frame.set_index("parameter")

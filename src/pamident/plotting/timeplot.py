"""Figures of time records: excitations (paper Fig. 13) and simulations (paper Fig. 14).

Each function has the form ``f(data, *, ax=None, **style) -> PamPlot`` (see
:mod:`pamident.plotting.style`). :meth:`pamident.signals.excitation.Excitation.plot`
and :meth:`pamident.seat.plant.SimulationResult.plot` call them, and the paper figures
of ``pamident.plotting.figures`` are rows of the same panels.

===============================  ========================================================
function                         draws
===============================  ========================================================
:func:`excitation_history_plot`  platform acceleration (or displacement) of an excitation
:func:`excitation_psd_plot`      its Welch PSD against the target and ±0.1·Gmax tolerance
:func:`excitation_plot`          the record: acceleration, displacement, PSD
:func:`simulation_plot`          accelerations, travel z, pressures and valve voltages
:func:`histories_plot`           body acceleration and z of several controllers overlaid
===============================  ========================================================

Simulation results are read by attribute: ``time`` [s], ``platform_acc`` and ``body_acc``
[m/s²], ``z`` [m], and for :func:`simulation_plot` also ``p1``, ``p2`` [Pa] and ``u1``,
``u2`` [V] (:class:`pamident.seat.plant.SimulationResult`, or anything with those).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from pamident.errors import UsageError
from pamident.plotting.style import (
    CLASS_COLORS,
    PamPlot,
    controller_style,
    draw_order,
    new_figure,
    source_label,
    styled,
)
from pamident.units import BAR

__all__ = ["excitation_history_plot", "excitation_psd_plot", "excitation_plot",
           "simulation_plot", "histories_plot"]

#: Colour of muscle 1 (pulls the body forward) and muscle 2 in pressure/voltage panels.
MUSCLE_COLORS = {1: "#00838f", 2: "#ef6c00"}
#: Colour of the platform (input) signal next to the body's.
PLATFORM_COLOR = "0.55"


def _series(result, name: str) -> np.ndarray:
    try:
        return np.asarray(getattr(result, name), dtype=float)
    except AttributeError:
        raise UsageError(f"{type(result).__name__} has no '{name}' array; give simulation "
                         "results (time, platform_acc, body_acc, z)") from None


def _span(t: np.ndarray, window) -> np.ndarray | slice:
    """Samples of ``t`` inside ``window`` = (start, end) [s]; all of them if none is."""
    if window is None:
        return slice(None)
    sel = (t >= window[0]) & (t <= window[1])
    return sel if sel.any() else slice(None)


def _bumper_lines(ax, zb) -> list:
    """Dotted lines at ±zb [m], drawn in mm: where the end-stop bumpers begin."""
    if not zb:
        return []
    return [ax.axhline(sign * zb * 1e3, color="0.4", ls=":", lw=0.8,
                       label="bumper onset ±zb" if sign > 0 else None) for sign in (-1, 1)]


def _class_color(name: str, index: int = 0) -> str:
    return CLASS_COLORS.get(name, f"C{index % 10}")


# ---------------------------------------------------------------------------------------
# excitations
# ---------------------------------------------------------------------------------------

def excitation_history_plot(excitation, *, ax=None, quantity: str = "acceleration",
                            window=None, color=None, details: bool = False,
                            **style) -> PamPlot:
    """Platform acceleration [m/s²] or displacement [mm] of an excitation against time.

    Parameters
    ----------
    excitation : pamident.signals.excitation.Excitation
        The record.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    quantity : {"acceleration", "displacement"}
        What to draw. The acceleration panel is titled with the rms against the target
        and the peak displacement.
    window : tuple of float, optional
        Time span shown [s] (the whole record by default).
    color : optional
        Line colour (default the class's, :data:`pamident.plotting.style.CLASS_COLORS`).
    details : bool
        Also name the synthesis method and seed in the title.
    **style
        Passed to the line (``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines[quantity]`` the line.
    """
    if quantity not in ("acceleration", "displacement"):
        raise UsageError(f"quantity must be 'acceleration' or 'displacement', got {quantity!r}")
    t = np.asarray(excitation.time)
    sel = _span(t, window)
    y = np.asarray(excitation.acceleration if quantity == "acceleration"
                   else 1e3 * np.asarray(excitation.displacement))
    style.setdefault("lw", 0.35 if quantity == "acceleration" else 0.6)
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(8.0, 2.6))
        line, = ax.plot(t[sel], y[sel], color=color or _class_color(excitation.name), **style)
        ax.set_xlim(t[sel][0], t[sel][-1])
        ax.set_xlabel("time [s]")
        if quantity == "acceleration":
            ax.set_ylabel("platform acc. [m/s²]")
            how = f" — {excitation.method}, seed {excitation.seed}" if details else ""
            ax.set_title(f"{excitation.name}: rms {excitation.rms:.3f} m/s² (target "
                         f"{excitation.target_rms:.3f}), peak displacement "
                         f"{1e3 * excitation.peak_displacement:.1f} mm{how}", loc="left")
        else:
            ax.set_ylabel("platform disp. [mm]")
    return PamPlot(fig, (ax,), lines={quantity: [line]})


def excitation_psd_plot(excitation, *, ax=None, resolution: float = 0.2, overlap: float = 0.75,
                        f_max: float | None = None, tabulated: bool = False,
                        check: bool = False, color=None, **style) -> PamPlot:
    """Welch PSD of an excitation against its target G(f) and the ±0.1·Gmax tolerance.

    Parameters
    ----------
    excitation : pamident.signals.excitation.Excitation
        The record.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    resolution : float
        Resolution of the Welch PSD [Hz] (Hann window). At 0.05 Hz the estimate of even
        an exact random-phase record scatters beyond the tolerance band (see
        ``Excitation.psd_check``).
    overlap : float
        Segment overlap [-]; 0.75 keeps the estimate of an exact-PSD record inside the
        tolerance.
    f_max : float, optional
        Top of the frequency axis [Hz] (default 1.5 × the band's top, at most fs/2).
    tabulated : bool
        Also draw G with G0 as tabulated, dashed, when the rms scaling moved the level.
    check : bool
        Title the panel with the deviation of ``Excitation.psd_check`` (at its own
        0.2 Hz resolution) instead of the band only.
    color : optional
        Colour of the Welch PSD (default the class's).
    **style
        Passed to the Welch PSD line (``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines``: ``target`` (the first line of the axes), ``tolerance``, ``tabulated``,
        ``psd``, ``edges``.
    """
    from pamident.signals.excitation import PSD_TOLERANCE
    from pamident.signals.spectral import welch_psd

    lo, hi = excitation.band
    fs = float(excitation.fs)
    spec = welch_psd(excitation.acceleration, fs, overlap=overlap,
                     resolution=max(float(resolution), fs / len(excitation.acceleration)))
    top = min(1.5 * hi if f_max is None else float(f_max), fs / 2)
    fg = np.linspace(0.0, top, 3001)
    g = excitation.target(fg)
    tol = PSD_TOLERANCE * float(np.max(g))
    inband = (fg >= lo) & (fg <= hi)
    keep = spec.f <= top
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(6.0, 3.5))
        target = ax.plot(fg, g, color="k", lw=1.1, label="target G(f)", zorder=2.5)
        band = [ax.fill_between(fg[inband], np.maximum(g[inband] - tol, 0.0), g[inband] + tol,
                                color="0.86", lw=0, label="target ± 0.1·Gmax")]
        extra = []
        gain2 = excitation.params.get("psd_gain", 1.0) * excitation.scale ** 2
        if tabulated and abs(gain2 - 1.0) > 1e-3:
            # how far the rms scaling moved the level from the tabulated G0
            extra = ax.plot(fg, excitation.excitation_class.psd(fg), color="k", lw=0.8,
                            ls="--", label="G with G0 as tabulated")
        psd = ax.plot(spec.f[keep], spec.psd[keep], **{
            "lw": 1.0, "zorder": 3, "color": color or _class_color(excitation.name),
            "label": f"Welch PSD ({spec.resolution:.2g} Hz)", **style})
        edges = [ax.axvline(edge, color="0.5", ls=":", lw=0.8) for edge in (lo, hi)]
        ax.set_xlim(0, top)
        ax.set_ylim(0, 1.25 * max(float(np.max(g)) + tol, float(np.max(spec.psd[keep]))))
        title = f"band {lo:g}–{hi:g} Hz"
        if check:
            c = excitation.psd_check()
            title += (f"; at {c['resolution_Hz']:g} Hz the PSD deviates by ≤ "
                      f"{c['max_deviation']:.3f}·Gmax")
        ax.set_title(title, loc="left")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("PSD [(m/s²)²/Hz]")
        legend = ax.legend(loc="upper right")
    return PamPlot(fig, (ax,), legend=legend, lines={"target": target, "tolerance": band,
                                                     "tabulated": extra, "psd": psd,
                                                     "edges": edges})


def excitation_plot(excitation, *, ax=None, resolution: float = 0.05, **style) -> PamPlot:
    """An excitation record: acceleration, displacement, and its PSD against the target.

    Parameters
    ----------
    excitation : pamident.signals.excitation.Excitation
        The record.
    ax : sequence of 3 matplotlib.axes.Axes, optional
        Axes for acceleration, displacement and PSD (a new figure otherwise).
    resolution : float
        Resolution of the Welch PSD shown [Hz] (Hann, 75 % overlap). At 0.05 Hz the
        estimate of even an exact random-phase record scatters beyond the tolerance
        band; the PSD panel's title reports ``Excitation.psd_check`` at 0.2 Hz.
    **style
        Passed to the acceleration line (``color``, ``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines``: ``acceleration``, ``displacement`` and those of
        :func:`excitation_psd_plot`.
    """
    from pamident.signals.excitation import CHECK_OVERLAP

    with styled():
        fig, axes = new_figure(3, 1, ax=ax, figsize=(8.0, 8.0),
                               gridspec_kw={"height_ratios": (1, 1, 1.6)})
        ax_t, ax_d, ax_f = axes
        if ax is None:
            ax_d.sharex(ax_t)
            ax_t.tick_params(labelbottom=False)
        acc = excitation_history_plot(excitation, ax=ax_t, details=True, **style)
        ax_t.set_xlabel("")
        disp = excitation_history_plot(excitation, ax=ax_d, quantity="displacement",
                                       color="0.25")
        psd = excitation_psd_plot(excitation, ax=ax_f, resolution=resolution,
                                  overlap=CHECK_OVERLAP, tabulated=True, check=True)
    return PamPlot(fig, tuple(axes), legend=psd.legend,
                   lines={**acc.lines, **disp.lines, **psd.lines})


# ---------------------------------------------------------------------------------------
# simulations
# ---------------------------------------------------------------------------------------

def simulation_plot(result, *, ax=None, t_range=None, **style) -> PamPlot:
    """A simulation against time: accelerations, travel z, pressures, valve voltages.

    Parameters
    ----------
    result : pamident.seat.plant.SimulationResult
        The simulation (``time``, ``platform_acc``, ``body_acc``, ``z``, ``p1``, ``p2``,
        ``u1``, ``u2``; ``passive.zb`` for the bumper lines, ``profile.name`` and
        ``summary()`` for the colour and the title, when present).
    ax : sequence of 4 matplotlib.axes.Axes, optional
        Axes for the four panels (a new figure otherwise).
    t_range : tuple of float, optional
        (start, end) [s] to show (default: all).
    **style
        Passed to every curve (``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines``: ``platform``, ``body``, ``z``, ``bumpers``, ``pressure``, ``voltage``.
    """
    t_all = _series(result, "time")
    sel = _span(t_all, t_range)
    t = t_all[sel]
    name = getattr(getattr(result, "profile", None), "name", "body")
    body_color = controller_style(name)["color"] if name != "body" else "C0"
    kw = {"lw": 0.7, **style}
    with styled():
        fig, axes = new_figure(4, 1, ax=ax, figsize=(9.0, 9.0), sharex=True)
        platform = axes[0].plot(t, _series(result, "platform_acc")[sel],
                                **{"color": PLATFORM_COLOR, "label": "platform", **kw})
        body = axes[0].plot(t, _series(result, "body_acc")[sel],
                            **{"color": body_color, "label": "body", **kw})
        axes[0].set_ylabel("acceleration [m/s²]")
        z = axes[1].plot(t, 1e3 * _series(result, "z")[sel], **{"color": body_color, **kw})
        bumpers = _bumper_lines(axes[1], getattr(getattr(result, "passive", None), "zb", None))
        axes[1].set_ylabel("z [mm]")
        pressure, voltage = [], []
        for k in (1, 2):
            line = {"color": MUSCLE_COLORS[k], **kw}
            pressure += axes[2].plot(t, _series(result, f"p{k}")[sel] / BAR, label=f"p{k}",
                                     **line)
            voltage += axes[3].plot(t, _series(result, f"u{k}")[sel], label=f"u{k}", **line)
        axes[2].set_ylabel("gauge pressure [bar]")
        axes[3].set_ylabel("valve voltage [V]")
        axes[3].set_xlabel("time [s]")
        legend = axes[0].legend(loc="upper right")
        for a in axes[1:] if bumpers else axes[2:]:
            a.legend(loc="upper right")
        axes[0].set_title(_simulation_title(result, name), loc="left")
    return PamPlot(fig, tuple(axes), legend=legend,
                   lines={"platform": platform, "body": body, "z": z, "bumpers": bumpers,
                          "pressure": pressure, "voltage": voltage})


def _simulation_title(result, name: str) -> str:
    s = result.summary() if hasattr(result, "summary") else {}
    if "body_aw_mps2" not in s:
        return name
    weighting = str(s.get("weighting", "")).split()[0] if s.get("weighting") else ""
    return (f"{name}: body {s['body_aw_mps2']:.3f} vs platform {s['platform_aw_mps2']:.3f} "
            f"m/s² ({weighting}), max |z| {s.get('max_abs_z_mm', float('nan')):.1f} mm")


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def histories_plot(results: Mapping, *, ax=None,
                   controllers: Sequence[str] = ("atmega328p", "crio9074"),
                   window=(20.0, 30.0), title: str = "", legend: str = "auto",
                   **style) -> PamPlot:
    """Body acceleration and travel z of several controllers on one excitation, overlaid.

    Parameters
    ----------
    results : mapping
        ``{controller name: simulation result}`` (``time``, ``body_acc``, ``z``; a
        ``passive.zb`` for the bumper lines).
    ax : sequence of 2 matplotlib.axes.Axes, optional
        Axes for the acceleration and z (a new figure otherwise).
    controllers : sequence of str
        Which controllers to overlay (the paper: Atmega328p and cRIO); each in its house
        colour, line style and width (:data:`pamident.plotting.style.CONTROLLERS`), drawn
        in :func:`pamident.plotting.style.draw_order` (the cRIO wide and solid underneath,
        the Atmega dashed on top), since they nearly coincide.
    window : tuple of float
        Time span shown [s] (all of a record that does not reach it).
    title : str
        Prefix of the panel titles (the excitation class, say).
    legend : {"auto", "below", "axes", "none"}
        Where the legend goes: ``below`` the panels (a figure legend, so that no trace is
        hidden under it), on the acceleration ``axes``, or ``none``; ``auto`` is ``below``
        on a figure of its own and ``axes`` in axes that were given.
    **style
        Passed to every curve (``alpha`` ...).

    Returns
    -------
    PamPlot
        ``lines``: one list per controller name, and ``bumpers``. The titles give the rms
        of the difference between the first two controllers.
    """
    if not isinstance(results, Mapping):
        raise UsageError("results must map controller names to simulation results")
    drawn = [n for n in controllers if n in results]
    if not drawn:
        raise UsageError(f"results have none of the controllers {list(controllers)}")
    if legend not in ("auto", "below", "axes", "none"):
        raise UsageError(f"legend must be auto, below, axes or none, got {legend!r}")
    lines: dict = {}
    with styled():
        fig, (ax_a, ax_z) = new_figure(1, 2, ax=ax, figsize=(10.0, 3.0), sharex=True)
        for k, name in enumerate(draw_order(drawn)):
            res, st = results[name], controller_style(name, k)
            t = _series(res, "time")
            sel = _span(t, window)
            line = {"color": st["color"], "lw": st["lw"], "ls": st["ls"],
                    "label": source_label(st["label"], res), "zorder": 2 + k, **style}
            lines[name] = [ax_a.plot(t[sel], _series(res, "body_acc")[sel], **line)[0],
                           ax_z.plot(t[sel], 1e3 * _series(res, "z")[sel], **line)[0]]
        gap_a = gap_z = ""
        if len(drawn) >= 2:
            a, b = results[drawn[0]], results[drawn[1]]
            if _series(a, "time").size == _series(b, "time").size:
                d_acc = _rms(_series(a, "body_acc") - _series(b, "body_acc"))
                d_z = _rms(_series(a, "z") - _series(b, "z"))
                gap_a = f" (rms of the difference {d_acc:.2g} m/s²)"
                gap_z = f" (rms of the difference {1e3 * d_z:.2g} mm)"
        zb = next((getattr(getattr(r, "passive", None), "zb", None) for r in results.values()
                   if getattr(getattr(r, "passive", None), "zb", None)), None)
        lines["bumpers"] = _bumper_lines(ax_z, zb)
        rec = [n for n in drawn if getattr(results[n], "recorded", False)]
        prefix = (f"{title}: " if title else "") + (f"RECORDED {', '.join(rec)} · " if rec else "")
        ax_a.set_ylabel("body acc. [m/s²]")
        ax_z.set_ylabel("z [mm]")
        ax_a.set_title(f"{prefix}body acceleration{gap_a}", loc="left")
        ax_z.set_title(f"{prefix}relative displacement z{gap_z}", loc="left")
        for a in (ax_a, ax_z):
            a.set_xlabel("time [s]")
        where = ("below" if ax is None else "axes") if legend == "auto" else legend
        handles = [lines[n][0] for n in drawn]
        handle = None
        if where == "below":
            handle = fig.legend(handles=handles, loc="outside lower center",
                                ncols=len(handles), frameon=False)
        elif where == "axes":
            handle = ax_a.legend(handles=handles, loc="upper right")
    return PamPlot(fig, (ax_a, ax_z), legend=handle, lines=lines)

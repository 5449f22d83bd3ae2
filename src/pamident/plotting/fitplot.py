"""Figures of the identification: muscle force tests, the muscle fit, the passive fit.

:func:`force_data_plot`
    A :class:`~pamident.muscle.forcedata.ForceData` as measured: force against
    displacement, one colour per pressure (isobaric tests), or against pressure, one
    colour per held length (isometric tests); one panel per kind of row (pair, muscle 1,
    muscle 2); what :meth:`~pamident.muscle.forcedata.ForceData.plot` shows.
:func:`muscle_fit_plot`
    A :class:`~pamident.identification.muscle.MuscleFit`: measured and fitted force per
    curve (pair curves, single-muscle curves; isobaric or isometric) with the residuals
    below (:meth:`~pamident.identification.muscle.MuscleFit.plot`, the left half of paper
    Fig. 3 in :func:`pamident.plotting.figures.fig3_active`).
:func:`passive_fit_plot`
    A :class:`~pamident.identification.passive.PassiveFit`: the loop coloured by speed with
    the fitted model, the residuals, and the friction part against velocity
    (:meth:`~pamident.identification.passive.PassiveFit.plot`, paper Fig. 2).

Each has the form ``f(data, *, ax=None, **style) -> PamPlot`` and draws in the house style
(:func:`pamident.plotting.style.styled`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pamident.plotting.style import PamPlot, new_figure, styled
from pamident.units import BAR

__all__ = ["force_data_plot", "muscle_fit_plot", "passive_fit_plot"]


def _pressure_colours(pressures):
    """One viridis colour per pressure, in ascending order."""
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis")
    return {p: cmap(i / max(len(pressures) - 1, 1)) for i, p in enumerate(pressures)}


def _held_colours(data) -> tuple[dict, Callable]:
    """Colour of every curve ``(muscle, held)`` and its legend label: one colour per
    pressure (isobaric), per contraction of the muscle (isometric; pair curves by z)."""
    curves = [(m, h) for m, h, _ in data.curves()]
    if getattr(data, "protocol", "isobaric") == "isometric":
        l0 = data.geometry.l_m0

        def key(m, h):   # muscle 1 at lm0 − z, muscle 2 at lm0 + z: the same contraction
            return round({0: h * 1e3, 1: 100 * h / l0, 2: -100 * h / l0}[m], 6) + 0.0

        def label(m, h):
            return f"z = {h * 1e3:.4g} mm" if m == 0 else f"{key(m, h):.3g} % contraction"
    else:
        def key(m, h):
            return round(h / BAR, 6)

        def label(m, h):
            return f"{h / BAR:.3g} bar"
    values = sorted({key(m, h) for m, h in curves})
    colours = _pressure_colours(values)
    return {(m, h): colours[key(m, h)] for m, h in curves}, label


def force_data_plot(data, *, ax=None, ms: float = 3.0, **style) -> PamPlot:
    """Force against displacement (isobaric) or pressure (isometric), one colour per
    curve, one panel per row kind.

    Parameters
    ----------
    data : ForceData
        Muscle force tests (:func:`pamident.muscle.forcedata.read_pam_forces`).
    ax : matplotlib.axes.Axes or sequence of Axes, optional
        One axes for everything, or one per kind of row present (pair, muscle 1,
        muscle 2); a new figure otherwise.
    ms : float
        Marker size [pt].
    **style
        Passed to the markers (``alpha`` ...).

    Returns
    -------
    PamPlot
        ``lines``: ``measured`` (the markers of every curve and branch).
    """
    kinds = sorted(set(np.asarray(data.muscle).tolist()))
    iso = getattr(data, "protocol", "isobaric") == "isometric"
    x_all = np.asarray(data.pressure) / BAR if iso else np.asarray(data.z) * 1e3
    with styled():
        if ax is not None and not np.iterable(ax):
            fig, axes = ax.figure, [ax] * len(kinds)
        else:
            fig, axes = new_figure(1, len(kinds), ax=ax, figsize=(5.0 * len(kinds), 4.0))
        colour, label = _held_colours(data)
        measured = []
        for a, m in zip(axes, kinds):
            for mm, held, mask in data.curves():
                if mm != m:
                    continue
                for br, marker in (("loading", "^"), ("unloading", "v"), ("", "o")):
                    sel = mask & (data.branch == br)
                    if sel.any():
                        measured += a.plot(x_all[sel], data.force[sel], marker, ms=ms,
                                           color=colour[mm, held], **style,
                                           label=label(mm, held) if br in ("loading", "")
                                           else None)
            a.set_xlabel("gauge pressure [bar]" if iso else "displacement z [mm]")
            a.set_ylabel("load-cell force [N]" if m == 0 else f"muscle {m} tension [N]")
            kind = "isometric" if iso else ("pair, equal pressure" if m == 0 else "isobars")
            a.set_title(f"pair, {kind}" if m == 0 and iso else
                        kind if m == 0 else f"muscle {m} {kind}")
            a.legend(fontsize="small", ncol=2)
    return PamPlot(fig, tuple(dict.fromkeys(axes)), lines={"measured": measured})


def muscle_fit_plot(fit, *, ax=None, fig=None, ms: float = 2.5, **style) -> PamPlot:
    """Measured vs fitted force per pressure (pair curves, isobars) and residuals.

    Parameters
    ----------
    fit : MuscleFit
        Result of :func:`pamident.identification.muscle.fit_muscle` (one read back from
        JSON re-reads its data file).
    ax : sequence of matplotlib.axes.Axes, optional
        2 × k axes (row-major: the fits, then the residuals) for the k kinds of curve
        present (pair tests; single-muscle isobars).
    fig : matplotlib.figure.Figure or SubFigure, optional
        Figure to draw into when ``ax`` is not given (a new one by default).
    ms : float
        Marker size of the measurements [pt].
    **style
        Passed to the fitted lines (``lw`` ...).

    Returns
    -------
    PamPlot
        Axes: fits then residuals, one column per kind of curve. ``lines``: ``measured``,
        ``fitted``, ``residuals``.
    """
    data = fit.require_data()
    muscle = np.asarray(data.muscle)
    iso = getattr(data, "protocol", "isobaric") == "isometric"
    x_all = np.asarray(data.pressure) / BAR if iso else np.asarray(data.z) * 1e3
    force = np.asarray(data.force)
    # one column per kind of curve present (isobars-only data get no empty pair panel)
    single = "isometric curves" if iso else "isobars"
    groups = []
    if np.any(muscle == 0):
        groups.append(("pair, pressure swept (load cell)" if iso
                       else "equal-pressure pair (load cell)", [0]))
    if np.any(muscle != 0):
        # name the markers of the muscles present only
        marks = ", ".join(f"{m} muscle {k}" for k, m in ((1, "▽"), (2, "△"))
                          if np.any(muscle == k))
        groups.append((f"single-muscle {single} ({marks})", [1, 2]))
    style = {"lw": 1.0, **style}
    with styled():
        if ax is None and fig is not None:
            axes = fig.subplots(2, len(groups), sharex="col", squeeze=False,
                                gridspec_kw={"height_ratios": [3, 1]})
        elif ax is None:
            fig, flat = new_figure(2, len(groups), figsize=(5.5 * len(groups), 6.5),
                                   sharex="col", gridspec_kw={"height_ratios": [3, 1]})
            axes = np.array(flat, dtype=object).reshape(2, len(groups))
        else:
            fig, flat = new_figure(2, len(groups), ax=ax)
            axes = np.array(flat, dtype=object).reshape(2, len(groups))
        colour, label = _held_colours(data)
        markers = {0: "o", 1: "v", 2: "^"}
        lines: dict[str, list] = {"measured": [], "fitted": [], "residuals": []}
        for col, (title, which) in enumerate(groups):
            a, ar = axes[0, col], axes[1, col]
            for m, held, idx, _ in fit.curves():
                if m not in which:
                    continue
                c = colour[m, held]
                lines["measured"] += a.plot(x_all[idx], force[idx], markers[m], ms=ms,
                                            color=c, alpha=0.6, label=None)
                lines["fitted"] += a.plot(*_model_line(fit, m, held, x_all[idx], iso), "-",
                                          color=c, label=label(m, held) if m in (0, 1) else None,
                                          **style)
                lines["residuals"] += ar.plot(x_all[idx], force[idx] - fit.fitted_force[idx],
                                              markers[m], ms=0.8 * ms, color=c, alpha=0.6)
            a.set_title(title)
            a.set_ylabel("force [N]")
            ar.axhline(0.0, color="k", lw=0.6)
            ar.set_ylabel("measured − fit [N]")
            ar.set_xlabel("gauge pressure [bar]" if iso else "displacement z [mm]")
        legend = axes[0, 0].legend(fontsize="small", ncols=2,
                                   title="held length" if iso else "gauge pressure")
        if fit.band is not None:
            axes[0, 0].text(0.98, 0.02, f"hysteresis band ± {fit.band['max_half_width_N']:.3g} N "
                            "(lines: its middle)", transform=axes[0, 0].transAxes,
                            ha="right", va="bottom", fontsize="small", color="0.35")
        if ax is None:
            fig.suptitle(f"Muscle model '{fit.model.name}': max relative error "
                         f"{100 * fit.max_relative_error:.2f} %")
    return PamPlot(fig.figure, tuple(axes.ravel()), lines=lines, legend=legend)


def _model_line(fit, m: int, held: float, x_data, iso: bool):
    """The fitted model over one curve's own range (no extrapolation past the data)."""
    x = np.linspace(np.min(x_data), np.max(x_data), 200)
    if iso:
        p_gauge, z = x * BAR, np.full_like(x, held)
    else:
        p_gauge, z = np.full_like(x, held), x * 1e-3
    model = (fit.muscle.pair_force(p_gauge, z) if m == 0
             else fit.muscle.single_force(m, p_gauge, z))
    return x, model


def passive_fit_plot(fit, *, ax=None, s: float = 4.0, cmap: str = "viridis",
                     **style) -> PamPlot:
    """Measured loop and fitted model, residuals and the friction curve (paper Fig. 2).

    Parameters
    ----------
    fit : PassiveFit
        Result of :func:`pamident.identification.passive.fit_passive` (one read back from
        JSON re-reads its data file).
    ax : sequence of 3 matplotlib.axes.Axes, optional
        Axes for the loop, the residuals and the friction curve (a new figure otherwise:
        the loop on top, the other two below).
    s : float
        Marker area of the measurements [pt²].
    cmap : str
        Colour map of the speed.
    **style
        Passed to the fitted lines (``lw``, ``color`` ...).

    Returns
    -------
    PamPlot
        Axes: the loop (load-cell force against displacement, measured coloured by speed,
        and fitted), the residuals, the friction part of the measurement (force minus the
        fitted spring and bumper stiffness) against velocity with the fitted friction law,
        and the colour bar. ``lines``: ``measured``, ``fitted``, ``friction``.
    """
    import matplotlib.pyplot as plt

    from pamident.seat.passive import friction_force, load_cell_force

    data = fit.require_data()
    z = data["displacement_mm"].to_numpy()
    y = data["force_N"].to_numpy()
    vel = data["velocity_mps"].to_numpy()
    speed = np.abs(vel) * 1e3
    style = {"color": "C3", "lw": 0.8, **style}
    with styled():
        if ax is None:
            fig = plt.figure(figsize=(8.0, 6.5), layout="constrained")
            grid = fig.add_gridspec(2, 2, height_ratios=[3, 2])
            ax0 = fig.add_subplot(grid[0, :])
            ax1 = fig.add_subplot(grid[1, 0], sharex=ax0)
            ax2 = fig.add_subplot(grid[1, 1])
        else:
            fig, (ax0, ax1, ax2) = new_figure(1, 3, ax=ax)
        sc = ax0.scatter(z, y, c=speed, s=s, cmap=cmap, alpha=0.5, label="measured")
        # The model in time order traces the loops themselves.
        fitted = ax0.plot(z, fit.fitted_force, label="fitted model", **style)
        if fit.bumpers_reached:
            zb = fit.values["zb"] * 1e3
            for edge in (-zb, zb):
                ax0.axvline(edge, color="0.5", ls=":", lw=0.8)
        ax0.set_ylabel("load-cell force [N]")
        ax0.set_title("Passive sub-system: force–displacement loop")
        legend = ax0.legend(loc="upper left")
        bar = fig.colorbar(sc, ax=ax0, label="|speed| [mm/s]")
        ax1.scatter(z, fit.residuals, c=speed, s=0.75 * s, cmap=cmap, alpha=0.5)
        ax1.axhline(0.0, color="k", lw=0.6)
        ax1.set_xlabel("displacement z [mm]")
        ax1.set_ylabel("model − measured [N]")
        p = fit.passive
        elastic = load_cell_force(z * 1e-3, np.zeros_like(z), p.replace(fd0=0.0, c=0.0, cb=0.0))
        ax2.scatter(vel * 1e3, y - elastic, c=speed, s=0.75 * s, cmap=cmap, alpha=0.5)
        v_grid = np.linspace(-1.05, 1.05, 401) * float(np.max(np.abs(vel)))
        friction = ax2.plot(v_grid * 1e3, friction_force(v_grid, p),
                            label="fitted friction (free stroke)", **{**style, "lw": 1.0})
        ax2.legend(loc="upper left", fontsize="small")
        ax2.set_xlabel("velocity ż [mm/s]")
        ax2.set_ylabel("friction + damping [N]")
    return PamPlot(fig, (ax0, ax1, ax2, bar.ax),
                   lines={"measured": [sc], "fitted": fitted, "friction": friction},
                   legend=legend)

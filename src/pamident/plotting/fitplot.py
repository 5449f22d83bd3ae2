"""Figures of the identification: muscle force tests, the muscle fit, the passive fit.

:func:`force_data_plot`
    A :class:`~pamident.muscle.forcedata.ForceData` as measured: force against
    displacement, one colour per pressure, one panel per kind of row (pair, muscle 1,
    muscle 2); what :meth:`~pamident.muscle.forcedata.ForceData.plot` shows.
:func:`muscle_fit_plot`
    A :class:`~pamident.identification.muscle.MuscleFit`: measured and fitted force per
    pressure (pair curves, isobars) with the residuals below (:meth:`~pamident.identification.muscle.MuscleFit.plot`, the
    left half of paper Fig. 3 in :func:`pamident.plotting.figures.fig3_active`).
:func:`passive_fit_plot`
    A :class:`~pamident.identification.passive.PassiveFit`: the loop coloured by speed with
    the fitted model, the residuals, and the friction part against velocity
    (:meth:`~pamident.identification.passive.PassiveFit.plot`, paper Fig. 2).

Each has the form ``f(data, *, ax=None, **style) -> PamPlot`` and draws in the house style
(:func:`pamident.plotting.style.styled`).
"""

from __future__ import annotations

import numpy as np

from pamident.plotting.style import PamPlot, new_figure, styled
from pamident.units import BAR

__all__ = ["force_data_plot", "muscle_fit_plot", "passive_fit_plot"]


def _pressure_colours(pressures):
    """One viridis colour per pressure, in ascending order."""
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("viridis")
    return {p: cmap(i / max(len(pressures) - 1, 1)) for i, p in enumerate(pressures)}


def force_data_plot(data, *, ax=None, ms: float = 3.0, **style) -> PamPlot:
    """Force against displacement, one colour per pressure, one panel per row kind.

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
    with styled():
        if ax is not None and not np.iterable(ax):
            fig, axes = ax.figure, [ax] * len(kinds)
        else:
            fig, axes = new_figure(1, len(kinds), ax=ax, figsize=(5.0 * len(kinds), 4.0))
        levels = data.pressure_levels_bar
        colours = _pressure_colours(list(levels))
        measured = []
        for a, m in zip(axes, kinds):
            for mm, level, mask in data.curves():
                if mm != m:
                    continue
                colour = colours[levels[int(np.searchsorted(levels, level / BAR - 1e-9))]]
                for br, marker in (("loading", "^"), ("unloading", "v"), ("", "o")):
                    sel = mask & (data.branch == br)
                    if sel.any():
                        measured += a.plot(data.z[sel] * 1e3, data.force[sel], marker, ms=ms,
                                           color=colour, **style,
                                           label=f"{level / BAR:.3g} bar"
                                           if br in ("loading", "") else None)
            a.set_xlabel("displacement z [mm]")
            a.set_ylabel("load-cell force [N]" if m == 0 else f"muscle {m} tension [N]")
            a.set_title("pair, equal pressure" if m == 0 else f"muscle {m} isobars")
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
    z_mm = np.asarray(data.z) * 1e3
    force = np.asarray(data.force)
    # one column per kind of curve present (isobars-only data get no empty pair panel)
    groups = []
    if np.any(muscle == 0):
        groups.append(("equal-pressure pair (load cell)", [0]))
    if np.any(muscle != 0):
        groups.append(("single-muscle isobars (▽ muscle 1, △ muscle 2)", [1, 2]))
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
        colour = _pressure_colours(sorted({c.pressure_bar for c in fit.per_curve}))
        markers = {0: "o", 1: "v", 2: "^"}
        lines: dict[str, list] = {"measured": [], "fitted": [], "residuals": []}
        for col, (title, which) in enumerate(groups):
            a, ar = axes[0, col], axes[1, col]
            for c, (m, p, idx, _) in zip(fit.per_curve, fit.curves()):
                if m not in which:
                    continue
                lines["measured"] += a.plot(z_mm[idx], force[idx], markers[m], ms=ms,
                                            color=colour[c.pressure_bar], alpha=0.6, label=None)
                # the model over the curve's own stroke: no extrapolation past the data
                z = np.linspace(z_mm[idx].min(), z_mm[idx].max(), 200) * 1e-3
                p_gauge = np.full_like(z, p)
                model = (fit.muscle.pair_force(p_gauge, z) if m == 0
                         else fit.muscle.single_force(m, p_gauge, z))
                label = f"{c.pressure_bar:.3g} bar" if m in (0, 1) else None
                lines["fitted"] += a.plot(z * 1e3, model, "-", color=colour[c.pressure_bar],
                                          label=label, **style)
                lines["residuals"] += ar.plot(z_mm[idx], force[idx] - fit.fitted_force[idx],
                                              markers[m], ms=0.8 * ms,
                                              color=colour[c.pressure_bar], alpha=0.6)
            a.set_title(title)
            a.set_ylabel("force [N]")
            ar.axhline(0.0, color="k", lw=0.6)
            ar.set_ylabel("measured − fit [N]")
            ar.set_xlabel("displacement z [mm]")
        legend = axes[0, 0].legend(fontsize="small", ncols=2, title="gauge pressure")
        if ax is None:
            fig.suptitle(f"Muscle model '{fit.model.name}': max relative error "
                         f"{100 * fit.max_relative_error:.2f} %")
    return PamPlot(fig.figure, tuple(axes.ravel()), lines=lines, legend=legend)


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

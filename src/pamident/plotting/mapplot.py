"""Figure of a pressure map of the inverse muscle model (paper Fig. 4).

:func:`pressure_map_plot` draws what :meth:`pamident.seat.pressure_map.PressureMap.plot`
and ``pamident.plotting.figures.fig4_pressure_maps`` show: filled contours of the
pressures pm1 and pm2 over displacement and demanded force, one shared colour scale, and
the saturated or fully contracted cells hatched behind a white outline.
"""

from __future__ import annotations

from pamident.plotting.style import PamPlot, new_figure, styled
from pamident.units import BAR

__all__ = ["pressure_map_plot"]


def pressure_map_plot(pmap, *, ax=None, gauge: bool = False, cmap: str = "viridis",
                      levels: int = 16, **style) -> PamPlot:
    """Filled contours of pm1 and pm2 over (z, F), saturated cells hatched (paper Fig. 4).

    Parameters
    ----------
    pmap : pamident.seat.pressure_map.PressureMap
        The map.
    ax : sequence of 2 matplotlib.axes.Axes, optional
        Axes for muscle 1 and muscle 2 (a new figure otherwise; its title then states
        the saturation limit and the set level).
    gauge : bool
        Show gauge pressure p − p0 instead of the absolute model pressure (which is
        numerically the Eq. 6 command in V and the delivered gauge pressure in bar).
    cmap : str
        Colour map of the pressure.
    levels : int
        About how many contour levels (chosen at round pressures).
    **style
        Passed to the pressure contours (``alpha`` ...).

    Returns
    -------
    PamPlot
        Axes: muscle 1, muscle 2, the colour bar. ``lines``: ``contours`` (the two
        filled contour sets), ``saturated`` (hatching and outlines).
    """
    from matplotlib.ticker import MaxNLocator

    zmm = pmap.z * 1e3
    ps = [pmap.pressure(i, gauge=gauge) / BAR for i in (1, 2)]
    top = max(float(p.max()) for p in ps)
    bottom = min(float(p.min()) for p in ps)
    ticks = MaxNLocator(levels).tick_values(bottom, top if top > bottom else bottom + 1e-3)
    with styled():
        fig, axes = new_figure(1, 2, ax=ax, figsize=(10.0, 4.2), sharey=True)
        contours, saturated = [], []
        for k, (a, p) in enumerate(zip(axes, ps), start=1):
            contours.append(a.contourf(zmm, pmap.force, p, levels=ticks, cmap=cmap, **style))
            sat = getattr(pmap, f"saturated{k}") | getattr(pmap, f"infeasible{k}")
            if sat.any():
                saturated.append(a.contourf(zmm, pmap.force, sat.astype(float),
                                            levels=[0.5, 1.5], colors="none", hatches=["///"]))
                saturated.append(a.contour(zmm, pmap.force, sat.astype(float), levels=[0.5],
                                           colors="w", linewidths=0.8))
            a.set_title(f"p_m{k}: muscle {k} at l_m0 {'−' if k == 1 else '+'} z")
            a.set_xlabel("displacement z [mm]")
            a.grid(False)  # the contours carry the information; a grid only hides them
        axes[0].set_ylabel("active force F_ax [N]")
        what = "gauge" if gauge else "absolute (= Eq. 6 command in V)"
        bar = fig.colorbar(contours[-1], ax=list(axes), label=f"pressure [bar, {what}]")
        if ax is None:
            sl = pmap.set_level
            fig.suptitle(f"Inverse muscle model; hatched: saturated (> "
                         f"{pmap.valve.p_max_gauge / BAR:g} bar) or fully contracted; set level "
                         f"{sl['delivered_gauge_bar']:.3f} bar gauge at F = 0", fontsize="medium")
    return PamPlot(fig, (*axes, bar.ax), lines={"contours": contours, "saturated": saturated})

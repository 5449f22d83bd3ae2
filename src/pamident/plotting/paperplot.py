"""Figures of the paper's claims and of the calibration of what it leaves open.

Each function has the form ``f(data, *, ax=None, **style) -> PamPlot`` (see
:mod:`pamident.plotting.style`); ``Ledger.plot`` (:class:`pamident.paper.claims.Ledger`)
calls :func:`claims_plot`, notebook 08 the others, and
:func:`pamident.plotting.figures.calibration_physics` lays :func:`mounting_plot` and
:func:`buffer_plot` out side by side.

==================================  ====================================================
function                            draws
==================================  ====================================================
:func:`claims_plot`                 the ledger at a glance: one row per claim, by verdict
:func:`calibration_history_plot`    the loss of every point the calibration evaluated
:func:`ka2_plot`                    rms travel against ka2, linearised and simulated
:func:`mounting_plot`               the stretched muscle's pull against the ideal bound
:func:`buffer_plot`                 end-stop buffer force against penetration
==================================  ====================================================
"""

from __future__ import annotations

import numpy as np

from pamident.errors import UsageError
from pamident.plotting.style import PamPlot, new_figure, styled

__all__ = ["VERDICT_COLORS", "claims_plot", "calibration_history_plot", "ka2_plot",
           "mounting_plot", "buffer_plot"]

#: Colour of each verdict of the claims ledger.
VERDICT_COLORS = {"reproduced": "#1b7f3b", "partly": "#e08214", "not": "#b00020"}
#: Colours of the two cases each calibration figure compares: as before the calibration
#: (muscles at rest length, linear buffers, valve lag) and as calibrated (or instantaneous).
_BEFORE, _AFTER, _THIRD = "#c62828", "#1f5fa8", "#2e7d32"


def _clip(text: str, width: int) -> str:
    text = str(text)
    return text if len(text) <= width else text[: width - 1] + "…"


def claims_plot(table, *, ax=None, width: int = 78, **style) -> PamPlot:
    """The claims ledger at a glance: one row per claim, coloured by its verdict.

    Parameters
    ----------
    table : pandas.DataFrame
        :meth:`pamident.paper.claims.Ledger.to_frame` (index claim id; columns ``paper``,
        ``pamident``, ``verdict``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    width : int
        Characters of the measured value shown per row.
    **style
        Passed to the row texts (``fontsize`` …).

    Returns
    -------
    PamPlot
        ``lines["badges"]``: one patch per claim.
    """
    for col in ("paper", "pamident", "verdict"):
        if col not in getattr(table, "columns", ()):
            raise UsageError(f"claims_plot: table lacks column {col!r}")
    import matplotlib.patches as mpatches

    n = len(table)
    text = {"fontsize": 7, **style}
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(11.0, 0.26 * n + 0.9))
        badges = []
        for k, (cid, row) in enumerate(table.iterrows()):
            y = n - 1 - k
            color = VERDICT_COLORS.get(str(row["verdict"]), "0.5")
            badges.append(ax.add_patch(mpatches.Rectangle((0.0, y - 0.4), 0.11, 0.8,
                                                          color=color, lw=0)))
            ax.text(0.055, y, str(row["verdict"]), ha="center", va="center", color="w",
                    fontweight="bold", **text)
            ax.text(0.12, y, f"{cid}", ha="left", va="center", fontweight="bold",
                    **{**text, "fontsize": text["fontsize"] + 0.5})
            ax.text(0.34, y, f"paper: {_clip(row['paper'], 34)}", ha="left", va="center", **text)
            ax.text(0.56, y, _clip(row["pamident"], width), ha="left", va="center",
                    color="0.25", **text)
        ax.set_xlim(0, 1.0)
        ax.set_ylim(-0.6, n - 0.4)
        ax.axis("off")
        counts = table["verdict"].value_counts()
        ax.set_title("The paper's claims on the simulated seat: "
                     + ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICT_COLORS), loc="left")
    return PamPlot(fig, (ax,), lines={"badges": badges})


def calibration_history_plot(history, *, ax=None, **style) -> PamPlot:
    """Loss of every point the calibration evaluated, stage by stage.

    Parameters
    ----------
    history : sequence of dict
        ``CalibrationResult.history`` (or the histories of a record's stages, one after
        the other): ``stage`` and ``loss`` per evaluation, in order. A stage named
        ``screen`` is drawn grey; the adopted optimum is the best point of the last stage.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    **style
        Passed to the markers (``ms`` …).

    Returns
    -------
    PamPlot
        ``lines``: one list per stage (markers and the running minimum), and ``best``.
    """
    if not history:
        raise UsageError("calibration_history_plot needs the evaluated points")
    marker = {"ms": 3, **style}
    k = np.arange(1, len(history) + 1)
    loss = np.array([h["loss"] for h in history], dtype=float)
    stage = np.array([str(h.get("stage", "local")) for h in history])
    stages = list(dict.fromkeys(stage))
    names = {"screen": "Sobol screen", "local": "Nelder–Mead"}
    colors = iter([_AFTER, _THIRD, "#6a3d9a", "#e08214"])
    lines: dict = {}
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(7.5, 3.2))
        for name in stages:
            sel = np.flatnonzero(stage == name)
            color = "0.6" if name == "screen" else next(colors, "0.3")
            lines[name] = ax.semilogy(k[sel], loss[sel], "o", color=color,
                                      label=names.get(name, name), **marker)
            if name != "screen":
                lines[name] += ax.semilogy(k[sel], np.minimum.accumulate(loss[sel]),
                                           color=color, lw=1.0)
        last = np.flatnonzero(stage == stages[-1])
        best = last[np.argmin(loss[last])]
        lines["best"] = ax.plot(k[best], loss[best], "*", ms=12, color=_BEFORE,
                                label=f"adopted optimum (loss {loss[best]:.3g})")
        ax.set_xlabel("evaluation")
        ax.set_ylabel("loss [-]")
        ax.set_title("Calibration: loss of every evaluated seat (line: best so far)", loc="left")
        legend = ax.legend(loc="upper right", fontsize=7)
    return PamPlot(fig, (ax,), lines=lines, legend=legend)


def ka2_plot(linear, *, ax=None, simulated=None, mark: float | None = 900.0, **style) -> PamPlot:
    """Why ka2 does or does not limit the travel: rms travel against ka2.

    Parameters
    ----------
    linear : mapping
        ``{(class, tau_s): DataFrame}`` from :func:`pamident.paper.ka2.linear_travel`
        (index ka2, column ``z_rms_mm``).
    ax : sequence of matplotlib.axes.Axes, optional
        One axes per class (a new figure otherwise).
    simulated : pandas.DataFrame, optional
        :func:`pamident.paper.ka2.ka2_sweep` (index class, tau_s, ka2), drawn as markers.
    mark : float, optional
        A ka2 to mark (the paper's 900 N/m).
    **style
        Passed to the lines of the linearised seat (``lw`` …).

    Returns
    -------
    PamPlot
        ``lines``: one list per class; a legend below the panels on a figure of its own.
    """
    classes = list(dict.fromkeys(c for c, _ in linear))
    if not classes:
        raise UsageError("ka2_plot needs at least one (class, tau) table")
    kw = {"lw": 1.2, **style}
    lines: dict = {}
    with styled():
        fig, axes = new_figure(1, len(classes), ax=ax, figsize=(5.0 * len(classes), 3.9))
        for a, cls in zip(axes, classes):
            lines[cls] = []
            for (c, tau), table in linear.items():
                if c != cls:
                    continue
                color = _BEFORE if tau > 0 else _THIRD
                name = f"valve lag {1e3 * tau:g} ms" if tau > 0 else "instantaneous valve"
                lines[cls] += a.plot(table.index, table["z_rms_mm"], color=color,
                                     label=f"linearised, {name}", **kw)
                if simulated is not None:
                    try:
                        sim = simulated.xs((cls, tau), level=("class", "tau_s"))
                    except KeyError:
                        continue
                    lines[cls] += a.plot(sim.index, sim["z_rms_mm"], "o", color=color, ms=5,
                                         label=f"simulated, {name}")
            if mark is not None:
                lines[cls].append(a.axvline(mark, color="0.5", ls=":", lw=0.8,
                                            label=f"paper's ka2 = {mark:g} N/m"))
            a.set_xlabel("ka2 [N/m]")
            a.set_ylabel("rms travel z [mm]")
            a.set_title(f"{cls}: travel against the displacement gain", loc="left")
        handles, labels = axes[0].get_legend_handles_labels()
        legend = (fig.legend(handles, labels, loc="outside lower center", ncols=3, frameon=False)
                  if ax is None else axes[0].legend(fontsize=7))
    return PamPlot(fig, tuple(axes), lines=lines, legend=legend)


def mounting_plot(muscle, *, ax=None, mounting=None, stroke: float = 0.022, **style) -> PamPlot:
    """The stretched muscle's pull at full pressure against the ideal McKibben bound.

    Parameters
    ----------
    muscle : pamident.muscle.models.Muscle
        Force law (its βm gives the ideal bound,
        :func:`pamident.paper.calibration.ideal_mckibben_gain`).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    mounting : pamident.seat.mounting.Mounting, optional
        The calibrated mounting (default: the default seat's), drawn against the muscles
        mounted at their rest length.
    stroke : float
        |z| range shown [m].
    **style
        Passed to the model curves (``lw`` …).

    Returns
    -------
    PamPlot
        ``lines``: ``rest`` and ``mounted``, each the model curve and its bound.
    """
    from pamident.paper.calibration import ideal_mckibben_gain
    from pamident.seat.airpower import braid_angle_of
    from pamident.seat.mounting import Mounting

    mounting = mounting if mounting is not None else Mounting()
    geom = muscle.geometry
    beta = braid_angle_of(muscle)
    z = np.linspace(-stroke, stroke, 401)
    kw = {"lw": 1.4, **style}
    lines = {}
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(5.5, 3.6))
        for key, m, color, name in (
                ("rest", Mounting(contraction=0.0), _BEFORE, "at rest length (ε0 = 0)"),
                ("mounted", mounting, _AFTER, f"pre-contracted, ε0 = {mounting.contraction:.3g}")):
            _, l2 = m.lengths(muscle, z)
            lines[key] = ax.plot(1e3 * z, muscle.force(geom.p_max, l2), color=color,
                                 label=f"model, {name}", **kw)
            lines[key] += ax.plot(1e3 * z, geom.p_max_gauge * ideal_mckibben_gain(l2, geom, beta),
                                  color=color, ls="--", lw=1.0, label="ideal McKibben bound")
        ax.set_xlabel("z [mm] (muscle 2 at lc + z)")
        ax.set_ylabel(f"tension at {geom.p_max_gauge / 1e5:g} bar [N]")
        ax.set_title("Mounting: the stretched muscle against the physical bound", loc="left")
        legend = ax.legend(loc="upper left", fontsize=7)
    return PamPlot(fig, (ax,), lines=lines, legend=legend)


def buffer_plot(passive, *, ax=None, reference=None, penetration: float | None = None,
                **style) -> PamPlot:
    """End-stop buffer force against penetration beyond the free stroke.

    Parameters
    ----------
    passive : pamident.seat.passive.PassiveParams
        The buffer law to show (the calibrated one).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (a new figure otherwise).
    reference : pamident.seat.passive.PassiveParams, optional
        A second law to compare with (the linear buffers before the calibration).
    penetration : float, optional
        A penetration to mark [m] (the deepest of a run).
    **style
        Passed to the curves (``lw`` …).

    Returns
    -------
    PamPlot
        ``lines``: ``buffer``, ``reference``, ``penetration``.
    """
    top = max(passive.zb * 0.25, 0.006)
    pen = np.linspace(0.0, top, 200)
    kw = {"lw": 1.4, **style}
    lines: dict[str, list] = {"buffer": [], "reference": [], "penetration": []}
    with styled():
        fig, (ax,) = new_figure(ax=ax, figsize=(5.5, 3.6))
        for key, p, color in (("reference", reference, _BEFORE), ("buffer", passive, _AFTER)):
            if p is None:
                continue
            name = "progressive" if p.kb3 > 0 else "linear"
            lines[key] += ax.plot(1e3 * pen, 1e-3 * (p.kb * pen + p.kb3 * pen**3), color=color,
                                  label=f"{name}: kb {p.kb:.3g} N/m, kb3 {p.kb3:.3g} N/m³", **kw)
        if penetration is not None and penetration > 0:
            lines["penetration"].append(ax.axvline(
                1e3 * penetration, color="0.4", ls=":", lw=1.0,
                label=f"deepest penetration, {1e3 * penetration:.2g} mm"))
        ax.set_xlabel("penetration |z| − zb [mm]")
        ax.set_ylabel("buffer force [kN]")
        ax.set_title("End-stop buffers: force beyond the free stroke", loc="left")
        legend = ax.legend(loc="upper left", fontsize=7)
    return PamPlot(fig, (ax,), lines=lines, legend=legend)

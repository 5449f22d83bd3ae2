"""Figures of the design studies (:mod:`pamident.design`): Pareto fronts of comfort
against travel and air power, the bands of a Monte Carlo, and how tuned gains move with
a seat parameter."""

from __future__ import annotations

import numpy as np

from pamident.plotting.style import CLASS_COLORS, PamPlot, new_figure, styled

__all__ = ["pareto_plot", "band_plot", "sensitivity_plot"]

_MARKS = {"tuned": {"marker": "*", "s": 140, "edgecolor": "k", "zorder": 5},
          "paper 600/900": {"marker": "D", "s": 55, "facecolor": "none", "zorder": 5}}


def _class_color(name: str, index: int) -> str:
    return CLASS_COLORS.get(name, f"C{index % 10}")


def pareto_plot(data, *, ax=None, marks=None, **style) -> PamPlot:
    """SEAT against max |z| and against peak air power, per excitation class, with the
    Pareto front of the three (all minimised) drawn as a line.

    Parameters
    ----------
    data : pandas.DataFrame
        Rows of a sweep or a tuning (``excitation``, ``seat``, ``max_abs_z_mm``,
        ``peak_air_power_W``).
    ax : sequence of two matplotlib Axes, optional
        Draw there instead of a new figure.
    marks : dict of str to list of dict, optional
        Rows to mark, by label (``"tuned"``, ``"paper 600/900"``).
    **style
        Passed to ``Axes.scatter`` of the rows (``s``, ``alpha`` ...).

    Returns
    -------
    PamPlot
        ``lines["points"]``, ``lines["front"]`` and one group per mark.
    """
    from pamident.design.sweep import pareto_front

    style.setdefault("s", 14)
    style.setdefault("alpha", 0.45)
    groups: dict[str, list] = {"points": [], "front": []}
    with styled():
        fig, axes = new_figure(1, 2, ax=ax, figsize=(10.5, 4.2))
        classes = list(dict.fromkeys(data["excitation"]))
        for i, name in enumerate(classes):
            rows = data[data["excitation"] == name]
            color = _class_color(name, i)
            front = pareto_front(rows)
            for axis, x in zip(axes, ("max_abs_z_mm", "peak_air_power_W")):
                groups["points"].append(axis.scatter(rows[x], rows["seat"], color=color,
                                                     label=name if axis is axes[0] else None,
                                                     **style))
                on = rows[front].sort_values(x)
                # the 2-D front of this panel (the 3-objective front projected may zig-zag)
                best: np.ndarray | list = (np.minimum.accumulate(on["seat"].to_numpy())
                                           if len(on) else [])
                keep = on[on["seat"].to_numpy() <= best] if len(on) else on
                groups["front"] += axis.plot(keep[x], keep["seat"], "-", color=color, lw=1.4)
        for label, rows in (marks or {}).items():
            kw = dict(_MARKS.get(label, {"marker": "o", "s": 60, "zorder": 5}))
            for j, row in enumerate(rows):
                i = classes.index(row["excitation"]) if row["excitation"] in classes else j
                color = _class_color(row["excitation"], i)
                for axis, x in zip(axes, ("max_abs_z_mm", "peak_air_power_W")):
                    face = kw.get("facecolor", color)
                    art = axis.scatter([row[x]], [row["seat"]], color=color,
                                       label=label if (axis is axes[0] and j == 0) else None,
                                       **{**kw, "facecolor": face})
                    groups.setdefault(label, []).append(art)
        axes[0].set_xlabel("max |z| [mm]")
        axes[1].set_xlabel("peak air power (1 s mean) [W]")
        for axis in axes:
            axis.set_ylabel("SEAT [-]")
        legend = axes[0].legend(loc="best")
        axes[0].set_title("comfort against travel (lines: Pareto front)")
        axes[1].set_title("comfort against air power")
    return PamPlot(fig, tuple(axes), groups, legend)


def band_plot(bands, *, ax=None, **style) -> PamPlot:
    """Median and 5–95 % band of SEAT and max |z| per class and gains (a Monte Carlo).

    Parameters
    ----------
    bands : pandas.DataFrame
        :meth:`pamident.design.robustness.RobustnessResult.bands` (index (excitation,
        gains); columns ``seat_q05`` … ``max_abs_z_mm_q95``).
    ax : sequence of two matplotlib Axes, optional
        Draw there.
    **style
        Passed to ``Axes.errorbar`` (``capsize``, ``ms`` ...).

    Returns
    -------
    PamPlot
        ``lines[<gains label>]``: the error bars of each gains.
    """
    style.setdefault("capsize", 4)
    style.setdefault("fmt", "o")
    frame = bands.reset_index()
    classes = list(dict.fromkeys(frame["excitation"]))
    labels = list(dict.fromkeys(frame["gains"]))
    groups: dict[str, list] = {}
    with styled():
        fig, axes = new_figure(1, 2, ax=ax, figsize=(10.5, 3.8))
        width = 0.6 / max(len(labels), 1)
        for j, label in enumerate(labels):
            sub = frame[frame["gains"] == label].set_index("excitation").reindex(classes)
            x = np.arange(len(classes)) + (j - (len(labels) - 1) / 2) * width
            for axis, metric in zip(axes, ("seat", "max_abs_z_mm")):
                mid = sub[f"{metric}_q50"].to_numpy()
                err = np.vstack([mid - sub[f"{metric}_q05"].to_numpy(),
                                 sub[f"{metric}_q95"].to_numpy() - mid])
                art = axis.errorbar(x, mid, yerr=err, color=f"C{j}",
                                    label=label if axis is axes[0] else None, **style)
                groups.setdefault(label, []).append(art)
        for axis, ylabel in zip(axes, ("SEAT [-]", "max |z| [mm]")):
            axis.set_xticks(np.arange(len(classes)), classes)
            axis.set_ylabel(ylabel)
        axes[0].set_title("median and 5–95 % band over the parameter draws")
        legend = axes[0].legend(loc="best")
    return PamPlot(fig, tuple(axes), groups, legend)


def sensitivity_plot(table, *, x: str | None = None, ax=None, xlabel: str | None = None,
                     **style) -> PamPlot:
    """Tuned ka1, ka2 and their SEAT against a seat parameter, per class.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per value of ``x`` and class: ``excitation``, ``x``, ``ka1``, ``ka2``,
        ``seat``.
    x : str, optional
        The parameter's column (default: the one column besides those).
    ax : sequence of three matplotlib Axes, optional
        Draw there.
    xlabel : str, optional
        Label of the x axis (default ``x``).
    **style
        Passed to ``Axes.plot`` (``marker``, ``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines[<class>]``.
    """
    if x is None:
        others = [c for c in table.columns if c not in ("excitation", "ka1", "ka2", "seat")]
        if len(others) != 1:
            from pamident.errors import UsageError

            raise UsageError(f"say which column is the parameter (x=...): {others}")
        x = others[0]
    style.setdefault("marker", "o")
    groups: dict[str, list] = {}
    with styled():
        fig, axes = new_figure(1, 3, ax=ax, figsize=(12, 3.6))
        for i, name in enumerate(dict.fromkeys(table["excitation"])):
            rows = table[table["excitation"] == name].sort_values(x)
            for axis, col in zip(axes, ("ka1", "ka2", "seat")):
                groups.setdefault(name, []).extend(
                    axis.plot(rows[x], rows[col], color=_class_color(name, i), label=name,
                              **style))
        for axis, (_col, ylabel) in zip(axes, (("ka1", "tuned ka1 [N·s/m]"),
                                              ("ka2", "tuned ka2 [N/m]"),
                                              ("seat", "SEAT at the tuned gains [-]"))):
            axis.set_xlabel(xlabel or x)
            axis.set_ylabel(ylabel)
        for axis, paper in ((axes[0], 600.0), (axes[1], 900.0)):
            axis.axhline(paper, color="k", ls=":", lw=0.8)
            axis.annotate(f"paper {paper:g}", (0.01, paper), xycoords=("axes fraction", "data"),
                          va="bottom", fontsize=7)
        legend = axes[2].legend(loc="best")
    return PamPlot(fig, tuple(axes), groups, legend)

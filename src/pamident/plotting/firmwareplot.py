"""Figures of the controller's arithmetic (notebook 09): the firmware variants against the
float64 model and the cRIO, and what the lookup table's resolution costs."""

from __future__ import annotations

import numpy as np

from pamident.plotting.style import PamPlot, new_figure, styled

__all__ = ["arithmetic_plot", "resolution_plot"]

#: Bar colour per compared controller arithmetic, in table order.
_COLORS = ("#1f5fa8", "#6a9fd8", "#c62828")


def arithmetic_plot(table, *, ax=None, profile_rate_hz: float = 1000.0,
                    flash_limit: int = 32 * 1024, **style) -> PamPlot:
    """Four bar panels: pressure error, flash, cycles per step and maximum loop rate.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`pamident.firmware.study.comparison`: one row per arithmetic (``expf``,
        ``table`` firmware, the cRIO) with ``max_error_mbar``, ``rms_error_mbar``,
        ``flash_bytes``, ``cycles_per_step``, ``max_loop_rate_Hz``.
    ax : sequence of 4 matplotlib.axes.Axes, optional
        Draw there instead of a new figure.
    profile_rate_hz : float
        The atmega328p profile's loop rate [Hz], drawn as a line on the rate panel.
    flash_limit : int
        The chip's flash [bytes] (32 KB on the Atmega328p), drawn on the flash panel.
    **style
        Passed to ``Axes.bar``.

    Returns
    -------
    PamPlot
        ``lines`` holds the bars of each panel (``error``, ``flash``, ``cycles``, ``rate``).
    """
    names = list(table.index)
    x = np.arange(len(names))
    colors = [_COLORS[i % len(_COLORS)] for i in range(len(names))]
    w = 0.38
    with styled():
        fig, axes = new_figure(1, 4, ax=ax, figsize=(13, 3.8))
        a_err, a_flash, a_cyc, a_rate = axes
        bars = {"error": [a_err.bar(x - w / 2, table["max_error_mbar"], w, color=colors,
                                    label="max", **style),
                          a_err.bar(x + w / 2, table["rms_error_mbar"], w, color=colors,
                                    alpha=0.45, label="rms", **style)]}
        a_err.set_ylabel("pressure error vs float64 model [mbar]")
        a_err.set_yscale("symlog", linthresh=1.0)
        a_err.legend()
        bars["flash"] = [a_flash.bar(x, table["flash_bytes"].fillna(0), color=colors, **style)]
        a_flash.axhline(flash_limit, color="k", ls=":", lw=0.8,
                        label=f"chip flash ({flash_limit // 1024} KB)")
        a_flash.axhline(16 * 1024, color="#c62828", ls="--", lw=0.8, label="16 KB target")
        a_flash.legend(loc="center right")
        a_flash.set_ylabel("flash [bytes]")
        bars["cycles"] = [a_cyc.bar(x, table["cycles_per_step"].fillna(0), color=colors,
                                    **style)]
        a_cyc.set_ylabel("CPU cycles of the control step (max)")
        bars["rate"] = [a_rate.bar(x, table["max_loop_rate_Hz"], color=colors, **style)]
        a_rate.axhline(profile_rate_hz, color="k", ls="--", lw=0.8,
                       label=f"atmega328p profile ({profile_rate_hz:g} Hz)")
        a_rate.legend(loc="upper left")
        a_rate.set_ylabel("max loop rate [Hz]")
        for a in axes:
            a.set_xticks(x, [n.replace(", ", "\n") for n in names], fontsize=8)
            a.grid(axis="x", visible=False)
        for a, col in ((a_flash, "flash_bytes"), (a_cyc, "cycles_per_step")):
            for xi, val in zip(x, table[col]):
                if not np.isfinite(val):
                    a.text(xi, 0, "n/a", ha="center", va="bottom", fontsize=8)
        if ax is None:
            fig.suptitle("The controller's arithmetic: Atmega328p firmware in simavr (expf, "
                         "table) and the cRIO-9074")
    return PamPlot(fig, tuple(axes), bars, a_err.get_legend())


def resolution_plot(study, *, ax=None, **style) -> PamPlot:
    """Table resolution against accuracy and against what it changes in the seat.

    Parameters
    ----------
    study : pandas.DataFrame
        :func:`pamident.firmware.study.resolution_study`: one row per table grid with
        ``table_bytes``, ``max_code_error``, ``rms_code_error``, ``body_aw_change_pct``.
    ax : sequence of 2 matplotlib.axes.Axes, optional
        Draw there instead of a new figure.
    **style
        Passed to ``Axes.plot``.

    Returns
    -------
    PamPlot
        ``lines["error"]`` (max, rms) and ``lines["seat"]``.
    """
    kb = study["table_bytes"] / 1024
    with styled():
        fig, (a_err, a_seat) = new_figure(1, 2, ax=ax, figsize=(10, 3.8))
        err = (a_err.plot(kb, study["max_code_error"], "o-", label="max", **style)
               + a_err.plot(kb, study["rms_code_error"], "s-", label="rms", **style))
        a_err.set_yscale("log")
        a_err.set_xlabel("table size [KB] (both muscles)")
        a_err.set_ylabel("DAC code error vs float64 model")
        a_err.legend()
        seat = a_seat.plot(kb, study["body_aw_change_pct"], "o-", color="#1b7837", **style)
        a_seat.axhline(0, color="k", lw=0.6)
        a_seat.set_xlabel("table size [KB] (both muscles)")
        a_seat.set_ylabel("body a_w change vs expf firmware [%]")
        for k, name in zip(kb, study.index):
            a_err.annotate(name, (k, study.loc[name, "max_code_error"]), fontsize=7,
                           textcoords="offset points", xytext=(3, 3))
            a_seat.annotate(name, (k, study.loc[name, "body_aw_change_pct"]), fontsize=7,
                            textcoords="offset points", xytext=(3, 3))
        if ax is None:
            fig.suptitle("What the lookup table's resolution costs")
    return PamPlot(fig, (a_err, a_seat), {"error": err, "seat": seat}, a_err.get_legend())

"""Figures of the controller's arithmetic (notebook 09); data in, matplotlib Figure out."""

from __future__ import annotations

import numpy as np

__all__ = ["arithmetic_figure", "resolution_figure"]


def arithmetic_figure(table, profile_rate_hz: float, flash_limit: int = 32 * 1024):
    """Four bar panels: pressure error, flash, cycles per step and max loop rate.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`pamident.firmware.study.comparison`.
    profile_rate_hz : float
        The atmega328p profile's loop rate [Hz], drawn as a line on the rate panel.
    flash_limit : int
        The chip's flash [bytes] (32 KB on the Atmega328p), drawn on the flash panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    names = list(table.index)
    x = np.arange(len(names))
    colors = ["C0", "C1", "C2"][: len(names)]
    fig, ax = plt.subplots(1, 4, figsize=(13, 3.8), layout="constrained")
    w = 0.38
    ax[0].bar(x - w / 2, table["max_error_mbar"], w, color=colors, label="max")
    ax[0].bar(x + w / 2, table["rms_error_mbar"], w, color=colors, alpha=0.45, label="rms")
    ax[0].set_ylabel("pressure error vs float64 model [mbar]")
    ax[0].set_yscale("symlog", linthresh=1.0)
    ax[0].legend(fontsize=8)
    ax[1].bar(x, table["flash_bytes"].fillna(0), color=colors)
    ax[1].axhline(flash_limit, color="k", ls=":", lw=0.8)
    ax[1].axhline(16 * 1024, color="C3", ls="--", lw=0.8)
    ax[1].text(0.02, 16 * 1024, " 16 KB target", color="C3", fontsize=7, va="bottom",
               transform=ax[1].get_yaxis_transform())
    ax[1].set_ylabel("flash [bytes]")
    ax[2].bar(x, table["cycles_per_step"].fillna(0), color=colors)
    ax[2].set_ylabel("CPU cycles of the control step (max)")
    ax[3].bar(x, table["max_loop_rate_Hz"], color=colors)
    ax[3].axhline(profile_rate_hz, color="k", ls="--", lw=0.8)
    ax[3].text(0.02, profile_rate_hz, " atmega328p profile", fontsize=7, va="bottom",
               transform=ax[3].get_yaxis_transform())
    ax[3].set_ylabel("max loop rate [Hz]")
    for a in ax:
        a.set_xticks(x, [n.replace(", ", "\n") for n in names], fontsize=8)
    for a, col in ((ax[1], "flash_bytes"), (ax[2], "cycles_per_step")):
        for xi, val in zip(x, table[col]):
            if not np.isfinite(val):
                a.text(xi, 0, "n/a", ha="center", va="bottom", fontsize=8)
    fig.suptitle("The controller's arithmetic: Atmega328p firmware in simavr (expf, table) "
                 "and the cRIO-9074", fontsize="medium")
    return fig


def resolution_figure(study):
    """Table resolution against accuracy and against what it changes in the seat.

    Parameters
    ----------
    study : pandas.DataFrame
        :func:`pamident.firmware.study.resolution_study`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
    kb = study["table_bytes"] / 1024
    ax[0].plot(kb, study["max_code_error"], "o-", label="max")
    ax[0].plot(kb, study["rms_code_error"], "s-", label="rms")
    ax[0].set_yscale("log")
    ax[0].set_xlabel("table size [KB] (both muscles)")
    ax[0].set_ylabel("DAC code error vs float64 model")
    ax[0].legend(fontsize=8)
    ax[1].plot(kb, study["body_aw_change_pct"], "o-", color="C2")
    ax[1].axhline(0, color="k", lw=0.6)
    ax[1].set_xlabel("table size [KB] (both muscles)")
    ax[1].set_ylabel("body a_w change vs expf firmware [%]")
    for k, name in zip(kb, study.index):
        ax[0].annotate(name, (k, study.loc[name, "max_code_error"]), fontsize=7,
                       textcoords="offset points", xytext=(3, 3))
        ax[1].annotate(name, (k, study.loc[name, "body_aw_change_pct"]), fontsize=7,
                       textcoords="offset points", xytext=(3, 3))
    fig.suptitle("What the lookup table's resolution costs", fontsize="medium")
    return fig

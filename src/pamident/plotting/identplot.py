"""Figure of the dynamic identification: the identified seat simulated against the recording.

:func:`identification_plot`
    A :class:`~pamident.identification.seatfit.SeatIdentification` (or anything with its
    ``series``): measured and simulated body acceleration and displacement over a window,
    the transmissibility Tp = √(G_body/G_platform) of both (and of the validation record
    when there is one), and the simulation error of the body acceleration over the whole
    record (:meth:`pamident.identification.seatfit.SeatIdentification.plot`).

It has the form ``f(data, *, ax=None, **style) -> PamPlot`` and draws in the house style
(:func:`pamident.plotting.style.styled`).
"""

from __future__ import annotations

import numpy as np

from pamident.plotting.style import PamPlot, new_figure, styled

__all__ = ["identification_plot"]

_MEASURED = {"color": "0.2", "lw": 1.0}
_SIMULATED = {"color": "tab:red", "lw": 1.0, "ls": "--"}


def _tp(series, fs: float, body: str):
    from pamident.signals.spectral import transmissibility

    return transmissibility(series["platform_acc"], series[body], fs)


def identification_plot(fit, *, ax=None, window: float = 4.0, **style) -> PamPlot:
    """Measured against simulated channels, the Tp overlay and the simulation error.

    Parameters
    ----------
    fit : SeatIdentification
        The identification (its ``series``: ``time`` [s], ``platform_acc``, ``body_acc``
        [m/s²], ``z`` [m] and the simulated ``body_acc_sim``, ``z_sim``; optionally
        ``validation_series`` of the same form, and ``values["zb"]`` [m] for the bumper
        lines).
    ax : sequence of 4 matplotlib.axes.Axes, optional
        Axes for body acceleration, displacement, Tp and the error (a new 2 × 2 figure
        otherwise).
    window : float
        Length of the time window shown in the first two panels [s] (the middle of the
        record).
    **style
        Passed to the simulated lines (``color``, ``lw`` ...).

    Returns
    -------
    PamPlot
        ``lines``: ``measured``, ``simulated``, ``tp``, ``error``.
    """
    s = fit.series
    t = np.asarray(s["time"], dtype=float)
    mid = 0.5 * (t[0] + t[-1])
    span = (t >= mid - 0.5 * window) & (t <= mid + 0.5 * window)
    sim_style = {**_SIMULATED, **style}
    zb = getattr(fit, "values", {}).get("zb")
    with styled():
        fig, axes = new_figure(2, 2, ax=ax, figsize=(10.0, 6.5))
        a_acc, a_z, a_tp, a_err = axes
        measured = a_acc.plot(t[span], s["body_acc"][span], label="measured", **_MEASURED)
        simulated = a_acc.plot(t[span], s["body_acc_sim"][span], label="identified seat",
                               **sim_style)
        a_acc.set_xlabel("time [s]")
        a_acc.set_ylabel("body acceleration [m/s²]")
        legend = a_acc.legend(loc="upper right")
        measured += a_z.plot(t[span], 1e3 * s["z"][span], **_MEASURED)
        simulated += a_z.plot(t[span], 1e3 * s["z_sim"][span], **sim_style)
        if zb:
            for sign in (1, -1):
                a_z.axhline(sign * 1e3 * zb, color="0.6", lw=0.8, ls=":")
        a_z.set_xlabel("time [s]")
        a_z.set_ylabel("displacement z [mm]")
        tp_lines = []
        records = [("identification", s)]
        other = getattr(fit, "validation_series", None)
        if other:
            records.append(("validation", other))
        for i, (name, series) in enumerate(records):
            ts = np.asarray(series["time"], dtype=float)
            fs_i = 1.0 / float(ts[1] - ts[0])
            meas, sim = _tp(series, fs_i, "body_acc"), _tp(series, fs_i, "body_acc_sim")
            colour = "0.2" if i == 0 else "tab:blue"
            f, m = meas.f[meas.mask], meas.tp[meas.mask]
            tp_lines += a_tp.semilogy(f, m, color=colour, lw=1.2, label=f"{name}: measured")
            tp_lines += a_tp.semilogy(sim.f[sim.mask], sim.tp[sim.mask], color=colour, lw=1.2,
                                      ls="--", label=f"{name}: identified seat")
        a_tp.axhline(1.0, color="0.6", lw=0.8)
        a_tp.set_xlabel("frequency [Hz]")
        a_tp.set_ylabel("Tp [-]")
        a_tp.legend(loc="lower left", fontsize="small")
        error = a_err.plot(t, s["body_acc_sim"] - s["body_acc"], color="tab:red", lw=0.5)
        a_err.set_xlabel("time [s]")
        a_err.set_ylabel("simulated − measured\nbody acceleration [m/s²]")
    return PamPlot(fig, tuple(axes), legend=legend,
                   lines={"measured": measured, "simulated": simulated, "tp": tp_lines,
                          "error": error})

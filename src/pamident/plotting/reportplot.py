"""Figures of a report build (:class:`pamident.report.runner.ReportResult`)."""

from __future__ import annotations

from pamident.plotting.style import PamPlot, new_figure, styled

__all__ = ["timing_plot"]

#: Bar colours of notebooks that ran to the end and of those that failed.
_STATUS_COLORS = {"ok": "#1b7f3b", "failed": "#b00020"}


def timing_plot(result, *, ax=None, **style) -> PamPlot:
    """Wall time of every notebook of a build as horizontal bars, failed ones in red.

    Each bar is labelled with the notebook's number of figures; the title gives the whole
    build's time, which is less than the sum of the bars when notebooks ran in parallel.

    Parameters
    ----------
    result : pamident.report.runner.ReportResult
        The build (or one read back with :func:`pamident.results.load`).
    ax : matplotlib.axes.Axes, optional
        Draw there instead of a new figure.
    **style
        Passed to ``Axes.barh`` (``height``, ``alpha`` ...).

    Returns
    -------
    PamPlot
        ``lines["ok"]`` and ``lines["failed"]`` hold the bars of each status.
    """
    runs = list(result.runs)
    with styled():
        fig, (axis,) = new_figure(ax=ax, figsize=(6.4, 0.45 * len(runs) + 1.4))
        names = [r.name for r in runs][::-1]  # first notebook on top
        seconds = [r.elapsed for r in runs][::-1]
        status = ["ok" if r.ok else "failed" for r in runs][::-1]
        style.setdefault("height", 0.6)
        bars = axis.barh(names, seconds, color=[_STATUS_COLORS[s] for s in status], **style)
        for bar, run in zip(bars, runs[::-1]):
            note = f" {len(run.figures)} fig." if run.ok else f" failed at cell {run.failure.cell}"
            axis.annotate(note, (bar.get_width(), bar.get_y() + bar.get_height() / 2),
                          va="center", fontsize=8)
        axis.set_xlabel("wall time [s]")
        axis.set_xlim(0, 1.25 * max([*seconds, 0.001]))
        axis.grid(axis="y", visible=False)
        axis.set_title(f"{len(runs)} notebooks in {result.elapsed:.1f} s "
                       f"({result.jobs} at a time, cache {'on' if result.cache else 'off'})")
    groups = {s: [b for b, st in zip(bars, status) if st == s] for s in _STATUS_COLORS}
    return PamPlot(fig, (axis,), groups, None)

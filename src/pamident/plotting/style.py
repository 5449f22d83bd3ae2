"""The house style of every pamident figure, and the one handle plots return.

Every plot function of :mod:`pamident.plotting` has the form
``f(data, *, ax=None, **style) -> PamPlot``: it draws into the axes it is given (or a
new figure in :data:`STYLE`) and returns a :class:`PamPlot` holding the figure, its axes,
the named line groups and the legend — the pattern of python-control's ``ControlPlot``.
Colours are fixed per controller (:data:`CONTROLLERS`: Atmega328p blue and CompactRIO
red, as in the paper's Fig. 14) and per excitation class (:data:`CLASS_COLORS`), so
that a reader can tell them apart across pages. The two controllers nearly coincide, so
they differ in line style and width too and are drawn in a fixed order
(:func:`draw_order`): the cRIO wide, solid and light underneath, the Atmega thin, dashed
and dark on top — both stay visible wherever they overlap.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import Any

__all__ = ["STYLE", "CONTROLLERS", "DRAW_ORDER", "CLASS_COLORS", "controller_style",
           "source_label", "draw_order", "styled", "PamPlot", "new_figure"]

#: Matplotlib settings shared by every figure of the report.
STYLE = {
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "legend.framealpha": 0.85,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.0,
}

#: Colour, label, line style and width per controller profile (paper Fig. 14: blue =
#: custom microcontroller, red = CompactRIO).
CONTROLLERS = {
    "atmega328p": {"color": "#0d3b7a", "label": "Atmega328p (custom board)", "ls": "--",
                   "lw": 1.0},
    "crio9074": {"color": "#e57373", "label": "CompactRIO-9074", "ls": "-", "lw": 2.2},
    "passive": {"color": "#555555", "label": "passive (muscles at set level)", "ls": "-",
                "lw": 1.1},
    "ideal": {"color": "#2e7d32", "label": "ideal controller", "ls": "-.", "lw": 1.0},
    "vented": {"color": "#8e24aa", "label": "passive (muscles vented)", "ls": ":", "lw": 1.4},
}
#: Drawing order of the controllers, bottom to top (:func:`draw_order`).
DRAW_ORDER = ("passive", "vented", "crio9074", "atmega328p", "ideal")

#: Colour per excitation class.
CLASS_COLORS = {"EM3": "#6a3d9a", "EM5": "#e08214", "EM6": "#1b7837"}

def controller_style(name: str, index: int = 0) -> dict:
    """Colour, label, line style and width of a controller (a cycle colour for unknown names).

    Parameters
    ----------
    name : str
        Controller profile name.
    index : int
        Position among the plotted controllers (picks the colour of an unknown name).
    """
    if name in CONTROLLERS:
        return dict(CONTROLLERS[name])
    return {"color": f"C{index % 10}", "label": str(name), "ls": "-", "lw": 1.0}


def source_label(label: str, data) -> str:
    """A curve's legend label, marked "RECORDED" when its data are a recording.

    Parameters
    ----------
    label : str
        The controller's label.
    data : object
        What the curve draws; a recording has ``recorded = True``
        (:class:`pamident.report.measured.RecordedRun`).
    """
    return f"{label} — RECORDED" if getattr(data, "recorded", False) else label


def draw_order(names) -> list[str]:
    """Controllers in drawing order, bottom first (:data:`DRAW_ORDER`; unknown names last,
    in the order given).

    Parameters
    ----------
    names : sequence of str
        Controller profile names.
    """
    names = list(names)
    rank = {n: i for i, n in enumerate(DRAW_ORDER)}
    return sorted(names, key=lambda n: (rank.get(n, len(rank)), names.index(n)))


@contextlib.contextmanager
def styled():
    """Context in which figures are created with :data:`STYLE`.

    Only the keys of :data:`STYLE` are restored afterwards. ``plt.rc_context`` restores
    every setting, and so would undo what the first figure of a Jupyter session does on the
    way (the inline backend switches interactive mode on when it loads): every later
    figure of the notebook would then silently not be shown.
    """
    import matplotlib

    # keys are plain strings here (matplotlib checks them when they are set)
    rc: dict[Any, Any] = matplotlib.rcParams
    saved = {k: rc[k] for k in STYLE}
    rc.update(STYLE)
    try:
        yield
    finally:
        rc.update(saved)


@dataclass
class PamPlot:
    """What a pamident plot function returns: the figure and what was drawn on it.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    axes : tuple of matplotlib.axes.Axes
        Its axes in drawing order (as ``figure.axes``).
    lines : dict
        Named groups of artists (``{"fitted": [Line2D, ...]}``), for restyling.
    legend : matplotlib.legend.Legend or None
        The main legend, if any.

    Attribute access not defined here falls through to the figure, so a ``PamPlot``
    can be used where a ``Figure`` is expected (``p.savefig(...)``, ``p.suptitle(...)``).
    """

    figure: Any
    axes: tuple = ()
    lines: dict = field(default_factory=dict)
    legend: Any = None

    def __post_init__(self):
        if not self.axes:
            self.axes = tuple(self.figure.axes)

    def __getattr__(self, name: str):
        # only called for names not found normally: delegate to the figure
        if name in ("figure", "axes", "lines", "legend"):
            raise AttributeError(name)
        return getattr(self.figure, name)

    def close(self) -> None:
        """Release the figure (``matplotlib.pyplot.close``)."""
        import matplotlib.pyplot as plt

        plt.close(self.figure)


def new_figure(nrows: int = 1, ncols: int = 1, *, ax=None, figsize=None, **kw):
    """Figure and flat axes list for a plot function, honouring an ``ax`` argument.

    Parameters
    ----------
    nrows, ncols : int
        Grid of axes to create when ``ax`` is None.
    ax : matplotlib.axes.Axes or sequence of Axes, optional
        Draw there instead (must hold ``nrows * ncols`` axes).
    figsize : tuple of float, optional
        Size of a new figure [inch].
    **kw
        Passed to ``matplotlib.pyplot.subplots`` (``sharex=True`` ...).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : list of matplotlib.axes.Axes
    """
    import numpy as np

    if ax is not None:
        axes = list(np.ravel(np.asarray(ax, dtype=object)))
        if len(axes) != nrows * ncols:
            from pamident.errors import UsageError

            raise UsageError(f"this plot needs {nrows * ncols} axes, got {len(axes)}")
        return axes[0].figure, axes
    import matplotlib.pyplot as plt

    kw.setdefault("constrained_layout", True)
    # call inside ``with styled():`` — rcParams apply to artists when they are created,
    # so the whole drawing, not only the figure, must happen in the style
    fig, grid = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False, **kw)
    return fig, list(grid.ravel())

"""Plotting: the house style and every figure (matplotlib is imported here only)."""

from pamident._lazy import attach

_EXPORTS = {
    "PamPlot": "style",
    "STYLE": "style",
    "CONTROLLERS": "style",
    "CLASS_COLORS": "style",
    "controller_style": "style",
    "styled": "style",
    "new_figure": "style",
    "force_data_plot": "fitplot",
    "muscle_fit_plot": "fitplot",
    "passive_fit_plot": "fitplot",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

"""Plotting: the house style and every figure (matplotlib is imported here only).

``style`` (the look, :class:`~pamident.plotting.style.PamPlot`), one module per kind of data — ``specplot``
(spectra, transmissibility, analyses), ``timeplot`` (excitation records, simulations),
``mapplot`` (pressure maps) — and ``figures``, the paper's figures laid out from those.
"""

from pamident._lazy import attach

_EXPORTS = {
    "PamPlot": "style",
    "STYLE": "style",
    "CONTROLLERS": "style",
    "CLASS_COLORS": "style",
    "controller_style": "style",
    "styled": "style",
    "new_figure": "style",
    "spectrum_plot": "specplot",
    "tp_plot": "specplot",
    "transmissibility_plot": "specplot",
    "analysis_plot": "specplot",
    "excitation_history_plot": "timeplot",
    "excitation_psd_plot": "timeplot",
    "excitation_plot": "timeplot",
    "simulation_plot": "timeplot",
    "histories_plot": "timeplot",
    "pressure_map_plot": "mapplot",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

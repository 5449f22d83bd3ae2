"""Plotting: the house style and every figure (matplotlib is imported here only).

``style`` (the look, :class:`~pamident.plotting.style.PamPlot`), one module per kind of
data — ``fitplot`` (force tests and fits), ``specplot`` (spectra, transmissibility,
analyses), ``timeplot`` (excitation records, simulations), ``mapplot`` (pressure maps),
``firmwareplot`` (the controller's arithmetic), ``identplot`` (the dynamic
identification), ``reportplot`` (report builds), ``paperplot`` (the paper's claims and
the calibration) — and ``figures``, the paper's figures laid out from those."""

from pamident._lazy import attach

_EXPORTS = {
    "pareto_plot": "designplot",
    "band_plot": "designplot",
    "sensitivity_plot": "designplot",
    "PAPER_TABLE1": "figures",
    "fig2_passive": "figures",
    "fig3_active": "figures",
    "model_errors": "figures",
    "fig4_pressure_maps": "figures",
    "fig13_excitations": "figures",
    "fig14_time_histories": "figures",
    "spectra_of": "figures",
    "fig15_spectra": "figures",
    "model_vs_measurement": "figures",
    "gain_map": "figures",
    "what_if": "figures",
    "calibration_physics": "figures",
    "table1_controllers": "figures",
    "arithmetic_plot": "firmwareplot",
    "resolution_plot": "firmwareplot",
    "force_data_plot": "fitplot",
    "muscle_fit_plot": "fitplot",
    "passive_fit_plot": "fitplot",
    "identification_plot": "identplot",
    "pressure_map_plot": "mapplot",
    "VERDICT_COLORS": "paperplot",
    "claims_plot": "paperplot",
    "calibration_history_plot": "paperplot",
    "ka2_plot": "paperplot",
    "mounting_plot": "paperplot",
    "buffer_plot": "paperplot",
    "timing_plot": "reportplot",
    "spectrum_plot": "specplot",
    "tp_plot": "specplot",
    "transmissibility_plot": "specplot",
    "analysis_plot": "specplot",
    "shade_band": "specplot",
    "limit_to_band": "specplot",
    "STYLE": "style",
    "CONTROLLERS": "style",
    "DRAW_ORDER": "style",
    "CLASS_COLORS": "style",
    "controller_style": "style",
    "source_label": "style",
    "draw_order": "style",
    "styled": "style",
    "PamPlot": "style",
    "new_figure": "style",
    "excitation_history_plot": "timeplot",
    "excitation_psd_plot": "timeplot",
    "excitation_plot": "timeplot",
    "simulation_plot": "timeplot",
    "histories_plot": "timeplot",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

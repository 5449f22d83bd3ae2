"""Plotting: the house style and every figure (matplotlib lives here only)."""

from pamident._lazy import attach

_EXPORTS = {
    "STYLE": "figures",
    "CONTROLLERS": "figures",
    "CLASS_COLORS": "figures",
    "PAPER_TABLE1": "figures",
    "controller_style": "figures",
    "styled": "figures",
    "fig2_passive": "figures",
    "fig3_active": "figures",
    "model_errors": "figures",
    "fig4_pressure_maps": "figures",
    "fig13_excitations": "figures",
    "fig14_time_histories": "figures",
    "spectra_of": "figures",
    "fig15_spectra": "figures",
    "gain_map": "figures",
    "what_if": "figures",
    "table1_controllers": "figures",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

"""Identification of model parameters from measurements: the muscle and passive fits."""

from pamident._lazy import attach

_EXPORTS = {
    "PRIOR_ORDER": "muscle",
    "PRIOR_REASONS": "muscle",
    "ERRORS": "muscle",
    "LOSSES": "muscle",
    "Combination": "muscle",
    "COMBINATIONS": "muscle",
    "CurveError": "muscle",
    "Identifiability": "muscle",
    "FitSettings": "muscle",
    "MuscleFit": "muscle",
    "fit_muscle": "muscle",
    "compare_models": "muscle",
    "LINEAR": "passive",
    "NONLINEAR": "passive",
    "PARAMS": "passive",
    "BUMPER": "passive",
    "UNITS": "passive",
    "DESCRIPTIONS": "passive",
    "design_matrix": "passive",
    "PassiveFit": "passive",
    "fit_passive": "passive",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

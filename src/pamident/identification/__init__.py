"""Identification of model parameters from measurements: the muscle and passive fits.

One subpackage by concept, shared by both fits (``docs/identification.md``):
``problem`` (the residuals), ``multistart`` (screened starts and local fits),
``identifiability`` (what the data determine, the verdict in words), ``uncertainty``
(covariance, delta method, guarded confidence intervals), ``result`` (one
:class:`FitResult` with one vocabulary), and the two front ends ``muscle``
(:func:`fit_muscle`, :func:`compare_models`) and ``passive`` (:func:`fit_passive`).
"""

from pamident._lazy import attach

_EXPORTS = {
    "fit_muscle": "muscle",
    "compare_models": "muscle",
    "MuscleFit": "muscle",
    "FitSettings": "muscle",
    "fit_passive": "passive",
    "PassiveFit": "passive",
    "LINEAR": "passive",
    "NONLINEAR": "passive",
    "PARAMS": "passive",
    "BUMPER": "passive",
    "FitResult": "result",
    "FittedParam": "result",
    "Identifiability": "identifiability",
    "STATUSES": "identifiability",
    "PRIOR_ORDER": "identifiability",
    "PRIOR_REASONS": "identifiability",
    "Combination": "identifiability",
    "COMBINATIONS": "identifiability",
    "ERRORS": "problem",
    "LOSSES": "problem",
    "CurveError": "problem",
    "MuscleProblem": "problem",
    "PassiveProblem": "problem",
    "design_matrix": "problem",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

"""Identification of model parameters from measurements: the muscle and passive fits.

One subpackage by concept, shared by both fits (``docs/identification.md``):
``problem`` (the residuals), ``multistart`` (screened starts and local fits),
``identifiability`` (what the data determine, the verdict in words), ``uncertainty``
(covariance, delta method, guarded confidence intervals), ``result`` (one
:class:`~pamident.identification.result.FitResult` with one vocabulary), and the two front ends ``muscle``
(:func:`~pamident.identification.muscle.fit_muscle`, :func:`~pamident.identification.muscle.compare_models`) and ``passive`` (:func:`~pamident.identification.passive.fit_passive`)."""

from pamident._lazy import attach

_EXPORTS = {
    "STATUSES": "identifiability",
    "PRIOR_ORDER": "identifiability",
    "PRIOR_REASONS": "identifiability",
    "Combination": "identifiability",
    "COMBINATIONS": "identifiability",
    "log_jacobian": "identifiability",
    "Analysis": "identifiability",
    "analyse": "identifiability",
    "not_identified": "identifiability",
    "weakly_determined": "identifiability",
    "most_degenerate": "identifiability",
    "priors_to_fix": "identifiability",
    "structural": "identifiability",
    "combinations": "identifiability",
    "Identifiability": "identifiability",
    "parameter_status": "identifiability",
    "display_unit": "identifiability",
    "words": "identifiability",
    "value_text": "identifiability",
    "verdict_sentence": "identifiability",
    "Run": "multistart",
    "values_of": "multistart",
    "with_values": "multistart",
    "sample_box": "multistart",
    "sobol_points": "multistart",
    "local_fit": "multistart",
    "local_fits": "multistart",
    "FitSettings": "muscle",
    "MuscleFit": "muscle",
    "fit_muscle": "muscle",
    "compare_models": "muscle",
    "LINEAR": "passive",
    "NONLINEAR": "passive",
    "PARAMS": "passive",
    "BUMPER": "passive",
    "PassiveFit": "passive",
    "fit_passive": "passive",
    "ERRORS": "problem",
    "LOSSES": "problem",
    "cost": "problem",
    "CurveError": "problem",
    "MuscleProblem": "problem",
    "PassiveProblem": "problem",
    "design_matrix": "problem",
    "FittedParam": "result",
    "FitResult": "result",
    "summary_key": "result",
    "curve_covariance": "uncertainty",
    "parameter_stderr": "uncertainty",
    "correlations": "uncertainty",
    "delta_stderr": "uncertainty",
    "conf_interval": "uncertainty",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

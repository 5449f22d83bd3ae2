"""The paper: its experiment, its claims about its results, and the calibration of what it
leaves open.

:mod:`~pamident.paper.experiment`
    The classes, controllers and Table 1 of the paper, the muscle the reproduction
    identifies once (:func:`~pamident.paper.experiment.fitted_muscle`) and the whole
    experiment (:func:`~pamident.paper.experiment.paper_simulations`).
:mod:`~pamident.paper.evidence`
    The simulated seat the claims are measured on (:class:`~pamident.paper.evidence.Evidence`).
:mod:`~pamident.paper.measures`
    How each claim is measured, and what a measure finds
    (:class:`~pamident.paper.measures.Measurement`).
:mod:`~pamident.paper.claims`
    The claims ledger: every statement of the paper about its results as data
    (:data:`~pamident.paper.claims.CLAIMS`), evaluated into a
    :class:`~pamident.paper.claims.Ledger`.
:mod:`~pamident.paper.calibration`
    The mounting, the buffer law and the horizontal levels inferred from the claims, with
    the optimiser's record (``calibration.json``).
:mod:`~pamident.paper.ka2`
    Why ka2 does not limit the travel on the simulated seat.

Everything is importable from here (``from pamident.paper import fitted_muscle``); the
submodules load on first use. Nothing below this package imports it: the calibrated values
are the plain defaults of the families that own them (docs/model/calibration.md).
"""

from pamident._lazy import attach

_EXPORTS = {
    "RECORD_PATH": "calibration",
    "PARAMETERS": "calibration",
    "STROKE_LIMIT": "calibration",
    "MAX_CONTRACTION": "calibration",
    "BOUND_RATIO": "calibration",
    "CONSTRAINTS": "calibration",
    "CONSTRAINT_WEIGHT": "calibration",
    "ideal_mckibben_gain": "calibration",
    "physical_mount_range": "calibration",
    "defaults": "calibration",
    "seat_and_levels": "calibration",
    "evidence_at": "calibration",
    "loss_terms": "calibration",
    "term_cost": "calibration",
    "loss": "calibration",
    "CalibrationResult": "calibration",
    "calibrate": "calibration",
    "round_sig": "calibration",
    "sensitivity": "calibration",
    "write_record": "calibration",
    "read_record": "calibration",
    "main": "calibration",
    "Claim": "claims",
    "CLAIMS": "claims",
    "get_claim": "claims",
    "Ledger": "claims",
    "evaluate": "claims",
    "CLASSES": "evidence",
    "ACTIVE": "evidence",
    "PASSIVE": "evidence",
    "PROFILES": "evidence",
    "NOISE_BAND_HZ": "evidence",
    "Evidence": "evidence",
    "PAPER_CLASSES": "experiment",
    "PAPER_CONTROLLERS": "experiment",
    "PAPER_TABLE1": "experiment",
    "PAPER_COST_PLN": "experiment",
    "fitted_muscle": "experiment",
    "paper_simulations": "experiment",
    "set_level_stiffness": "ka2",
    "linear_seat": "ka2",
    "linear_travel": "ka2",
    "ka2_sweep": "ka2",
    "VERDICTS": "measures",
    "Measurement": "measures",
    "summary_band": "measures",
    "tp_median": "measures",
    "tp_shape": "measures",
    "impacts": "measures",
    "resonance": "measures",
    "air_power": "measures",
    "active_vs": "measures",
    "gain_effect": "measures",
    "lower_amplitudes": "measures",
    "em6_peaks": "measures",
    "input_power_ranking": "measures",
    "air_power_ranking": "measures",
    "passive_uses_no_air": "measures",
    "controllers_comparable": "measures",
    "crio_faster": "measures",
    "crio_resilient": "measures",
    "atmega_less_noisy": "measures",
    "fit_error": "measures",
    "set_level": "measures",
    "ka2_travel": "measures",
    "cost": "measures",
    "tp_outside": "measures",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

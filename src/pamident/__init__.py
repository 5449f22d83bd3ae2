"""pamident — identify, simulate and analyse active seat suspensions driven by
pneumatic artificial muscles (McKibben muscles).

Starts from I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
"Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
Appl. Sci. 2024, 14(14), 6385, doi:10.3390/app14146385.

The top level holds the entry points a user reaches for first; everything else lives in
the subpackages named after the concepts (:mod:`pamident.muscle`,
:mod:`pamident.seat`, :mod:`pamident.signals`, :mod:`pamident.identification`,
:mod:`pamident.io`, :mod:`pamident.plotting`, :mod:`pamident.report`). Attributes load
lazily (``import pamident`` stays cheap so the command line starts fast).
"""

from __future__ import annotations

from pamident._lazy import attach

__version__ = "0.1.0"

#: The curated API: name → module that defines it.
_EXPORTS = {
    # errors
    "PamidentError": "errors",
    "DataError": "errors",
    "UsageError": "errors",
    "InfeasibleError": "errors",
    "RunError": "errors",
    "DataWarning": "errors",
    # parameters and results
    "ParamSpec": "params",
    "ParamSet": "params",
    "Result": "results",
    "load": "results",
    # muscles
    "Muscle": "muscle.models",
    "MuscleGeometry": "muscle.models",
    "get_model": "muscle.models",
    "read_pam_forces": "muscle.forcedata",
    # identification
    "fit_muscle": "identification.muscle",
    "compare_models": "identification.muscle",
    "select_model": "identification.selection",
    "fit_passive": "identification.passive",
    # the seat
    "Seat": "seat.seat",
    "PassiveParams": "seat.passive",
    "read_passive_forces": "seat.passive_data",
    "ControlGains": "seat.control_law",
    "ValveParams": "seat.valves",
    "get_profile": "seat.controller",
    "simulate": "seat.plant",
    "pressure_map": "seat.pressure_map",
    # signals
    "synthesize": "signals.excitation",
    "welch_psd": "signals.spectral",
    "transmissibility": "signals.spectral",
    "analyze": "signals.spectral",
    "comfort_metrics": "signals.comfort",
    # files
    "load_table": "io.recordings",
    "ChannelMap": "io.channels",
    "read_timeseries": "io.timeseries",
}

__getattr__, __dir__, __all__ = attach(__name__, __path__, _EXPORTS)

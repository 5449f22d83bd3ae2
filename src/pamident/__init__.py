"""pamident — identify, simulate and analyse active seat suspensions driven by
pneumatic artificial muscles (McKibben muscles).

Starts from I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
"Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
Appl. Sci. 2024, 14(14), 6385, doi:10.3390/app14146385.

Sub-modules are imported lazily (``import pamident`` stays cheap so the command line
starts fast); ``pamident.muscle`` and friends load on first attribute access.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_SUBMODULES = {
    "errors",
    "fileio",
    "csvio",
    "muscle",
    "measurements",
    "recordings",
    "synth",
    "identification",
    "passive",
    "passive_fit",
    "control_law",
    "valves",
    "controller",
    "plant",
    "airpower",
    "excitation",
    "spectral",
    "comfort",
    "timeseries",
    "pressure_map",
    "figures",
    "report",
    "cli",
}


def __getattr__(name: str):
    if name in _SUBMODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module 'pamident' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | _SUBMODULES)

"""The paper's own experiment and facts, for the notebooks and figures that reproduce it.

Maciejewski et al. [1]_ compare two controller boards on one seat under three ISO 7096
input classes. This module holds what is specific to that paper rather than to seat
suspensions in general: the classes and controllers it compares (:data:`PAPER_CLASSES`,
:data:`PAPER_CONTROLLERS`, with both passive references: the muscles held at the set
level and vented), its Table 1 (:data:`PAPER_TABLE1`, :data:`PAPER_COST_PLN`), the muscle
the reproduction identifies once and shares between notebooks (:func:`fitted_muscle`), and
the whole experiment — every class driving the seat under every controller, each class at
its horizontal level (:func:`paper_simulations`). The general tools these use live in the
subpackages (:mod:`pamident.identification`, :mod:`pamident.seat`,
:mod:`pamident.signals`); the paper's statements about its results are the claims ledger
(:mod:`pamident.paper.claims`).

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024, doi:10.3390/app14146385.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from pamident.report.cache import cached

__all__ = ["PAPER_CLASSES", "PAPER_CONTROLLERS", "PAPER_TABLE1", "PAPER_COST_PLN",
           "fitted_muscle", "paper_simulations"]

#: The paper's excitation classes (Fig. 13-15).
PAPER_CLASSES = ("EM3", "EM5", "EM6")
#: The controllers compared in Fig. 14/15 and the passive seat, in both readings: the
#: muscles held at the set level (``passive``) and vented (``vented``); the paper does not
#: say which its passive seat was.
PAPER_CONTROLLERS = ("atmega328p", "crio9074", "passive", "vented")

#: Table 1 of the paper, verbatim in content (its header names the cRIO column "USB-6211",
#: a slip: the text and caption compare with the CompactRIO-9074). Every row is from the
#: paper; :func:`pamident.plotting.figures.table1_controllers` marks them "paper Table 1"
#: beside the simulator's rows (derived or assumed).
PAPER_TABLE1 = {
    "device type": ("microcontroller", "programmable industrial automation controller"),
    "processor": ("8-bit AVR", "400 MHz Freescale MPC5200"),
    "memory": ("2 KB SRAM, 32 KB flash, 1 KB EEPROM", "128 MB RAM, 256 MB flash"),
    "operating system": ("none (direct programming)", "NI Linux Real-Time"),
    "I/O": ("23 digital I/O lines, 6 10-bit ADC channels",
            "I/O modules such as NI 9421, 9481, 9264, 9208, 9205"),
    "communication": ("UART, I2C, SPI", "Ethernet, RS232, USB"),
    "applications": ("DIY projects, education, simple embedded systems",
                     "complex real-time control and monitoring, industry, research"),
    "programming": ("C/C++", "primarily LabVIEW, also other languages like C/C++"),
    "cost": ("approx. 300 PLN (all components, also additional)", "4000 PLN (current price)"),
}

#: The prices of Table 1 [PLN], the basis of the paper's "more than a tenfold reduction".
PAPER_COST_PLN = {"atmega328p": 300.0, "crio9074": 4000.0}


def _fit_muscle_file(path, model: str, seed: int, channels=None):
    from pamident.identification.muscle import fit_muscle
    from pamident.muscle.forcedata import read_pam_forces

    return fit_muscle(read_pam_forces(path, **dict(channels or {})), model=model,
                      seed=seed).muscle


def fitted_muscle(path: str | os.PathLike, *, model: str = "exponential", seed: int = 0,
                  channels=None):
    """The muscle identified from a force-data file, fitted once per report build.

    Notebooks 03 and later need the muscle that notebook 02 identifies; under the runner
    the fit is computed once and shared through :func:`pamident.report.cache.cached` (keyed by the file's
    contents), interactively it is simply fitted.

    Parameters
    ----------
    path : path-like
        Force data (:func:`pamident.muscle.forcedata.read_pam_forces`).
    model : str
        Muscle model name.
    seed : int
        Seed of the fit's multi-start stage.
    channels : mapping, optional
        A recording's channel names and units (``map``, ``units``, ``group``,
        ``variable``, ``columns``, as :func:`pamident.io.recordings.load_table` takes them).

    Returns
    -------
    pamident.muscle.models.Muscle
    """
    if channels:
        return cached(_fit_muscle_file, Path(path), model, int(seed), dict(channels))
    return cached(_fit_muscle_file, Path(path), model, int(seed))


def paper_simulations(muscle=None, passive=None, *, seat=None,
                      classes: Sequence[str] = PAPER_CLASSES,
                      controllers: Sequence[str] = PAPER_CONTROLLERS, duration: float = 180.0,
                      fs: float = 1000.0, seed: int = 0, gains=None, levels=None,
                      skip=()) -> dict:
    """The paper's experiment: every excitation class driving the seat under every controller.

    The same excitation record (seed ``seed + k`` for the k-th class, at the class's
    horizontal level) drives every controller, and every controller gets the same noise
    seed, so differences between controllers come from the controllers alone. Not cached:
    a 180 s run takes ≈ 0.3 s (numba kernel), while its pickled time series take ≈ 22 MB.

    Parameters
    ----------
    muscle : pamident.muscle.models.Muscle, optional
        Muscle model (replaces the seat's).
    passive : pamident.seat.passive.PassiveParams, optional
        Passive sub-system (replaces the seat's).
    seat : pamident.seat.Seat, optional
        The seat (default: the shipped one); its controller is replaced by each of
        ``controllers`` in turn.
    classes : sequence of str
        Excitation classes (:data:`pamident.signals.iso7096.CLASSES`).
    controllers : sequence of str
        Controller profiles (:data:`pamident.seat.controller.PROFILES`).
    duration : float
        Record length [s].
    fs : float
        Sampling rate of the excitation [Hz].
    seed : int
        Base seed of the excitations and of the controllers' noise.
    gains : pamident.seat.control_law.ControlGains, optional
        Control gains (replace the seat's; the paper's by default).
    levels : mapping, optional
        Factor on the ISO rms target per class (default
        :func:`pamident.signals.iso7096.horizontal_level`, inferred from the paper's text).
    skip : collection of (str, str)
        (class, controller) pairs not simulated (recorded instead); the others get the
        same excitations and seeds as without them.

    Returns
    -------
    dict
        ``{class: {controller: SimulationResult}}`` (``result.source`` records the
        excitation, its seed and band).
    """
    from pamident.seat.plant import simulate
    from pamident.seat.seat import Seat
    from pamident.signals.excitation import synthesize
    from pamident.signals.iso7096 import horizontal_level

    seat = seat if seat is not None else Seat()
    parts = {k: v for k, v in (("muscle", muscle), ("passive", passive), ("gains", gains))
             if v is not None}
    if parts:
        seat = seat.with_(**parts)
    out: dict = {}
    for k, name in enumerate(classes):
        scale = float((levels or {}).get(name, horizontal_level(name)))
        exc = synthesize(name, duration=duration, fs=fs, seed=seed + k, scale=scale)
        out[name] = {ctrl: simulate(exc, seat.with_(controller=ctrl), seed=seed)
                     for ctrl in controllers if (name, ctrl) not in set(skip)}
    return out

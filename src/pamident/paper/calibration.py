"""Calibration of what the paper leaves open, against the paper's own statements.

Three things decide whether the simulated seat behaves as the paper's Section 4 says, and
the paper gives none of them (docs/model/calibration.md):

``mount_contraction`` ε0 (seat parameter ``mounting.contraction``)
    The muscles' pre-contraction at mounting: centred, each is at lm0·(1 − ε0). Its range
    is fixed by physics before any fit (:func:`physical_mount_range`): over the whole stroke
    the force law must stay below the ideal McKibben bound (a real muscle cannot pull more)
    and the shorter muscle inside the working contraction range (≤ 25 %).
``bumper_kb3`` (seat parameter ``passive.kb3``)
    The progressive (cubic) stiffness of the end-stop buffers, kb·δ + kb3·δ³ beyond the
    free stroke zb (kb = 100 kN/m kept): the paper's buffers "limit the maximum displacement".
``level_EM3``, ``level_EM5``, ``level_EM6``
    The factor on the ISO 7096 (vertical) rms target at which each class is applied
    horizontally (:data:`pamident.signals.iso7096.HORIZONTAL_LEVELS`).

:func:`calibrate` fits them to the quantitative claims of the ledger
(:data:`pamident.paper.claims.CLAIMS` with ``calibrated=True``), evaluated on runs of both
controllers and both passive references for EM3, EM5 and EM6
(:class:`pamident.paper.evidence.Evidence`): a seeded Sobol screen of the bounded box, then
Nelder–Mead (``scipy.optimize.minimize``, bounded, seeded initial simplex). The loss
(:func:`loss_terms`) is a sum over statements of ρ(v) = ln(1 + v²) (a Cauchy loss) of a
normalised violation v per statement and controller:

* a *range* statement (contacts ≥ 5, SEAT < 0.9, Tp start 0.7–1.4, …) gives v = distance
  outside the range divided by its scale, 0 inside;
* a *value* statement (travel "almost ±20 mm" → 19.5 mm, Tp "around 1" → 1, the paper's
  98.1 / 63.5 / 31.9 W) gives v = (value − target)/scale (powers on a log scale, scale
  ln 1.5);
* the ranking of the *inputs* (EM3 the most power, EM6 the least: a statement about the
  excitations, i.e. about the levels themselves) is a constraint, costing 10·v².

The Cauchy loss keeps a statement that no setting can satisfy (EM6's impacts, its power
share) from dominating: far from its target a term grows only logarithmically. The record
of the optimiser (``calibration.json`` beside this module, :func:`read_record`) holds every
evaluated point, the optimum, the values adopted from it (the optimum to three significant
digits), the statements each value serves (:func:`sensitivity`) and the ledger at the
adopted values; the adopted values are the plain defaults of the families that own them
(:class:`pamident.seat.mounting.Mounting`, :class:`pamident.seat.passive.PassiveParams`,
:data:`pamident.signals.iso7096.HORIZONTAL_LEVELS`), and :func:`defaults` reads them back
so that a test can hold the two equal. Run ``python -m pamident.paper.calibration`` to
calibrate again (:func:`main`; ≈ 40 min on a shared 2-core machine).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import UsageError

__all__ = ["RECORD_PATH", "PARAMETERS", "STROKE_LIMIT", "MAX_CONTRACTION", "BOUND_RATIO",
           "CONSTRAINTS", "CONSTRAINT_WEIGHT", "ideal_mckibben_gain", "physical_mount_range",
           "defaults", "seat_and_levels", "evidence_at", "loss_terms", "term_cost", "loss",
           "CalibrationResult", "calibrate", "round_sig", "sensitivity", "write_record",
           "read_record", "main"]

#: Where the calibration record is stored (package data).
RECORD_PATH = Path(__file__).with_name("calibration.json")

#: The calibrated parameters, in the optimiser's order: (record name, unit, lower, upper,
#: transform, where the value lives). ``log`` parameters are optimised as their natural
#: logarithm. The bounds of ``mount_contraction`` are replaced by :func:`physical_mount_range`.
#: The upper bound of ``bumper_kb3`` is a plausible rubber buffer: with it the stop carries
#: 6.8 kN (≈ 10 g on the 70 kg body) at 4 mm penetration. Left free (bound 1e13), the travel
#: statement alone drove the buffer to 7.4e12 N/m³ (25 kN at 1.5 mm, a steel-like stop;
#: loss 9.11 against the bounded optimum's 10.23).
PARAMETERS = (
    ("mount_contraction", "-", 0.0, 0.25, "lin", "mounting.contraction"),
    ("bumper_kb3", "N/m^3", 1e9, 1e11, "log", "passive.kb3"),
    ("level_EM3", "-", 0.2, 1.5, "log", "level EM3"),
    ("level_EM5", "-", 0.2, 1.5, "log", "level EM5"),
    ("level_EM6", "-", 0.2, 1.5, "log", "level EM6"),
)
#: Stroke over which the mounting must keep the muscles physical [m]: the travel claim's
#: upper limit (22 mm, bumper penetration included).
STROKE_LIMIT = 0.022
#: Largest working contraction of the muscle [-] (Festo-type fluidic muscles: 25 %).
MAX_CONTRACTION = 0.25
#: Ratio to the ideal McKibben force that the force law may not exceed anywhere on the stroke.
BOUND_RATIO = 1.0
#: Statements about the *inputs* that the levels must respect, not outcomes to trade off:
#: their violations cost :data:`CONSTRAINT_WEIGHT`·v² instead of ln(1 + v²).
CONSTRAINTS = ("input_ranking",)
CONSTRAINT_WEIGHT = 10.0
_CLASSES = ("EM3", "EM5", "EM6")


# ---------------------------------------------------------------------------------------
# the physical window of the mounting
# ---------------------------------------------------------------------------------------

def ideal_mckibben_gain(length, geometry, braid_angle: float) -> np.ndarray:
    """Pressure gain of the ideal McKibben cylinder [N/Pa]: the physical upper bound.

    For an inextensible braid of fibre length b = lm0/cos βm wound so that the muscle has
    diameter dm and braid angle βm at its rest length lm0 (Chou & Hannaford),

        g_ideal(l) = (π/4)·dm²·(3·(l/b)² − 1)/sin²βm      (≥ 0; 0 below l = b/√3),

    which equals (π/4)·dm²·(2/tan²βm − 1) at l = lm0. A real muscle pulls less (end
    effects, wall elasticity, friction), so a force law above this bound anywhere on the
    stroke describes no real muscle.

    Parameters
    ----------
    length : array_like
        Muscle length [m].
    geometry : pamident.muscle.models.MuscleGeometry
        Diameter and rest length.
    braid_angle : float
        Braid angle at rest βm [rad].

    Returns
    -------
    ndarray
        g_ideal [N/Pa] (= m²).
    """
    b = geometry.l_m0 / math.cos(braid_angle)
    ratio = np.asarray(length, dtype=float) / b
    return np.maximum(geometry.area * (3.0 * ratio**2 - 1.0) / math.sin(braid_angle) ** 2, 0.0)


def physical_mount_range(muscle=None, stroke: float = STROKE_LIMIT,
                         max_contraction: float = MAX_CONTRACTION,
                         bound_ratio: float = BOUND_RATIO) -> tuple[float, float]:
    """Range of mounting pre-contractions ε0 that keep both muscles physical over the stroke.

    Lower limit: over |z| ≤ ``stroke`` the force law stays at or below ``bound_ratio`` times
    the ideal McKibben force (:func:`ideal_mckibben_gain`, with the muscle's βm) — the longest
    muscle, at lm0·(1 − ε0) + stroke, is the critical one. Upper limit: the shorter muscle,
    at lm0·(1 − ε0) − stroke, contracts at most ``max_contraction``.

    Parameters
    ----------
    muscle : pamident.muscle.models.Muscle, optional
        Force law and geometry (default: the shipped muscle).
    stroke : float
        Largest |z| to cover [m].
    max_contraction : float
        Working contraction limit [-].
    bound_ratio : float
        Allowed ratio of model to ideal force [-].

    Returns
    -------
    (float, float)
        (ε_min, ε_max) [-].
    """
    from scipy.optimize import brentq

    from pamident.muscle.models import Muscle
    from pamident.seat.airpower import braid_angle_of
    from pamident.seat.mounting import Mounting

    muscle = muscle or Muscle()
    geom = muscle.geometry
    beta = braid_angle_of(muscle)
    z = np.linspace(-stroke, stroke, 401)

    def excess(eps):
        _, l2 = Mounting(contraction=eps).lengths(muscle, z)
        return float(np.max(muscle.gain(l2) / ideal_mckibben_gain(l2, geom, beta))) - bound_ratio

    eps_max = max_contraction - stroke / geom.l_m0
    eps_min = 0.0 if excess(0.0) <= 0 else brentq(excess, 0.0, eps_max, xtol=1e-6)
    if eps_min > eps_max:
        raise UsageError(f"no mounting keeps the muscle physical over ±{stroke * 1e3:g} mm")
    return float(eps_min), float(eps_max)


# ---------------------------------------------------------------------------------------
# the calibrated values on the seat
# ---------------------------------------------------------------------------------------

def defaults() -> dict[str, float]:
    """The calibrated values as the library's defaults hold them, by record name.

    ``mount_contraction`` from :class:`pamident.seat.mounting.Mounting`, ``bumper_kb3``
    from :class:`pamident.seat.passive.PassiveParams`, the levels from
    :data:`pamident.signals.iso7096.HORIZONTAL_LEVELS`: what ``tests/test_calibration.py``
    holds equal to the record's ``adopted`` values.
    """
    from pamident.seat.mounting import Mounting
    from pamident.seat.passive import PassiveParams
    from pamident.signals.iso7096 import HORIZONTAL_LEVELS

    return {"mount_contraction": Mounting().contraction, "bumper_kb3": PassiveParams().kb3,
            **{f"level_{c}": float(HORIZONTAL_LEVELS[c]) for c in _CLASSES}}


def seat_and_levels(values: Mapping[str, float]):
    """The seat and the class levels of a set of calibrated values.

    Parameters
    ----------
    values : mapping
        Record names of :data:`PARAMETERS` (missing ones: the defaults, :func:`defaults`).

    Returns
    -------
    seat : pamident.seat.seat.Seat
        The default seat with the mounting and the buffer law of ``values``.
    levels : dict
        Factor per class.
    """
    from pamident.seat.seat import Seat

    v = {**defaults(), **dict(values)}
    seat = Seat().with_(contraction=float(v["mount_contraction"]), kb3=float(v["bumper_kb3"]))
    return seat, {c: float(v[f"level_{c}"]) for c in _CLASSES}


def evidence_at(values: Mapping[str, float], duration: float = 120.0, seed: int = 1):
    """The :class:`pamident.paper.evidence.Evidence` of a set of calibrated values.

    Parameters
    ----------
    values : mapping
        Record names of :data:`PARAMETERS`.
    duration : float
        Record length of the runs [s].
    seed : int
        Seed of excitations and controller noise.
    """
    from pamident.paper.evidence import Evidence

    seat, levels = seat_and_levels(values)
    return Evidence(seat, duration=duration, seed=seed, levels=levels)


# ---------------------------------------------------------------------------------------
# the loss
# ---------------------------------------------------------------------------------------

def _range(x, lo, hi, scale):
    if not math.isfinite(x):
        return math.nan          # reported as a far violation by loss_terms
    if lo is not None and x < lo:
        return (lo - x) / scale
    if hi is not None and x > hi:
        return (x - hi) / scale
    return 0.0


def _controller_terms(ev, c, add) -> None:
    """The loss terms of one active controller (see :func:`loss_terms`)."""
    from pamident.paper.claims import get_claim

    s3 = ev.summary("EM3", c)
    zb_mm = ev.seat.passive.zb * 1e3
    add("em3_travel", f"{c} max|z| [mm]", s3["max_abs_z_mm"],
        (s3["max_abs_z_mm"] - get_claim("em3_travel").tol["target"]) / 1.0)
    add("em3_contacts", f"{c} contacts", s3["endstop_contacts"],
        _range(s3["endstop_contacts"] * 120.0 / ev.duration,
               get_claim("em3_contacts").tol["lo"], None, 2.0))
    tp = ev.tp_stats("EM3", c)["median"]
    add("em3_tp", f"{c} Tp median", tp, (tp - get_claim("em3_tp").tol["target"]) / 0.1)
    per10 = 10.0 / ev.duration
    for cls in ("EM5", "EM6"):
        s, k = ev.summary(cls, c), cls.lower()
        add(f"{k}_impacts", f"{c} max|z| vs zb [mm]", s["max_abs_z_mm"],
            _range(s["max_abs_z_mm"], zb_mm + 0.2, None, 1.0))
        add(f"{k}_impacts", f"{c} contacts per 10 s", s["endstop_contacts"] * per10,
            _range(s["endstop_contacts"] * per10, None,
                   get_claim(f"{k}_impacts").tol["per_10s_max"], 0.5))
        t, st = get_claim(f"{k}_tp_shape").tol, ev.tp_stats(cls, c)
        add(f"{k}_tp_shape", f"{c} Tp below 1 Hz", st["below_1Hz"],
            _range(st["below_1Hz"], t["start_lo"], t["start_hi"], 0.1))
        add(f"{k}_tp_shape", f"{c} Tp top third", st["top_third"],
            _range(st["top_third"], None, t["end_hi"], 0.1))
        add(f"{k}_seat", f"{c} SEAT", s["seat"],
            _range(s["seat"], None, get_claim(f"{k}_seat").tol["hi"], 0.05))
    for cls in _CLASSES:
        s = ev.summary(cls, c)
        for ref in ("passive", "vented"):
            r = s["seat"] / ev.summary(cls, ref)["seat"]
            add(f"active_vs_{ref}", f"{cls} {c} SEAT ratio", r, _range(r, None, 0.98, 0.05))
    for cls in ("EM3", "EM5"):
        f, t = ev.body_psd_peak(cls, c), get_claim(f"resonance_{cls.lower()}").tol
        add(f"resonance_{cls.lower()}", f"{c} body PSD peak [Hz]", f,
            _range(f, t["lo"], t["hi"], 0.2))
    p = [ev.summary(cls, c)["peak_air_power_W"] for cls in _CLASSES]
    for cls, power in zip(_CLASSES, p):
        t = get_claim(f"air_power_{cls.lower()}").tol
        add(f"air_power_{cls.lower()}", f"{c} peak air power [W]", power,
            math.log(max(power, 1e-3) / t["target"]) / math.log(t["factor"]))
    add("air_power_ranking", f"{c} EM5/EM3", p[1] / p[0],
        _range(math.log(p[1] / p[0]), None, -0.05, 0.05))
    add("air_power_ranking", f"{c} EM6/EM5", p[2] / p[1],
        _range(math.log(max(p[2], 1e-3) / p[1]), None, -0.05, 0.05))


def loss_terms(evidence, controllers: Sequence[str] | None = None
               ) -> list[tuple[str, str, float, float]]:
    """Normalised violations of the calibrated statements on one evidence (module notes).

    Parameters
    ----------
    evidence : pamident.paper.evidence.Evidence
        Runs of the seat to score.
    controllers : sequence of str, optional
        Active controllers to score (default both, :data:`pamident.paper.evidence.ACTIVE`).

    Returns
    -------
    list of (claim id, what, measured value, violation v)
        One entry per statement, controller and aspect; the loss is Σ ln(1 + v²). A
        quantity the runs cannot provide (no bin below 1 Hz in a short record) counts as
        v = 10.
    """
    from pamident.paper.evidence import ACTIVE

    out: list[tuple[str, str, float, float]] = []

    def add(cid, what, value, v):
        v = float(v) if math.isfinite(float(v)) else 10.0
        out.append((cid, what, float(value), v))

    for c in (ACTIVE if controllers is None else controllers):
        _controller_terms(evidence, c, add)
    rms = {cls: evidence.platform_rms(cls) for cls in _CLASSES}
    add("input_ranking", "rms EM5/EM3", rms["EM5"] / rms["EM3"],
        _range(math.log(rms["EM5"] / rms["EM3"]), None, -0.05, 0.05))
    add("input_ranking", "rms EM6/EM5", rms["EM6"] / rms["EM5"],
        _range(math.log(rms["EM6"] / rms["EM5"]), None, -0.05, 0.05))
    return out


def term_cost(claim_id: str, v: float) -> float:
    """Cost of one normalised violation: ln(1 + v²), or 10·v² for :data:`CONSTRAINTS`.

    Parameters
    ----------
    claim_id : str
        The statement.
    v : float
        Its normalised violation.
    """
    if claim_id in CONSTRAINTS:
        return CONSTRAINT_WEIGHT * v * v
    return math.log1p(v * v)


def loss(evidence, controllers: Sequence[str] | None = None) -> float:
    """Σ of :func:`term_cost` over :func:`loss_terms`, per controller scored [-].

    Parameters
    ----------
    evidence : pamident.paper.evidence.Evidence
        Runs of the seat to score.
    controllers : sequence of str, optional
        Active controllers to score (default both); the sum is divided by their number,
        so that a screen on one controller and a fit on two have comparable losses.
    """
    from pamident.paper.evidence import ACTIVE

    n = len(ACTIVE if controllers is None else controllers)
    terms = loss_terms(evidence, controllers)
    per_ctrl = sum(term_cost(c, v) for c, w, _, v in terms if not w.startswith("rms "))
    inputs = sum(term_cost(c, v) for c, w, _, v in terms if w.startswith("rms "))
    return float(per_ctrl / n + inputs)


# ---------------------------------------------------------------------------------------
# the optimiser
# ---------------------------------------------------------------------------------------

def _to_x(values):
    return np.array([math.log(values[name]) if tr == "log" else values[name]
                     for name, _, _, _, tr, _ in PARAMETERS])


def _from_x(x):
    return {name: (float(math.exp(xi)) if tr == "log" else float(xi))
            for (name, _, _, _, tr, _), xi in zip(PARAMETERS, x)}


@dataclass
class CalibrationResult:
    """The outcome of :func:`calibrate`.

    Parameters
    ----------
    values : dict
        Optimum, per parameter of :data:`PARAMETERS` [SI / -].
    loss : float
        Loss at the optimum.
    start : dict
        Starting point.
    bounds : dict
        (lower, upper) per parameter, the mounting's from :func:`physical_mount_range`.
    settings : dict
        Duration, seeds, optimiser and its options.
    history : list of dict
        Every evaluated point with its loss, in order.
    terms : list of tuple
        :func:`loss_terms` at the optimum.
    elapsed : float
        Wall time [s].
    message : str
        The optimiser's message.
    """

    values: dict
    loss: float
    start: dict
    bounds: dict
    settings: dict
    history: list = field(repr=False, default_factory=list)
    terms: list = field(repr=False, default_factory=list)
    elapsed: float = 0.0
    message: str = ""

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return {"values": self.values, "loss": self.loss, "start": self.start,
                "bounds": {k: list(v) for k, v in self.bounds.items()},
                "settings": self.settings, "elapsed_s": self.elapsed, "message": self.message,
                "terms": [{"claim": c, "what": w, "value": v, "violation": x}
                          for c, w, v, x in self.terms],
                "history": self.history}


def _bounds() -> dict:
    lo_eps, hi_eps = physical_mount_range()
    return {name: ((lo_eps, hi_eps) if name == "mount_contraction" else (lo, hi))
            for name, _, lo, hi, _, _ in PARAMETERS}


def _simplex(x0, xb, step):
    simplex = [x0]
    for i in range(len(PARAMETERS)):
        x = x0.copy()
        width = step * (xb[i, 1] - xb[i, 0])
        x[i] = x[i] + width if x[i] + width <= xb[i, 1] else x[i] - width
        simplex.append(x)
    return np.array(simplex)


def calibrate(start: Mapping[str, float] | None = None, *, duration: float = 120.0,
              seed: int = 1, seeds: Sequence[int] | None = None, n_screen: int = 32,
              screen_duration: float = 60.0, screen_seed: int = 0, maxfev: int = 120,
              xatol: float = 1e-3, fatol: float = 1e-3, step: float = 0.1,
              local_controllers: Sequence[str] | None = None,
              progress=None) -> CalibrationResult:
    """Fit the open seat parameters to the ledger's quantitative statements.

    Two stages, as the muscle identification does: a seeded quasi-random screen of the
    bounded box (``n_screen`` scrambled Sobol points, ``scipy.stats.qmc.Sobol``, scored on
    the Atmega profile at ``screen_duration``), because the loss has more than one basin
    (EM3 at 0.7 of its ISO level, where Tp ≈ 1 comes from the resonance, and at 1.4, where
    the body rides on the buffers); then Nelder–Mead (``scipy.optimize.minimize``, bounded)
    from the best screened point.

    Parameters
    ----------
    start : mapping, optional
        Starting point of the local stage (default: the best screened point).
    duration : float
        Record length of each run of the local stage [s].
    seed : int
        Seed of excitations and controller noise of the screen, and of the local stage
        unless ``seeds`` is given.
    seeds : sequence of int, optional
        Seeds whose losses the local stage averages (a 120 s record's peaks vary from one
        realisation to the next).
    n_screen : int
        Points of the screen (0: no screen; then ``start`` or the box centre).
    screen_duration : float
        Record length of the screen's runs [s].
    screen_seed : int
        Seed of the Sobol scrambling.
    maxfev : int
        Budget of loss evaluations of the local stage.
    xatol, fatol : float
        Nelder–Mead tolerances (in the transformed coordinates, and on the loss).
    step : float
        Size of the initial simplex: each edge moves one parameter by this fraction of its
        box width (in the transformed coordinates).
    local_controllers : sequence of str, optional
        Active controllers scored by the local stage (default both).
    progress : callable, optional
        Called with (stage, evaluation number, values, loss) after each evaluation.

    Returns
    -------
    CalibrationResult
    """
    from scipy.optimize import minimize
    from scipy.stats import qmc

    from pamident.paper.evidence import ACTIVE

    bounds = _bounds()
    xb = np.array([((math.log(lo), math.log(hi)) if tr == "log" else (lo, hi))
                   for (_, _, _, _, tr, _), (lo, hi) in zip(PARAMETERS, bounds.values())])
    history: list[dict] = []
    t0 = time.perf_counter()
    local_seeds = tuple(seeds) if seeds is not None else (seed,)

    def score(x, stage, dur, controllers, run_seeds):
        values = _from_x(x)
        value = float(np.mean([loss(evidence_at(values, dur, sd), controllers)
                               for sd in run_seeds]))
        history.append({"stage": stage, **values, "loss": value})
        if progress is not None:
            progress(stage, len(history), values, value)
        return value

    screen = []
    if n_screen:
        unit = qmc.Sobol(len(PARAMETERS), scramble=True, seed=screen_seed).random(n_screen)
        for u in unit:
            x = xb[:, 0] + u * (xb[:, 1] - xb[:, 0])
            screen.append((score(x, "screen", screen_duration, ("atmega328p",), (seed,)), x))
    if start is not None:
        x0 = _to_x({**defaults(), **dict(start)})
    elif screen:
        x0 = min(screen, key=lambda t: t[0])[1]
    else:
        x0 = xb.mean(axis=1)
    local_ctrl = tuple(local_controllers) if local_controllers is not None else ACTIVE
    res = minimize(lambda x: score(x, "local", duration, local_ctrl, local_seeds), x0,
                   method="Nelder-Mead", bounds=[tuple(b) for b in xb],
                   options={"initial_simplex": _simplex(x0, xb, step), "maxfev": maxfev,
                            "xatol": xatol, "fatol": fatol})
    best = min((h for h in history if h["stage"] == "local"), key=lambda h: h["loss"])
    values = {k: best[k] for k, *_ in PARAMETERS}
    return CalibrationResult(
        values=values, loss=best["loss"], start=_from_x(x0), bounds=bounds,
        settings={"duration_s": duration, "seed": seed, "local_seeds": list(local_seeds),
                  "local_controllers": list(local_ctrl), "screen": {
                      "points": n_screen, "sampler": "scipy.stats.qmc.Sobol (scrambled)",
                      "seed": screen_seed, "duration_s": screen_duration,
                      "controllers": ["atmega328p"]},
                  "optimizer": "scipy.optimize.minimize", "method": "Nelder-Mead",
                  "maxfev": maxfev, "xatol": xatol, "fatol": fatol,
                  "initial_simplex_step": step,
                  "loss": "sum of ln(1 + v^2) per controller (mean over controllers); "
                          "10 v^2 for " + ", ".join(CONSTRAINTS),
                  "profiles": ["atmega328p", "crio9074", "passive", "vented"],
                  "classes": list(_CLASSES), "stroke_limit_m": STROKE_LIMIT,
                  "max_contraction": MAX_CONTRACTION, "bound_ratio": BOUND_RATIO,
                  "transforms": {n: tr for n, _, _, _, tr, _ in PARAMETERS}},
        history=history, terms=loss_terms(evidence_at(values, duration, local_seeds[0])),
        elapsed=time.perf_counter() - t0, message=str(res.message))


def round_sig(x: float, digits: int = 3) -> float:
    """``x`` rounded to ``digits`` significant digits.

    Parameters
    ----------
    x : float
        Value.
    digits : int
        Significant digits.
    """
    if x == 0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits}g}")


def sensitivity(values: Mapping[str, float], *, duration: float = 120.0, seed: int = 1,
                rel_step: float = 0.05, threshold: float = 0.2,
                controllers: Sequence[str] = ("atmega328p",)) -> tuple[Any, dict]:
    """Which statements each calibrated value serves: elasticities of the measured quantities.

    Each parameter is raised by ``rel_step`` of its value (one evidence per parameter); the
    elasticity of a statement's measured quantity is d ln(value)/d ln(parameter). A value
    *serves* a statement when one of the statement's quantities has |elasticity| ≥
    ``threshold`` — it moves what the statement measures.

    Parameters
    ----------
    values : mapping
        The calibrated point (record names of :data:`PARAMETERS`).
    duration : float
        Record length [s].
    seed : int
        Seed of excitations and noise.
    rel_step : float
        Relative step of each parameter [-].
    threshold : float
        Smallest |elasticity| that counts [-].
    controllers : sequence of str
        Active controllers whose quantities are differentiated.

    Returns
    -------
    table : pandas.DataFrame
        Index (claim, what); one column of elasticities per parameter.
    served : dict
        Per parameter, the claim ids it serves (sorted).
    """
    import pandas as pd

    def measured(vals):
        return {(c, w): v for c, w, v, _ in loss_terms(evidence_at(vals, duration, seed),
                                                       controllers)}

    base = measured(values)
    cols = {}
    for name, *_ in PARAMETERS:
        moved = {**dict(values), name: values[name] * (1.0 + rel_step)}
        new = measured(moved)
        cols[name] = {k: (math.log(abs(new[k]) + 1e-12) - math.log(abs(v) + 1e-12))
                      / math.log1p(rel_step) for k, v in base.items()}
    table = pd.DataFrame(cols)
    table.index = pd.MultiIndex.from_tuples(table.index, names=["claim", "what"])
    served = {name: sorted({c for (c, _), e in table[name].items() if abs(e) >= threshold})
              for name in table.columns}
    return table, served


# ---------------------------------------------------------------------------------------
# the record
# ---------------------------------------------------------------------------------------

def write_record(result: CalibrationResult, adopted: Mapping[str, float], ledger,
                 path: str | Path = RECORD_PATH, *, previous: Mapping | None = None,
                 served: Mapping | None = None, sensitivity=None) -> Path:
    """Store a calibration, the values adopted from it and the ledger at those values.

    Parameters
    ----------
    result : CalibrationResult
        The optimiser's outcome.
    adopted : mapping
        The values to become the defaults (the optimum rounded to 3 significant digits).
    ledger : pamident.paper.claims.Ledger
        The ledger evaluated at the adopted values.
    path : path-like
        Destination JSON (written atomically).
    previous : mapping, optional
        The record the local stage started from (kept under ``previous``).
    served : mapping, optional
        Per parameter, the claims it serves (:func:`sensitivity`).
    sensitivity : pandas.DataFrame, optional
        The elasticities behind ``served``.

    Returns
    -------
    pathlib.Path
    """
    from pamident.io.outputs import write_json

    doc = {"what": "calibration of the seat parameters the paper leaves open "
                   "(pamident.paper.calibration.calibrate)",
           "optimum": result.to_dict(), "adopted": dict(adopted),
           "statements_served": dict(served or {}),
           "ledger_at_adopted": _ledger_doc(ledger)}
    if sensitivity is not None:
        doc["sensitivity"] = {"elasticity d ln(value)/d ln(parameter)": [
            {"claim": c, "what": w, **{k: float(v) for k, v in row.items()}}
            for (c, w), row in sensitivity.iterrows()]}
    if previous is not None:
        doc["previous"] = {k: previous[k] for k in ("optimum", "adopted") if k in previous}
    return write_json(Path(path), doc)


def _ledger_doc(ledger) -> dict:
    """The ledger part of the record: the evidence's settings, the counts and every claim."""
    body = ledger.to_dict()
    return {"evidence": body["evidence"], "counts": body["counts"], "claims": body["claims"]}


def read_record(path: str | Path = RECORD_PATH) -> dict:
    """The stored calibration record (:func:`write_record`).

    Parameters
    ----------
    path : path-like
        The JSON file (default: the one shipped with the package).
    """
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _parser():
    import argparse

    ap = argparse.ArgumentParser(
        prog="python -m pamident.paper.calibration",
        description="calibrate the seat parameters the paper leaves open and write the record")
    ap.add_argument("--maxfev", type=int, default=120, help="local-stage evaluations (120)")
    ap.add_argument("--screen", type=int, default=32, help="Sobol screen points (32)")
    ap.add_argument("--duration", type=float, default=120.0, help="record length [s] (120)")
    ap.add_argument("--seed", type=int, default=1, help="excitation and noise seed (1)")
    ap.add_argument("--seeds", type=int, nargs="+", default=None,
                    help="seeds whose losses the local stage averages (default: --seed only)")
    ap.add_argument("--local-controllers", nargs="+", default=None,
                    help="controllers the local stage scores (default both)")
    ap.add_argument("--start-from", default=None, metavar="RECORD",
                    help="start the local stage at the adopted values of this record (no screen)")
    ap.add_argument("--record", default=str(RECORD_PATH), help="the record to write")
    ap.add_argument("--refresh-ledger", action="store_true",
                    help="only re-evaluate the ledger at the record's adopted values (which "
                         "must be the library's defaults) and rewrite that part")
    return ap


def _refresh_ledger(path, duration: float, seed: int) -> int:
    from pamident.io.outputs import write_json
    from pamident.paper.claims import evaluate
    from pamident.paper.evidence import Evidence

    doc = read_record(path)
    now = defaults()
    if any(abs(now[k] - v) > 1e-12 * max(abs(v), 1.0) for k, v in doc["adopted"].items()):
        print(f"the record's adopted values {doc['adopted']} are not the library's defaults "
              f"{now}; copy them into the defaults first")
        return 1
    ledger = evaluate(Evidence(duration=duration, seed=seed))
    print(ledger)
    doc["ledger_at_adopted"] = _ledger_doc(ledger)
    write_json(Path(path), doc)
    print("rewrote the ledger of", path)
    return 0


def main(argv=None) -> int:
    """``python -m pamident.paper.calibration``: calibrate and write the record.

    Without options: the full calibration (Sobol screen and Nelder–Mead, seed 1). The third
    stage of the shipped record was ``--start-from RECORD --seeds 1 2 3
    --local-controllers atmega328p --maxfev 70``; ``--refresh-ledger`` only re-evaluates
    the ledger at the record's adopted values (which must be the library's defaults) and
    rewrites that part. The adopted values (the optimum to 3 significant digits) are then
    to be copied into the defaults (``Mounting``, ``PassiveParams``,
    ``HORIZONTAL_LEVELS``): ``tests/test_calibration.py`` fails until they are.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line).
    """
    from pamident.paper.claims import evaluate

    args = _parser().parse_args(argv)
    if args.refresh_ledger:
        return _refresh_ledger(args.record, args.duration, args.seed)
    start, previous = None, None
    if args.start_from:
        previous = read_record(args.start_from)
        start, args.screen = previous["adopted"], 0
    t0 = time.perf_counter()

    def progress(stage, k, values, value):
        vals = ", ".join(f"{n}={v:.4g}" for n, v in values.items())
        print(f"[{stage:6s} {k:4d} {time.perf_counter() - t0:6.0f} s] loss {value:8.4f}  {vals}",
              flush=True)

    result = calibrate(start, duration=args.duration, seed=args.seed, seeds=args.seeds,
                       maxfev=args.maxfev, n_screen=args.screen,
                       local_controllers=args.local_controllers, progress=progress)
    adopted = {k: round_sig(v, 3) for k, v in result.values.items()}
    print("optimum:", json.dumps(result.values), "loss", result.loss, result.message)
    print("adopted:", json.dumps(adopted))
    ledger = evaluate(evidence_at(adopted, args.duration, args.seed))
    print(ledger)
    table, served = sensitivity(adopted, duration=args.duration, seed=args.seed)
    print("statements served:", json.dumps(served))
    write_record(result, adopted, ledger, args.record, previous=previous, served=served,
                 sensitivity=table)
    print("wrote", args.record)
    return 0


if __name__ == "__main__":  # pragma: no cover
    import sys

    sys.exit(main())

"""Seeded synthetic muscle force tests with documented ground truth (``data/pam_forces.csv``).

The paper's recordings are not public, so the project ships data produced here from a
known muscle (docs/departures.md#synthetic-data, docs/model/muscle.md).
:func:`generate_pam_forces` simulates the tests of a force-test rig in the layout of
docs/formats.md#pam-forces-csv:

* **pair tests** (paper Fig. 3): both muscles at one constant gauge pressure, 1 to 8 bar,
  the body moved quasi-statically over the free stroke ±18 mm and back; the load cell
  reads F2(p, lm0 + z) − F1(p, lm0 − z);
* **single-muscle isobars** (docs/model/muscle.md#identifiability): one muscle at a time at
  constant pressure, stretched from well below its rest length to the end of the stroke and
  released; the load cell reads its tension. These keep the model's "−1" that cancels
  in pair data, so that ηm becomes separable from the gain (βm and μm still enter every
  force only through (2/tan²βm − 1)/μm).

Measurement imperfections, each seeded and recorded in the truth:

* **hysteresis** — a friction-like band (the braid rubbing on the bladder): every muscle's
  tension is offset by ±h(p) with h(p) = ``hysteresis`` · F(p, lm0), a fraction of its
  tension at rest length, i.e. proportional to the gauge pressure like a friction force
  pressed by the air. The offset is + on *loading* (the measured force being increased:
  the pair pushed forward, z rising, or a single muscle stretched) and − on *unloading*.
  In a pair test muscle 2 stretches while muscle 1 shortens, so their bands add: ±2h.
* **pressure wander** — the regulator holds each set level within a few mbar: the recorded
  gauge pressure of every row is the set level plus Gaussian wander, rounded to the
  sensor resolution, and the force is computed at the recorded pressure.
* **load-cell noise** — additive Gaussian, σ = ``noise_rel`` × the peak |force| of that
  curve (one muscle kind at one pressure level, both branches), as from a load cell whose
  range is matched to each test.

:func:`generate_isometric_forces` simulates the isometric tests of a *realistic* muscle
(docs/formats.md#isometric-tests, ``data/pam_isometric.csv``): a muscle with a threshold
pressure that rises with contraction (:func:`realistic_muscle`, the ``tondu_lopez_elastic``
model), held at 0–13 % contraction while the pressure is stepped from 0 to 6.2 bar and
vented, three times, with hysteresis, pressure wander and load-cell noise — data that the
paper's exponential model cannot describe. With ``sweep=True`` the same tests come as a
continuous recording (``time_s``, ``phase``).

:func:`~pamident.io.truth.write_with_truth` writes a table and its ``<stem>.truth.json``
atomically and byte for byte reproducibly; ``pamident synth`` is the command-line face of
both.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError, positive_number

# shared by every synthetic data set; re-exported here, where they were defined first
from pamident.io.truth import truth_path_for, write_with_truth
from pamident.muscle.models import ExponentialModel, Muscle
from pamident.units import BAR

__all__ = ["GENERATOR_VERSION", "DEFAULT_SEED", "PAIR_PRESSURES_BAR",
           "SINGLE_PRESSURES_BAR", "SINGLE_STROKE_MM", "PRESSURE_RESOLUTION_BAR",
           "generate_pam_forces", "pam_forces_meta", "truth_path_for", "write_with_truth",
           "ISOMETRIC_SEED", "ISOMETRIC_CONTRACTIONS", "ISOMETRIC_PRESSURES_BAR",
           "realistic_muscle", "generate_isometric_forces", "pam_isometric_meta"]

#: Version of the generator's algorithm; bump it when the same arguments give other data.
GENERATOR_VERSION = "1"
#: Seed of the shipped data set.
DEFAULT_SEED = 20240722
#: Set pressures of the pair tests, as in the paper (1 to 8 bar gauge) [bar].
PAIR_PRESSURES_BAR = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
#: Set pressures of the single-muscle isobars [bar]. Every model here is linear in gauge
#: pressure and the eight pair levels already test that; the isobars are there for the
#: length dependence, and four levels spanning the range show it at low and high pressure
#: at half the rig time.
SINGLE_PRESSURES_BAR = (2.0, 4.0, 6.0, 8.0)
#: Length changes l − lm0 covered by the isobars [mm]: from 45 mm shorter than rest (18 %
#: contraction, close to the 25 % limit, where the exponential law's "−1" matters most) to
#: the end of the free stroke.
SINGLE_STROKE_MM = (-45.0, 18.0)
#: Resolution of the recorded gauge pressure [bar] (0.1 mbar).
PRESSURE_RESOLUTION_BAR = 1e-4


def _grid(lo: float, hi: float, step: float, what: str) -> np.ndarray:
    """lo, lo + step, ..., hi; the span must be a whole number of steps."""
    step = positive_number(step, f"{what}: the step [mm]")
    if not (hi > lo):
        raise UsageError(f"{what}: empty range {lo:g} to {hi:g} mm")
    n = (hi - lo) / step
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise UsageError(f"{what}: {hi - lo:g} mm is not a whole number of {step:g} mm steps")
    return lo + step * np.arange(int(round(n)) + 1)


def _levels(values, what: str, rated_bar: float) -> list[float]:
    levels = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
    if not levels:
        raise UsageError(f"{what}: give at least one pressure")
    for v in levels:
        if not (0 < v <= rated_bar):
            raise UsageError(f"{what}: {v:g} bar is outside (0, {rated_bar:g}] bar gauge")
    if len(set(levels)) != len(levels):
        raise UsageError(f"{what}: pressures repeat")
    return levels


def generate_pam_forces(muscle: Muscle | None = None, *,
                        pressures_bar: Sequence[float] = PAIR_PRESSURES_BAR,
                        stroke_mm: float = 18.0, step_mm: float = 1.0,
                        single_muscle: bool = True,
                        single_pressures_bar: Sequence[float] = SINGLE_PRESSURES_BAR,
                        single_stroke_mm: tuple[float, float] = SINGLE_STROKE_MM,
                        hysteresis: float = 0.01, noise_rel: float = 0.01,
                        pressure_wander_bar: float = 0.002, seed: int = DEFAULT_SEED):
    """Synthetic pair tests and single-muscle isobars of a known muscle (see module doc).

    Parameters
    ----------
    muscle : Muscle, optional
        Ground truth; default the shipped synthetic muscle of docs/model/muscle.md#defaults
        (exponential model, βm = 23°, μm = 3.8, ηm = 0.75, νm = 40 mm, dm = 10 mm, lm0 = 250 mm).
    pressures_bar : sequence of float
        Set gauge pressures of the pair tests [bar].
    stroke_mm : float
        Pair tests run over z = −stroke … +stroke [mm] (the free stroke, 18 mm).
    step_mm : float
        Displacement step of all tests [mm].
    single_muscle : bool
        Also generate single-muscle isobars (both muscles).
    single_pressures_bar : sequence of float
        Set gauge pressures of the isobars [bar].
    single_stroke_mm : (float, float)
        Shortest and longest muscle length of the isobars as l − lm0 [mm]; the shortest
        must stay above the muscle's maximum contraction.
    hysteresis : float
        Half-width of each muscle's friction band as a fraction of its tension at rest
        length at the same pressure [-] (0.01 = 1 %).
    noise_rel : float
        Load-cell noise σ as a fraction of the peak |force| of each curve [-].
    pressure_wander_bar : float
        σ of the recorded pressure about its set level [bar].
    seed : int
        Seed of :func:`numpy.random.default_rng`; the same arguments and seed give the
        same table.

    Returns
    -------
    frame : pandas.DataFrame
        Columns ``pressure_bar``, ``displacement_mm``, ``force_N``, ``muscle``, ``branch``
        (docs/formats.md#pam-forces-csv), validated by
        :meth:`pamident.muscle.forcedata.ForceData.from_arrays`.
    truth : dict
        Everything that produced the table, JSON-ready: model, params (JSON units),
        constants, the test plan, hysteresis, noise and pressure wander (with the
        per-curve values in N), seed, generator version and the equivalent call.
    """
    muscle = _checked(muscle, Muscle(), seed, hysteresis=hysteresis, noise_rel=noise_rel,
                      pressure_wander_bar=pressure_wander_bar)
    plan = _pam_forces_plan(muscle, pressures_bar, stroke_mm, step_mm, single_muscle,
                            single_pressures_bar, single_stroke_mm)
    rng = np.random.default_rng(seed)
    p_bar = _recorded_pressure(plan["set_bar"], pressure_wander_bar, rng)
    p_pa, z, m_code = p_bar * BAR, plan["z_mm"] / 1e3, plan["muscle"]
    clean = np.where(m_code == 0, muscle.pair_force(p_pa, z),
                     np.where(m_code == 1, muscle.single_force(1, p_pa, z),
                              muscle.single_force(2, p_pa, z)))
    g = muscle.geometry
    rest_tension = muscle.force(p_pa + g.p0, g.l_m0)
    band = hysteresis * rest_tension * np.where(m_code == 0, 2.0, 1.0)
    true_force = clean + plan["sign"] * band
    measured, curve_rows = _relative_noise(plan, true_force, band, noise_rel, rng)
    frame = _validated_frame(p_pa, z, measured, m_code, plan["sign"], g,
                             f"lower noise_rel ({noise_rel:g})",
                             "pamident.muscle.synthetic.generate_pam_forces")
    given = {"pressures_bar": tuple(plan["pair_levels"]), "stroke_mm": float(stroke_mm),
             "step_mm": float(step_mm), "single_muscle": bool(single_muscle),
             "single_pressures_bar": tuple(float(v) for v in single_pressures_bar),
             "single_stroke_mm": tuple(float(v) for v in single_stroke_mm),
             "hysteresis": float(hysteresis), "noise_rel": float(noise_rel),
             "pressure_wander_bar": float(pressure_wander_bar)}
    truth = _pam_forces_truth(muscle, plan, given, seed, curve_rows, frame,
                              stroke_mm=stroke_mm, step_mm=step_mm, single_muscle=single_muscle,
                              single_stroke_mm=single_stroke_mm, hysteresis=hysteresis,
                              noise_rel=noise_rel, pressure_wander_bar=pressure_wander_bar)
    return frame, truth


def _checked(muscle, default: Muscle, seed, **amounts) -> Muscle:
    """The ground-truth muscle, with the imperfection amounts and the seed checked."""
    muscle = default if muscle is None else muscle
    if not isinstance(muscle, Muscle):
        raise UsageError("muscle must be a pamident.muscle.models.Muscle")
    for name, value in amounts.items():
        if not (math.isfinite(value) and value >= 0):
            raise UsageError(f"{name} must be a number ≥ 0, got {value!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"seed must be a whole number ≥ 0, got {seed!r}")
    return muscle


def _pam_forces_plan(muscle, pressures_bar, stroke_mm, step_mm, single_muscle,
                     single_pressures_bar, single_stroke_mm) -> dict:
    """The test plan, row by row: muscle, set level, z and branch sign.

    Loading raises the measured force: z up for the pair and muscle 2, z down (stretch)
    for muscle 1.
    """
    g = muscle.geometry
    rated = g.p_max_gauge / BAR
    l0_mm = g.l_m0 * 1e3
    lmin_mm = muscle.min_length * 1e3
    pair_levels = _levels(pressures_bar, "pressures_bar", rated)
    z_pair = _grid(-float(stroke_mm), float(stroke_mm), float(step_mm), "stroke_mm")
    if l0_mm - stroke_mm <= lmin_mm:
        raise UsageError(f"stroke_mm = {stroke_mm:g} shortens a muscle to or below its maximum "
                         f"contraction ({lmin_mm:g} mm)")
    if single_muscle:
        single_levels = _levels(single_pressures_bar, "single_pressures_bar", rated)
        lo, hi = (float(v) for v in single_stroke_mm)
        dl = _grid(lo, hi, float(step_mm), "single_stroke_mm")
        if l0_mm + lo <= lmin_mm:
            raise UsageError(
                f"single_stroke_mm starts at l = {l0_mm + lo:g} mm, at or below the muscle's "
                f"maximum contraction ({lmin_mm:g} mm), where it cannot pull; start higher"
            )
    else:
        single_levels, dl = [], np.empty(0)
    plan_m, plan_p, plan_z, plan_s = [], [], [], []

    def add(m, level, z, sign):
        plan_m.append(np.full(z.size, m))
        plan_p.append(np.full(z.size, level))
        plan_z.append(z)
        plan_s.append(np.full(z.size, sign))

    for level in pair_levels:
        add(0, level, z_pair, +1)
        add(0, level, z_pair[::-1], -1)
    for m in (1, 2):
        for level in single_levels:
            # The isobar stretches the muscle from its shortest to its longest length.
            z_load = -dl if m == 1 else dl
            add(m, level, z_load, +1)
            add(m, level, z_load[::-1], -1)
    return {"muscle": np.concatenate(plan_m), "set_bar": np.concatenate(plan_p),
            "z_mm": np.round(np.concatenate(plan_z), 9), "sign": np.concatenate(plan_s),
            "pair_levels": pair_levels, "single_levels": single_levels,
            "curves": ((0, pair_levels), (1, single_levels), (2, single_levels))}


def _recorded_pressure(set_bar, wander_bar: float, rng) -> np.ndarray:
    """Set level plus Gaussian wander, rounded to the sensor resolution [bar]."""
    p_bar = set_bar + rng.normal(0.0, wander_bar, set_bar.size) if wander_bar > 0 \
        else set_bar.copy()
    return np.round(p_bar / PRESSURE_RESOLUTION_BAR) * PRESSURE_RESOLUTION_BAR


def _relative_noise(plan, true_force, band, noise_rel: float, rng):
    """Noise per curve: σ = noise_rel · peak |force| of that curve (both branches)."""
    m_code, set_bar = plan["muscle"], plan["set_bar"]
    sigma = np.zeros(m_code.size)
    curve_rows = []
    for m, levels in plan["curves"]:
        for level in levels:
            sel = (m_code == m) & (set_bar == level)
            s = noise_rel * float(np.max(np.abs(true_force[sel])))
            sigma[sel] = s
            curve_rows.append({
                "muscle": "pair" if m == 0 else str(m),
                "pressure_bar": level,
                "rows": int(sel.sum()),
                "noise_std_N": _round(s),
                "hysteresis_half_width_N": _round(float(np.median(band[sel]))),
            })
    return true_force + rng.normal(0.0, 1.0, m_code.size) * sigma, curve_rows


def _validated_frame(p_pa, z, force, m_code, sign, geometry, advice: str, source: str,
                     **kw):
    """The rows through the reader's checks (errors become the caller's UsageError)."""
    from pamident.muscle.forcedata import ForceData

    with warnings.catch_warnings():
        # The reader's checks guard the generator against itself (errors still raise);
        # its notes, such as "only one pressure level", describe a plan the caller chose.
        warnings.simplefilter("ignore", DataWarning)
        try:
            data = ForceData.from_arrays(
                p_pa, z, force, muscle=m_code,
                branch=np.where(sign > 0, "loading", "unloading"), geometry=geometry,
                source=source, **kw)
        except DataError as exc:
            # e.g. noise so large that tensions near maximum contraction go negative
            raise UsageError(f"this plan gives a table the reader refuses ({exc}); {advice} "
                             "or change the plan") from None
    return data.to_frame()


def _call(function: str, given: Mapping, defaults: Mapping, muscle, default_muscle, seed) -> str:
    """The equivalent Python call: the arguments that differ from the defaults."""
    changed = [f"{k}={v!r}" for k, v in given.items() if v != defaults[k]]
    if muscle != default_muscle:
        changed.insert(0, "muscle=Muscle.from_dict(truth)")
    return f"{function}(" + ", ".join([*changed, f"seed={int(seed)}"]) + ")"


def _muscle_truth(muscle: Muscle) -> dict:
    """Model, params and constants in JSON units, rounded for a stable text."""
    description = muscle.to_dict()
    return {"model": description["model"],
            "params": {k: {"value": _round(v["value"]), "unit": v["unit"]}
                       for k, v in description["params"].items()},
            "constants": {k: _round(v) for k, v in description["constants"].items()}}


def _pam_forces_truth(muscle, plan, given, seed, curve_rows, frame, *, stroke_mm, step_mm,
                      single_muscle, single_stroke_mm, hysteresis, noise_rel,
                      pressure_wander_bar) -> dict:
    """The truth document of :func:`generate_pam_forces`."""
    from pamident.muscle.forcedata import geometry_to_meta

    defaults = {"pressures_bar": PAIR_PRESSURES_BAR, "stroke_mm": 18.0, "step_mm": 1.0,
                "single_muscle": True, "single_pressures_bar": SINGLE_PRESSURES_BAR,
                "single_stroke_mm": SINGLE_STROKE_MM, "hysteresis": 0.01, "noise_rel": 0.01,
                "pressure_wander_bar": 0.002}
    function = "pamident.muscle.synthetic.generate_pam_forces"
    return {
        "description": ("Synthetic pneumatic-muscle force tests "
                        "(docs/formats.md#pam-forces-csv): equal-pressure pair tests and single-muscle isobars of a known muscle, with "
                        "friction-like hysteresis, pressure wander and load-cell noise. "
                        "Not a measurement."),
        "generator": function,
        "generator_version": GENERATOR_VERSION,
        "seed": int(seed),
        "call": _call(function, given, defaults, muscle, Muscle(), seed),
        **_muscle_truth(muscle),
        "header": geometry_to_meta(muscle.geometry),
        "derived": _derived(muscle),
        "tests": {
            "pair": {"pressures_bar": plan["pair_levels"], "stroke_mm": float(stroke_mm),
                     "step_mm": float(step_mm),
                     "force": "load-cell force F2(p, lm0 + z) - F1(p, lm0 - z) [N]"},
            "single": ({"muscles": [1, 2], "pressures_bar": plan["single_levels"],
                        "length_change_mm": [float(v) for v in single_stroke_mm],
                        "step_mm": float(step_mm),
                        "force": "tension of the muscle [N]; muscle 1 at lm0 - z, muscle 2 at lm0 + z"}
                       if single_muscle else None),
            "branches": {"loading": "measured force being increased: z rising for the pair "
                                    "and muscle 2, z falling (stretch) for muscle 1",
                         "unloading": "the return stroke"},
        },
        "hysteresis": {
            "kind": "friction band proportional to pressure",
            "fraction_of_rest_tension": float(hysteresis),
            "definition": ("each muscle's tension is offset by +h on loading and -h on "
                           "unloading, h = fraction_of_rest_tension * F(p, lm0); pair rows "
                           "carry +-2h (both muscles rub)"),
        },
        "noise": {
            "kind": "additive gaussian",
            "noise_rel": float(noise_rel),
            "relative_to": "peak |force| of each curve (muscle kind and pressure level, both branches)",
        },
        "pressure_wander": {
            "std_bar": float(pressure_wander_bar),
            "resolution_bar": PRESSURE_RESOLUTION_BAR,
            "definition": "recorded gauge pressure = set level + gaussian wander, rounded to "
                          "the resolution; forces are computed at the recorded pressure",
        },
        "curves": curve_rows,
        "rows": int(len(frame)),
        "columns": list(frame.columns),
    }


def _round(value: float) -> float:
    """12 significant digits: stable text in the truth file (no 22.999999999999996°)."""
    return float(f"{float(value):.12g}")


def _derived(muscle: Muscle) -> dict:
    """Combinations the pair data determine, for checking fits (docs/model/muscle.md#identifiability)."""
    out: dict[str, float | str] = {"min_length_mm": _round(muscle.min_length * 1e3)}
    if isinstance(muscle.model, ExponentialModel):
        G = ExponentialModel.lumped_gain(muscle.geometry, **muscle.params)
        out["lumped_gain_N_per_bar"] = _round(G * BAR)
        out["pair_force"] = "-2*G*(p - p0)*sinh(z/nu_m) for F1 - F2; the load cell reads the negative"
    return out


def _meta_start(truth: Mapping, truth_name: str) -> dict:
    """``source``, ``command``, ``truth`` and the ``header`` keys of a synthetic file."""
    meta = {"source": f"synthetic: {truth['generator']} v{truth['generator_version']}, "
                      f"seed {truth['seed']}; not a measurement"}
    if truth.get("command"):
        meta["command"] = truth["command"]
    meta["truth"] = truth_name
    meta.update(truth["header"])
    return meta


def pam_forces_meta(truth: Mapping, truth_name: str = "pam_forces.truth.json") -> dict:
    """The ``# key: value`` header of a synthetic pam_forces file, from its truth.

    Parameters
    ----------
    truth : mapping
        As returned by :func:`generate_pam_forces` (optionally with ``"command"``).
    truth_name : str
        File name of the truth JSON, named in the header.

    Returns
    -------
    dict
        ``source``, ``command``, ``truth``, the geometry keys ``d_m_mm``, ``l_m0_mm``,
        ``p0_bar``, ``p_max_bar``, and the noise/hysteresis in words.
    """
    meta = _meta_start(truth, truth_name)
    meta["noise"] = (f"gaussian, sigma = {truth['noise']['noise_rel']:g} x peak |force| "
                     "of each curve")
    meta["hysteresis"] = (f"+-{truth['hysteresis']['fraction_of_rest_tension']:g} x rest "
                          "tension per muscle (+ loading, - unloading)")
    meta["columns"] = ("pressure_bar gauge [bar]; displacement_mm z [mm]; force_N load-cell "
                       "force (pair) or tension (muscle 1, 2) [N]; muscle pair/1/2; branch")
    return meta


# -- isometric tests of a realistic muscle ---------------------------------------------------
#: Seed of the shipped isometric data set (``data/pam_isometric.csv``).
ISOMETRIC_SEED = 20240723
#: Held contractions of the isometric tests [-]: 0 to 13 %, as the public tests of a 10 mm
#: fluidic muscle (docs/model/muscle.md#threshold-models).
ISOMETRIC_CONTRACTIONS = (0.0, 0.04, 0.085, 0.13)
#: Pressure steps of each inflate-vent cycle [bar gauge]: 0 to 6.2 bar in 0.2 bar steps.
ISOMETRIC_PRESSURES_BAR = tuple(round(0.2 * k, 1) for k in range(32))


def realistic_muscle() -> Muscle:
    """The ground truth of the isometric data: a 10 mm fluidic muscle with a threshold.

    ``tondu_lopez_elastic`` with α0 = 23°, k = 1.2, pe0 = 5.85 bar, pe1 = 21.6 bar,
    εe = 0.055 (dm = 10 mm, lm0 = 250 mm): at 6 bar it pulls 430 N at rest length and
    51 N at 13 % contraction, and its threshold pressure rises from 0.58 bar at rest to
    2.0 bar at 4 % and 4.8 bar at 13 % — the behaviour of the public isometric tests of a
    10 mm fluidic muscle (docs/model/muscle.md#threshold-models).

    Returns
    -------
    Muscle

    Examples
    --------
    >>> m = realistic_muscle()
    >>> round(float(m.single_force(1, 6 * BAR, 0.0)))
    430
    """
    return Muscle("tondu_lopez_elastic", {"alpha_0": math.radians(23.0), "k": 1.2,
                                          "p_e0": 5.85 * BAR, "p_e1": 21.6 * BAR,
                                          "eps_e": 0.055})


def _isometric_plan(muscle, contractions, pressures_bar, cycles, muscles) -> dict:
    """Rows of the step protocol: per muscle and held length, ``cycles`` inflate-vent cycles."""
    g = muscle.geometry
    levels = sorted(_levels_allowing_zero(pressures_bar, g.p_max_gauge / BAR))
    eps = [float(e) for e in np.atleast_1d(np.asarray(contractions, dtype=float))]
    if not eps or any(not (-0.1 <= e < 1.0 - muscle.min_length / g.l_m0) for e in eps):
        raise UsageError("contractions must lie between -0.1 and the muscle's maximum "
                         f"contraction {1.0 - muscle.min_length / g.l_m0:.3g}")
    if int(cycles) < 1 or set(muscles) - {1, 2} or not muscles:
        raise UsageError("cycles must be ≥ 1 and muscles a selection of 1 and 2")
    up = np.array(levels)
    cycle = np.concatenate([up, up[-2::-1]])
    sign = np.concatenate([np.ones(up.size), -np.ones(up.size - 1)])
    rows: dict[str, list] = {"muscle": [], "set_bar": [], "z_mm": [], "sign": [], "cycle": []}
    for m in muscles:
        for e in eps:
            z = (1 if m == 1 else -1) * e * g.l_m0 * 1e3    # muscle 1 at lm0 - z
            for c in range(int(cycles)):
                rows["muscle"].append(np.full(cycle.size, m))
                rows["set_bar"].append(cycle)
                rows["z_mm"].append(np.full(cycle.size, round(z, 9) + 0.0))  # no "-0"
                rows["sign"].append(sign)
                rows["cycle"].append(np.full(cycle.size, c))
    out: dict[str, Any] = {k: np.concatenate(v) for k, v in rows.items()}
    out.update(levels=levels, contractions=eps)
    return out


def _levels_allowing_zero(values, rated_bar: float) -> list[float]:
    levels = [float(v) for v in np.atleast_1d(np.asarray(values, dtype=float))]
    if len(levels) < 3 or len(set(levels)) != len(levels):
        raise UsageError("pressures_bar: give 3 or more different pressures")
    if any(not (0 <= v <= rated_bar) for v in levels):
        raise UsageError(f"pressures_bar must lie within [0, {rated_bar:g}] bar gauge")
    return levels


def _sweep_samples(plan: dict, fs: float, rate_bar_s: float):
    """Continuous triangle sweeps replacing each step cycle: time, true pressure, branch."""
    if not (fs > 0 and rate_bar_s > 0):
        raise UsageError("fs and rate_bar_s must be positive")
    top = max(plan["levels"])
    lo = min(plan["levels"])
    period = 2 * (top - lo) / rate_bar_s
    t_cycle = np.arange(0.0, period, 1.0 / fs)
    p_cycle = np.where(t_cycle <= period / 2, lo + rate_bar_s * t_cycle,
                       top - rate_bar_s * (t_cycle - period / 2))
    s_cycle = np.where(t_cycle <= period / 2, 1.0, -1.0)
    keys = np.unique(np.stack([plan["muscle"], plan["z_mm"], plan["cycle"]]), axis=1).T
    out: dict[str, list] = {"muscle": [], "set_bar": [], "z_mm": [], "sign": [], "time": []}
    t0 = 0.0
    order = sorted(keys.tolist(), key=lambda k: (k[0], abs(k[1]), k[2]))
    for m, z, _ in order:
        out["muscle"].append(np.full(t_cycle.size, int(m)))
        out["set_bar"].append(p_cycle)
        out["z_mm"].append(np.full(t_cycle.size, z))
        out["sign"].append(s_cycle)
        out["time"].append(t0 + t_cycle)
        t0 += period
    return {k: np.concatenate(v) for k, v in out.items()}


def generate_isometric_forces(muscle: Muscle | None = None, *,
                              contractions: Sequence[float] = ISOMETRIC_CONTRACTIONS,
                              pressures_bar: Sequence[float] = ISOMETRIC_PRESSURES_BAR,
                              cycles: int = 3, muscles: Sequence[int] = (1, 2),
                              hysteresis: float = 0.03, noise_N: float = 1.5,
                              pressure_wander_bar: float = 0.002, sweep: bool = False,
                              fs: float = 200.0, rate_bar_s: float = 0.5,
                              seed: int = ISOMETRIC_SEED):
    """Isometric tests of a realistic muscle (threshold, hysteresis, repeats) with ground truth.

    Each muscle is held at each contraction while the pressure is stepped up through
    ``pressures_bar`` and back down (inflate, vent), ``cycles`` times: the rig of the public
    tests of a 10 mm fluidic muscle (docs/model/muscle.md#threshold-models). The tension
    follows the ground-truth model at the recorded pressure, times (1 ± ``hysteresis``) on
    the loading (inflating) and unloading (venting) branch — the hysteresis term the fit
    states (:mod:`pamident.identification.hysteresis`) — plus Gaussian load-cell noise of
    ``noise_N``. With ``sweep=True`` each cycle is a continuous triangle sweep at
    ``rate_bar_s`` sampled at ``fs`` (a ``time_s`` column and a ``phase`` column
    inflate/vent), the recording that the reader bins into points.

    Parameters
    ----------
    muscle : Muscle, optional
        Ground truth (default :func:`realistic_muscle`).
    contractions : sequence of float
        Held contractions ε = 1 − l/lm0 [-]; muscle 1 at z = ε·lm0, muscle 2 at z = −ε·lm0.
    pressures_bar : sequence of float
        Pressure steps of a cycle [bar gauge] (3 or more, within the rating).
    cycles : int
        Inflate-vent cycles per held length (the repeats).
    muscles : sequence of int
        Which muscles are tested (1, 2).
    hysteresis : float
        Half-width of the band as a fraction of the tension [-] (+ inflating, − venting).
    noise_N : float
        Load-cell noise σ [N].
    pressure_wander_bar : float
        σ of the recorded pressure about its step (or, in a sweep, of the pressure sensor)
        [bar].
    sweep : bool
        Continuous sweeps instead of steps.
    fs : float
        Sampling rate of a sweep [Hz].
    rate_bar_s : float
        Pressure rate of a sweep [bar/s].
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    frame : pandas.DataFrame
        ``pressure_bar``, ``displacement_mm``, ``force_N``, ``muscle``, ``branch`` (steps)
        or ``time_s``, ``pressure_bar``, ``displacement_mm``, ``force_N``, ``muscle``,
        ``phase`` (sweep).
    truth : dict
        Everything that produced the table, JSON-ready (as :func:`generate_pam_forces`).

    Examples
    --------
    >>> frame, truth = generate_isometric_forces(cycles=1, muscles=(1,))
    >>> len(frame), truth["model"], truth["header"]["protocol"]
    (252, 'tondu_lopez_elastic', 'isometric')
    """
    muscle = _checked(muscle, realistic_muscle(), seed, hysteresis=hysteresis,
                      noise_N=noise_N, pressure_wander_bar=pressure_wander_bar)
    plan = _isometric_plan(muscle, contractions, pressures_bar, cycles, tuple(muscles))
    rows = _sweep_samples(plan, fs, rate_bar_s) if sweep else plan
    rng = np.random.default_rng(seed)
    g = muscle.geometry
    p_true = rows["set_bar"] if sweep else _recorded_pressure(rows["set_bar"],
                                                              pressure_wander_bar, rng)
    m_code, z = rows["muscle"], rows["z_mm"] / 1e3
    tension = np.where(m_code == 1, muscle.single_force(1, p_true * BAR, z),
                       muscle.single_force(2, p_true * BAR, z))
    force = tension * (1.0 + hysteresis * rows["sign"]) + rng.normal(0.0, noise_N, m_code.size)
    p_rec = p_true
    if sweep:   # the sensor's noise on the recorded pressure, not on the muscle
        p_rec = np.round((p_true + rng.normal(0.0, pressure_wander_bar, p_true.size))
                         / PRESSURE_RESOLUTION_BAR) * PRESSURE_RESOLUTION_BAR
    frame = _isometric_frame(rows, p_rec, force, g, sweep)
    given = {"contractions": tuple(plan["contractions"]), "pressures_bar": tuple(plan["levels"]),
             "cycles": int(cycles), "muscles": tuple(int(m) for m in muscles),
             "hysteresis": float(hysteresis), "noise_N": float(noise_N),
             "pressure_wander_bar": float(pressure_wander_bar), "sweep": bool(sweep),
             "fs": float(fs), "rate_bar_s": float(rate_bar_s)}
    return frame, _isometric_truth(muscle, plan, given, seed, frame)


def _isometric_frame(rows, p_bar, force, geometry, sweep: bool):
    """The table, checked by the reader (a sweep is checked binned, returned as samples)."""
    import pandas as pd

    source = "pamident.muscle.synthetic.generate_isometric_forces"
    z = rows["z_mm"] / 1e3
    if not sweep:
        return _validated_frame(p_bar * BAR, z, force, rows["muscle"], rows["sign"], geometry,
                                "lower noise_N", source, protocol="isometric")
    phase = np.where(rows["sign"] > 0, "inflate", "vent").astype(object)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        try:
            from pamident.muscle.forcedata import ForceData

            ForceData.from_arrays(p_bar * BAR, z, force, muscle=rows["muscle"],
                                  geometry=geometry, source=source, protocol="isometric",
                                  time=rows["time"], phase=phase)
        except DataError as exc:
            raise UsageError(f"this plan gives a table the reader refuses ({exc}); lower "
                             "noise_N or change the plan") from None
    return pd.DataFrame({"time_s": np.round(rows["time"], 6), "pressure_bar": p_bar,
                         "displacement_mm": rows["z_mm"], "force_N": force,
                         "muscle": [str(int(m)) for m in rows["muscle"]], "phase": phase})


def _isometric_truth(muscle, plan, given, seed, frame) -> dict:
    """The truth document of :func:`generate_isometric_forces`."""
    from pamident.muscle.forcedata import geometry_to_meta

    g = muscle.geometry
    defaults = {"contractions": ISOMETRIC_CONTRACTIONS, "pressures_bar": ISOMETRIC_PRESSURES_BAR,
                "cycles": 3, "muscles": (1, 2), "hysteresis": 0.03, "noise_N": 1.5,
                "pressure_wander_bar": 0.002, "sweep": False, "fs": 200.0, "rate_bar_s": 0.5}
    function = "pamident.muscle.synthetic.generate_isometric_forces"
    lengths = [g.l_m0 * (1 - e) for e in plan["contractions"]]
    return {
        "description": ("Synthetic isometric tests of a pneumatic muscle with a threshold "
                        "pressure (docs/formats.md#isometric-tests): each muscle held at each "
                        "contraction while the pressure is stepped up and vented, repeated, "
                        "with hysteresis, pressure wander and load-cell noise. Not a "
                        "measurement."),
        "generator": function,
        "generator_version": GENERATOR_VERSION,
        "seed": int(seed),
        "call": _call(function, given, defaults, muscle, realistic_muscle(), seed),
        **_muscle_truth(muscle),
        "header": {**geometry_to_meta(g), "protocol": "isometric"},
        "derived": {
            "contraction": [_round(e) for e in plan["contractions"]],
            "threshold_pressure_bar": [_round(float(muscle.threshold_pressure(x)) / BAR)
                                       for x in lengths],
            "force_at_6_bar_N": [_round(float(muscle.force(g.p0 + 6 * BAR, x))) for x in lengths],
            "min_length_mm": _round(muscle.min_length * 1e3),
        },
        "tests": {
            "protocol": "isometric",
            "muscles": list(given["muscles"]),
            "contractions": [_round(e) for e in plan["contractions"]],
            "displacement_mm": {str(m): [_round((1 if m == 1 else -1) * e * g.l_m0 * 1e3)
                                         for e in plan["contractions"]]
                                for m in given["muscles"]},
            "pressures_bar": list(plan["levels"]),
            "cycles": given["cycles"],
            "sweep": ({"fs_Hz": given["fs"], "rate_bar_per_s": given["rate_bar_s"]}
                      if given["sweep"] else None),
            "branches": {"loading": "inflating (pressure rising)",
                         "unloading": "venting (pressure falling)"},
        },
        "hysteresis": {
            "kind": "fraction of tension",
            "fraction": float(given["hysteresis"]),
            "definition": ("the tension is F * (1 + fraction) while inflating and "
                           "F * (1 - fraction) while venting, F the model's tension"),
        },
        "noise": {"kind": "additive gaussian", "std_N": float(given["noise_N"])},
        "pressure_wander": {
            "std_bar": float(given["pressure_wander_bar"]),
            "resolution_bar": PRESSURE_RESOLUTION_BAR,
            "definition": ("recorded gauge pressure = step + gaussian wander (a sweep: the "
                           "sensor's noise), rounded to the resolution"),
        },
        "rows": int(len(frame)),
        "columns": list(frame.columns),
    }


def pam_isometric_meta(truth: Mapping, truth_name: str = "pam_isometric.truth.json") -> dict:
    """The ``# key: value`` header of a synthetic isometric file, from its truth.

    Parameters
    ----------
    truth : mapping
        As returned by :func:`generate_isometric_forces` (optionally with ``"command"``).
    truth_name : str
        File name of the truth JSON, named in the header.

    Returns
    -------
    dict
        ``source``, ``command``, ``truth``, the geometry keys, ``protocol``, ``repeats`` and
        the noise/hysteresis in words.
    """
    meta = _meta_start(truth, truth_name)
    meta["repeats"] = f"{truth['tests']['cycles']} inflate-vent cycles per held length"
    meta["noise"] = f"gaussian, sigma = {truth['noise']['std_N']:g} N"
    meta["hysteresis"] = (f"tension x (1 +- {truth['hysteresis']['fraction']:g}) "
                          "(+ inflating, - venting)")
    sweep = truth["tests"].get("sweep")
    meta["columns"] = (("time_s [s]; " if sweep else "")
                       + "pressure_bar gauge [bar]; displacement_mm z [mm] (muscle 1 at "
                       "lm0 - z, muscle 2 at lm0 + z); force_N tension [N]; muscle 1/2; "
                       + ("phase inflate/vent" if sweep else "branch loading = inflating"))
    return meta

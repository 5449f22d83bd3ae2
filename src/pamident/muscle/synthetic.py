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

:func:`~pamident.io.truth.write_with_truth` writes a table and its ``<stem>.truth.json``
atomically and byte for byte reproducibly; ``pamident synth`` is the command-line face of
both.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError, positive_number

# shared by every synthetic data set; re-exported here, where they were defined first
from pamident.io.truth import truth_path_for, write_with_truth
from pamident.muscle.models import ExponentialModel, Muscle
from pamident.units import BAR

__all__ = ["GENERATOR_VERSION", "DEFAULT_SEED", "PAIR_PRESSURES_BAR",
           "SINGLE_PRESSURES_BAR", "SINGLE_STROKE_MM", "PRESSURE_RESOLUTION_BAR",
           "generate_pam_forces", "pam_forces_meta", "truth_path_for", "write_with_truth"]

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
    from pamident.muscle.forcedata import ForceData, geometry_to_meta

    muscle = Muscle() if muscle is None else muscle
    if not isinstance(muscle, Muscle):
        raise UsageError("muscle must be a pamident.muscle.models.Muscle")
    for name, value in (("hysteresis", hysteresis), ("noise_rel", noise_rel),
                        ("pressure_wander_bar", pressure_wander_bar)):
        if not (math.isfinite(value) and value >= 0):
            raise UsageError(f"{name} must be a number ≥ 0, got {value!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise UsageError(f"seed must be a whole number ≥ 0, got {seed!r}")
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

    # Test plan, row by row: (muscle, set level, z, branch sign). Loading raises the
    # measured force: z up for the pair and muscle 2, z down (stretch) for muscle 1.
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
    m_code = np.concatenate(plan_m)
    set_bar = np.concatenate(plan_p)
    z_mm = np.round(np.concatenate(plan_z), 9)
    sign = np.concatenate(plan_s)

    rng = np.random.default_rng(seed)
    p_bar = set_bar + rng.normal(0.0, pressure_wander_bar, set_bar.size) if pressure_wander_bar > 0 \
        else set_bar.copy()
    p_bar = np.round(p_bar / PRESSURE_RESOLUTION_BAR) * PRESSURE_RESOLUTION_BAR
    p_pa = p_bar * BAR
    z = z_mm / 1e3

    clean = np.where(m_code == 0, muscle.pair_force(p_pa, z),
                     np.where(m_code == 1, muscle.single_force(1, p_pa, z),
                              muscle.single_force(2, p_pa, z)))
    rest_tension = muscle.force(p_pa + g.p0, g.l_m0)
    band = hysteresis * rest_tension * np.where(m_code == 0, 2.0, 1.0)
    true_force = clean + sign * band

    # Noise per curve: σ = noise_rel · peak |force| of that curve (both branches).
    sigma = np.zeros(m_code.size)
    curve_rows = []
    for m, levels in ((0, pair_levels), (1, single_levels), (2, single_levels)):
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
    measured = true_force + rng.normal(0.0, 1.0, m_code.size) * sigma

    with warnings.catch_warnings():
        # The reader's checks guard the generator against itself (errors still raise);
        # its notes, such as "only one pressure level", describe a plan the caller chose.
        warnings.simplefilter("ignore", DataWarning)
        try:
            data = ForceData.from_arrays(
                p_pa, z, measured, muscle=m_code,
                branch=np.where(sign > 0, "loading", "unloading"), geometry=g,
                source="pamident.muscle.synthetic.generate_pam_forces",
            )
        except DataError as exc:
            # e.g. noise so large that tensions near maximum contraction go negative
            raise UsageError(f"this plan gives a table the reader refuses ({exc}); lower "
                             f"noise_rel ({noise_rel:g}) or change the plan") from None
    frame = data.to_frame()

    defaults = {"pressures_bar": PAIR_PRESSURES_BAR, "stroke_mm": 18.0, "step_mm": 1.0,
                "single_muscle": True, "single_pressures_bar": SINGLE_PRESSURES_BAR,
                "single_stroke_mm": SINGLE_STROKE_MM, "hysteresis": 0.01, "noise_rel": 0.01,
                "pressure_wander_bar": 0.002}
    given = {"pressures_bar": tuple(pair_levels), "stroke_mm": float(stroke_mm),
             "step_mm": float(step_mm), "single_muscle": bool(single_muscle),
             "single_pressures_bar": tuple(float(v) for v in single_pressures_bar),
             "single_stroke_mm": tuple(float(v) for v in single_stroke_mm),
             "hysteresis": float(hysteresis), "noise_rel": float(noise_rel),
             "pressure_wander_bar": float(pressure_wander_bar)}
    changed = [f"{k}={v!r}" for k, v in given.items() if v != defaults[k]]
    if muscle != Muscle():
        changed.insert(0, "muscle=Muscle.from_dict(truth)")
    call = "pamident.muscle.synthetic.generate_pam_forces(" + ", ".join([*changed, f"seed={int(seed)}"]) + ")"

    description = muscle.to_dict()
    truth = {
        "description": ("Synthetic pneumatic-muscle force tests "
                        "(docs/formats.md#pam-forces-csv): equal-pressure pair tests and single-muscle isobars of a known muscle, with "
                        "friction-like hysteresis, pressure wander and load-cell noise. "
                        "Not a measurement."),
        "generator": "pamident.muscle.synthetic.generate_pam_forces",
        "generator_version": GENERATOR_VERSION,
        "seed": int(seed),
        "call": call,
        "model": description["model"],
        "params": {k: {"value": _round(v["value"]), "unit": v["unit"]}
                   for k, v in description["params"].items()},
        "constants": {k: _round(v) for k, v in description["constants"].items()},
        "header": geometry_to_meta(g),
        "derived": _derived(muscle),
        "tests": {
            "pair": {"pressures_bar": pair_levels, "stroke_mm": float(stroke_mm),
                     "step_mm": float(step_mm),
                     "force": "load-cell force F2(p, lm0 + z) - F1(p, lm0 - z) [N]"},
            "single": ({"muscles": [1, 2], "pressures_bar": single_levels,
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
    return frame, truth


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
    meta = {
        "source": "synthetic: pamident.muscle.synthetic.generate_pam_forces "
                  f"v{truth['generator_version']}, seed {truth['seed']}; not a measurement",
    }
    if truth.get("command"):
        meta["command"] = truth["command"]
    meta["truth"] = truth_name
    meta.update(truth["header"])
    meta["noise"] = (f"gaussian, sigma = {truth['noise']['noise_rel']:g} x peak |force| "
                     "of each curve")
    meta["hysteresis"] = (f"+-{truth['hysteresis']['fraction_of_rest_tension']:g} x rest "
                          "tension per muscle (+ loading, - unloading)")
    meta["columns"] = ("pressure_bar gauge [bar]; displacement_mm z [mm]; force_N load-cell "
                       "force (pair) or tension (muscle 1, 2) [N]; muscle pair/1/2; branch")
    return meta

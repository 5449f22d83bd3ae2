"""The result of a dynamic identification of the seat, and its verdict.

:class:`SeatIdentification` (kind ``seat_identification``) is a
:class:`~pamident.identification.result.FitResult`: the same parameter table, status
words, identifiability record, report layout and JSON keys as the muscle and passive fits
(``docs/identification.md#dynamic-identification``), plus what a dynamic identification
adds — ``nrmse`` of the simulated channels, the ``adequacy`` verdict, the ``validation``
on a second record, ``derived`` quantities (the dissipated force at 0.1 m/s), the
equation-error start, the bootstrap and the identified ``seat``.

Its "force" is the body's inertial force m1·a1: ``rms_error_N`` is m1 × the rms error of
the simulated body acceleration, the quantity the force balance of the model gets wrong.

:func:`judge` gives every quantity its status and builds the identifiability record;
:func:`nrmse_table` and :func:`adequacy_verdict` say how well a simulation reproduces a record;
:func:`build_result` assembles the result of :func:`pamident.identification.dynamic.identify_seat`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.identification.identifiability import Identifiability, analyse, verdict_sentence
from pamident.identification.result import FitResult
from pamident.params import ParamSpec

__all__ = ["SeatIdentification", "judge", "nrmse_table", "adequacy_verdict", "build_result",
           "CHANNEL_NAMES"]

#: Channel → its name in ``nrmse`` (and the units of its series).
CHANNEL_NAMES = {"body_acc": "body_acc", "z": "displacement", "p1": "p1", "p2": "p2"}
#: NRMSE over the noise floor below which a simulation reproduces a record to within its
#: noise.
_WITHIN_NOISE = 2.0


# --------------------------------------------------------------------------------------
# How well a simulation reproduces a record
# --------------------------------------------------------------------------------------
def nrmse_table(sim, seat, free: Mapping[str, np.ndarray], noise: Mapping[str, float]) -> dict:
    """NRMSE of a free-run simulation against its record, and what the noise alone gives.

    NRMSE = ‖y − ŷ‖ / ‖y − mean(y)‖ (the ``fit`` of MATLAB's ``compare`` is 100·(1 − NRMSE))
    over the record after the washout, both low-passed alike. The noise floor is the NRMSE
    the sensor noise alone would cause: the output's own noise in the compared band, and
    the effect of the platform sensor's noise on the simulation (the seat simulated again
    with that much noise added to its input).

    Parameters
    ----------
    sim : SegmentSimulator
        The simulator of the record (its filter, washout and rates).
    seat : Seat
        The seat simulated.
    free : mapping
        :meth:`~pamident.identification.shooting.SegmentSimulator.free_run` of the seat.
    noise : mapping
        Sensor noise per channel [SI] (``platform_acc`` included).

    Returns
    -------
    dict
        ``nrmse``, ``fit_percent`` and ``noise_floor`` per channel (``body_acc``,
        ``displacement``, ``p1``, ``p2``).
    """
    rec = sim.record
    i0 = min(int(round(sim.washout_s * rec.fs)), rec.n // 2)
    again = None
    if noise.get("platform_acc", 0.0) > 0:
        again = sim.free_run(seat, input_noise=noise["platform_acc"], seed=1)
    out: dict[str, dict[str, Any]] = {"nrmse": {}, "fit_percent": {}, "noise_floor": {}}
    for c in sim.channels:
        y = sim.lowpass(getattr(rec, c))[i0:]
        yhat = sim.lowpass(free[c])[i0:]
        spread = float(np.linalg.norm(y - y.mean()))
        if spread == 0:
            continue
        name = CHANNEL_NAMES[c]
        value = float(np.linalg.norm(y - yhat) / spread)
        own = noise.get(c, 0.0) * math.sqrt(min(2.0 * sim.prefilter, 1.0)) * math.sqrt(y.size)
        moved = 0.0
        if again is not None:
            moved = float(np.linalg.norm(sim.lowpass(again[c])[i0:] - yhat))
        out["nrmse"][name] = value
        out["fit_percent"][name] = 100.0 * (1.0 - value)
        out["noise_floor"][name] = float(math.hypot(own, moved) / spread)
    return out


def adequacy_verdict(table: Mapping, what: str) -> dict:
    """Whether the model describes a record, in words.

    Parameters
    ----------
    table : mapping
        :func:`nrmse_table`.
    what : str
        The record in words (``"the identification record"``).

    Returns
    -------
    dict
        ``lack_of_fit`` (some channel's NRMSE is above twice its noise floor), ``worst``
        (that channel), ``ratio`` (its NRMSE over its floor) and ``sentence``.
    """
    ratios = {c: v / max(table["noise_floor"].get(c, 0.0), 1e-12) for c, v in table["nrmse"].items()}
    worst = max(ratios, key=lambda c: ratios[c])
    n, floor = table["nrmse"][worst], table["noise_floor"][worst]
    listing = ", ".join(f"{c} {100 * v:.3g} %" for c, v in table["nrmse"].items())
    if ratios[worst] <= _WITHIN_NOISE:
        sentence = (f"The identified seat reproduces {what} to within its noise (NRMSE {listing}; "
                    f"the sensor noise alone gives {100 * floor:.2g} % on {worst}).")
    elif n <= 0.1:
        sentence = (f"The identified seat describes {what} well (NRMSE {listing}), but above its "
                    f"noise ({100 * floor:.2g} % on {worst}): some dynamics are not in the model.")
    elif n <= 0.3:
        sentence = (f"The identified seat describes {what} only approximately (NRMSE {listing}, "
                    f"noise alone {100 * floor:.2g} % on {worst}): the model misses part of the "
                    "dynamics (another friction or bumper law, a flexible mount, the wrong "
                    "controller or mass?); treat its parameters as an effective fit.")
    else:
        sentence = (f"The identified seat does not describe {what} (NRMSE {listing}): check the "
                    "load mass, the controller, the channel units, that the channels are aligned "
                    "in time and that z is body minus platform; its parameters should not be "
                    "used.")
    return {"lack_of_fit": bool(ratios[worst] > _WITHIN_NOISE), "worst": worst,
            "ratio": float(ratios[worst]), "sentence": sentence}


# --------------------------------------------------------------------------------------
# The verdict per quantity
# --------------------------------------------------------------------------------------
def _dissipated(values: Mapping[str, float], speed: float = 0.1) -> float:
    return values["fd0"] * math.tanh(speed / values["v0"]) + values["c"] * speed


def _derived(values: Mapping[str, float], free, cov) -> dict:
    """Dissipated force at 0.1 m/s and the springs' frequency, with delta-method errors."""
    def stderr(func):
        if cov is None:
            return None
        grad = []
        for k in free:
            h = 1e-6 * max(abs(values[k]), 1e-9)
            grad.append((func({**values, k: values[k] + h}) - func({**values, k: values[k] - h}))
                        / (2 * h))
        var = float(np.asarray(grad) @ cov @ np.asarray(grad))
        return math.sqrt(var) if var >= 0 and math.isfinite(var) else None

    return {"dissipated_force_0p1mps_N": {"value": _dissipated(values), "stderr": stderr(_dissipated),
                                          "unit": "N",
                                          "formula": "Fd0·tanh(0.1 m/s / v0) + c·0.1 m/s"}}


def judge(prep, ee_stage: dict, oe_stage: dict, unc: dict, *, max_rel_stderr: float = 0.5):
    """The status of every quantity and the identifiability record, with its sentence.

    Parameters
    ----------
    prep : Prepared
        Stage 1 of :func:`~pamident.identification.dynamic.identify_seat`.
    ee_stage, oe_stage, unc : dict
        Stages 2, 3 and 4.
    max_rel_stderr : float
        Largest relative standard error of an identified quantity.

    Returns
    -------
    statuses : dict
        Status per quantity.
    ident : Identifiability
    """
    from pamident.identification.equation_error import BUMPER

    fit = oe_stage["fit"]
    values = fit.values
    free = fit.free
    stderr = {**{k: v for k, v in ee_stage["stderr"].items() if v is not None},
              **unc["stderr"]}
    statuses: dict[str, str] = {}
    reasons: dict[str, str] = {}
    # flat directions of the scaled sensitivity (structural for these data)
    null, rel_sv, flat = [], [], set()
    if free:
        ref = np.array([max(abs(values[k]), 1e-2 * prep.params[k].typical) for k in free])
        an = analyse(fit.jac * ref, 0.0, 1e-7, np.inf)
        rel_sv = [float(x) for x in an.rel_sv]
        flat = {k for k, w in zip(free, an.structural_weight) if w > 0.01}
        null = [{k: float(x) for k, x in zip(free, col)} for col in an.null.T]
    for k in prep.params:
        if k in prep.fixed:
            statuses[k] = "fixed"
        elif k in BUMPER and not ee_stage["bumpers_reached"]:
            statuses[k] = "prior"
            reasons[k] = "bumpers not reached"
        elif k in ee_stage.get("sum_only", ()):
            statuses[k] = "fitted given priors" if k == "valve_dead_time_s" else "prior"
            reasons[k] = "only the sum of latency and dead time is determined"
        elif k in unc.get("tested", {}) and k not in free:
            t = unc["tested"][k]
            stderr[k] = t["stderr"]
            statuses[k] = ("consistent with zero" if t["stderr"] is not None
                           and t["estimate"] - 2.0 * t["stderr"] <= 0.0 else "not identified")
        elif k in free or k in ee_stage["stderr"]:
            se = stderr.get(k)
            v = values[k]
            if k in flat or se is None:
                statuses[k] = "not identified"
            elif v - 2.0 * se <= 0.0 and prep.params[k].spec.min == 0.0:
                statuses[k] = "consistent with zero"
            elif se > max_rel_stderr * abs(v):
                statuses[k] = "not identified"
            else:
                statuses[k] = "fitted"
        else:
            statuses[k] = "prior"
            reasons[k] = "not fitted"
    analysed = tuple(k for k in prep.params if statuses[k] not in ("fixed",) and
                     (k in free or k in ee_stage["stderr"] or k in unc.get("tested", {})))
    confounded = [k for k in analysed if statuses[k] == "not identified"]
    derived = _derived(values, free, unc["cov"] if set(("fd0", "v0", "c")) <= set(values) else None)
    combos = []
    if {"fd0", "v0", "c"} & set(confounded):
        d = derived["dissipated_force_0p1mps_N"]
        combos.append({"name": "dissipated_force_0p1mps", "symbol": "Fd(0.1)",
                       "formula": d["formula"], "value": d["value"], "stderr": d["stderr"],
                       "unit": "N", "unit_si": "N", "value_display": d["value"],
                       "stderr_display": d["stderr"], "params": ["fd0", "v0", "c"]})
    ident = Identifiability(
        analysed=analysed, singular_values=rel_sv, null_directions=null,
        determined=[k for k in analysed if statuses[k] in ("fitted", "consistent with zero")],
        confounded=confounded,
        resolved_by_prior={k: values[k] for k in prep.params if statuses[k] == "prior"},
        carriers=[k for k in prep.params if statuses[k] == "fitted given priors"],
        fixed_by_user={**{k: values[k] for k in prep.params if statuses[k] == "fixed"},
                       **({"m1": float(prep.seat.passive.m1)}
                          if prep.mass_source == "argument" else {})},
        combinations=combos, structural=[], cost_increase=None,
        consistent_with_zero=[k for k in analysed if statuses[k] == "consistent with zero"],
        extra={"bumpers_reached": bool(ee_stage["bumpers_reached"]),
               "delta_aic_bumpers": ee_stage["delta_aic_bumpers"],
               "max_abs_z_mm": 1e3 * ee_stage["max_abs_z"], "notes": [],
               "known": {k: dict(v) for k, v in prep.known.items()}})
    ident.extra["notes"] = _notes(prep, ee_stage, statuses)
    spec = _spec_of(prep)
    rec = prep.record
    intro = (f"From this shaker test ({rec.duration:.3g} s at {rec.fs:g} Hz, "
             f"{prep.seat.controller.name} controller, |z| up to {1e3 * ee_stage['max_abs_z']:.3g} mm"
             + _known_text(prep))
    ident.sentence = verdict_sentence(
        intro, ident, spec, subject="seat", reasons=reasons,
        undefined=[k for k in confounded if stderr.get(k) is None],
        advice=" ".join(ident.extra["notes"]))
    return statuses, ident


#: Where a known value came from, in words (``argument`` is "fixed by the user").
_SOURCE_WORDS = {"header": "from the file's header", "seat": "of the given seat",
                 "default": "of the default seat"}


def _known_text(prep) -> str:
    """The known seat values not given by the user, with where they came from
    (``", with m1 = 70 kg and ε0 = 0.133 from the file's header"``)."""
    from pamident.identification.identifiability import value_text, words

    specs = prep.seat.parameters()
    groups: dict[str, list[str]] = {}
    for dotted, k in prep.known.items():
        if k["source"] in _SOURCE_WORDS:
            groups.setdefault(k["source"], []).append(value_text(specs[dotted], k["value"]))
    return "".join(f", {words(v)} {_SOURCE_WORDS[s]}" for s, v in groups.items())


def _notes(prep, ee_stage, statuses) -> list[str]:
    notes = list(prep.notes) + list(ee_stage.get("notes", []))
    zmax = 1e3 * ee_stage["max_abs_z"]
    if not ee_stage["bumpers_reached"]:
        notes.append(f"The record never reaches the bumpers (max |z| = {zmax:.3g} mm): zb, kb, "
                     "kb3 and cb are not determined by it and keep their prior values (the data "
                     f"only say zb ≥ {zmax:.3g} mm); excite harder to identify them.")
    if statuses.get("v0") == "not identified":
        notes.append("The friction velocity scale v0 is not determined: the velocity passes "
                     "through the friction's transition too quickly; the dissipated force at "
                     "0.1 m/s is.")
    return notes


def _spec_of(prep):
    def spec(name: str) -> ParamSpec:
        if name == "m1":
            from pamident.seat.passive import PassiveParams

            return PassiveParams.spec("m1")
        return prep.params[name].spec

    return spec


# --------------------------------------------------------------------------------------
# The result
# --------------------------------------------------------------------------------------
@dataclass
class SeatIdentification(FitResult):
    """Result of :func:`pamident.identification.dynamic.identify_seat`.

    Parameters
    ----------
    values, stderr, vary : dict
        Per quantity by JSON key: value [SI], standard error [SI] (None where not
        defined), whether it was fitted.
    identifiability : Identifiability
        What the data determine (with ``bumpers_reached``, ``delta_aic_bumpers``,
        ``max_abs_z_mm`` and ``notes`` added).
    statistics : dict
        ``chisqr``, ``redchi``, ``aic``, ``bic``, ``ndata``, ``nvarys``, ``nfev``,
        ``success``, ``message`` of the output-error fit (scaled residuals).
    rms_error_N, max_error_N, max_relative_error : float
        Errors of the simulated inertial force m1·a1 over the record after the washout [N,
        N, -].
    nrmse : dict
        NRMSE of each simulated channel (``body_acc``, ``displacement``, ``p1``, ``p2``).
    fit_percent, noise_floor : dict
        100·(1 − NRMSE), and the NRMSE the sensor noise alone would give.
    adequacy : dict
        ``lack_of_fit``, ``worst``, ``ratio``, ``sentence``.
    derived : dict
        ``dissipated_force_0p1mps_N``: ``value``, ``stderr`` [N].
    correlations : dict
        ``{a: {b: r}}`` of the fitted quantities.
    seat : Seat
        The identified seat (for the simulator).
    validation : dict or None
        The same figures on a second record (``source``, ``nrmse``, ``fit_percent``,
        ``noise_floor``, ``adequacy``, ``mass_kg``).
    equation_error : dict
        The start: ``values``, ``rms_N``, ``bumpers_reached``, ``delta_aic_bumpers``,
        ``lag_fits``, ``elapsed_s``.
    bootstrap : dict or None
        ``replicates``, ``requested``, ``seed``, ``stderr``, ``values``.
    uncertainty_budget : dict
        Per fitted quantity the parts of its standard error [SI]: ``statistical`` (the
        autocorrelation-consistent covariance), ``numerical`` (the simulator's resolution),
        ``input_noise`` (the platform sensor's noise); the standard error is their
        root-sum-square (:func:`pamident.identification.seat_uncertainty.estimate_uncertainty`).
    settings : dict
        Everything that produced the result.
    stages : list of dict
        The output-error refinements (internal rate, simulations, time, cost).
    noise : dict
        Estimated sensor noise per channel [SI].
    notes : list of str
        What the stages had to say.
    source : str
        The input file.
    elapsed_s : float
        Wall time of the identification [s].
    specs_ : tuple of ParamSpec
        Specs of the quantities, in table order.
    data : dict or None
        ``series`` of the identification record (time, measured and simulated
        channels); None for a result read from JSON.
    fitted_force : ndarray or None
        m1 × the simulated body acceleration [N].
    validation_series : dict or None
        The series of the validation record.
    result, minimizer : object
        The final lmfit fit and its minimizer (None when read back).
    prepared : Prepared or None
        Stage 1 of the identification (None when read back).
    simulator : SegmentSimulator or None
        The final output-error simulator with its scales and start-state responses: the
        objective the estimate minimises, to evaluate other parameter values on (None when
        read back).
    """

    kind = "seat_identification"

    values: dict
    stderr: dict
    vary: dict
    identifiability: Identifiability
    statistics: dict
    rms_error_N: float
    max_error_N: float
    max_relative_error: float
    nrmse: dict
    fit_percent: dict
    noise_floor: dict
    adequacy: dict
    derived: dict
    correlations: dict
    seat: Any
    validation: dict | None = None
    equation_error: dict = field(default_factory=dict)
    bootstrap: dict | None = None
    uncertainty_budget: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    stages: list = field(default_factory=list)
    noise: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    source: str = ""
    elapsed_s: float = 0.0
    specs_: tuple = ()
    data: object = field(default=None, repr=False)
    fitted_force: np.ndarray | None = field(default=None, repr=False)
    validation_series: dict | None = field(default=None, repr=False)
    result: object = field(default=None, repr=False)
    minimizer: object = field(default=None, repr=False)
    prepared: object = field(default=None, repr=False)
    simulator: object = field(default=None, repr=False)

    def specs(self):
        """Specs of the identified quantities (SI, by JSON key)."""
        return tuple(self.specs_)

    def spec(self, name: str) -> ParamSpec:
        """The spec of one quantity, or of the load mass ``m1`` (SI in the JSON).

        Parameters
        ----------
        name : str
            JSON key (``kc``, ``valve_tau_s`` ...) or ``m1``.
        """
        if name == "m1":
            from pamident.seat.passive import PassiveParams

            m1 = PassiveParams.spec("m1")
            return ParamSpec("m1", m1.symbol, m1.default, m1.min, m1.max, m1.unit,
                             description=m1.description)
        return super().spec(name)

    @property
    def passive(self):
        """The identified passive parts (:class:`~pamident.seat.passive.PassiveParams`)."""
        return self.seat.passive

    @property
    def series(self) -> dict:
        """Time, measured and simulated channels of the identification record (SI)."""
        return self.require_data()

    def plot(self, ax=None, **style):
        """Measured against simulated, the Tp overlay and the residuals
        (:func:`pamident.plotting.identplot.identification_plot`).

        Parameters
        ----------
        ax : sequence of 4 matplotlib.axes.Axes, optional
            Axes for body acceleration, displacement, Tp and residuals.
        **style
            Passed to the plot function.

        Returns
        -------
        PamPlot
        """
        from pamident.plotting.identplot import identification_plot

        return identification_plot(self, ax=ax, **style)

    # -- FitResult hooks ---------------------------------------------------------------
    def _measured_force(self):
        s = self.require_data()
        return self.values_m1 * s["body_acc"]

    @property
    def values_m1(self) -> float:
        """The load mass m1 [kg]."""
        return float(self.seat.passive.m1)

    def _read_data(self, path):
        from pamident.identification.dynamic import prepare, validation
        from pamident.identification.shooting import SegmentSimulator

        s = self.settings
        prep = prepare(path, mass=s["mass_kg"], controller=s["controller"], seat=self.seat,
                       internal_rate=s["internal_rate_Hz"])
        sim = SegmentSimulator(prep.record, self.seat, channels=prep.channels(),
                               scales={c: 1.0 for c in prep.channels()},
                               segment_s=s["segment_s"], washout_s=s["washout_s"],
                               internal_rate=s["internal_rate_Hz"], upsample=2,
                               prefilter=s["prefilter_Hz"] / prep.record.fs)
        return validation(prep, self.seat, sim)["series"]

    def _predict(self, data):
        return self.values_m1 * data["body_acc_sim"]

    def _title(self):
        return "pamident identify: the seat from a shaker test (grey-box, output error)"

    def _data_text(self):
        st = self.settings
        return (f"{self.source or 'in memory'}: {self.statistics['ndata']} residuals, "
                f"{st['controller']} controller, m1 = {st['mass_kg']:g} kg ({st['mass_source']})"
                + ("" if "mounting_contraction" not in st else
                   f", ε0 = {st['mounting_contraction']:g} ({st['mounting_source']})"))

    def _settings_text(self):
        st = self.settings
        start = ("each started at the estimated state" if st.get("shooting") == "state"
                 else f"after a {st['washout_s']:g} s washout")
        return (f"equation error, then output error on {st['segment_s']:g} s segments {start} "
                f"at {st['internal_rate_Hz']:g} Hz, loss "
                f"{st['loss']}, outputs compared below {st['prefilter_Hz']:.3g} Hz; "
                f"{self.elapsed_s:.1f} s")

    def _error_lines(self):
        lines = ["NRMSE of the simulation (after the washout): "
                 + ", ".join(f"{c} {100 * v:.3g} % (noise alone {100 * self.noise_floor.get(c, 0):.2g} %)"
                             for c, v in self.nrmse.items()),
                 f"inertial force m1·a1: rms error {self.rms_error_N:.3g} N, max {self.max_error_N:.3g} N",
                 self.adequacy["sentence"]]
        d = self.derived["dissipated_force_0p1mps_N"]
        se = "" if d["stderr"] is None else f" ± {d['stderr']:.2g}"
        lines.append(f"dissipated force at 0.1 m/s (friction + viscous): {d['value']:.4g}{se} N")
        if self.validation:
            v = self.validation
            lines.append(f"validation on {v['source']}: NRMSE "
                         + ", ".join(f"{c} {100 * x:.3g} %" for c, x in v["nrmse"].items()))
            lines.append(v["adequacy"]["sentence"])
        if self.bootstrap:
            b = self.bootstrap
            lines.append(f"bootstrap over segments ({b['replicates']} replicates): stderr "
                         + ", ".join(f"{k} {x:.3g}" for k, x in b["stderr"].items()))
        strong = sorted({",".join(sorted((a, b))) + f" {r:+.2f}"
                         for a, row in self.correlations.items() for b, r in row.items()
                         if abs(r) > 0.9})
        if strong:
            lines.append("strong correlations: " + ", ".join(strong))
        return lines

    # -- the protocol ------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Key figures (:meth:`pamident.identification.result.FitResult.summary`), the NRMSE per channel and the verdict."""
        out = super().summary()
        for c, v in self.nrmse.items():
            out[f"nrmse_{c}"] = v
        out["lack_of_fit"] = bool(self.adequacy["lack_of_fit"])
        out["dissipated_force_0p1mps_N"] = self.derived["dissipated_force_0p1mps_N"]["value"]
        out["bumpers_reached"] = bool(self.identifiability.extra.get("bumpers_reached"))
        if self.validation:
            for c, v in self.validation["nrmse"].items():
                out[f"validation_nrmse_{c}"] = v
        out["elapsed_s"] = self.elapsed_s
        return out

    def _payload(self) -> dict:
        out = self._shared_payload()
        for k, entry in out["params"].items():
            entry["seat_parameter"] = _seat_name(k)
        return {**out, "nrmse": dict(self.nrmse), "fit_percent": dict(self.fit_percent),
                "noise_floor": dict(self.noise_floor), "adequacy": dict(self.adequacy),
                "derived": self.derived, "correlations": self.correlations,
                "seat": self.seat.to_dict(), "validation": self.validation,
                "equation_error": self.equation_error, "bootstrap": self.bootstrap,
                "uncertainty_budget": self.uncertainty_budget,
                "settings": dict(self.settings), "stages": list(self.stages),
                "noise": dict(self.noise), "elapsed_s": self.elapsed_s,
                "specs": {s.name: {"symbol": s.symbol, "unit": s.unit, "min": s.min,
                                   "max": s.max, "description": s.description}
                          for s in self.specs_}}

    @classmethod
    def _from_payload(cls, payload, provenance):
        from pamident.seat.seat import Seat

        specs = tuple(ParamSpec(k, e["symbol"], 0.0, e["min"], e["max"], e["unit"],
                                description=e["description"])
                      for k, e in payload["specs"].items())
        fit = cls(**cls._shared_fields(payload, specs),
                  identifiability=Identifiability.from_dict(payload["identifiability"]),
                  nrmse=dict(payload["nrmse"]), fit_percent=dict(payload["fit_percent"]),
                  noise_floor=dict(payload["noise_floor"]), adequacy=dict(payload["adequacy"]),
                  derived=dict(payload["derived"]), correlations=dict(payload["correlations"]),
                  seat=Seat.from_dict(payload["seat"]), validation=payload.get("validation"),
                  equation_error=dict(payload.get("equation_error") or {}),
                  bootstrap=payload.get("bootstrap"),
                  uncertainty_budget=dict(payload.get("uncertainty_budget") or {}),
                  settings=dict(payload["settings"]),
                  stages=list(payload.get("stages", [])), noise=dict(payload.get("noise", {})),
                  source=payload.get("source") or "", elapsed_s=float(payload.get("elapsed_s", 0.0)),
                  specs_=specs)
        fit._provenance = provenance
        return fit


def _seat_name(key: str) -> str:
    from pamident.seat.shaker import IDENTIFIED

    return IDENTIFIED.get(key, key)


def _lag_dict(fit) -> dict:
    return {"tau_s": fit.tau, "delay_s": fit.delay, "tau_stderr_s": fit.tau_stderr,
            "delay_stderr_s": fit.delay_stderr, "rms": fit.rms, "gain": fit.gain}


def build_result(prep, ee_stage, oe_stage, unc, statuses, ident, seat, checks, settings,
                 elapsed) -> SeatIdentification:
    """Assemble the result of :func:`~pamident.identification.dynamic.identify_seat`.

    Parameters
    ----------
    prep : Prepared
        Stage 1.
    ee_stage, oe_stage, unc : dict
        Stages 2, 3, 4.
    statuses : dict
        Status per quantity (stage 5).
    ident : Identifiability
        The record (stage 5).
    seat : Seat
        The identified seat.
    checks : list of dict
        Stage 6: the identification record, then the validation record if any.
    settings : dict
        The settings.
    elapsed : float
        Wall time [s].
    """
    from pamident.identification.problem import cost

    fit = oe_stage["fit"]
    keys = list(prep.params)
    stderr = {**{k: v for k, v in ee_stage["stderr"].items()}, **unc["stderr"],
              **{k: t["stderr"] for k, t in unc.get("tested", {}).items() if k not in fit.free}}
    se = {k: (stderr.get(k) if statuses[k] in ("fitted", "consistent with zero",
                                               "fitted given priors", "not identified")
              and k not in ident.confounded else None) for k in keys}
    own = checks[0]
    s = own.pop("series")
    m1 = float(seat.passive.m1)
    i0 = min(int(round(settings["washout_s"] * prep.record.fs)), prep.record.n // 2)
    err = m1 * (s["body_acc_sim"][i0:] - s["body_acc"][i0:])
    n, p = fit.residual.size, len(fit.free)
    chisqr = float(fit.residual @ fit.residual)
    stats = {"chisqr": chisqr, "redchi": chisqr / max(n - p, 1),
             "aic": float(n * math.log(max(chisqr / n, 1e-300)) + 2 * p),
             "bic": float(n * math.log(max(chisqr / n, 1e-300)) + math.log(n) * p),
             "ndata": int(n), "nvarys": int(p), "nfev": int(sum(x["simulations"] for x in oe_stage["stages"])),
             "success": bool(fit.success), "message": str(fit.message),
             "cost": float(cost(fit.residual, settings["loss"], settings["f_scale"])),
             "cost_jitter": float(unc.get("jitter", 0.0))}
    validation = None
    vseries = None
    if len(checks) > 1:
        v = dict(checks[1])
        vseries = v.pop("series")
        validation = v
    ee_out = {"values": dict(ee_stage["values"]), "rms_N": ee_stage["rms_N"],
              "bumpers_reached": ee_stage["bumpers_reached"],
              "delta_aic_bumpers": ee_stage["delta_aic_bumpers"],
              "lag_fits": {k: _lag_dict(f) for k, f in ee_stage["lag_fits"].items()},
              "elapsed_s": ee_stage["elapsed_s"]}
    result = SeatIdentification(
        values={k: float(fit.values[k]) for k in keys}, stderr=se,
        vary={k: k in fit.free for k in keys}, identifiability=ident, statistics=stats,
        rms_error_N=float(np.sqrt(np.mean(err**2))), max_error_N=float(np.max(np.abs(err))),
        max_relative_error=float(np.max(np.abs(err)) / max(np.ptp(m1 * s["body_acc"][i0:]), 1e-300)),
        nrmse=own["nrmse"], fit_percent=own["fit_percent"], noise_floor=own["noise_floor"],
        adequacy=own["adequacy"],
        derived=_derived(fit.values, fit.free, unc["cov"]),
        correlations={a: {b: r for b, r in row.items()} for a, row in unc["correlations"].items()},
        seat=seat, validation=validation, equation_error=ee_out, bootstrap=unc["bootstrap"],
        uncertainty_budget=dict(unc.get("budget", {})), settings=settings,
        stages=[{k: v for k, v in st.items()} for st in oe_stage["stages"]],
        noise=dict(prep.noise), notes=list(ident.extra.get("notes", [])),
        source=prep.source, elapsed_s=float(elapsed),
        specs_=tuple(prep.params[k].spec for k in keys), data=s, fitted_force=m1 * s["body_acc_sim"],
        validation_series=vseries, result=fit.result, minimizer=fit.minimizer, prepared=prep,
        simulator=oe_stage["sim"])
    result._provenance = FitResult._provenance_of(prep.source if prep.source != "in memory" else None,
                                                  settings, settings.get("seed"))
    return result

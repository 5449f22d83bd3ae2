"""The claims ledger: every statement the paper makes about its results, as data.

Each :class:`Claim` holds the paper's own words (``quote``, verbatim from the published
text), where it is made (``where``: section, figure), the ``quantity`` that tests it, the
paper's value or wording (``paper``), the acceptance rule in words (``tolerance``) with
its numbers (``tol``), and a ``measure`` (:mod:`pamident.paper.measures`) that computes the
quantity on a simulated seat (an :class:`pamident.paper.evidence.Evidence`) and returns a
:class:`pamident.paper.measures.Measurement` with the verdict — ``reproduced``, ``partly``
or ``not``, and the reason unless reproduced.

:func:`evaluate` measures every claim (:data:`CLAIMS`) on one evidence and returns the
:class:`Ledger`, a result (:mod:`pamident.results`, kind ``claims``) whose
:meth:`Ledger.to_frame` is the report's table (claim / paper / pamident / verdict /
reason) and whose plot is :func:`pamident.plotting.paperplot.claims_plot`. The ledger is
evaluated on the default seat, calibrated to the claims marked ``calibrated``
(:mod:`pamident.paper.calibration`, ``docs/model/calibration.md``); every claim is
evaluated, not every claim passes, and the tests check the first, not the second.

Conventions of the measurements (all stated in the claims' ``quantity``): the runs are
those of ``pamident simulate --excitation CLASS --seed N --duration T``; "contacts" are
entries into the bumpers, |z| > zb (``endstop_contacts``); Tp and the PSD peaks are
those of :class:`pamident.paper.evidence.Evidence`; the air power is the simulator's
``peak_air_power_W`` (flow power, peak of the 1 s moving average;
:mod:`pamident.seat.airpower`).

Examples
--------
>>> [c.id for c in CLAIMS][:3]
['em3_travel', 'em3_contacts', 'em3_tp']
>>> get_claim("air_power_em3").tol["target"]
98.1
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from pamident.errors import UsageError
from pamident.paper.evidence import NOISE_BAND_HZ, Evidence
from pamident.paper.measures import (
    VERDICTS,
    Measurement,
    active_vs,
    air_power,
    air_power_ranking,
    atmega_less_noisy,
    controllers_comparable,
    cost,
    crio_faster,
    crio_resilient,
    em6_peaks,
    fit_error,
    gain_effect,
    impacts,
    input_power_ranking,
    ka2_travel,
    lower_amplitudes,
    passive_uses_no_air,
    resonance,
    set_level,
    summary_band,
    tp_median,
    tp_outside,
    tp_shape,
)
from pamident.results import Provenance, Result

__all__ = ["Claim", "CLAIMS", "get_claim", "Ledger", "evaluate"]


@dataclass(frozen=True)
class Claim:
    """One statement of the paper about its results.

    Parameters
    ----------
    id : str
        Short identifier (``em3_travel``).
    quote : str
        The paper's words, verbatim.
    where : str
        Section and figure/table the statement refers to.
    quantity : str
        What is measured to test it, with its unit and how it is computed.
    paper : str
        The paper's value or wording.
    tolerance : str
        The acceptance rule in words.
    tol : mapping
        The numbers of the rule (used by ``measure`` and by the calibration's loss).
    measure : callable
        ``measure(evidence, claim) -> Measurement``.
    calibrated : bool
        Whether the calibration fits the open parameters to this claim.
    """

    id: str
    quote: str
    where: str
    quantity: str
    paper: str
    tolerance: str
    tol: Mapping[str, Any]
    measure: Callable = field(repr=False, compare=False)
    calibrated: bool = False

    def evaluate(self, evidence: Evidence) -> Measurement:
        """Measure the claim on ``evidence``.

        Parameters
        ----------
        evidence : Evidence
            The simulated seat.
        """
        return self.measure(evidence, self)

    def to_dict(self) -> dict:
        """The claim as data (everything but its measure)."""
        return {"id": self.id, "quote": self.quote, "where": self.where,
                "quantity": self.quantity, "paper": self.paper, "tolerance": self.tolerance,
                "tol": dict(self.tol), "calibrated": self.calibrated}


_EM6_IMPACTS_WHY = ("EM6's spectrum (high-pass 6.5 Hz) lies far above the 2 Hz resonance: "
                    "its platform stroke (1.3 mm rms even at the full ISO level) cannot reach the "
                    "18 mm free stroke unless EM6 is made the strongest input, against the "
                    "paper's ranking of input power")

#: Every statement of the paper about its results (the reproduction targets).
CLAIMS: tuple[Claim, ...] = (
    Claim("em3_travel", "the high amplitudes of suspension displacement (almost ±20 mm—Figure 14b)",
          "§4, Fig. 14b", "max |z| under EM3, both controllers [mm]", "almost ±20 mm",
          "15–22 mm (calibration aims at 19.5 mm)", {"lo": 15.0, "hi": 22.0, "target": 19.5},
          summary_band("max_abs_z_mm", "EM3", "mm"), calibrated=True),
    Claim("em3_contacts", "that create numerous contacts with the end-stop buffers",
          "§4, Fig. 14b", "end-stop contacts (entries into |z| > zb) under EM3 in the record",
          "numerous", "≥ 5 in 120 s", {"lo": 5, "hi": None},
          summary_band("endstop_contacts", "EM3", ""), calibrated=True),
    Claim("em3_tp", "For the excitation signal EM3 (Figure 15b), the transmissibility function "
          "slightly fluctuates around 1", "§4, Fig. 15b",
          "median Tp over 0.5–5 Hz under EM3, both controllers [-]", "slightly fluctuates around 1",
          "median 0.8–1.25 (calibration aims at 1)", {"lo": 0.8, "hi": 1.25, "target": 1.0},
          tp_median("EM3"), calibrated=True),
    Claim("em56_lower_amplitudes", "For the lower vibration amplitudes (Figure 14d,f)",
          "§4, Fig. 14d,f", "max |z| of EM5 and EM6 against EM3 (larger of the two controllers) [mm]",
          "lower than EM3", "EM5 and EM6 below EM3", {}, lower_amplitudes),
    Claim("em5_impacts", "the end-stop impacts occur only occasionally", "§4, Fig. 14d",
          "end-stop contacts under EM5", "only occasionally",
          "at least 1 in the record, at most 1 per 10 s", {"per_10s_max": 1.0, "min_total": 1},
          impacts("EM5", "EM5 at a level that keeps it below EM3 stays inside the free stroke"),
          calibrated=True),
    Claim("em6_impacts", "the end-stop impacts occur only occasionally", "§4, Fig. 14f",
          "end-stop contacts under EM6", "only occasionally",
          "at least 1 in the record, at most 1 per 10 s", {"per_10s_max": 1.0, "min_total": 1},
          impacts("EM6", _EM6_IMPACTS_WHY), calibrated=True),
    Claim("em5_tp_shape", "the transmissibility functions of the active system begin with the "
          "value 1 and tend towards 0", "§4, Fig. 15d",
          "active Tp under EM5: median below 1 Hz → median over 8.5–12.5 Hz [-]",
          "begins at 1, tends towards 0", "start 0.7–1.4, top third ≤ 0.5",
          {"start_lo": 0.7, "start_hi": 1.4, "end_hi": 0.5}, tp_shape("EM5"), calibrated=True),
    Claim("em6_tp_shape", "the transmissibility functions of the active system begin with the "
          "value 1 and tend towards 0", "§4, Fig. 15f",
          "active Tp under EM6: median below 1 Hz → median over 13.7–20 Hz [-]",
          "begins at 1, tends towards 0", "start 0.7–1.4, top third ≤ 0.5",
          {"start_lo": 0.7, "start_hi": 1.4, "end_hi": 0.5}, tp_shape("EM6"), calibrated=True),
    Claim("em5_seat", "the end-stop impacts occur only occasionally; therefore, the "
          "transmissibility functions of the active system begin with the value 1 and tend "
          "towards 0 (typical behavior for active seat suspensions)", "§4, Fig. 15d",
          "SEAT (Wd) under EM5, both controllers [-]", "isolation (typical active seat)",
          "below 0.9", {"lo": None, "hi": 0.9}, summary_band("seat", "EM5", ""), calibrated=True),
    Claim("em6_seat", "the end-stop impacts occur only occasionally; therefore, the "
          "transmissibility functions of the active system begin with the value 1 and tend "
          "towards 0 (typical behavior for active seat suspensions)", "§4, Fig. 15f",
          "SEAT (Wd) under EM6, both controllers [-]", "isolation (typical active seat)",
          "below 0.9", {"lo": None, "hi": 0.9}, summary_band("seat", "EM6", ""), calibrated=True),
    Claim("active_vs_passive", "However, the transmissibility behavior of both active systems "
          "(NI Compact-RIO and custom controller) is much better compared to the passive seat.",
          "§4, Fig. 15", "SEAT of each active seat against the passive seat (muscles held at the "
          "set level), every class", "much better", "active SEAT below the passive one in every class",
          {"ratio_max": 1.0}, active_vs("passive"), calibrated=True),
    Claim("active_vs_vented", "However, the transmissibility behavior of both active systems "
          "(NI Compact-RIO and custom controller) is much better compared to the passive seat.",
          "§4, Fig. 15", "SEAT of each active seat against the vented seat (muscles at "
          "atmospheric pressure), every class", "much better",
          "active SEAT below the vented one in every class", {"ratio_max": 1.0},
          active_vs("vented"), calibrated=True),
    Claim("resonance_em3", "The clear peaks of PSD in Figure 15a and Figure 14c at around 2 Hz "
          "indicate the resonance frequency of the horizontal suspension system", "§4, Fig. 15a",
          "frequency of the body-acceleration PSD peak under EM3 [Hz]", "around 2 Hz", "1.5–2.6 Hz",
          {"lo": 1.5, "hi": 2.6}, resonance("EM3"), calibrated=True),
    Claim("resonance_em5", "The clear peaks of PSD in Figure 15a and Figure 14c at around 2 Hz "
          "indicate the resonance frequency of the horizontal suspension system", "§4, Fig. 14c",
          "frequency of the body-acceleration PSD peak under EM5 [Hz]", "around 2 Hz", "1.5–2.6 Hz",
          {"lo": 1.5, "hi": 2.6}, resonance("EM5"), calibrated=True),
    Claim("em6_peaks", "the several peaks in the range of 4 to 10 Hz in Figure 15e come from the "
          "nonlinear system behavior (e.g., friction) for over-resonant frequencies", "§4, Fig. 15e",
          "local maxima of the EM6 body PSD in 4–10 Hz with ≥ 3 dB prominence", "several peaks",
          "≥ 2 (1 is partly)", {"f_lo": 4.0, "f_hi": 10.0, "prominence_dB": 3.0, "n_min": 2},
          em6_peaks),
    Claim("input_ranking", "The EM3 signal exhibits the lowest frequency range (Figure 13b) but "
          "the highest power. Conversely, the EM6 signal displays the highest frequency range "
          "(Figure 13f) but the lowest power among the signals considered.", "§4, Fig. 13",
          "platform acceleration rms and PSD centroid per class",
          "power EM3 > EM5 > EM6, frequency the reverse",
          "rms EM3 > EM5 > EM6 and centroid EM3 < EM5 < EM6", {}, input_power_ranking,
          calibrated=True),
    Claim("air_power_em3", "98.1 W for excitation EM3", "§4",
          "peak_air_power_W under EM3 (flow power, 1 s mean), both controllers [W]", "98.1 W",
          "within ×1.5", {"factor": 1.5, "target": 98.1}, air_power("EM3"), calibrated=True),
    Claim("air_power_em5", "63.5 W for excitation EM5", "§4",
          "peak_air_power_W under EM5 (flow power, 1 s mean), both controllers [W]", "63.5 W",
          "within ×1.5", {"factor": 1.5, "target": 63.5}, air_power("EM5"), calibrated=True),
    Claim("air_power_em6", "and 31.9 W for excitation EM6", "§4",
          "peak_air_power_W under EM6 (flow power, 1 s mean), both controllers [W]", "31.9 W",
          "within ×1.5", {"factor": 1.5, "target": 31.9},
          air_power("EM6", "EM6, weakest input and far above resonance, moves the body "
                     "and the muscles little: its air use cannot be a third of EM3's"),
          calibrated=True),
    Claim("air_power_ranking", "The maximum power measured for the signals discussed in this "
          "paper is as follows: 98.1 W for excitation EM3, 63.5 W for excitation EM5, and 31.9 W "
          "for excitation EM6.", "§4", "peak_air_power_W ranked over the classes",
          "EM3 > EM5 > EM6 (EM6/EM3 = 0.33)", "EM3 > EM5 > EM6", {}, air_power_ranking,
          calibrated=True),
    Claim("passive_uses_no_air", "In contrast to a passive suspension, the active system "
          "proposed here consumes energy during operation.", "§4",
          "peak air power of the active seats and of both passive references under EM5 [W]",
          "active > 0, passive 0", "active > 0 and passive = 0", {}, passive_uses_no_air),
    Claim("controllers_comparable", "it is evident that the power spectral densities of the "
          "isolated body’s vibrations and the transfer functions of the active suspension system "
          "are comparable for both applied controllers", "§4, Fig. 15",
          "relative gap between the controllers: body a_w and median Tp, per class",
          "comparable", "≤ 5 % (a_w) and ≤ 10 % (Tp)", {"aw_rel": 0.05, "tp_rel": 0.10},
          controllers_comparable),
    Claim("crio_faster", "slightly faster information processing by the NI CompactRIO-9074 "
          "controller", "§4, §5", "mean input-to-output delay of the profiles [ms]",
          "cRIO slightly faster", "cRIO delay below Atmega's", {}, crio_faster),
    Claim("crio_resilient", "its greater resilience to external disturbances", "§4, §5",
          "rms deviation of the body acceleration from the ideal controller's [m/s²]",
          "cRIO more resilient", "cRIO closer to ideal in every class", {}, crio_resilient),
    Claim("atmega_less_noisy", "the noise level of control signals was reduced compared to the "
          "CompactRIO controller", "§5", f"rms of the valve voltages above {NOISE_BAND_HZ:g} Hz [mV]",
          "Atmega less noisy", "Atmega below cRIO in every class", {}, atmega_less_noisy),
    Claim("fit_error", "The obtained discrepancies between these forces do not exceed 10%.",
          "§2, Fig. 3", "max relative error (per curve) of the muscle fit [-]", "under 10 %",
          "< 10 %", {"max": 0.10}, fit_error),
    Claim("set_level", "From the graphs below, it can be seen that when the system displacement "
          "is zero, the pressure in individual muscles is maintained at a set level.", "§2, Fig. 4",
          "pressure the valves deliver at zero force demand over the stroke; mean z of the runs",
          "a set level; seat centred", "equal constant level in both muscles, |mean z| ≤ 0.5 mm",
          {"mean_z_mm": 0.5}, set_level),
    Claim("ka1_comfort", "the higher ka1 improves the ride comfort of the driver", "§2, Eq. 2–3",
          "SEAT with ka1 600 → 1200 N·s/m (Atmega; EM3, EM5)", "higher ka1, better comfort",
          "SEAT falls", {}, gain_effect("seat", "ka1", 600.0, 1200.0, ("EM3", "EM5"))),
    Claim("ka2_travel", "the value of ka2 has the main influence on limiting the suspension travel",
          "§2, Eq. 2–3", "rms of z and end-stop contacts with ka2 900 → 10 000 N/m (Atmega; EM3, "
          "EM5); the maximum is held by the buffers", "higher ka2 limits the travel",
          "rms travel falls and contacts do not rise",
          {"ka2_from": 900.0, "ka2_to": 10000.0, "classes": ("EM3", "EM5"),
           "why_not": "on this seat the displacement feedback, lagged by the 30 ms valve, is a "
                      "stiffness and a negative damping −τ·ka2/(1 + ω²τ²) that eats the sky-hook "
                      "damping and moves the resonance into the excited band: travel grows "
                      "(with an instantaneous valve it falls; notebook 08)"},
          ka2_travel),
    Claim("cost", "achieving more than a tenfold reduction compared to the commercially "
          "available NI CompactRIO-9074 controller", "§5, Table 1",
          "cost ratio of Table 1 (cRIO / custom board)", "more than tenfold", "> 10",
          {"ratio_min": 10.0}, cost),
    Claim("tp_outside_band", "Beyond these frequency ranges, no input vibrations are applied to "
          "the suspension system; therefore, the transmissibility functions tend to infinity as "
          "the ratio of output-to-input.", "§4, Fig. 15",
          "median Tp between 1.1× and 2× the band's upper edge (Atmega) [-]", "tends to infinity",
          "≥ 10", {"min": 10.0}, tp_outside),
)


def get_claim(claim_id: str) -> Claim:
    """The claim called ``claim_id``.

    Parameters
    ----------
    claim_id : str
        The ``id`` of a claim of :data:`CLAIMS`.
    """
    for c in CLAIMS:
        if c.id == claim_id:
            return c
    raise UsageError(f"no claim {claim_id!r}; the ledger has {', '.join(c.id for c in CLAIMS)}")


def _read_back(evidence, claim) -> Measurement:
    raise UsageError(f"claim {claim.id!r} was read from a ledger file and has no measure here")


@dataclass
class Ledger(Result):
    """Every claim with its measurement on one simulated seat (a result, kind ``claims``).

    Parameters
    ----------
    rows : list of (Claim, Measurement)
        In the order of :data:`CLAIMS`.
    settings : dict
        What was measured: :meth:`pamident.paper.evidence.Evidence.describe`.
    evidence : Evidence, optional
        The evidence itself (its runs), when the ledger was just evaluated; None when it
        was read from its JSON.
    """

    rows: list
    settings: dict
    evidence: Any = field(default=None, repr=False, compare=False)

    kind = "claims"

    def counts(self) -> dict:
        """Number of claims per verdict."""
        out = {v: 0 for v in VERDICTS}
        for _, m in self.rows:
            out[m.verdict] += 1
        return out

    def summary(self) -> dict:
        """``claims`` (how many), ``reproduced``, ``partly``, ``not``; the record length
        ``duration_s`` and ``seed`` of the runs."""
        return {"claims": len(self.rows), **self.counts(),
                "duration_s": self.settings.get("duration_s"), "seed": self.settings.get("seed")}

    def to_frame(self):
        """The ledger as the report's table: one row per claim.

        Returns
        -------
        pandas.DataFrame
            Index ``claim``; columns ``statement`` (the quote), ``where``, ``paper``,
            ``tolerance``, ``pamident``, ``verdict``, ``reason``.
        """
        import pandas as pd

        rows = [{"claim": c.id, "statement": c.quote, "where": c.where, "paper": c.paper,
                 "tolerance": c.tolerance, "pamident": m.text, "verdict": m.verdict,
                 "reason": m.reason} for c, m in self.rows]
        return pd.DataFrame(rows).set_index("claim")

    def report(self) -> str:
        """One line per claim: verdict, id, what pamident measured and why not."""
        n = self.counts()
        lines = [f"claims ledger: {n['reproduced']} reproduced, {n['partly']} partly, "
                 f"{n['not']} not (of {len(self.rows)}; {self.settings.get('duration_s', 0):g} s, "
                 f"seed {self.settings.get('seed')})"]
        for c, m in self.rows:
            lines.append(f"  [{m.verdict:>10s}] {c.id}: {m.text}"
                         + (f" — {m.reason}" if m.reason else ""))
        return "\n".join(lines)

    @property
    def provenance(self) -> Provenance:
        """The evidence's settings (record, seed, levels, seat)."""
        return getattr(self, "_provenance", None) or Provenance(
            (), dict(self.settings), self.settings.get("seed"))

    def _payload(self) -> dict:
        return {"evidence": self.settings, "counts": self.counts(),
                "claims": [{**c.to_dict(), "values": m.values, "pamident": m.text,
                            "verdict": m.verdict, "reason": m.reason} for c, m in self.rows]}

    @classmethod
    def _from_payload(cls, payload, provenance) -> Ledger:
        """The ledger as recorded; a claim known here keeps its measure."""
        from pamident._payload import reading, with_provenance

        with reading(cls.kind):
            known = {c.id: c.measure for c in CLAIMS}
            rows = []
            for d in payload["claims"]:
                claim = Claim(d["id"], d["quote"], d["where"], d["quantity"], d["paper"],
                              d["tolerance"], dict(d["tol"]), known.get(d["id"], _read_back),
                              bool(d["calibrated"]))
                rows.append((claim, Measurement(dict(d["values"]), d["pamident"],
                                                d["verdict"], d["reason"])))
            ledger = cls(rows, dict(payload["evidence"]))
        return with_provenance(ledger, provenance)

    def plot(self, ax=None, **style):
        """The ledger at a glance, one row per claim coloured by its verdict
        (:func:`pamident.plotting.paperplot.claims_plot`).

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on (a new figure otherwise).
        **style
            Passed to the plot function (``width`` …).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.paperplot import claims_plot

        return claims_plot(self.to_frame(), ax=ax, **style)


def evaluate(evidence: Evidence | None = None, claims: Sequence[Claim] = CLAIMS) -> Ledger:
    """Measure every claim on a simulated seat.

    Parameters
    ----------
    evidence : Evidence, optional
        The seat and runs (default: the default seat, 120 s, seed 1).
    claims : sequence of Claim
        The claims to measure (default: all of :data:`CLAIMS`).

    Returns
    -------
    Ledger
        One measurement per claim, in order.

    Examples
    --------
    >>> ledger = evaluate(Evidence(duration=4.0), claims=[get_claim("cost")])
    >>> ledger.summary()["reproduced"]
    1
    """
    evidence = evidence if evidence is not None else Evidence()
    return Ledger([(c, c.evaluate(evidence)) for c in claims], evidence.describe(), evidence)

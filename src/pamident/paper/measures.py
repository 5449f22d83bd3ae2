"""How each of the paper's claims is measured on the simulated seat, and what a measure finds.

A *measure* is a function ``measure(evidence, claim) -> Measurement``: it reads what it
needs from an :class:`pamident.paper.evidence.Evidence` (runs, summaries, spectra), compares
it with the claim's tolerance numbers (``claim.tol``) and returns a :class:`Measurement`
with the measured numbers, the text of the ledger's "pamident" column, the verdict and,
unless the claim is reproduced, the reason. The factories below (``summary_band``,
``tp_shape``, …) make the measures several claims share; the claims themselves are the
table :data:`pamident.paper.claims.CLAIMS`.

Verdicts (:data:`VERDICTS`): ``reproduced`` — the simulated seat satisfies the rule;
``partly`` — part of the statement holds (one controller of two, one class of two, the
bound but not the existence of an effect, …); ``not`` — the statement does not hold, and
the reason says by how much and, where known, why.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from pamident.errors import UsageError
from pamident.paper.evidence import ACTIVE, CLASSES, NOISE_BAND_HZ, PASSIVE

__all__ = ["VERDICTS", "Measurement", "summary_band", "tp_median", "tp_shape", "impacts",
           "resonance", "air_power", "active_vs", "gain_effect", "lower_amplitudes",
           "em6_peaks", "input_power_ranking", "air_power_ranking", "passive_uses_no_air",
           "controllers_comparable", "crio_faster", "crio_resilient", "atmega_less_noisy",
           "fit_error", "set_level", "ka2_travel", "cost", "tp_outside"]

#: The possible verdicts.
VERDICTS = ("reproduced", "partly", "not")


@dataclass(frozen=True)
class Measurement:
    """What a claim's measure found on the simulated seat.

    Parameters
    ----------
    values : dict
        The measured numbers, named with their units (e.g. ``{"atmega328p_max_abs_z_mm": 19.8}``).
    text : str
        The measured value(s) as shown in the ledger's "pamident" column.
    verdict : str
        One of :data:`VERDICTS`.
    reason : str
        Why, in one sentence (always given for ``partly`` and ``not``).
    """

    values: dict
    text: str
    verdict: str
    reason: str = ""

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise UsageError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")


# -- formatting and verdict helpers ---------------------------------------------------------

def _fmt(x, digits: int = 3) -> str:
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if x is None or not math.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _short(ctrl: str) -> str:
    return {"atmega328p": "Atmega", "crio9074": "cRIO"}.get(ctrl, ctrl)


def _per_controller(values: Mapping[str, float], unit: str = "", digits: int = 3) -> str:
    u = f" {unit}" if unit else ""
    return ", ".join(f"{_short(c)} {_fmt(v, digits)}{u}" for c, v in values.items())


def _all_or_some(ok: Mapping) -> str:
    n = sum(bool(v) for v in ok.values())
    return "reproduced" if n == len(ok) else ("partly" if n else "not")


def _in(x: float, lo: float | None, hi: float | None) -> bool:
    return (lo is None or x >= lo) and (hi is None or x <= hi) and math.isfinite(x)


def _band_text(lo, hi, unit="") -> str:
    u = f" {unit}" if unit else ""
    if lo is not None and hi is not None:
        return f"{_fmt(lo)}–{_fmt(hi)}{u}"
    return f"≥ {_fmt(lo)}{u}" if lo is not None else f"≤ {_fmt(hi)}{u}"


# -- measures several claims share ------------------------------------------------------------

def summary_band(key: str, cls: str, unit: str, *, why_not: str = "") -> Callable:
    """A measure: a summary quantity of both controllers inside ``[tol["lo"], tol["hi"]]``.

    Parameters
    ----------
    key : str
        Key of ``SimulationResult.summary()`` (``max_abs_z_mm``, ``seat`` …).
    cls : str
        Excitation class.
    unit : str
        Unit shown in the ledger.
    why_not : str
        Sentence added to the reason when the claim is not (fully) reproduced.
    """

    def measure(ev, claim) -> Measurement:
        lo, hi = claim.tol.get("lo"), claim.tol.get("hi")
        vals = {c: ev.summary(cls, c)[key] for c in ACTIVE}
        ok = {c: _in(v, lo, hi) for c, v in vals.items()}
        verdict = _all_or_some(ok)
        reason = ""
        if verdict != "reproduced":
            bad = [c for c in ACTIVE if not ok[c]]
            reason = (f"{', '.join(_short(c) for c in bad)} outside {_band_text(lo, hi, unit)}"
                      + (f"; {why_not}" if why_not else ""))
        return Measurement({f"{c}_{key}": v for c, v in vals.items()},
                           _per_controller(vals, unit), verdict, reason)

    return measure


def tp_median(cls: str) -> Callable:
    """A measure: the median Tp over the class's band of both controllers inside the tolerance.

    Parameters
    ----------
    cls : str
        Excitation class.
    """

    def measure(ev, claim) -> Measurement:
        lo, hi = claim.tol["lo"], claim.tol["hi"]
        stats = {c: ev.tp_stats(cls, c) for c in ACTIVE}
        ok = {c: _in(s["median"], lo, hi) for c, s in stats.items()}
        verdict = _all_or_some(ok)
        reason = "" if verdict == "reproduced" else \
            f"median outside {lo:g}–{hi:g} for " + ", ".join(_short(c) for c in ACTIVE if not ok[c])
        vals = {f"{c}_tp_{k}": v for c, s in stats.items() for k, v in s.items()
                if k in ("median", "p10", "p90")}
        text = "; ".join(f"{_short(c)} median {_fmt(s['median'])} (10–90 % {_fmt(s['p10'])}–"
                         f"{_fmt(s['p90'])})" for c, s in stats.items())
        return Measurement(vals, text, verdict, reason)

    return measure


def tp_shape(cls: str) -> Callable:
    """A measure: the active Tp starts near 1 (below 1 Hz) and tends to 0 (top third).

    Parameters
    ----------
    cls : str
        Excitation class.
    """

    def measure(ev, claim) -> Measurement:
        t = claim.tol
        vals, parts = {}, {}
        for c in ACTIVE:
            s = ev.tp_stats(cls, c)
            vals[f"{c}_tp_below_1Hz"] = s["below_1Hz"]
            vals[f"{c}_tp_top_third"] = s["top_third"]
            parts[c] = (_in(s["below_1Hz"], t["start_lo"], t["start_hi"]),
                        _in(s["top_third"], None, t["end_hi"]))
        n_ok = sum(a + b for a, b in parts.values())
        verdict = "reproduced" if n_ok == 2 * len(ACTIVE) else ("partly" if n_ok else "not")
        reason = ""
        if verdict != "reproduced":
            bad = [f"{_short(c)} {'start' if not a else ''}{' and ' if not a and not b else ''}"
                   f"{'end' if not b else ''}" for c, (a, b) in parts.items() if not (a and b)]
            reason = f"outside the rule: {'; '.join(bad)}"
        text = "; ".join(f"{_short(c)} {_fmt(vals[f'{c}_tp_below_1Hz'])} → "
                         f"{_fmt(vals[f'{c}_tp_top_third'])}" for c in ACTIVE)
        return Measurement(vals, text, verdict, reason)

    return measure


def impacts(cls: str, why_not: str) -> Callable:
    """A measure: impacts occur (at least ``tol["min_total"]``) but at most
    ``tol["per_10s_max"]`` per 10 s.

    Parameters
    ----------
    cls : str
        Excitation class.
    why_not : str
        Why impacts cannot occur, added to the reason when none does.
    """

    def measure(ev, claim) -> Measurement:
        cap = claim.tol["per_10s_max"]
        vals = {c: ev.summary(cls, c)["endstop_contacts"] for c in ACTIVE}
        rate = {c: n / ev.duration * 10.0 for c, n in vals.items()}
        within = {c: rate[c] <= cap for c in ACTIVE}
        occur = {c: vals[c] >= claim.tol["min_total"] for c in ACTIVE}
        if all(within.values()) and all(occur.values()):
            verdict, reason = "reproduced", ""
        elif all(within.values()):
            verdict = "partly"
            who = ("no impact at all" if not any(occur.values())
                   else "no impact with " + ", ".join(_short(c) for c in ACTIVE if not occur[c]))
            reason = f"at most {cap:g} per 10 s holds, but {who} in {ev.duration:g} s; {why_not}"
        else:
            verdict = "partly" if any(within.values()) else "not"
            reason = f"more than {cap:g} contacts per 10 s ({_per_controller(rate, '/10 s')})"
        text = _per_controller(vals) + f" contacts in {ev.duration:g} s"
        return Measurement({f"{c}_endstop_contacts": v for c, v in vals.items()}, text,
                           verdict, reason)

    return measure


def resonance(cls: str) -> Callable:
    """A measure: the body-acceleration PSD peak of both controllers inside the tolerance.

    Parameters
    ----------
    cls : str
        Excitation class.
    """

    def measure(ev, claim) -> Measurement:
        lo, hi = claim.tol["lo"], claim.tol["hi"]
        vals = {c: ev.body_psd_peak(cls, c) for c in (*ACTIVE, "passive")}
        ok = {c: _in(vals[c], lo, hi) for c in ACTIVE}
        verdict = _all_or_some(ok)
        reason = ""
        if verdict != "reproduced":
            reason = f"body PSD peak outside {lo:g}–{hi:g} Hz for " + \
                ", ".join(_short(c) for c in ACTIVE if not ok[c])
        return Measurement({f"{c}_body_psd_peak_Hz": v for c, v in vals.items()},
                           _per_controller(vals, "Hz"), verdict, reason)

    return measure


def air_power(cls: str, why_not: str = "") -> Callable:
    """A measure: the peak flow power of both controllers within ×``tol["factor"]`` of
    the paper's ``tol["target"]``.

    Parameters
    ----------
    cls : str
        Excitation class.
    why_not : str
        Sentence added to the reason when the claim is not (fully) reproduced.
    """

    def measure(ev, claim) -> Measurement:
        k, paper_w = claim.tol["factor"], claim.tol["target"]
        vals = {c: ev.summary(cls, c)["peak_air_power_W"] for c in ACTIVE}
        exergy = {c: ev.summary(cls, c)["peak_air_exergy_W"] for c in ACTIVE}
        ok = {c: _in(v, paper_w / k, paper_w * k) for c, v in vals.items()}
        verdict = _all_or_some(ok)
        ratio = {c: v / paper_w for c, v in vals.items()}
        reason = ""
        if verdict != "reproduced":
            reason = (f"flow power / paper = {_per_controller(ratio)}, outside ×{k:g}"
                      + (f"; {why_not}" if why_not else ""))
        values = {f"{c}_peak_air_power_W": v for c, v in vals.items()}
        values.update({f"{c}_peak_air_exergy_W": v for c, v in exergy.items()})
        text = (_per_controller(vals, "W") + " flow (exergy "
                + _per_controller(exergy, "W") + ")")
        return Measurement(values, text, verdict, reason)

    return measure


def active_vs(reference: str) -> Callable:
    """A measure: the SEAT of each controller below ``tol["ratio_max"]`` × a passive
    reference's, in every class.

    Parameters
    ----------
    reference : str
        ``passive`` (muscles held at the set level) or ``vented``.
    """

    def measure(ev, claim) -> Measurement:
        ratio_max = claim.tol["ratio_max"]
        vals, ok = {}, {}
        for cls in CLASSES:
            ref = ev.summary(cls, reference)["seat"]
            vals[f"{cls}_{reference}_seat"] = ref
            for c in ACTIVE:
                s = ev.summary(cls, c)["seat"]
                vals[f"{cls}_{c}_seat"] = s
                ok[(cls, c)] = s < ratio_max * ref
        verdict = _all_or_some(ok)
        reason = ""
        if verdict != "reproduced":
            bad = sorted({cls for (cls, c), v in ok.items() if not v})
            reason = (f"SEAT not below {ratio_max:g}× the {reference} seat's for "
                      f"{', '.join(bad)}")
            if reference == "vented" and bad == ["EM6"]:
                reason += (": above resonance the vented seat (springs only, ≈ 1.3 Hz) "
                           "isolates better than a seat stiffened by pressurised muscles "
                           "whose control force lags 30 ms behind")
        text = "; ".join(
            f"{cls} {_fmt(vals[f'{cls}_atmega328p_seat'])}/{_fmt(vals[f'{cls}_crio9074_seat'])}"
            f" vs {_fmt(vals[f'{cls}_{reference}_seat'])}" for cls in CLASSES)
        return Measurement(vals, "SEAT Atmega/cRIO vs " + reference + ": " + text, verdict, reason)

    return measure


def gain_effect(key: str, gain: str, value_from: float, value_to: float, classes) -> Callable:
    """A measure: a summary quantity falls when one control gain goes from one value to
    another (Atmega).

    Parameters
    ----------
    key : str
        Key of ``SimulationResult.summary()``.
    gain : str
        Seat parameter (``ka1``, ``ka2``).
    value_from, value_to : float
        The two values of the gain [SI].
    classes : sequence of str
        Excitation classes.
    """

    def measure(ev, claim) -> Measurement:
        vals, ok = {}, {}
        for cls in classes:
            a = ev.summary(cls, "atmega328p", **{gain: value_from})[key]
            b = ev.summary(cls, "atmega328p", **{gain: value_to})[key]
            vals[f"{cls}_{key}_{gain}_{value_from:g}"] = a
            vals[f"{cls}_{key}_{gain}_{value_to:g}"] = b
            ok[cls] = b < a
        verdict = _all_or_some(ok)
        reason = ""
        if verdict != "reproduced":
            reason = claim.tol.get("why_not", "") or f"{key} does not fall with {gain}"
        text = "; ".join(f"{cls} {_fmt(vals[f'{cls}_{key}_{gain}_{value_from:g}'])} → "
                         f"{_fmt(vals[f'{cls}_{key}_{gain}_{value_to:g}'])}" for cls in classes)
        return Measurement(vals, f"{key}, {gain} {value_from:g} → {value_to:g}: {text}",
                           verdict, reason)

    return measure


# -- measures of single claims ---------------------------------------------------------------

def lower_amplitudes(ev, claim) -> Measurement:
    """Max |z| of EM5 and EM6 below EM3's (the larger of the two controllers).

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    vals = {cls: max(ev.summary(cls, c)["max_abs_z_mm"] for c in ACTIVE) for cls in CLASSES}
    ok = {cls: vals[cls] < vals["EM3"] for cls in ("EM5", "EM6")}
    verdict = _all_or_some(ok)
    reason = "" if verdict == "reproduced" else \
        "max |z| not below EM3's for " + ", ".join(c for c in ok if not ok[c])
    return Measurement({f"{c}_max_abs_z_mm": v for c, v in vals.items()},
                       ", ".join(f"{c} {_fmt(v)} mm" for c, v in vals.items()), verdict, reason)


def em6_peaks(ev, claim) -> Measurement:
    """Local maxima of the EM6 body PSD in ``tol["f_lo"]``–``tol["f_hi"]`` with at least
    ``tol["prominence_dB"]`` of prominence.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    from scipy.signal import find_peaks

    lo, hi = claim.tol["f_lo"], claim.tol["f_hi"]
    vals = {}
    for c in ACTIVE:
        tr = ev.spectra("EM6", c)
        sel = (tr.f >= lo) & (tr.f <= hi)
        db = 10.0 * np.log10(np.maximum(tr.psd_body.psd[sel], 1e-300))
        peaks, _ = find_peaks(db, prominence=claim.tol["prominence_dB"])
        vals[c] = int(peaks.size)
    n_min = claim.tol["n_min"]
    ok = {c: n >= n_min for c, n in vals.items()}
    verdict = _all_or_some(ok)
    if verdict != "reproduced" and any(v > 0 for v in vals.values()):
        verdict = "partly"
    reason = "" if verdict == "reproduced" else (
        f"fewer than {n_min} peaks of ≥ {claim.tol['prominence_dB']:g} dB prominence: the "
        "simulated friction (a smooth tanh of 20 N) and bumpers, untouched by EM6's small "
        "strokes, add little harmonic content")
    return Measurement({f"{c}_peaks_4_10Hz": v for c, v in vals.items()},
                       _per_controller(vals) + " peaks", verdict, reason)


def _centroid(ev, cls: str) -> float:
    tr = ev.spectra(cls, "passive")
    g = tr.psd_platform.psd * tr.mask
    return float(np.sum(tr.f * g) / np.sum(g))


def input_power_ranking(ev, claim) -> Measurement:
    """Platform rms ranked EM3 > EM5 > EM6 and PSD centroids EM3 < EM5 < EM6.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    rms = {cls: ev.platform_rms(cls) for cls in CLASSES}
    cen = {cls: _centroid(ev, cls) for cls in CLASSES}
    power_ok = rms["EM3"] > rms["EM5"] > rms["EM6"]
    freq_ok = cen["EM3"] < cen["EM5"] < cen["EM6"]
    verdict = "reproduced" if power_ok and freq_ok else ("partly" if power_ok or freq_ok else "not")
    reason = ""
    if not power_ok:
        reason = "input rms not ranked EM3 > EM5 > EM6"
    if not freq_ok:
        reason += ("; " if reason else "") + "frequency centroids not ranked EM3 < EM5 < EM6"
    values = {f"{c}_platform_rms_mps2": v for c, v in rms.items()}
    values.update({f"{c}_centroid_Hz": v for c, v in cen.items()})
    text = ", ".join(f"{c} {_fmt(rms[c])} m/s² @ {_fmt(cen[c])} Hz" for c in CLASSES)
    return Measurement(values, text, verdict, reason)


def air_power_ranking(ev, claim) -> Measurement:
    """Peak flow power ranked EM3 > EM5 > EM6 for both controllers.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    vals = {(cls, c): ev.summary(cls, c)["peak_air_power_W"] for cls in CLASSES for c in ACTIVE}
    ok = {c: vals[("EM3", c)] > vals[("EM5", c)] > vals[("EM6", c)] for c in ACTIVE}
    verdict = _all_or_some(ok)
    share = {c: vals[("EM6", c)] / vals[("EM3", c)] for c in ACTIVE}
    reason = "" if verdict == "reproduced" else "flow power not ranked EM3 > EM5 > EM6"
    values = {f"{cls}_{c}_peak_air_power_W": v for (cls, c), v in vals.items()}
    values.update({f"{c}_EM6_over_EM3": v for c, v in share.items()})
    text = "; ".join(f"{_short(c)} " + " > ".join(_fmt(vals[(cls, c)]) for cls in CLASSES)
                     + f" W (EM6/EM3 {_fmt(share[c], 2)})" for c in ACTIVE)
    return Measurement(values, text, verdict, reason)


def passive_uses_no_air(ev, claim) -> Measurement:
    """The active seats draw air under EM5, both passive references none.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    act = {c: ev.summary("EM5", c)["peak_air_power_W"] for c in ACTIVE}
    pas = {c: ev.summary("EM5", c)["peak_air_power_W"] for c in PASSIVE}
    ok = all(v > 0 for v in act.values()) and all(v == 0 for v in pas.values())
    return Measurement({f"{c}_peak_air_power_W": v for c, v in {**act, **pas}.items()},
                       "EM5: " + _per_controller({**act, **pas}, "W"),
                       "reproduced" if ok else "not",
                       "" if ok else "a passive reference draws air, or an active seat none")


def controllers_comparable(ev, claim) -> Measurement:
    """Relative gap between the controllers in body a_w and median Tp, per class.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    gap_aw, gap_tp = {}, {}
    for cls in CLASSES:
        a, c = (ev.summary(cls, k)["body_aw_mps2"] for k in ACTIVE)
        gap_aw[cls] = abs(a / c - 1.0)
        ta, tc = (ev.tp_stats(cls, k)["median"] for k in ACTIVE)
        gap_tp[cls] = abs(ta / tc - 1.0)
    ok = {cls: gap_aw[cls] <= claim.tol["aw_rel"] and gap_tp[cls] <= claim.tol["tp_rel"]
          for cls in CLASSES}
    verdict = _all_or_some(ok)
    reason = "" if verdict == "reproduced" else \
        "controllers differ by more than the tolerance for " + ", ".join(c for c in ok if not ok[c])
    values = {f"{c}_body_aw_gap": v for c, v in gap_aw.items()}
    values.update({f"{c}_tp_median_gap": v for c, v in gap_tp.items()})
    text = ", ".join(f"{c} Δaw {100 * gap_aw[c]:.2g} %, ΔTp {100 * gap_tp[c]:.2g} %" for c in CLASSES)
    return Measurement(values, text, verdict, reason)


def crio_faster(ev, claim) -> Measurement:
    """Mean input-to-output delay of the two (assumed) controller profiles.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    from pamident.seat.controller import PROFILES

    d = {c: PROFILES[c].mean_delay * 1e3 for c in ACTIVE}
    ok = d["crio9074"] < d["atmega328p"]
    return Measurement({f"{c}_mean_delay_ms": v for c, v in d.items()},
                       _per_controller(d, "ms") + " mean delay (assumed profiles)",
                       "reproduced" if ok else "not",
                       "" if ok else "the cRIO profile is not faster")


def crio_resilient(ev, claim) -> Measurement:
    """rms deviation of each controller's body acceleration from the ideal controller's.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    vals, ok = {}, {}
    for cls in CLASSES:
        ideal = ev.run(cls, "ideal").body_acc
        dev = {c: float(np.sqrt(np.mean((ev.run(cls, c).body_acc - ideal) ** 2))) for c in ACTIVE}
        vals.update({f"{cls}_{c}_rms_dev_from_ideal_mps2": v for c, v in dev.items()})
        ok[cls] = dev["crio9074"] < dev["atmega328p"]
    verdict = _all_or_some(ok)
    reason = "" if verdict == "reproduced" else \
        "the cRIO's body response is not closer to the ideal controller's for " + \
        ", ".join(c for c in ok if not ok[c])
    text = "; ".join(f"{cls} {_fmt(vals[f'{cls}_crio9074_rms_dev_from_ideal_mps2'], 2)} vs "
                     f"{_fmt(vals[f'{cls}_atmega328p_rms_dev_from_ideal_mps2'], 2)} m/s²"
                     for cls in CLASSES)
    return Measurement(vals, "rms deviation from ideal, cRIO vs Atmega: " + text, verdict, reason)


def _u_noise(res) -> float:
    from pamident.signals.spectral import welch_psd

    spectra = [welch_psd(u, res.fs, resolution=1.0) for u in (res.u1, res.u2)]
    return float(np.sqrt(sum(np.sum(s.psd[s.f > NOISE_BAND_HZ]) * s.resolution
                             for s in spectra) / 2))


def atmega_less_noisy(ev, claim) -> Measurement:
    """rms of the valve voltages above :data:`pamident.paper.evidence.NOISE_BAND_HZ`.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    vals, ok = {}, {}
    for cls in CLASSES:
        n = {c: 1e3 * _u_noise(ev.run(cls, c)) for c in ACTIVE}
        vals.update({f"{cls}_{c}_u_noise_mV": v for c, v in n.items()})
        ok[cls] = n["atmega328p"] < n["crio9074"]
    verdict = _all_or_some(ok)
    reason = "" if verdict == "reproduced" else "Atmega valve voltages not quieter for " + \
        ", ".join(c for c in ok if not ok[c])
    text = "; ".join(f"{cls} {_fmt(vals[f'{cls}_atmega328p_u_noise_mV'], 2)} vs "
                     f"{_fmt(vals[f'{cls}_crio9074_u_noise_mV'], 2)} mV" for cls in CLASSES)
    return Measurement(vals, f"u above {NOISE_BAND_HZ:g} Hz, Atmega vs cRIO: " + text, verdict,
                       reason + ("; the noise levels are assumed, not measured" if reason else ""))


def fit_error(ev, claim) -> Measurement:
    """Largest relative error (per curve) of the muscle fit.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat (its ``fit``).
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    err = float(ev.fit.max_relative_error)
    ok = err < claim.tol["max"]
    return Measurement({"max_relative_error": err}, f"{100 * err:.2g} % (synthetic data)",
                       "reproduced" if ok else "not",
                       "" if ok else f"fit error {100 * err:.3g} % ≥ {100 * claim.tol['max']:g} %")


def set_level(ev, claim) -> Measurement:
    """Delivered pressure at zero force demand over the free stroke, and the mean z of the runs.

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    from pamident.seat.control_law import command_pressures
    from pamident.seat.valves import pressure_to_voltage, valve_target

    seat = ev.seat
    zb = seat.passive.zb
    z = np.linspace(-zb, zb, 37)
    cmd = command_pressures(np.zeros_like(z), np.zeros_like(z), z, seat.muscle, seat.mounting)
    p1 = valve_target(pressure_to_voltage(cmd.p1, seat.valve), seat.valve)
    p2 = valve_target(pressure_to_voltage(cmd.p2, seat.valve), seat.valve)
    spread = float(max(np.ptp(p1), np.ptp(p2)))
    level = float(p1[18])
    mean_z = max(abs(float(np.mean(ev.run(cls, "atmega328p").z))) for cls in CLASSES) * 1e3
    ok = spread == 0.0 and abs(float(p1[18] - p2[18])) == 0.0 and mean_z <= claim.tol["mean_z_mm"]
    return Measurement({"set_level_bar": level / 1e5, "spread_bar": spread / 1e5,
                        "max_mean_z_mm": mean_z},
                       f"{level / 1e5:.4g} bar gauge in both muscles at F = 0 for every z; "
                       f"mean z within {mean_z:.2g} mm", "reproduced" if ok else "not",
                       "" if ok else "set level not constant or the seat off centre")


def ka2_travel(ev, claim) -> Measurement:
    """rms travel and contacts at two values of ka2 (the maximum is held by the buffers).

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured (``tol``: ``ka2_from``, ``ka2_to``, ``classes``, ``why_not``).
    """
    lo, hi = claim.tol["ka2_from"], claim.tol["ka2_to"]
    vals, ok = {}, {}
    for cls in claim.tol["classes"]:
        z = {k: 1e3 * float(np.sqrt(np.mean(ev.run(cls, "atmega328p", ka2=k).z ** 2)))
             for k in (lo, hi)}
        n = {k: ev.summary(cls, "atmega328p", ka2=k)["endstop_contacts"] for k in (lo, hi)}
        vals.update({f"{cls}_z_rms_mm_ka2_{k:g}": z[k] for k in (lo, hi)})
        vals.update({f"{cls}_contacts_ka2_{k:g}": n[k] for k in (lo, hi)})
        ok[cls] = (z[hi] < z[lo], n[hi] <= n[lo])
    n_ok = sum(a + b for a, b in ok.values())
    verdict = "reproduced" if n_ok == 2 * len(ok) else ("partly" if n_ok else "not")
    reason = "" if verdict == "reproduced" else claim.tol["why_not"]
    text = "; ".join(
        f"{cls} z rms {_fmt(vals[f'{cls}_z_rms_mm_ka2_{lo:g}'])} → "
        f"{_fmt(vals[f'{cls}_z_rms_mm_ka2_{hi:g}'])} mm, "
        f"contacts {vals[f'{cls}_contacts_ka2_{lo:g}']} → {vals[f'{cls}_contacts_ka2_{hi:g}']}"
        for cls in claim.tol["classes"])
    return Measurement(vals, f"ka2 {lo:g} → {hi:g} N/m: {text}", verdict, reason)


def cost(ev, claim) -> Measurement:
    """Cost ratio of Table 1 (not simulated).

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat (not used).
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    from pamident.paper.experiment import PAPER_COST_PLN

    ratio = PAPER_COST_PLN["crio9074"] / PAPER_COST_PLN["atmega328p"]
    ok = ratio > claim.tol["ratio_min"]
    return Measurement({"cost_ratio": ratio},
                       f"{PAPER_COST_PLN['crio9074']:g} / {PAPER_COST_PLN['atmega328p']:g} PLN "
                       f"= {ratio:.3g} (Table 1, not simulated)", "reproduced" if ok else "not",
                       "" if ok else "Table 1's prices give less than tenfold")


def tp_outside(ev, claim) -> Measurement:
    """Median Tp between 1.1× and 2× the band's upper edge (Atmega).

    Parameters
    ----------
    ev : pamident.paper.evidence.Evidence
        The simulated seat.
    claim : pamident.paper.claims.Claim
        The claim measured.
    """
    vals = {}
    for cls in CLASSES:
        tr = ev.spectra(cls, "atmega328p")
        lo, hi = tr.band
        out = (tr.f > hi * 1.1) & (tr.f < min(2.0 * hi, tr.f[-1]))
        vals[cls] = float(np.nanmedian(tr.tp[out]))
    ok = {c: v >= claim.tol["min"] for c, v in vals.items()}
    verdict = _all_or_some(ok)
    return Measurement({f"{c}_tp_median_above_band": v for c, v in vals.items()},
                       ", ".join(f"{c} {_fmt(v)}" for c, v in vals.items())
                       + " (median Tp above the band)",
                       verdict, "" if verdict == "reproduced" else "Tp stays moderate outside the band")

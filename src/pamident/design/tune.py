"""Gain tuning: the ka1, ka2 of lowest SEAT per excitation class, within limits.

The paper fixes ka1 = 600 N·s/m and ka2 = 900 N/m "by a first estimation" and leaves
their choice to the preferences of drivers. :func:`tune_gains` answers the designer's
next question for each class: which gains give the lowest SEAT while the travel, the
end-stop contacts and the air power stay within stated limits (:class:`TuneLimits`).

Method (deterministic, on the batched kernel): a coarse grid of N × N gain pairs over the
given ranges, then a local refinement — a pattern search that evaluates the eight
neighbours of the best pair at half the previous step, for a fixed number of rounds. A
pair that breaks a limit ranks behind every pair that keeps them (by how far it breaks
them, relative to the limits), so the answer is the best feasible pair found, or, when
none is feasible, the least infeasible one (and it says so). The objective is evaluated
on one seeded record per class: the answer is that record's, and the same seed gives the
same answer anywhere (``docs/design.md``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.design.executors import evaluate, make_tasks, open_executor
from pamident.errors import UsageError
from pamident.results import Provenance, Result

__all__ = ["TuneLimits", "TuneResult", "tune_gains", "PAPER_GAINS", "violation",
           "DEFAULT_AIR_POWER_W", "TRAVEL_MARGIN"]

#: The paper's gains (ka1 [N·s/m], ka2 [N/m]).
PAPER_GAINS = (600.0, 900.0)
#: Default limit on the peak (1 s mean) air power [W]: about the largest the paper's rig
#: drew (98.1 W on EM3), i.e. what its supply demonstrably delivered.
DEFAULT_AIR_POWER_W = 100.0
#: Default travel limit as a fraction of the free stroke zb: a margin of 10 % before the
#: bumpers, for excitations a little stronger than the record tuned on.
TRAVEL_MARGIN = 0.9


@dataclass(frozen=True)
class TuneLimits:
    """Limits a tuned pair of gains must keep (None: no limit).

    Parameters
    ----------
    max_travel_mm : float or None
        Largest |z| [mm].
    max_contacts : int or None
        Most end-stop contacts in the record.
    max_air_power_W : float or None
        Largest peak (1 s mean) air power [W].
    """

    max_travel_mm: float | None = None
    max_contacts: int | None = 0
    max_air_power_W: float | None = DEFAULT_AIR_POWER_W

    @classmethod
    def defaults(cls, seat) -> TuneLimits:
        """The documented defaults for ``seat``: travel ≤ 0.9·zb, no end-stop contact,
        peak air power ≤ 100 W.

        Parameters
        ----------
        seat : Seat
            The seat (its free stroke zb).
        """
        return cls(TRAVEL_MARGIN * seat.passive.zb * 1e3, 0, DEFAULT_AIR_POWER_W)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"max_travel_mm": self.max_travel_mm, "max_contacts": self.max_contacts,
                "max_air_power_W": self.max_air_power_W}


def violation(row: dict, limits: TuneLimits) -> float:
    """How far a row breaks the limits: the sum of the relative excesses (0 if it keeps them).

    Parameters
    ----------
    row : dict
        A row with ``max_abs_z_mm``, ``endstop_contacts``, ``peak_air_power_W``.
    limits : TuneLimits
        The limits.
    """
    total = 0.0
    checks = ((row["max_abs_z_mm"], limits.max_travel_mm),
              (row["endstop_contacts"], limits.max_contacts),
              (row["peak_air_power_W"], limits.max_air_power_W))
    for value, limit in checks:
        if limit is None:
            continue
        if not math.isfinite(value):
            return math.inf
        if value > limit:
            total += (value - limit) / max(abs(limit), 1.0)
    return total


def _rank(row: dict, limits: TuneLimits) -> tuple:
    seat = row["seat"] if math.isfinite(row["seat"]) else math.inf
    return (violation(row, limits), seat, row["ka1"], row["ka2"])


@dataclass
class TuneResult(Result):
    """Recommended gains per class, against the paper's 600/900.

    Parameters
    ----------
    settings : dict
        Classes, ranges, limits, grid, rounds, record, seed and seat.
    recommended : dict
        Per class: the chosen row (``ka1``, ``ka2``, ``seat``, ``max_abs_z_mm``,
        ``endstop_contacts``, ``peak_air_power_W`` ...) and ``feasible``.
    paper : dict
        Per class: the row of the paper's gains.
    evaluations : list of dict
        Every row evaluated (coarse grid and refinement).
    elapsed : float
        Wall time [s].
    _provenance : pamident.results.Provenance, optional
        Set when the result is read back from its JSON.
    """

    settings: dict
    recommended: dict
    paper: dict
    evaluations: list
    elapsed: float = 0.0
    _provenance: Provenance | None = field(default=None, repr=False, compare=False)

    kind = "tune"

    @property
    def provenance(self) -> Provenance:
        """The tuning's settings and seed."""
        return self._provenance or Provenance((), self.settings, self.settings.get("seed"))

    def summary(self) -> dict[str, Any]:
        """Per class: the recommended gains, their SEAT, and the paper's SEAT (flat)."""
        out: dict[str, Any] = {"evaluations": len(self.evaluations),
                               "elapsed_s": round(self.elapsed, 3)}
        for name, row in self.recommended.items():
            out[f"ka1_{name}"] = row["ka1"]
            out[f"ka2_{name}"] = row["ka2"]
            out[f"seat_{name}"] = row["seat"]
            out[f"feasible_{name}"] = bool(row["feasible"])
            out[f"paper_seat_{name}"] = self.paper[name]["seat"]
        return out

    def to_frame(self):
        """One row per class: recommended and paper gains with their figures."""
        import pandas as pd

        rows = []
        for name, rec in self.recommended.items():
            pap = self.paper[name]
            rows.append({"excitation": name, "ka1": rec["ka1"], "ka2": rec["ka2"],
                         "seat": rec["seat"], "max_abs_z_mm": rec["max_abs_z_mm"],
                         "endstop_contacts": rec["endstop_contacts"],
                         "peak_air_power_W": rec["peak_air_power_W"],
                         "feasible": rec["feasible"], "paper_seat": pap["seat"],
                         "paper_max_abs_z_mm": pap["max_abs_z_mm"],
                         "paper_endstop_contacts": pap["endstop_contacts"],
                         "paper_peak_air_power_W": pap["peak_air_power_W"]})
        return pd.DataFrame(rows).set_index("excitation")

    def report(self) -> str:
        """Recommended gains per class against the paper's 600/900, in a table."""
        lim = self.settings["limits"]
        limits = ", ".join(f"{k.removeprefix('max_').replace('_', ' ')} ≤ {v:g}"
                           for k, v in lim.items() if v is not None) or "none"
        lines = [f"tune: lowest SEAT per class with {limits}; {self.settings['duration_s']:g} s "
                 f"per run, seed {self.settings['seed']}, {len(self.evaluations)} runs in "
                 f"{self.elapsed:.1f} s",
                 f"  {'class':<6}{'ka1':>8}{'ka2':>8}{'SEAT':>8}{'max|z|':>8}{'stops':>6}"
                 f"{'air W':>7}   | paper 600/900: {'SEAT':>6}{'max|z|':>8}{'stops':>6}"
                 f"{'air W':>7}"]
        for name, r in self.recommended.items():
            p = self.paper[name]
            flag = "" if r["feasible"] else "  (no pair keeps the limits: least violation)"
            lines.append(f"  {name:<6}{r['ka1']:8.0f}{r['ka2']:8.0f}{r['seat']:8.3f}"
                         f"{r['max_abs_z_mm']:8.1f}{r['endstop_contacts']:6d}"
                         f"{r['peak_air_power_W']:7.1f}   |{'':15}{p['seat']:6.3f}"
                         f"{p['max_abs_z_mm']:8.1f}{p['endstop_contacts']:6d}"
                         f"{p['peak_air_power_W']:7.1f}{flag}")
        return "\n".join(lines)

    def plot(self, ax=None, **style):
        """The evaluated pairs with their Pareto fronts, tuned and paper gains marked
        (:func:`pamident.plotting.designplot.pareto_plot`).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Draw there.
        **style
            Passed to the plot function.
        """
        import pandas as pd

        from pamident.plotting.designplot import pareto_plot

        marks = {"tuned": list(self.recommended.values()),
                 "paper 600/900": list(self.paper.values())}
        return pareto_plot(pd.DataFrame(self.evaluations), ax=ax, marks=marks, **style)

    def _payload(self) -> dict[str, Any]:
        return {"summary": self.summary(), "settings": self.settings,
                "recommended": self.recommended, "paper": self.paper,
                "evaluations": self.evaluations, "elapsed_s": self.elapsed}

    @classmethod
    def _from_payload(cls, payload, provenance):
        return cls(dict(payload["settings"]), dict(payload["recommended"]),
                   dict(payload["paper"]), [dict(r) for r in payload["evaluations"]],
                   float(payload.get("elapsed_s", 0.0)), _provenance=provenance)


def _check_range(rng, what: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise UsageError(f"{what} must be (low, high), got {rng!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise UsageError(f"{what} must satisfy 0 ≤ low < high, got {lo:g}:{hi:g}")
    return lo, hi


def tune_gains(base=None, excitations: Sequence[str] = ("EM3", "EM5", "EM6"), *,
               duration: float = 60.0, seed: int = 0,
               ka1_range: tuple = (0.0, 4800.0), ka2_range: tuple = (0.0, 3600.0),
               coarse: int = 7, refine: int = 4, limits: TuneLimits | None = None,
               workers: int = 1, scheduler=None, progress: Callable | None = None,
               internal_rate: float = 10_000.0) -> TuneResult:
    """The ka1, ka2 of lowest SEAT on each class within the limits (see the module notes).

    Parameters
    ----------
    base : Seat, optional
        The seat whose gains are tuned (default: the shipped seat).
    excitations : sequence of str
        ISO 7096 classes; each is tuned on its own.
    duration : float
        Record length of every run [s].
    seed : int
        Seed of the excitations and of the controller's jitter and noise.
    ka1_range : (float, float)
        Range of the velocity gain [N·s/m].
    ka2_range : (float, float)
        Range of the displacement gain [N/m].
    coarse : int
        Values per gain of the coarse grid (coarse² pairs).
    refine : int
        Rounds of the local refinement (each halves the step).
    limits : TuneLimits, optional
        Limits (default :meth:`TuneLimits.defaults` of the seat).
    workers : int
        Local processes.
    scheduler : str or distributed.Client, optional
        Run on a dask cluster instead.
    progress : callable, optional
        ``progress(done, total)`` per stage.
    internal_rate : float
        Internal integration rate [Hz].

    Returns
    -------
    TuneResult
    """
    from pamident.seat.seat import Seat
    from pamident.signals.excitation import get_class

    t0 = time.perf_counter()
    base = base if base is not None else Seat()
    names = tuple(get_class(e).name for e in excitations)
    if not names:
        raise UsageError("tune needs at least one excitation class")
    lo1, hi1 = _check_range(ka1_range, "ka1 range")
    lo2, hi2 = _check_range(ka2_range, "ka2 range")
    for value, what, least in ((coarse, "coarse", 2), (refine, "refine", 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise UsageError(f"{what} must be a whole number ≥ {least}, got {value!r}")
    limits = limits if limits is not None else TuneLimits.defaults(base)
    grid1, grid2 = np.linspace(lo1, hi1, coarse), np.linspace(lo2, hi2, coarse)
    pairs = [(float(a), float(b)) for a in grid1 for b in grid2] + [PAPER_GAINS]
    evaluated: dict[str, dict[tuple, dict]] = {n: {} for n in names}

    with open_executor(workers, scheduler) as executor:
        def run(todo: dict[str, list[tuple]]) -> None:
            inputs = {}
            for name, chosen in todo.items():
                start = len(evaluated[name])
                unique = list(dict.fromkeys(p for p in chosen if p not in evaluated[name]))
                inputs[name] = [(start + i, {"ka1": a, "ka2": b},
                                 {"gains__ka1": a, "gains__ka2": b})
                                for i, (a, b) in enumerate(unique)]
            tasks = make_tasks(base, names, inputs, duration, seed, internal_rate)
            for row in evaluate(tasks, executor, progress=progress):
                evaluated[row["excitation"]][(row["ka1"], row["ka2"])] = row

        run({n: pairs for n in names})
        step = [(hi1 - lo1) / (coarse - 1), (hi2 - lo2) / (coarse - 1)]
        for _ in range(refine):
            step = [s / 2 for s in step]
            todo = {}
            for name in names:
                best = min(evaluated[name].values(), key=lambda r: _rank(r, limits))
                todo[name] = [(min(max(best["ka1"] + i * step[0], lo1), hi1),
                               min(max(best["ka2"] + j * step[1], lo2), hi2))
                              for i in (-1, 0, 1) for j in (-1, 0, 1) if i or j]
            run(todo)

    recommended, paper = {}, {}
    for name in names:
        best_row = min(evaluated[name].values(), key=lambda r: _rank(r, limits))
        best = dict(best_row)
        best["feasible"] = violation(best, limits) == 0.0
        recommended[name] = best
        paper[name] = dict(evaluated[name][PAPER_GAINS])
    rows = [r for name in names for r in sorted(evaluated[name].values(),
                                                key=lambda r: r["point"])]
    settings = {"excitation": list(names), "duration_s": float(duration), "seed": int(seed),
                "ka1_range": [lo1, hi1], "ka2_range": [lo2, hi2], "coarse": coarse,
                "refine": refine, "limits": limits.to_dict(),
                "internal_rate_Hz": float(internal_rate), "seat": base.to_dict()}
    return TuneResult(settings, recommended, paper, rows, time.perf_counter() - t0)

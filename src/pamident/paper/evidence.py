"""The simulated seat the paper's claims are measured on: runs computed on first use, once.

An :class:`Evidence` is the experiment of the claims ledger (:mod:`pamident.paper.claims`)
and of the calibration (:mod:`pamident.paper.calibration`): for each of the paper's classes
the excitation of ``pamident simulate --excitation CLASS --seed N --duration T`` — the
class synthesised at its horizontal level (:func:`pamident.signals.iso7096.horizontal_level`)
with seed N — drives the seat under each controller profile, with the controllers' noise
and jitter drawn from the same seed. Runs, summaries and spectra are memoised, so claims
that share a run share its cost.

Conventions of the quantities it derives (the claims' ``quantity`` texts repeat them):

* Tp = sqrt(G_body/G_platform), Welch with the default resolution for the record length
  (0.075 Hz for 120 s), restricted to the paper's band of the class
  (:data:`pamident.signals.iso7096.PAPER_BANDS`);
* "below 1 Hz" is the median of Tp over the band's bins up to 1 Hz, "the top third" the
  median over the band's upper third (EM5: 8.5–12.5 Hz, EM6: 13.7–20 Hz);
* the body PSD peak is the frequency of the largest body-acceleration PSD bin in the band.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pamident.errors import UsageError
from pamident.signals.iso7096 import PAPER_BANDS

__all__ = ["CLASSES", "ACTIVE", "PASSIVE", "PROFILES", "NOISE_BAND_HZ", "Evidence"]

#: The paper's excitation classes.
CLASSES = ("EM3", "EM5", "EM6")
#: The two controllers of the paper.
ACTIVE = ("atmega328p", "crio9074")
#: The two passive references: muscles held at the set level, and vented.
PASSIVE = ("passive", "vented")
#: Every profile the ledger simulates per class (``ideal`` for the resilience claim).
PROFILES = ACTIVE + PASSIVE + ("ideal",)
#: The controller signals above this frequency count as noise [Hz] (valve bandwidth ≈ 5 Hz).
NOISE_BAND_HZ = 30.0


def _key(cls: str, controller: str, changes: Mapping[str, Any]) -> tuple:
    return (cls, controller, tuple(sorted((k, repr(v)) for k, v in changes.items())))


def _effective(seat, changes: Mapping[str, Any]) -> dict:
    """The changes that change the seat: a parameter set to its current value is dropped,
    so that a gain study's baseline shares the run of the unchanged seat."""
    out = {}
    for name, value in changes.items():
        same = (isinstance(value, (int, float)) and not isinstance(value, bool)
                and seat.get(name) == value)
        if not same:
            out[name] = value
    return out


class Evidence:
    """The simulated seat the claims are measured on (runs computed on first use, once).

    Parameters
    ----------
    seat : pamident.seat.seat.Seat, optional
        The seat (default: the default seat, calibrated, docs/model/calibration.md); its
        controller is replaced by each profile in turn.
    duration : float
        Record length of every run [s].
    seed : int
        Seed of the excitations and of the controllers' noise and jitter (the convention of
        ``pamident simulate --seed``).
    fs : float
        Sampling rate of the excitations [Hz].
    levels : mapping, optional
        Factor on the ISO rms target per class (default
        :func:`pamident.signals.iso7096.horizontal_level`).
    fit : pamident.identification.muscle.MuscleFit, optional
        Muscle identification for the fit-error claim; default: a fit of the synthetic
        force data (:func:`pamident.muscle.synthetic.generate_pam_forces`), done on first use.

    Examples
    --------
    >>> ev = Evidence(duration=2.0, seed=4)
    >>> ev.level("EM5")
    0.53
    >>> ev.run("EM5", "ideal") is ev.run("EM5", "ideal")
    True
    """

    def __init__(self, seat=None, *, duration: float = 120.0, seed: int = 1,
                 fs: float = 1000.0, levels: Mapping[str, float] | None = None, fit=None):
        from pamident.seat.seat import Seat

        if seat is not None and not isinstance(seat, Seat):
            raise UsageError(f"seat must be a Seat, got {type(seat).__name__}")
        self.seat = seat if seat is not None else Seat()
        self.duration = float(duration)
        self.seed = int(seed)
        self.fs = float(fs)
        self._levels = dict(levels) if levels is not None else {}
        self._fit = fit
        self._exc: dict = {}
        self._runs: dict = {}
        self._summaries: dict = {}
        self._spectra: dict = {}

    # -- inputs --------------------------------------------------------------------------
    def level(self, cls: str) -> float:
        """Factor on the ISO rms target of ``cls`` [-].

        Parameters
        ----------
        cls : str
            Excitation class.
        """
        from pamident.signals.iso7096 import horizontal_level

        return float(self._levels[cls]) if cls in self._levels else horizontal_level(cls)

    def excitation(self, cls: str):
        """The platform motion of ``cls`` at its level (:func:`pamident.signals.excitation.synthesize`).

        Parameters
        ----------
        cls : str
            Excitation class.
        """
        from pamident.signals.excitation import synthesize

        if cls not in self._exc:
            self._exc[cls] = synthesize(cls, self.duration, self.fs, seed=self.seed,
                                        scale=self.level(cls))
        return self._exc[cls]

    # -- runs ----------------------------------------------------------------------------
    def run(self, cls: str, controller: str, **changes):
        """Simulation of ``cls`` under ``controller`` (memoised).

        Parameters
        ----------
        cls : str
            Excitation class.
        controller : str
            Controller profile.
        **changes
            Changes to the seat (:meth:`pamident.seat.seat.Seat.with_`, SI), e.g.
            ``ka2=1e4`` for a gain study or ``tau=0.0`` for an instantaneous valve.
        """
        from pamident.seat.plant import simulate

        changes = _effective(self.seat, changes)
        key = _key(cls, controller, changes)
        if key not in self._runs:
            seat = self.seat.with_(controller=controller, **changes)
            self._runs[key] = simulate(self.excitation(cls), seat, seed=self.seed)
        return self._runs[key]

    def summary(self, cls: str, controller: str, **changes) -> dict:
        """``SimulationResult.summary()`` of :meth:`run` (memoised with the run).

        Parameters
        ----------
        cls : str
            Excitation class.
        controller : str
            Controller profile.
        **changes
            See :meth:`run`.
        """
        changes = _effective(self.seat, changes)
        key = _key(cls, controller, changes)
        if key not in self._summaries:
            self._summaries[key] = self.run(cls, controller, **changes).summary()
        return self._summaries[key]

    def spectra(self, cls: str, controller: str):
        """Tp and both PSDs of a run, in the paper's band of the class (memoised).

        Parameters
        ----------
        cls : str
            Excitation class.
        controller : str
            Controller profile.
        """
        from pamident.signals.spectral import transmissibility

        key = (cls, controller)
        if key not in self._spectra:
            res = self.run(cls, controller)
            self._spectra[key] = transmissibility(res.platform_acc, res.body_acc, res.fs,
                                                  band=PAPER_BANDS.get(cls))
        return self._spectra[key]

    def results(self, profiles=PROFILES[:4]) -> dict:
        """The runs as ``{class: {profile: SimulationResult}}`` (for the paper's figures).

        Parameters
        ----------
        profiles : sequence of str
            Controller profiles (both controllers and both passive references by default).
        """
        return {cls: {p: self.run(cls, p) for p in profiles} for cls in CLASSES}

    # -- derived numbers shared by several claims -----------------------------------------
    def tp_stats(self, cls: str, controller: str) -> dict:
        """Median Tp over the band, its 10th and 90th percentiles, the median below 1 Hz
        and over the band's top third [-].

        Parameters
        ----------
        cls : str
            Excitation class.
        controller : str
            Controller profile.
        """
        tr = self.spectra(cls, controller)
        f, tp = tr.f, tr.tp
        lo, hi = tr.band
        band = tr.mask
        low = band & (f <= 1.0)
        top = band & (f >= hi - (hi - lo) / 3.0)
        return {"median": float(np.median(tp[band])),
                "p10": float(np.percentile(tp[band], 10)),
                "p90": float(np.percentile(tp[band], 90)),
                "below_1Hz": float(np.median(tp[low])) if low.any() else math.nan,
                "top_third": float(np.median(tp[top])) if top.any() else math.nan}

    def body_psd_peak(self, cls: str, controller: str) -> float:
        """Frequency of the largest body-acceleration PSD bin in the class's band [Hz].

        Parameters
        ----------
        cls : str
            Excitation class.
        controller : str
            Controller profile.
        """
        tr = self.spectra(cls, controller)
        psd = np.where(tr.mask, tr.psd_body.psd, -np.inf)
        return float(tr.f[int(np.argmax(psd))])

    def platform_rms(self, cls: str) -> float:
        """Unweighted rms of the platform acceleration of ``cls`` [m/s²].

        Parameters
        ----------
        cls : str
            Excitation class.
        """
        return float(np.sqrt(np.mean(self.excitation(cls).acceleration ** 2)))

    def table(self, profiles=PROFILES[:4]):
        """Every quantity the calibration targets, per class and profile.

        Parameters
        ----------
        profiles : sequence of str
            Controller profiles (both active ones and both passive references by default).

        Returns
        -------
        pandas.DataFrame
            Index (class, profile); columns ``level`` (factor on the ISO rms),
            ``platform_rms_mps2``, ``max_abs_z_mm``, ``contacts``, ``contacts_per_10s``,
            ``tp_median``, ``tp_below_1Hz``, ``tp_top_third``, ``seat``,
            ``body_psd_peak_Hz``, ``peak_air_power_W``, ``peak_air_exergy_W``.
        """
        import pandas as pd

        rows = []
        for cls in CLASSES:
            for p in profiles:
                s, tp = self.summary(cls, p), self.tp_stats(cls, p)
                rows.append({"class": cls, "profile": p, "level": self.level(cls),
                             "platform_rms_mps2": s["platform_rms_mps2"],
                             "max_abs_z_mm": s["max_abs_z_mm"], "contacts": s["endstop_contacts"],
                             "contacts_per_10s": s["endstop_contacts"] / self.duration * 10.0,
                             "tp_median": tp["median"], "tp_below_1Hz": tp["below_1Hz"],
                             "tp_top_third": tp["top_third"], "seat": s["seat"],
                             "body_psd_peak_Hz": self.body_psd_peak(cls, p),
                             "peak_air_power_W": s["peak_air_power_W"],
                             "peak_air_exergy_W": s["peak_air_exergy_W"]})
        return pd.DataFrame(rows).set_index(["class", "profile"])

    @property
    def fit(self):
        """Muscle identification used by the fit-error claim (fitted on first use)."""
        if self._fit is None:
            from pamident.identification.muscle import fit_muscle
            from pamident.muscle.forcedata import ForceData
            from pamident.muscle.synthetic import generate_pam_forces, pam_forces_meta

            frame, truth = generate_pam_forces()
            data = ForceData.from_frame(frame, pam_forces_meta(truth), source="synthetic")
            self._fit = fit_muscle(data, seed=0)
        return self._fit

    def describe(self) -> dict:
        """The settings of the evidence, JSON-ready: record, seed, rate, levels and the seat."""
        return {"duration_s": self.duration, "seed": self.seed, "fs_Hz": self.fs,
                "levels": {c: self.level(c) for c in CLASSES}, "seat": self.seat.to_dict()}

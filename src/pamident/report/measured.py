"""Recorded runs beside the model: what the notebooks draw from a researcher's recordings.

A notebook of the report (docs/report.md#recordings-folder) gets its recordings as
parameters (:mod:`pamident.report.recordings`) and hands them to this module:

* :func:`read_record` reads one run (``CLASS_CONTROLLER.*``, any format the readers take,
  with its channel map) into a :class:`RecordedRun`, which the paper figures draw like a
  simulation result, after :func:`check_run` has asked whether the record can give the
  figure what it needs: long enough for a Welch resolution that resolves the class band's
  lower edge, sampled fast enough for its upper edge. Its numbers are those of
  :func:`pamident.signals.spectral.analyze` with its defaults — the numbers
  ``pamident analyze FILE`` prints.
* :func:`identified_seat` is the seat identified from the user's own force tests (muscle
  fit of ``pam_forces``, passive fit of ``passive_forces`` when given).
* :func:`recorded_experiment` runs the paper's experiment with the recorded runs in place
  of the simulated ones and, for each recording, the identified seat driven by the
  *recorded* platform acceleration (:class:`Experiment`): the model beside the
  measurement.
* :func:`key_numbers` lists the index's numbers with their source (the recorded file or
  ``simulated``); :func:`sources_html` is the badge line a page shows above each figure.

A recording the checks refuse is not drawn: the page says why in one line and the figure
falls back to the simulation (``Experiment.unusable``).
"""

from __future__ import annotations

import html
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pamident.errors import DataError, PamidentError, UsageError

__all__ = ["KEY_NUMBERS_ITEM", "KEY_QUANTITIES", "RECORD_COLUMNS", "BADGE_COLORS", "RecordedRun",
           "check_run", "read_record", "check_file", "identified_seat", "Experiment",
           "recorded_experiment", "key_numbers", "sources_html", "data_sources_html",
           "show_html"]

#: Name of the published list the runner collects into ``report.json["key_numbers"]``.
KEY_NUMBERS_ITEM = "key_numbers"
#: The index's key numbers per class and controller: (quantity, unit).
KEY_QUANTITIES = (("platform_aw_mps2", "m/s²"), ("body_aw_mps2", "m/s²"), ("seat", "1"),
                  ("tp_peak", "1"), ("tp_peak_frequency_Hz", "Hz"), ("max_abs_z_mm", "mm"),
                  ("endstop_contacts", "1"))
#: Columns a run must hold.
RECORD_COLUMNS = ("platform_acc_mps2", "body_acc_mps2")
#: The shortest class band fraction a Welch bin may span at the lower band edge: the
#: resolution must be at most half the lower edge, so that the edge has bins below it.
_EDGE_BINS = 2.0
#: Sampling rate needed per Hz of the class band's upper edge (Nyquist with margin).
_RATE_PER_HZ = 2.5

_BADGE = ("<span style='display:inline-block;padding:1px 7px;border-radius:4px;"
          "font:600 12px system-ui,sans-serif;color:#fff;background:{bg}'>{text}</span>")
#: Badge colours: recorded green, simulated grey, unusable red.
BADGE_COLORS = {"recorded": "#1b7f3b", "simulated": "#6c757d", "unusable": "#b00020"}


def _badge(kind: str) -> str:
    return _BADGE.format(bg=BADGE_COLORS[kind], text=kind.upper())


def check_run(fs: float, duration: float, cls: str, source: str = "record") -> None:
    """Refuse a run that cannot give its class's figures (one line saying what it needs).

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    duration : float
        Record length [s].
    cls : str
        Excitation class (its band: :meth:`pamident.signals.iso7096.ExcitationClass.default_band`).
    source : str
        Named in the message.

    Raises
    ------
    DataError
        Too short for a Welch resolution of half the band's lower edge at the default
        averaging (:func:`pamident.signals.welch.default_resolution`), or sampled below
        2.5 times the band's upper edge.
    """
    from pamident.signals.iso7096 import get_class
    from pamident.signals.welch import FINE_RESOLUTION_HZ, LONG_RECORD_S, default_resolution

    lo, hi = get_class(cls).default_band()
    need = lo / _EDGE_BINS
    res = default_resolution(duration)
    if res > need:
        shortest = FINE_RESOLUTION_HZ * LONG_RECORD_S / need
        raise DataError(f"{source}: {duration:.3g} s is too short for {cls}: its Welch resolution "
                        f"{res:.3g} Hz does not resolve the band's lower edge {lo:g} Hz (needs "
                        f"≤ {need:g} Hz, a record of at least {shortest:.0f} s)")
    if fs < _RATE_PER_HZ * hi:
        raise DataError(f"{source}: sampled at {fs:.4g} Hz, too slow for the {cls} band up to "
                        f"{hi:g} Hz (needs at least {_RATE_PER_HZ * hi:g} Hz)")


def _expected_band(cls: str, f, mask_fraction: float | None) -> tuple[float, float]:
    """The span of the class band where its target PSD is at least ``mask_fraction`` of
    its maximum: the excited band an ideal record of the class shows [Hz]."""
    from pamident.signals.iso7096 import get_class
    from pamident.signals.spectral import MASK_FRACTION

    c = get_class(cls)
    lo, hi = c.default_band()
    f = np.asarray(f, dtype=float)
    g = np.where((f >= lo) & (f <= hi), c.psd(f), 0.0)
    keep = f[g >= (mask_fraction or MASK_FRACTION) * g.max()] if g.max() > 0 else f[:0]
    return (float(keep[0]), float(keep[-1])) if keep.size else (lo, hi)


def _contact_entries(z_m, zb: float) -> int:
    from pamident.seat.metrics import contact_entries

    return contact_entries(z_m, zb)


@dataclass
class RecordedRun:
    """One recorded run, drawn by the paper figures like a simulation result.

    Parameters
    ----------
    path : pathlib.Path
        The file.
    cls : str
        Excitation class.
    controller : str
        Controller profile name.
    frame : pandas.DataFrame
        The time series as read (§5.1 columns).
    analysis : pamident.signals.spectral.Analysis
        :func:`pamident.signals.spectral.analyze` of the record with its defaults.
    sha256 : str
        Hex digest of the file.
    zb : float
        Bumper onset [m] the end-stop contacts are counted against.
    check : str
        One line: what was read and what the checks found.
    """

    path: Path
    cls: str
    controller: str
    frame: Any
    analysis: Any
    sha256: str
    zb: float
    check: str = ""
    recorded = True

    def _column(self, name: str, scale: float = 1.0) -> np.ndarray:
        if name in self.frame.columns:
            return scale * self.frame[name].to_numpy(dtype=float)
        return np.full(len(self.frame), np.nan)

    @property
    def time(self) -> np.ndarray:
        """Time [s]."""
        return self.frame["time_s"].to_numpy(dtype=float)

    @property
    def fs(self) -> float:
        """Sampling rate [Hz]."""
        return float(self.frame.attrs["fs"])

    @property
    def platform_acc(self) -> np.ndarray:
        """Platform acceleration [m/s²]."""
        return self._column("platform_acc_mps2")

    @property
    def body_acc(self) -> np.ndarray:
        """Body acceleration [m/s²]."""
        return self._column("body_acc_mps2")

    @property
    def z(self) -> np.ndarray:
        """Suspension displacement [m] (NaN when the file has no ``displacement_mm``)."""
        return self._column("displacement_mm", 1e-3)

    @property
    def u1(self) -> np.ndarray:
        """Valve 1 voltage [V] (NaN when not recorded)."""
        return self._column("u1_V")

    @property
    def u2(self) -> np.ndarray:
        """Valve 2 voltage [V] (NaN when not recorded)."""
        return self._column("u2_V")

    @property
    def profile(self):
        """The controller profile named by the file (its assumed timing, for the tables)."""
        from pamident.seat.controller import get_profile

        return get_profile(self.controller)

    @property
    def transmissibility(self):
        """Tp, H1 and both PSDs of the record (the analysis's)."""
        return self.analysis.transmissibility

    @property
    def source(self) -> dict:
        """What the run is: the file, its sha256 and the class band."""
        from pamident.signals.iso7096 import get_class

        return {"kind": "recording", "file": self.path.name, "sha256": self.sha256,
                "band": get_class(self.cls).default_band()}

    @property
    def has_travel(self) -> bool:
        """Whether the file records the suspension displacement."""
        return "displacement_mm" in self.frame.columns

    def summary(self) -> dict:
        """The run's numbers, under the keys of a simulation's summary.

        ``platform_aw_mps2``, ``body_aw_mps2``, ``seat``, ``seat_psd``, ``tp_peak``,
        ``tp_peak_frequency_Hz`` are the analysis's (what ``pamident analyze`` gives);
        ``max_abs_z_mm`` and ``endstop_contacts`` (entries into |z| > zb) come from
        ``displacement_mm`` (NaN without it); air power and pressures are NaN (not
        recorded).
        """
        a = self.analysis.summary()
        z = self.z
        out = {k: a[k] for k in ("platform_aw_mps2", "body_aw_mps2", "seat", "seat_psd",
                                 "tp_peak", "tp_peak_frequency_Hz", "duration_s", "fs_Hz")}
        out["controller"] = self.controller
        out["max_abs_z_mm"] = float(np.max(np.abs(z))) * 1e3 if self.has_travel else math.nan
        out["endstop_contacts"] = _contact_entries(z, self.zb) if self.has_travel else math.nan
        for key in ("peak_air_power_W", "peak_air_exergy_W", "mean_air_power_W",
                    "max_pressure_bar"):
            out[key] = math.nan
        return out


def _spec(spec) -> tuple[Path, dict]:
    """(path, reader options) of a RECORDS entry: a path or ``{"path": ..., options}``."""
    if isinstance(spec, (str, os.PathLike)):
        return Path(spec), {}
    if isinstance(spec, Mapping) and "path" in spec:
        return Path(spec["path"]), {k: v for k, v in spec.items() if k != "path"}
    raise UsageError(f"a record is a path or {{'path': ..., 'map': ..., 'units': ...}}, got {spec!r}")


def read_record(spec, cls: str, controller: str, *, zb: float | None = None) -> RecordedRun:
    """Read and check one recorded run.

    Parameters
    ----------
    spec : path-like or mapping
        The file, or ``{"path": file, "map": {COLUMN: CHANNEL}, "units": {NAME: unit},
        "group": ..., "variable": ..., "columns": [...]}`` as the readers take them
        (:func:`pamident.io.timeseries.read_timeseries`).
    cls : str
        Its excitation class.
    controller : str
        Its controller profile name.
    zb : float, optional
        Bumper onset [m] for the contact count (default: the shipped seat's).

    Returns
    -------
    RecordedRun

    Raises
    ------
    DataError
        Unreadable, missing a channel, or failing :func:`check_run`.
    """
    from pamident.io.timeseries import read_timeseries
    from pamident.results import sha256_of
    from pamident.seat.seat import Seat
    from pamident.signals.iso7096 import get_class
    from pamident.signals.spectral import analyze

    path, options = _spec(spec)
    if not path.is_file():
        raise DataError(f"{path}: no such recording")
    meta, frame = read_timeseries(path, require=list(RECORD_COLUMNS), **options)
    fs = float(frame.attrs["fs"])
    duration = len(frame) / fs
    check_run(fs, duration, cls, path.name)
    analysis = analyze(frame, inputs=[path])
    lo, hi = get_class(cls).default_band()
    tr = analysis.transmissibility
    b_lo, b_hi = tr.band
    e_lo, e_hi = _expected_band(cls, tr.f, tr.mask_fraction)
    line = (f"{path.name}: {duration:.4g} s at {fs:.6g} Hz, Welch resolution "
            f"{analysis.params['resolution_Hz']:.3g} Hz, excited {b_lo:.3g}–{b_hi:.3g} Hz "
            f"(an {cls} input excites {e_lo:.3g}–{e_hi:.3g} Hz of its band {lo:g}–{hi:g} Hz)")
    if b_hi < 0.75 * e_hi or b_lo > 1.33 * e_lo + tr.psd_platform.resolution:
        line += "; the record does not excite the class's band: Tp is drawn where it does"
    if "displacement_mm" not in frame.columns:
        line += "; no displacement_mm: travel and contacts are not recorded"
    zb = Seat().passive.zb if zb is None else float(zb)
    return RecordedRun(path, cls, controller, frame, analysis, sha256_of(path), zb, line)


def check_file(path, role: str, options: Mapping | None = None) -> str:
    """Read a recordings-folder file as its role needs it; one line of what was found.

    A run is read (its accelerations only) and checked by :func:`check_run`; its band is
    judged where it is drawn (:func:`read_record`).

    Parameters
    ----------
    path : path-like
        The file.
    role : str
        ``pam_forces``, ``passive_forces`` or ``CLASS_CONTROLLER``.
    options : mapping, optional
        Reader options (``map``, ``units``, ...).

    Raises
    ------
    pamident.errors.PamidentError
        The file cannot be used (the message says why).
    """
    path, options = Path(path), dict(options or {})
    if role == "pam_forces":
        from pamident.muscle.forcedata import read_pam_forces

        data = read_pam_forces(path, **options)
        return f"{path.name}: {len(data.force)} force samples on {len(data.curves())} curves"
    if role == "passive_forces":
        from pamident.seat.passive_data import read_passive_forces

        loop = read_passive_forces(path, **options)
        return f"{path.name}: {len(loop)} samples of the passive loop"
    from pamident.io.timeseries import read_timeseries

    cls, _, ctrl = role.partition("_")
    _, frame = read_timeseries(path, require=list(RECORD_COLUMNS), usecols=[], **options)
    fs = float(frame.attrs["fs"])
    check_run(fs, len(frame) / fs, cls, path.name)
    return f"{path.name}: {len(frame) / fs:.4g} s at {fs:.6g} Hz"


def _fit_passive_file(path, channels: Mapping, mass: float | None):
    from pamident.identification.passive import fit_passive
    from pamident.seat.passive_data import read_passive_forces

    return fit_passive(read_passive_forces(path, **dict(channels)), mass=mass).passive


def identified_seat(data, *, model: str = "exponential", seed: int = 0,
                    channels: Mapping | None = None, passive_data=None,
                    passive_channels: Mapping | None = None, mass: float | None = None):
    """The seat identified from force tests: its muscle from ``data``, its passive parts from
    ``passive_data`` (the shipped seat's without it).

    Both fits are computed once per report build (:func:`pamident.report.cache.cached`).

    Parameters
    ----------
    data : path-like
        Muscle force tests (:func:`pamident.muscle.forcedata.read_pam_forces`).
    model : str
        Muscle model name.
    seed : int
        Seed of the muscle fit's multi-start stage.
    channels : mapping, optional
        Reader options of ``data`` (``map``, ``units``, ...).
    passive_data : path-like, optional
        Passive force loop (:func:`pamident.seat.passive_data.read_passive_forces`).
    passive_channels : mapping, optional
        Reader options of ``passive_data``.
    mass : float, optional
        Body mass m1 [kg] for the passive fit (default: its prior's).

    Returns
    -------
    pamident.seat.seat.Seat
    """
    from pamident.paper.experiment import fitted_muscle
    from pamident.report.cache import cached
    from pamident.seat.seat import Seat

    seat = Seat().with_(muscle=fitted_muscle(data, model=model, seed=seed, channels=channels))
    if passive_data is not None:
        passive = cached(_fit_passive_file, Path(passive_data), dict(passive_channels or {}),
                         None if mass is None else float(mass))
        seat = seat.with_(passive=passive)
    return seat


@dataclass
class Experiment:
    """The paper's experiment with recorded runs in place of simulated ones.

    Parameters
    ----------
    results : dict
        ``{class: {controller: RecordedRun or SimulationResult}}``: what the figures draw.
    model : dict
        ``{class: {controller: SimulationResult}}`` for every recording: the identified
        seat driven by the recorded platform acceleration.
    checks : list of str
        One line per recording used: what was read and what the checks found.
    unusable : list of str
        One line per recording given but not used, saying why.
    seat : pamident.seat.seat.Seat
        The seat of the simulations.
    seat_from : list of str
        The files the seat was identified from (named on the badges).
    """

    results: dict
    model: dict = field(default_factory=dict)
    checks: list[str] = field(default_factory=list)
    unusable: list[str] = field(default_factory=list)
    seat: Any = None
    seat_from: list = field(default_factory=list)

    def _simulated_note(self) -> str:
        return f" (seat identified from {', '.join(self.seat_from)})" if self.seat_from else ""

    def recorded(self) -> list[tuple[str, str, RecordedRun]]:
        """(class, controller, run) of every recording drawn."""
        return [(c, n, r) for c, per in self.results.items() for n, r in per.items()
                if getattr(r, "recorded", False)]

    def source(self, cls: str, controller: str) -> str:
        """The recorded file's name, or ``simulated``."""
        run = self.results[cls][controller]
        return run.path.name if getattr(run, "recorded", False) else "simulated"

    def sources_html(self, figure: str, controllers: Sequence[str] | None = None) -> str:
        """The badge line of a figure: which series are recorded (file, sha256), which simulated.

        Parameters
        ----------
        figure : str
            The figure's name (``"Fig. 14"``).
        controllers : sequence of str, optional
            The controllers the figure draws (default all).
        """
        recorded, simulated = [], []
        for cls, per in self.results.items():
            for name, run in per.items():
                if controllers is not None and name not in controllers:
                    continue
                if getattr(run, "recorded", False):
                    recorded.append((f"{cls} · {name}", run.path.name, run.sha256))
                else:
                    simulated.append(f"{cls} · {name}")
        if simulated:
            simulated[-1] += self._simulated_note()
        return sources_html(figure, recorded=recorded, simulated=simulated,
                            unusable=self.unusable, checks=self.checks)

    def model_sources_html(self, figure: str) -> str:
        """The badge line of the model-beside-measurement figure.

        Parameters
        ----------
        figure : str
            The figure's name.
        """
        recorded = [(f"{c} · {n}", r.path.name, r.sha256) for c, n, r in self.recorded()]
        model = ["the model: the seat driven by each recorded platform acceleration"
                 + self._simulated_note()] if recorded else []
        return sources_html(figure, recorded=recorded, simulated=model, unusable=self.unusable)

    def model_spectra(self) -> dict:
        """``{class: {controller: (recorded Tp, model Tp)}}`` at the recording's own Welch
        settings and excited band, so the two curves share their bins."""
        from pamident.signals.spectral import transmissibility

        out: dict = {}
        for cls, name, run in self.recorded():
            tr = run.transmissibility
            sim = self.model[cls][name]
            model = transmissibility(sim.platform_acc, sim.body_acc, sim.fs,
                                     resolution=run.analysis.params["resolution_requested_Hz"],
                                     band=tr.band)
            out.setdefault(cls, {})[name] = (tr, model)
        return out

    def comparison(self):
        """Recorded against modelled numbers per recording: one row per quantity.

        Returns
        -------
        pandas.DataFrame
            Index (class, controller, quantity); columns ``recorded``, ``model``,
            ``difference`` (model − recorded) and ``difference [%]``.
        """
        import pandas as pd

        spectra = self.model_spectra()
        rows = []
        for cls, name, run in self.recorded():
            rec, sim = run.summary(), self.model[cls][name].summary()
            f_pk, tp_pk = spectra[cls][name][1].peak()
            sim = {**sim, "tp_peak": tp_pk, "tp_peak_frequency_Hz": f_pk}
            for q, unit in KEY_QUANTITIES:
                r, m = float(rec.get(q, math.nan)), float(sim.get(q, math.nan))
                if math.isnan(r):
                    continue
                rows.append({"class": cls, "controller": name, "quantity": f"{q} [{unit}]",
                             "recorded": r, "model": m, "difference": m - r,
                             "difference [%]": 100 * (m - r) / r if r else math.nan})
        frame = pd.DataFrame(rows, columns=["class", "controller", "quantity", "recorded",
                                            "model", "difference", "difference [%]"])
        return frame.set_index(["class", "controller", "quantity"])


def recorded_experiment(seat, records: Mapping | None = None, *,
                        classes: Sequence[str] = ("EM3", "EM5", "EM6"),
                        controllers: Sequence[str] = ("atmega328p", "crio9074"),
                        duration: float = 180.0, seed: int = 0,
                        seat_from: Sequence = ()) -> Experiment:
    """Simulate the paper's experiment, put the recordings in place, and model each one.

    Parameters
    ----------
    seat : pamident.seat.seat.Seat
        The seat of the simulations and of the model beside each recording
        (:func:`identified_seat`).
    records : mapping, optional
        ``{class: {controller: path or {"path": ..., reader options}}}``.
    classes : sequence of str
        Classes simulated (a recorded class outside them is drawn too).
    controllers : sequence of str
        Controllers simulated.
    duration : float
        Length of the simulated records [s].
    seed : int
        Base seed of the excitations and of the controller noise (also of the model runs).
    seat_from : sequence of path-like
        The files ``seat`` was identified from (None entries skipped), named on the badges.

    Returns
    -------
    Experiment
    """
    from pamident.paper.experiment import paper_simulations
    from pamident.seat.plant import simulate

    exp = Experiment({}, seat=seat, seat_from=[Path(p).name for p in seat_from if p is not None])
    runs = []
    for cls, per in (records or {}).items():
        if not isinstance(per, Mapping):
            raise UsageError(f"RECORDS[{cls!r}] must map controller names to recordings")
        for name, spec in per.items():
            try:
                runs.append(read_record(spec, str(cls), str(name), zb=seat.passive.zb))
            except PamidentError as exc:
                path = _spec(spec)[0]
                msg = str(exc).replace(str(path), path.name)
                exp.unusable.append(f"{msg} — simulated instead")
    # the recorded roles are not simulated; the others keep their excitations and seeds
    exp.results = paper_simulations(seat=seat, classes=list(classes),
                                    controllers=list(controllers), duration=duration,
                                    seed=seed, skip={(r.cls, r.controller) for r in runs})
    for run in runs:
        exp.checks.append(run.check)
        exp.results.setdefault(run.cls, {})[run.controller] = run
        exp.model.setdefault(run.cls, {})[run.controller] = simulate(
            run.frame, seat.with_(controller=run.controller), seed=seed)
    # controllers in the order asked for, whether recorded or simulated
    order = {c: i for i, c in enumerate(controllers)}
    exp.results = {c: dict(sorted(per.items(), key=lambda kv: order.get(kv[0], len(order))))
                   for c, per in exp.results.items()}
    return exp


def key_numbers(results: Mapping, spectra: Mapping | None = None) -> list[dict]:
    """The index's key numbers, one object per number, with their source.

    Parameters
    ----------
    results : mapping
        ``{class: {controller: RecordedRun or SimulationResult}}``.
    spectra : mapping, optional
        ``{class: {controller: Transmissibility}}`` for the Tp peak of simulated runs
        (recorded runs use their own analysis).

    Returns
    -------
    list of dict
        ``quantity``, ``class``, ``controller``, ``value``, ``unit``, ``source`` (the
        recorded file's name or ``simulated``); numbers a run does not have (the travel of
        a record without ``displacement_mm``) are left out.
    """
    out = []
    for cls, per in results.items():
        for name, run in per.items():
            recorded = getattr(run, "recorded", False)
            s = dict(run.summary())
            if not recorded and spectra and name in spectra.get(cls, {}):
                f_pk, tp_pk = spectra[cls][name].peak()
                s.update(tp_peak=tp_pk, tp_peak_frequency_Hz=f_pk)
            for q, unit in KEY_QUANTITIES:
                v = s.get(q)
                if v is None or (isinstance(v, float) and math.isnan(v)):
                    continue
                out.append({"quantity": q, "class": cls, "controller": name,
                            "value": int(v) if q == "endstop_contacts" else float(v),
                            "unit": unit, "source": run.path.name if recorded else "simulated"})
    return out


def sources_html(figure: str, *, recorded: Sequence[tuple[str, str, str]] = (),
                 simulated: Sequence[str] = (), unusable: Sequence[str] = (),
                 checks: Sequence[str] = ()) -> str:
    """One badge line per figure: RECORDED (file, sha256), SIMULATED, UNUSABLE.

    Parameters
    ----------
    figure : str
        The figure's name.
    recorded : sequence of (str, str, str)
        (what, file name, sha256) of each recorded series.
    simulated : sequence of str
        What is simulated.
    unusable : sequence of str
        One line per recording that could not be used.
    checks : sequence of str
        One line per recording used: what the checks found (shown small).
    """
    parts = [f"<div class='pam-sources' style='font:13px/1.7 system-ui,sans-serif;"
             f"margin:4px 0'><b>{html.escape(figure)}</b>"]
    for what, name, sha in recorded:
        parts.append(f"<br>{_badge('recorded')} {html.escape(what)}: <code>{html.escape(name)}"
                     f"</code> <span style='color:#666'>sha256 {html.escape(sha[:12])}…</span>")
    if simulated:
        parts.append(f"<br>{_badge('simulated')} {html.escape(', '.join(simulated))}")
    for line in unusable:
        parts.append(f"<br>{_badge('unusable')} {html.escape(line)}")
    for line in checks:
        parts.append(f"<br><span style='color:#666;font-size:12px'>check: {html.escape(line)}</span>")
    return "".join(parts) + "</div>"


def data_sources_html(figure: str, what: str, path, *, recorded: bool,
                      derived: Sequence[str] = ()) -> str:
    """The badge line of a figure drawn from one data file (a force test) and what the
    model computes from it.

    Parameters
    ----------
    figure : str
        The figure's name (``"Fig. 2"``).
    what : str
        What the file holds (``"passive force loop"``).
    path : path-like
        The file.
    recorded : bool
        A user's recording (True) or pamident's synthetic data (False).
    derived : sequence of str
        Series the model computes from it (always simulated).
    """
    from pamident.results import sha256_of

    path = Path(path)
    if recorded:
        return sources_html(figure, recorded=[(what, path.name, sha256_of(path))],
                            simulated=list(derived))
    return sources_html(figure, simulated=[f"{what} ({path.name}, synthetic)", *derived])


def show_html(text: str) -> None:
    """Display HTML in a notebook (print its text outside one).

    Parameters
    ----------
    text : str
        The HTML.
    """
    try:
        from IPython import get_ipython
        from IPython.display import HTML, display
    except ImportError:  # pragma: no cover - IPython ships with ipykernel
        get_ipython = None
    if get_ipython is not None and get_ipython() is not None:
        display(HTML(text))
    else:
        import re

        print(re.sub(r"<[^>]+>", " ", text.replace("<br>", "\n")).strip())

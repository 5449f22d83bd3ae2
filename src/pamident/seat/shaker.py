"""Seeded synthetic shaker tests of the seat, with documented ground truth.

A shaker (vibration) test drives the platform with a random acceleration of an ISO 7096
class while an inert load mass sits on the seat (ISO 10326-1) and records the platform and
body accelerations and the suspension displacement — with an active seat also the muscle
pressures and valve voltages (paper Section 4). The paper's recordings are not public, so
the project ships such tests produced here by its own simulator from a known seat
(``data/shaker_*.csv`` beside ``<stem>.truth.json``, ``docs/formats.md#shaker-tests``):

1. the excitation is synthesised at ``sim_fs`` (a few kHz, :func:`pamident.signals.excitation.synthesize`);
2. the closed loop is simulated at ``internal_rate`` (:func:`pamident.seat.plant.simulate`);
3. every channel gets white sensor noise (``noise`` × the channel's standard deviation in
   the recorded band);
4. an anti-alias filter and decimation bring it to the recording rate ``fs``: a linear-phase
   (delay-compensated) Kaiser-window FIR, :func:`scipy.signal.resample_poly`, as the
   delta-sigma converters of vibration DAQ modules do.

:func:`synthesize_shaker_test` makes the table and its truth; :func:`write_shaker_dataset`
writes both (:func:`pamident.io.truth.write_with_truth`), byte for byte reproducibly;
``pamident synth shaker`` is its command-line face. The seat they are made from is given
explicitly (:func:`truth_seat`), not taken from the library defaults, so that the shipped
files and the tests that recover them do not move when the defaults are recalibrated.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from pamident.errors import UsageError
from pamident.io.truth import write_with_truth
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.seat.control_law import ControlGains
from pamident.seat.mounting import Mounting
from pamident.seat.passive import PassiveParams, friction_force
from pamident.seat.seat import Seat
from pamident.seat.valves import ValveParams
from pamident.units import BAR, P_ATM

__all__ = ["TRUTH_PASSIVE", "TRUTH_VALVE", "TRUTH_GAINS", "TRUTH_MUSCLE", "TRUTH_MOUNTING", "SHIPPED",
           "IDENTIFIED", "truth_seat", "identified_values", "synthesize_shaker_test", "write_shaker_dataset",
           "dissipated_force"]

#: Passive parts of the seat behind the shipped shaker tests [SI] (explicit on purpose:
#: not the library defaults).
TRUTH_PASSIVE = {"m1": 70.0, "kc": 5500.0, "zb": 0.017, "kb": 1.2e5, "kb3": 0.0, "cb": 600.0,
                 "fd0": 18.0, "v0": 0.008, "c": 30.0}
#: Valves of the seat behind the shipped active tests [SI].
TRUTH_VALVE = {"km": 1.0e5, "u_max": 10.0, "p_max_gauge": 8.0e5, "tau": 0.025,
               "dead_time": 0.004}
#: Control gains of the seat behind the shipped active tests [SI] (the paper's).
TRUTH_GAINS = {"ka1": 600.0, "ka2": 900.0}
#: Muscle of the seat behind the shipped active tests (model, parameters [SI], geometry [SI]).
TRUTH_MUSCLE: dict[str, Any] = {"model": "exponential",
                "params": {"beta_m": math.radians(23.0), "mu_m": 3.8, "eta_m": 0.75,
                           "nu_m": 0.040},
                "geometry": {"d_m": 0.010, "l_m0": 0.250, "p0": P_ATM, "p_max_gauge": 8.0 * BAR}}

#: Mounting of the muscles on the seat behind the shipped tests [SI]: pre-contracted by
#: ε0 = 0.133 with the seat centred, as the calibrated reference seat
#: (docs/model/calibration.md); written in the header (``mounting_contraction``), since
#: the identification takes the mounting as known, like the mass.
TRUTH_MOUNTING = {"contraction": 0.133}

#: What a shaker test identifies: JSON key of ``pamident identify`` → the Seat parameter
#: (passive parts by their spec names; the others ``<family>_<name>[_<unit>]``, SI; the loop
#: latency in seconds, latency × loop period).
IDENTIFIED = {**{k: f"passive.{k}" for k in PassiveParams.names() if k != "m1"},
              "valve_tau_s": "valve.tau", "valve_dead_time_s": "valve.dead_time",
              "controller_latency_s": "controller.latency", "muscle_mu_m": "muscle.mu_m"}

#: The shipped shaker tests: file stem → arguments of :func:`write_shaker_dataset`.
SHIPPED = {
    "shaker_em5_vented": {"excitation": "EM5", "controller": "vented", "scale": 0.45, "seed": 51},
    "shaker_em3_vented": {"excitation": "EM3", "controller": "vented", "scale": 0.35, "seed": 31},
    "shaker_em5_active": {"excitation": "EM5", "controller": "atmega328p", "scale": 0.9,
                          "seed": 52},
}

#: Default recording: 60 s at 200 Hz, simulated at 2 kHz input and 10 kHz internal rate.
_DEFAULTS = {"duration": 60.0, "fs": 200.0, "sim_fs": 2000.0, "internal_rate": 10_000.0,
             "noise": 0.01}


def truth_seat(controller: str = "vented", *, passive: Mapping[str, float] | None = None,
               valve: Mapping[str, float] | None = None,
               gains: Mapping[str, float] | None = None, muscle: Mapping | None = None,
               mounting: Mapping[str, float] | None = None) -> Seat:
    """The seat behind the shipped shaker tests, every number given explicitly.

    Parameters
    ----------
    controller : str
        Controller profile name (``vented``, ``passive``, ``atmega328p`` ...).
    passive, valve, gains : mapping, optional
        Values [SI] replacing those of :data:`TRUTH_PASSIVE`, :data:`TRUTH_VALVE`,
        :data:`TRUTH_GAINS` (a test of another seat).
    muscle : mapping, optional
        ``{"params": {...}, "geometry": {...}}`` [SI] replacing those of :data:`TRUTH_MUSCLE`.
    mounting : mapping, optional
        Values [SI] replacing those of :data:`TRUTH_MOUNTING`.

    Examples
    --------
    >>> seat = truth_seat("vented", passive={"kc": 6000.0})
    >>> seat.passive.kc, seat.passive.zb, seat.passive.kb3, seat.controller.name
    (6000.0, 0.017, 0.0, 'vented')
    >>> seat.mounting.contraction
    0.133
    """
    m = {"params": {**TRUTH_MUSCLE["params"], **dict((muscle or {}).get("params", {}))},
         "geometry": {**TRUTH_MUSCLE["geometry"], **dict((muscle or {}).get("geometry", {}))}}
    return Seat(muscle=Muscle(TRUTH_MUSCLE["model"], m["params"], MuscleGeometry(**m["geometry"])),
                passive=PassiveParams(**{**TRUTH_PASSIVE, **dict(passive or {})}),
                gains=ControlGains(**{**TRUTH_GAINS, **dict(gains or {})}),
                valve=ValveParams(**{**TRUTH_VALVE, **dict(valve or {})}),
                controller=controller,
                mounting=Mounting(**{**TRUTH_MOUNTING, **dict(mounting or {})}))


def dissipated_force(seat_or_passive, speed: float = 0.1) -> float:
    """Friction plus viscous force of the mechanism at a sliding speed, Fd0·tanh(v/v0) + c·v [N].

    What a shaker test determines best of the friction law: Fd0, v0 and c separately need
    reversals resolved in time, their sum at a typical speed does not.

    Parameters
    ----------
    seat_or_passive : Seat or PassiveParams
        The seat or its passive parts.
    speed : float
        Sliding speed [m/s].
    """
    passive = getattr(seat_or_passive, "passive", seat_or_passive)
    return float(friction_force(speed, passive))


def identified_values(seat: Seat) -> dict[str, float]:
    """The values [SI] ``pamident identify`` reports, by its JSON keys (:data:`IDENTIFIED`).

    Parameters
    ----------
    seat : Seat
        The seat.

    Examples
    --------
    >>> v = identified_values(truth_seat("atmega328p"))
    >>> v["kc"], v["valve_tau_s"], v["muscle_mu_m"]
    (5500.0, 0.025, 3.8)
    """
    out = {}
    for key, dotted in IDENTIFIED.items():
        if dotted == "muscle.mu_m" and "mu_m" not in seat.muscle.params:
            continue
        value = seat.get(dotted)
        if dotted == "controller.latency":
            value = value * seat.controller.period
        out[key] = float(value)
    return out


def _anti_alias(x: np.ndarray, q: int) -> np.ndarray:
    """Linear-phase anti-alias filter and decimation by ``q`` (no delay left)."""
    from scipy.signal import resample_poly

    if q == 1:
        return np.asarray(x, dtype=float).copy()
    return resample_poly(x, 1, q, window=("kaiser", 8.0), padtype="line")


def synthesize_shaker_test(seat: Seat | None = None, *, excitation: str = "EM5",
                           scale: float = 0.45, duration: float = _DEFAULTS["duration"],
                           fs: float = _DEFAULTS["fs"], sim_fs: float = _DEFAULTS["sim_fs"],
                           internal_rate: float = _DEFAULTS["internal_rate"],
                           noise: float = _DEFAULTS["noise"], seed: int = 1,
                           active_channels: bool | None = None):
    """A seeded synthetic shaker test of a seat and its ground truth.

    Parameters
    ----------
    seat : Seat, optional
        The seat (default :func:`truth_seat` with the vented controller).
    excitation : str
        ISO 7096 class of the platform acceleration (``EM3``, ``EM5``, ``EM6`` ...).
    scale : float
        Factor on the class's rms level (the paper gives no level; a few percent of the
        time on the bumpers is what an identification wants to see).
    duration : float
        Record length [s].
    fs : float
        Recording rate [Hz].
    sim_fs : float
        Rate of the synthesised excitation and of the simulated outputs before the
        anti-alias decimation [Hz]; an integer multiple of ``fs``.
    internal_rate : float
        Internal integration rate of the simulator [Hz].
    noise : float
        Sensor noise: standard deviation as a fraction of each channel's standard deviation
        in the recorded band [-] (0.01 = 1 %).
    seed : int
        Seed of the excitation, of the controller's jitter and noise, and of the sensor noise.
    active_channels : bool, optional
        Record muscle pressures ``p1_bar``, ``p2_bar`` and valve voltages ``u1_V``, ``u2_V``
        (default: when the controller modulates the pressures).

    Returns
    -------
    frame : pandas.DataFrame
        ``time_s``, ``platform_acc_mps2``, ``body_acc_mps2``, ``displacement_mm`` (and the
        active channels), ``attrs["meta"]`` the header of the file.
    truth : dict
        The seat (``seat``, as :meth:`pamident.seat.seat.Seat.to_dict`), the identified quantities by the
        keys of ``pamident identify --json`` (``params``, SI), ``derived`` figures (time on
        the bumpers, dissipated force at 0.1 m/s), the excitation, the noise, the sampling
        chain and the seed.
    """
    import pandas as pd

    from pamident.seat.plant import simulate
    from pamident.signals.excitation import synthesize

    seat = truth_seat("vented") if seat is None else seat
    if not isinstance(seat, Seat):
        raise UsageError(f"seat must be a Seat, got {type(seat).__name__}")
    q = int(round(sim_fs / fs))
    if not (fs > 0 and q >= 1 and abs(q * fs - sim_fs) < 1e-9 * sim_fs):
        raise UsageError(f"sim_fs ({sim_fs:g} Hz) must be an integer multiple of fs ({fs:g} Hz)")
    if not (duration > 0 and noise >= 0 and scale > 0):
        raise UsageError("duration and scale must be > 0, noise ≥ 0")
    exc = synthesize(excitation, duration, sim_fs, scale=scale, seed=seed)
    run = simulate(exc, seat, internal_rate=internal_rate, seed=seed)
    active = seat.controller.uses_air if active_channels is None else bool(active_channels)
    channels = {"platform_acc_mps2": run.platform_acc, "body_acc_mps2": run.body_acc,
                "displacement_mm": run.z * 1e3}
    if active:
        channels.update(p1_bar=run.p1 / BAR, p2_bar=run.p2 / BAR, u1_V=run.u1, u2_V=run.u2)
    rng = np.random.default_rng([seed, 7])
    recorded, sigma = {}, {}
    for name, x in channels.items():
        clean = _anti_alias(x, q)
        # white noise at sim_fs whose part below the new Nyquist has the stated size
        s = noise * float(np.std(clean))
        noisy = x + rng.normal(0.0, s * math.sqrt(q), x.size) if s > 0 else x
        recorded[name] = _anti_alias(noisy, q)
        sigma[name] = s
    n = recorded["body_acc_mps2"].size
    frame = pd.DataFrame({"time_s": np.arange(n) / fs, **recorded})
    summary = run.summary()
    truth = {
        "description": ("synthetic shaker test: pamident's own simulator driven by an ISO 7096 "
                        "excitation, with sensor noise and anti-alias decimation; not a measurement"),
        "seat": seat.to_dict(),
        "params": identified_values(seat),
        "units": {"kc": "N/m", "zb": "m", "kb": "N/m", "kb3": "N/m^3", "cb": "N*s/m", "fd0": "N",
                  "v0": "m/s", "c": "N*s/m", "valve_tau_s": "s", "valve_dead_time_s": "s",
                  "controller_latency_s": "s", "muscle_mu_m": "1"},
        "m1_kg": float(seat.passive.m1),
        "mounting_contraction": float(seat.mounting.contraction),
        "controller": seat.controller.name,
        "derived": {
            "dissipated_force_0p1mps_N": dissipated_force(seat, 0.1),
            "time_in_contact_fraction": summary["time_in_contact_s"] / max(run.duration, 1e-300),
            "endstop_contacts": summary["endstop_contacts"],
            "max_abs_z_mm": summary["max_abs_z_mm"],
            "body_rms_mps2": summary["body_rms_mps2"],
            "platform_rms_mps2": summary["platform_rms_mps2"],
        },
        "excitation": {"class": exc.name, "scale": float(scale), "duration_s": float(duration),
                       "sim_fs_Hz": float(sim_fs), "band_Hz": [float(b) for b in exc.band]},
        "sampling": {"fs_Hz": float(fs), "internal_rate_Hz": float(run.internal_rate),
                     "decimation": q,
                     "anti_alias": "linear-phase Kaiser FIR (scipy.signal.resample_poly, beta 8)"},
        "noise": {"fraction_of_std": float(noise),
                  "std": {k: float(v) for k, v in sigma.items()},
                  "kind": "white, added at sim_fs before the anti-alias filter"},
        "seed": int(seed),
        "rows": int(n),
        "columns": list(frame.columns),
    }
    frame.attrs["meta"] = {
        "source": "synthetic (pamident.seat.shaker.synthesize_shaker_test); not a measurement",
        "m1_kg": f"{seat.passive.m1:g}",
        "mounting_contraction": f"{seat.mounting.contraction:g}",
        "controller": seat.controller.name,
        "excitation": f"{exc.name} x {scale:g}",
    }
    return frame, truth


def write_shaker_dataset(path: str | os.PathLike, *, excitation: str = "EM5",
                         controller: str = "vented", scale: float = 0.45, seed: int = 51,
                         seat: Seat | None = None, **kw):
    """Write a synthetic shaker test and its ground truth (byte for byte reproducible).

    Parameters
    ----------
    path : path-like
        Destination CSV; the truth goes to ``<stem>.truth.json`` beside it.
    excitation : str
        ISO 7096 class.
    controller : str
        Controller of the :func:`truth_seat` (ignored when ``seat`` is given).
    scale : float
        Factor on the class's rms level.
    seed : int
        Seed of everything random.
    seat : Seat, optional
        Another seat than :func:`truth_seat`.
    **kw
        Passed to :func:`synthesize_shaker_test` (``duration``, ``fs``, ``noise`` ...).

    Returns
    -------
    (csv_path, truth_path) : tuple of Path
    """
    from pamident.io.truth import truth_path_for

    seat = truth_seat(controller) if seat is None else seat
    frame, truth = synthesize_shaker_test(seat, excitation=excitation, scale=scale, seed=seed,
                                          **kw)
    extra = "".join(f" --{k.replace('_', '-')} {v:g}" for k, v in sorted(kw.items()))
    truth["command"] = (f"pamident synth shaker --excitation {excitation} --controller "
                        f"{truth['controller']} --scale {scale:g} --seed {seed}{extra}")
    meta = dict(frame.attrs["meta"])
    meta["truth"] = truth_path_for(path).name
    meta["generator"] = truth["command"]
    return write_with_truth(path, frame, truth, meta)

"""An example recordings folder: synthetic "recordings" of another seat, in several formats.

:func:`write_example_recordings` writes what a researcher's folder for
``pamident report --recordings`` looks like (docs/report.md#recordings-folder): the force
tests and the runs of a seat that is *not* the shipped one (stiffer springs, more
friction, earlier bumpers, a stronger muscle), simulated by pamident and written as CSV,
NI TDMS (with DAQ channel names and a ``map.json`` naming them) or MATLAB files. Every
series is synthetic; ``truth.json`` records the seat that produced them, so a test or a
benchmark can check what the report recovers. The report treats the files exactly as it
treats real recordings.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from pamident.errors import UsageError

__all__ = ["OTHER_SEAT", "DAQ_CHANNELS", "write_example_recordings"]

#: The seat the example recordings come from [SI], as ``Seat.with_`` takes it.
OTHER_SEAT = {"kc": 6500.0, "fd0": 30.0, "zb": 0.016, "kb3": 0.0, "mu_m": 4.2}
#: The channel names a TDMS run is written with (DAQ names), pamident column → channel.
DAQ_CHANNELS = {"platform_acc_mps2": "Dev1/ai0", "body_acc_mps2": "Dev1/ai1",
                "displacement_mm": "Dev1/ai2"}
_WRITERS = ("csv", "tdms", "mat")


def _write_run(path: Path, frame, fmt: str) -> dict:
    """Write one run; the ``map.json`` entry it needs (empty for plain columns)."""
    from pamident.io.csvio import write_commented_csv

    if fmt == "csv":
        write_commented_csv(path, frame, {"source": "pamident synthetic example"}, "%.8g")
        return {}
    if fmt == "mat":
        import scipy.io

        scipy.io.savemat(path, {c: frame[c].to_numpy() for c in frame.columns})
        return {}
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    fs = float(frame.attrs["fs"])
    # body acceleration in g, as an accelerometer's DAQ channel often is
    scale = {"body_acc_mps2": 1.0 / 9.80665}
    units = {"platform_acc_mps2": "m/s^2", "body_acc_mps2": "g", "displacement_mm": "mm"}
    objects = [RootObject(properties={"name": path.stem}), GroupObject("Seat")]
    for col, channel in DAQ_CHANNELS.items():
        props = {"wf_increment": 1.0 / fs, "wf_start_offset": 0.0}
        objects.append(ChannelObject("Seat", channel, scale.get(col, 1.0) * frame[col].to_numpy(),
                                     properties=props))
    with TdmsWriter(path) as writer:
        writer.write_segment(objects)
    return {"map": dict(DAQ_CHANNELS), "units": {DAQ_CHANNELS[c]: u for c, u in units.items()}}


def write_example_recordings(folder: str | os.PathLike, *,
                             runs: Mapping[str, str] | None = None,
                             duration: float = 180.0, fs: float = 1000.0, seed: int = 7,
                             forces: bool = True, short: Sequence[str] = ()) -> Path:
    """Write a recordings folder of synthetic runs of :data:`OTHER_SEAT`.

    Parameters
    ----------
    folder : path-like
        Where (created).
    runs : mapping, optional
        ``{"CLASS_CONTROLLER": format}``, format ``csv``, ``tdms`` (DAQ channel names,
        body acceleration in g, named by ``map.json``) or ``mat``; default EM3, EM5, EM6
        with the Atmega328p board and the passive seat, in all three formats.
    duration : float
        Length of each run [s].
    fs : float
        Sampling rate [Hz].
    seed : int
        Seed of the excitations (class k of ``runs`` gets ``seed + k``), the controller
        noise and the force tests.
    forces : bool
        Also write ``pam_forces.csv`` and ``passive_forces.csv`` of the same seat.
    short : sequence of str
        Extra runs (``CLASS_CONTROLLER``) written 5 s long as CSV: too short for the
        report's checks, to show how an unusable recording is reported.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    from pamident.io.outputs import write_json
    from pamident.muscle.synthetic import generate_pam_forces
    from pamident.seat.plant import simulate
    from pamident.seat.seat import Seat
    from pamident.seat.synthetic import synthesize_passive_loop
    from pamident.signals.excitation import synthesize
    from pamident.signals.iso7096 import horizontal_level

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    runs = dict(runs) if runs is not None else {
        "EM3_passive": "tdms", "EM5_atmega328p": "csv", "EM6_atmega328p": "mat",
        "EM3_atmega328p": "csv", "EM5_passive": "tdms", "EM6_passive": "csv"}
    bad = [f for f in runs.values() if f not in _WRITERS]
    if bad:
        raise UsageError(f"example run format {bad[0]!r}: use {', '.join(_WRITERS)}")
    seat = Seat().with_(**OTHER_SEAT)
    maps: dict = {}
    classes = list(dict.fromkeys(r.split("_")[0] for r in [*runs, *short]))
    for k, (name, fmt) in enumerate([*runs.items(), *((s, "csv") for s in short)]):
        cls, ctrl = name.split("_", 1)
        length = duration if k < len(runs) else 5.0
        exc = synthesize(cls, duration=length, fs=fs, seed=seed + classes.index(cls),
                         scale=horizontal_level(cls))
        run = simulate(exc, seat.with_(controller=ctrl), seed=seed)
        cols = ["time_s", "platform_acc_mps2", "body_acc_mps2", "displacement_mm"]
        frame = run.to_frame()[cols]
        frame.attrs["fs"] = run.fs
        entry = _write_run(folder / f"{name}.{fmt}", frame, fmt)
        if entry:
            maps[name] = entry
    if maps:
        write_json(folder / "map.json", maps)
    if forces:
        from pamident.io.truth import write_with_truth
        from pamident.muscle.forcedata import geometry_to_meta

        pam, pam_truth = generate_pam_forces(seat.muscle, seed=seed)
        write_with_truth(folder / "pam_forces.csv", pam, pam_truth,
                         geometry_to_meta(seat.muscle.geometry))
        loop, loop_truth = synthesize_passive_loop(seat.passive, seed=seed)
        write_with_truth(folder / "passive_forces.csv", loop, loop_truth,
                         {"source": "pamident synthetic example"})
    write_json(folder / "truth.json", {"seat": seat.to_dict(), "seed": int(seed),
                                       "duration_s": float(duration), "fs_Hz": float(fs),
                                       "note": "synthetic: pamident simulated every file"})
    return folder

"""``pamident simulate``: closed-loop simulation of the seat (docs/model/equation-of-motion.md, docs/cli.md#pamident-simulate).

The platform motion is an ISO 7096 class synthesised on the fly (``--excitation EM5``, the
default) at the class's horizontal level (:func:`pamident.signals.iso7096.horizontal_level`,
a factor on its ISO rms target inferred from the paper's text; ``--scale K`` replaces it),
or a §5.1 time-series file (``--excitation FILE``, needs ``time_s`` and
``platform_acc_mps2``; scaled only by ``--scale``). The JSON summary states the factor
applied (``excitation_scale``) and where it came from (``excitation_scale_source``). Prints the summary (body and platform weighted rms, SEAT, max |z|,
end-stop contacts, peak air power); ``--json`` writes it with every parameter; the time
series is written only with ``-o FILE``.
"""

from __future__ import annotations

from pathlib import Path

from pamident.errors import UsageError

from ._common import (
    SERIES_SUFFIXES,
    add_json_option,
    add_plot_option,
    add_recording_options,
    add_set_option,
    check_outputs,
    check_plot_suffix,
    check_suffix,
    emit,
    existing_file,
    int_at_least,
    non_negative_float,
    positive_float,
    recording_options,
    text_assignments,
)

__all__ = ["register", "run"]

_CONTROLLERS = ("atmega328p", "crio9074", "ideal", "passive", "vented")


def register(subparsers) -> None:
    """Add the ``simulate`` sub-command."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate the seat in closed loop on an ISO 7096 class or a recorded input",
        description="Simulate the horizontal seat suspension driven by platform motion: "
                    "passive springs, bumpers and friction, two pneumatic muscles behind "
                    "proportional valves, and a controller profile (sensors, ADC, loop "
                    "rate, latency, DAC). Prints the summary; writes the time series only "
                    "with -o.",
    )
    p.add_argument("--excitation", metavar="CLASS|FILE", default="EM5",
                   help="ISO 7096 class EM1 … EM9 to synthesise, or a time-series CSV with "
                        "time_s and platform_acc_mps2 (default EM5)")
    p.add_argument("--controller", choices=_CONTROLLERS, default="atmega328p",
                   help="controller hardware profile (default atmega328p)")
    p.add_argument("--muscle", metavar="FIT.json", type=existing_file, default=None,
                   help="muscle model from 'pamident fit --json' (default: the shipped "
                        "synthetic muscle)")
    p.add_argument("--duration", metavar="S", type=positive_float, default=None,
                   help="seconds to simulate (default: 180 s of a class, or the whole file)")
    p.add_argument("--seed", metavar="N", type=int_at_least(0, "a whole number"), default=0,
                   help="seed of the synthesised excitation and of the controller's noise "
                        "and jitter (default 0)")
    p.add_argument("--scale", metavar="K", type=positive_float, default=None,
                   help="amplitude factor on the platform motion; for a class, on its ISO "
                        "rms target (default: the class's horizontal level inferred from the "
                        "paper's text, EM3 0.624, EM5 0.53, EM6 0.582, others 1; 1 for a file)")
    p.add_argument("--ka1", metavar="NS_PER_M", type=non_negative_float, default=None,
                   help="velocity gain ka1 in N·s/m (default 600)")
    p.add_argument("--ka2", metavar="N_PER_M", type=non_negative_float, default=None,
                   help="displacement gain ka2 in N/m (default 900)")
    p.add_argument("--tau", metavar="S", type=non_negative_float, default=None,
                   help="valve time constant in s (default 0.030)")
    p.add_argument("--dead-time", metavar="S", type=non_negative_float, default=None,
                   help="valve dead time in s (default 0)")
    add_set_option(p)
    add_recording_options(p)
    p.add_argument("--internal-rate", metavar="HZ", type=positive_float, default=10_000.0,
                   help="internal integration rate in Hz (default 10000)")
    p.add_argument("--engine", choices=("auto", "numba", "numpy"), default="auto",
                   help="compiled kernel (numba) or the interpreted fallback (default auto)")
    p.add_argument("-o", "--output", metavar="FILE", type=Path, default=None,
                   help="write the simulated time series (§5.1 CSV) to FILE")
    add_json_option(p)
    add_plot_option(p)
    p.set_defaults(func=run)


def _is_file(text: str) -> bool:
    path = Path(text)
    return path.exists() or path.suffix.lower() in (".csv", ".txt") or len(path.parts) > 1


def _platform(args):
    """The platform motion asked for, and the input file (or None)."""
    from pamident.io.timeseries import read_timeseries
    from pamident.seat.plant import PlatformMotion, platform_motion
    from pamident.signals import excitation

    if _is_file(args.excitation):
        path = Path(args.excitation)
        meta, frame = read_timeseries(path, require=["platform_acc_mps2"],
                                      usecols=["platform_vel_mps"], **recording_options(args))
        frame.attrs["path"] = str(path)
        motion = platform_motion(frame)
        if args.duration is not None:
            held = motion.time.size / motion.fs  # N samples at fs hold N/fs seconds
            if args.duration > held * (1 + 1e-9):
                raise UsageError(f"{path} holds {held:.6g} s ({motion.time.size} samples at "
                                 f"{motion.fs:g} Hz); --duration {args.duration:g} is longer")
            keep = motion.time - motion.time[0] <= args.duration + 1e-9
            motion = PlatformMotion(motion.time[keep], motion.acceleration[keep],
                                    motion.velocity[keep], motion.fs, motion.source)
        if args.scale is not None and args.scale != 1.0:
            motion = PlatformMotion(motion.time, motion.acceleration * args.scale,
                                    motion.velocity * args.scale, motion.fs,
                                    {**motion.source, "scale": args.scale})
        return motion, path
    cls = excitation.get_class(args.excitation)
    duration = 180.0 if args.duration is None else args.duration
    # a class is applied at its horizontal level unless --scale says otherwise
    scale = excitation.horizontal_level(cls) if args.scale is None else args.scale
    return excitation.synthesize(cls, duration, scale=scale, seed=args.seed), None


def _scale_source(args) -> str:
    """Where the factor on the platform motion came from (recorded in the JSON)."""
    from pamident.signals.iso7096 import HORIZONTAL_LEVEL_SOURCE

    if args.scale is not None:
        return "--scale"
    return "file as recorded" if _is_file(args.excitation) else HORIZONTAL_LEVEL_SOURCE


def run(args) -> int:
    """Simulate, print the summary, write the requested outputs; returns the exit code."""
    from pamident.muscle.models import Muscle
    from pamident.seat.plant import simulate
    from pamident.seat.seat import Seat

    outputs = [args.output, args.json, args.plot]
    inputs = [args.muscle] + ([Path(args.excitation)] if _is_file(args.excitation) else [])
    check_outputs(inputs, outputs)
    check_suffix(args.output, SERIES_SUFFIXES, "the time series")
    check_plot_suffix(args.plot)

    seat = Seat(muscle=Muscle.from_json(args.muscle)) if args.muscle is not None else Seat()
    flags = {"gains__ka1": args.ka1, "gains__ka2": args.ka2, "valve__tau": args.tau,
             "valve__dead_time": args.dead_time}
    seat = seat.with_(controller=args.controller,
                      **{k: v for k, v in flags.items() if v is not None})
    seat = seat.with_text(text_assignments(args.set_params))
    platform, _ = _platform(args)
    result = simulate(platform, seat, internal_rate=args.internal_rate, seed=args.seed,
                      engine=args.engine)
    def document():
        doc = result.to_dict()
        doc["summary"]["excitation"] = str(args.excitation)
        doc["summary"]["excitation_scale"] = float(result.source.get("scale", 1.0))
        doc["summary"]["excitation_scale_source"] = _scale_source(args)
        return doc

    return emit(args, result.report(), document=document, figure=result.plot,
                files=[(args.output, result.to_csv)])

"""``pamident firmware``: the Atmega328p controller built with avr-gcc and run in simavr."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from ._common import (
    add_json_option,
    check_outputs,
    emit,
    existing_file,
    int_at_least,
    non_negative_float,
    positive_float,
)

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "firmware",
        help="build the Atmega328p firmware, run it cycle-counted in simavr, compare with the twin",
        description=("Build the controller firmware (firmware/, avr-gcc -Os) in both variants of "
                     "the inverse muscle model (expf, lookup table), run each in simavr on a "
                     "test vector of ADC codes, compare every DAC code with the Python twin, "
                     "and report cycles per step, the loop rate the board can sustain, flash "
                     "and RAM. Needs the Debian packages gcc-avr avr-libc simavr libsimavr-dev."),
    )
    p.add_argument("--steps", type=int_at_least(1000, "a whole number of steps"), default=4096,
                   metavar="N", help="length of the test vector (default 4096, at least 1000)")
    p.add_argument("--seed", type=int_at_least(0, "a seed"), default=0, metavar="N",
                   help="seed of the test vector (default 0)")
    p.add_argument("--muscle", type=existing_file, metavar="FIT.json",
                   help="muscle from `pamident fit --json` (default: the shipped muscle)")
    p.add_argument("--rate", type=positive_float, default=1000.0, metavar="HZ",
                   help="loop rate the firmware's timer is built for (default 1000)")
    p.add_argument("--closed-loop", type=non_negative_float, default=0.0, metavar="S",
                   help="also simulate S seconds of EM5 with the firmware in the loop (default 0: no)")
    p.add_argument("--timing", type=Path, metavar="PATH",
                   help="write the timing file the atmega328p profile reads "
                        "(src/pamident/firmware/atmega328p_timing.json)")
    p.add_argument("--build-dir", type=Path, metavar="DIR",
                   help="keep the build (ELFs, host builds, harness) in DIR")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from pamident.firmware.measure import measure, timing_record
    from pamident.io.outputs import to_json_text

    check_outputs([args.muscle], [args.json, args.timing])
    report = measure(args.steps, args.seed, muscle_json=args.muscle, rate_hz=args.rate,
                     closed_loop_s=args.closed_loop, build_dir=args.build_dir)
    argv = ["pamident", "firmware", *sys.argv[2:]] if sys.argv[1:2] == ["firmware"] else \
        ["pamident", "firmware", f"--steps={args.steps}", f"--seed={args.seed}"]
    timing = to_json_text(timing_record(report, shlex.join(argv)))
    return emit(args, str(report), document=report,
                files=[(args.timing, lambda tmp: tmp.write_text(timing, encoding="utf-8"))])

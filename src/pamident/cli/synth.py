"""``pamident synth``: regenerate the shipped synthetic data sets with their ground truth.

``pamident synth pam-forces`` writes ``data/pam_forces.csv`` and ``pam_forces.truth.json``
(:func:`pamident.muscle.synthetic.generate_pam_forces`); ``pamident synth pam-isometric``
writes ``data/pam_isometric.csv`` and its truth, isometric tests of a realistic muscle
with a threshold pressure (:func:`pamident.muscle.synthetic.generate_isometric_forces`;
``--sweep`` gives the same tests as a continuous recording); ``pamident synth passive`` writes
``data/passive_forces.csv`` and its truth (:func:`pamident.seat.synthetic.write_passive_dataset`);
``pamident synth shaker`` writes a shaker test and its truth
(:func:`pamident.seat.shaker.write_shaker_dataset`). With the default arguments (for a shaker
test: the arguments its truth records) the files are reproduced byte for byte.
"""

from __future__ import annotations

from pathlib import Path

from ._common import check_outputs, int_at_least, non_negative_float, positive_float

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "synth",
        help="write a seeded synthetic data set and its ground truth",
        description=("Write one of the shipped synthetic data sets and its <stem>.truth.json "
                     "(all parameters, the seed and the command). The defaults reproduce the "
                     "shipped files byte for byte."),
    )
    sub = p.add_subparsers(dest="dataset", metavar="DATASET", parser_class=type(p))
    a = sub.add_parser(
        "pam-forces",
        help="muscle force tests: pair tests 1-8 bar over +-18 mm and single-muscle isobars",
        description=("Equal-pressure pair tests at 1 to 8 bar over the +-18 mm free stroke "
                     "and single-muscle isobars, loading and unloading, with friction-like "
                     "hysteresis and load-cell noise (docs/formats.md#pam-forces-csv)."),
    )
    _output_and_seed(a, "data/pam_forces.csv", ", 20240722")
    a.add_argument("--noise", type=non_negative_float, default=None, metavar="REL",
                   help="load-cell noise sigma as a fraction of each curve's peak |force| "
                        "(default 0.01)")
    a.set_defaults(func=run_pam_forces)
    c = sub.add_parser(
        "pam-isometric",
        help="isometric tests of a realistic muscle: threshold pressure, hysteresis, repeats",
        description=("Each muscle held at 0, 4, 8.5 and 13 %% contraction while the pressure is "
                     "stepped from 0 to 6.2 bar and vented, three times, for a muscle whose "
                     "threshold pressure rises with contraction (tondu_lopez_elastic), with "
                     "hysteresis, pressure wander and load-cell noise "
                     "(docs/formats.md#isometric-tests)."),
    )
    _output_and_seed(c, "data/pam_isometric.csv", ", 20240723")
    c.add_argument("--noise", type=non_negative_float, default=None, metavar="N",
                   help="load-cell noise sigma [N] (default 1.5)")
    c.add_argument("--sweep", action="store_true",
                   help="continuous inflate-vent sweeps at 0.5 bar/s sampled at 200 Hz "
                        "(time_s and phase columns) instead of pressure steps")
    c.set_defaults(func=run_pam_isometric)
    b = sub.add_parser(
        "passive",
        help="passive sub-system: constant-speed force-displacement loops (paper Fig. 2)",
        description="Slow triangle-wave loops of the passive suspension (springs, bumpers, friction).",
    )
    _output_and_seed(b, "data/passive_forces.csv")
    b.set_defaults(func=run_passive)
    c = sub.add_parser(
        "shaker",
        help="shaker test: platform and body accelerations, displacement (vented or active seat)",
        description=("A vibration test of the seat simulated at a high internal rate from an "
                     "ISO 7096 excitation, with 1 %% sensor noise and anti-alias decimation "
                     "(docs/formats.md#shaker-tests); the seat is given explicitly "
                     "(pamident.seat.shaker.truth_seat), not taken from the defaults."),
    )
    c.add_argument("-o", "--output", type=Path, default=Path("data/shaker_em5_vented.csv"),
                   metavar="FILE", help="CSV to write (default: data/shaker_em5_vented.csv)")
    c.add_argument("--excitation", default="EM5", metavar="CLASS",
                   help="ISO 7096 class of the platform acceleration (default EM5)")
    c.add_argument("--controller", default="vented", metavar="NAME",
                   help="controller profile of the seat (default vented; atmega328p, crio9074, "
                        "ideal, passive)")
    c.add_argument("--scale", type=positive_float, default=0.45,
                   help="factor on the class's rms level (default 0.45)")
    c.add_argument("--seed", type=int_at_least(0), default=51,
                   help="seed of the excitation and the noise (default 51)")
    c.add_argument("--duration", type=positive_float, default=None, metavar="S",
                   help="record length [s] (default 60)")
    c.add_argument("--fs", type=positive_float, default=None, metavar="HZ",
                   help="recording rate [Hz] (default 200)")
    c.add_argument("--noise", type=non_negative_float, default=None, metavar="REL",
                   help="sensor noise as a fraction of each channel's standard deviation "
                        "(default 0.01)")
    c.set_defaults(func=run_shaker)
    p.set_defaults(func=run, _parser=p)


def _output_and_seed(parser, default: str, seed_note: str = "") -> None:
    """``-o/--output`` (default the shipped file) and ``--seed`` of a data set."""
    parser.add_argument("-o", "--output", type=Path, default=Path(default), metavar="FILE",
                        help=f"CSV to write (default: {default})")
    parser.add_argument("--seed", type=int_at_least(0), default=None,
                        help=f"noise seed (default: that of the shipped file{seed_note})")


def run(args) -> int:
    """``pamident synth`` without a data set: show what there is."""
    args._parser.print_help()
    return 2


def _outputs(path: Path):
    from pamident.io.truth import truth_path_for

    out = [path, truth_path_for(path)]
    check_outputs([], out)
    return out


def run_pam_forces(args) -> int:
    from pamident.io.truth import write_with_truth
    from pamident.muscle.synthetic import DEFAULT_SEED, generate_pam_forces, pam_forces_meta

    csv_path, truth_path = _outputs(args.output)
    kw = {}
    if args.noise is not None:
        kw["noise_rel"] = args.noise
    seed = DEFAULT_SEED if args.seed is None else args.seed
    frame, truth = generate_pam_forces(seed=seed, **kw)
    # The command is recorded without -o: where the file goes does not change its content.
    truth["command"] = f"pamident synth pam-forces --seed {seed} --noise {truth['noise']['noise_rel']:g}"
    meta = pam_forces_meta(truth, truth_path.name)
    write_with_truth(csv_path, frame, truth, meta)
    n_pair = int((frame["muscle"] == "pair").sum())
    print(f"wrote {csv_path}: {len(frame)} rows ({n_pair} pair-test rows at "
          f"{len(truth['tests']['pair']['pressures_bar'])} pressures, "
          f"{len(frame) - n_pair} single-muscle rows), seed {seed}")
    print(f"wrote {truth_path}: ground truth (model {truth['model']}, "
          + ", ".join(f"{k} = {v['value']:g}" + ("" if v["unit"] == "1" else f" {v['unit']}")
                      for k, v in truth["params"].items())
          + ")")
    return 0


def run_pam_isometric(args) -> int:
    from pamident.io.truth import write_with_truth
    from pamident.muscle.synthetic import (
        ISOMETRIC_SEED,
        generate_isometric_forces,
        pam_isometric_meta,
    )

    csv_path, truth_path = _outputs(args.output)
    kw = {} if args.noise is None else {"noise_N": args.noise}
    seed = ISOMETRIC_SEED if args.seed is None else args.seed
    frame, truth = generate_isometric_forces(seed=seed, sweep=args.sweep, **kw)
    truth["command"] = (f"pamident synth pam-isometric --seed {seed} "
                        f"--noise {truth['noise']['std_N']:g}" + (" --sweep" if args.sweep else ""))
    write_with_truth(csv_path, frame, truth, pam_isometric_meta(truth, truth_path.name))
    t = truth["tests"]
    print(f"wrote {csv_path}: {len(frame)} rows (muscles {', '.join(map(str, t['muscles']))} at "
          f"{len(t['contractions'])} held lengths, {t['cycles']} inflate-vent cycles"
          + (", continuous sweeps" if args.sweep else "") + f"), seed {seed}")
    print(f"wrote {truth_path}: ground truth (model {truth['model']}, "
          + ", ".join(f"{k} = {v['value']:g}" + ("" if v["unit"] == "1" else f" {v['unit']}")
                      for k, v in truth["params"].items()) + ")")
    return 0


def run_passive(args) -> int:
    _outputs(args.output)
    from pamident.seat.synthetic import write_passive_dataset

    kw = {} if args.seed is None else {"seed": args.seed}
    csv_path, truth_path = write_passive_dataset(args.output, **kw)
    print(f"wrote {csv_path} and {truth_path}")
    return 0


def run_shaker(args) -> int:
    _outputs(args.output)
    from pamident.seat.shaker import write_shaker_dataset

    kw = {k: getattr(args, k) for k in ("duration", "fs", "noise") if getattr(args, k) is not None}
    csv_path, truth_path = write_shaker_dataset(args.output, excitation=args.excitation,
                                                controller=args.controller, scale=args.scale,
                                                seed=args.seed, **kw)
    print(f"wrote {csv_path} and {truth_path}")
    return 0

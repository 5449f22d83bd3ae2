"""``pamident map``: pressure maps of the inverse muscle model (paper Fig. 4) as CSV, figure or C table."""

from __future__ import annotations

from pathlib import Path

from pamident.errors import UsageError

from ._common import (
    add_json_option,
    check_outputs,
    emit,
    existing_file,
    int_at_least,
    positive_float,
)

__all__ = ["register", "run"]

#: Keep in step with pamident.seat.pressure_map.SUFFIXES (not imported here: it pulls numpy in).
_SUFFIXES = (".csv", ".png", ".pdf", ".svg", ".h")


#: Grid sizes: at least two points per axis.
_GRID = int_at_least(2, "a whole number of grid points")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "map",
        help="pressure maps pm1(F, z), pm2(F, z) of the inverse muscle model (Fig. 4)",
        description=("Compute the absolute pressures the inverse muscle model (paper Eq. 4-5) "
                     "asks of each muscle over a grid of demanded force F and displacement z, "
                     "with the Eq. 6 valve commands and the saturated cells. The output format "
                     f"follows the suffix of -o: {', '.join(_SUFFIXES)} (.h: a uint16 lookup "
                     "table of valve DAC codes for a microcontroller)."),
    )
    p.add_argument("--muscle", type=existing_file, metavar="FIT.json",
                   help="muscle model from `pamident fit --json` (default: the shipped muscle)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE",
                   help=f"output file ({', '.join(_SUFFIXES)})")
    p.add_argument("--force-max", type=positive_float, metavar="N",
                   help="top of the force axis [N] (default: the muscle's pull at its "
                        "centred length on the seat and full pressure, rounded down to 50 N)")
    p.add_argument("--n-force", type=_GRID, default=51, metavar="N",
                   help="force grid points (default 51)")
    p.add_argument("--z-max", type=positive_float, default=18.0, metavar="MM",
                   help="displacement range ±MM [mm] (default 18, the free stroke)")
    p.add_argument("--n-z", type=_GRID, default=37, metavar="N",
                   help="displacement grid points (default 37)")
    p.add_argument("--controller", default="atmega328p", metavar="NAME",
                   help="controller whose DAC the .h table is for (default atmega328p)")
    add_json_option(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import numpy as np

    from pamident.muscle.models import Muscle
    from pamident.seat.pressure_map import SUFFIXES, default_force_max, pressure_map

    out = Path(args.output)
    if out.suffix.lower() not in SUFFIXES:
        raise UsageError(f"{out}: unknown output format {out.suffix or '(no suffix)'!r}; "
                         f"use one of {', '.join(SUFFIXES)}")
    check_outputs([args.muscle], [out, args.json])
    muscle = Muscle.from_json(args.muscle) if args.muscle else Muscle()
    fmax = args.force_max if args.force_max else default_force_max(muscle)
    force = np.linspace(0.0, fmax, args.n_force)
    z = np.linspace(-args.z_max, args.z_max, args.n_z) * 1e-3
    pmap = pressure_map(muscle, force=force, z=z, inputs=[args.muscle])
    kw = {"profile": args.controller} if out.suffix.lower() == ".h" else {}
    return emit(args, f"{pmap}\n  map: {out}",
                document=lambda: {**pmap.to_dict(), "output": str(out),
                                  "muscle_source": str(args.muscle) if args.muscle else "default"},
                files=[(out, lambda tmp: pmap.save(tmp, **kw))])

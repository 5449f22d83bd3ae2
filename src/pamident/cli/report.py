"""``pamident report``: execute the notebooks and write the HTML report (docs/cli.md#pamident-report)."""

from __future__ import annotations

from pathlib import Path

from ._common import int_at_least, positive_float

__all__ = ["register", "run"]


def _default_notebooks() -> Path:
    """``./notebooks`` if present, else the notebooks beside the source checkout."""
    here = Path("notebooks")
    if here.is_dir():
        return here
    checkout = Path(__file__).resolve().parents[3] / "notebooks"
    return checkout if checkout.is_dir() else here


def _selected(folder: Path, only: str) -> list[Path]:
    """The notebooks of ``folder`` whose names start with one of the ``--only`` prefixes."""
    from pamident.errors import UsageError
    from pamident.report.runner import find_notebooks

    prefixes = [p.strip() for p in only.split(",") if p.strip()]
    found = find_notebooks(folder)
    chosen = [p for p in found if any(p.name.startswith(x) for x in prefixes)]
    missing = [x for x in prefixes if not any(p.name.startswith(x) for p in found)]
    if missing or not chosen:
        raise UsageError(f"--only {only}: no notebook {', '.join(missing) or only} in {folder} "
                         f"(notebooks: {', '.join(p.name[:2] for p in found)})")
    return chosen


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "report", help="execute the notebooks and write the HTML report",
        description="Execute every notebooks/[0-9]*.ipynb (in parallel), write one HTML page "
                    "per notebook, the figures as PNG files and an index.html with the key "
                    "numbers. A failing cell gives exit status 1 and one line naming the "
                    "notebook and the cell (1-based, counting every cell); the other pages "
                    "are still written.")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("reports"),
                   help="output folder (default: reports)")
    p.add_argument("--notebooks", metavar="DIR", type=Path, default=None,
                   help="folder of the notebooks (default: ./notebooks)")
    p.add_argument("--jobs", metavar="N", type=int_at_least(1), default=None,
                   help="notebooks executed at the same time (default: min(2, CPUs))")
    p.add_argument("--timeout", metavar="S", type=positive_float, default=600.0,
                   help="time limit per cell in seconds (default: 600)")
    p.add_argument("--no-cache", action="store_true",
                   help="recompute everything instead of sharing the fit and the simulations "
                        "between notebooks through DIR/.cache")
    p.add_argument("--recordings", metavar="DIR", type=Path, default=None,
                   help="a folder of your own recordings named by role (pam_forces.*, "
                        "passive_forces.*, CLASS_CONTROLLER.* such as EM5_atmega328p.csv; "
                        "optional map.json of channel names and units): they replace the "
                        "simulated series of their roles, and each page says which series "
                        "are recorded (docs/report.md)")
    p.add_argument("--only", metavar="NN,...", default=None,
                   help="run only the notebooks whose names start with these numbers, "
                        "e.g. 05,06")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args) -> int:
    from pamident.errors import RunError
    from pamident.report.runner import ConsoleProgress, build_report

    folder = args.notebooks if args.notebooks is not None else _default_notebooks()
    notebooks = _selected(folder, args.only) if args.only else folder
    result = build_report(notebooks, args.out, jobs=args.jobs, timeout=args.timeout,
                          cache=not args.no_cache,
                          progress=None if args.quiet else ConsoleProgress(),
                          recordings=args.recordings)
    print(result.report())
    if not result.ok:
        raise RunError("; ".join(result.failure_lines()))
    return 0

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
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args) -> int:
    from pamident.errors import RunError
    from pamident.report.runner import ConsoleProgress, build_report

    folder = args.notebooks if args.notebooks is not None else _default_notebooks()
    result = build_report(folder, args.out, jobs=args.jobs, timeout=args.timeout,
                          cache=not args.no_cache,
                          progress=None if args.quiet else ConsoleProgress())
    print(result.report())
    if not result.ok:
        raise RunError("; ".join(result.failure_lines()))
    return 0

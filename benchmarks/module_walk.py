"""Which pamident modules a command passes through (issue 8's module walk).

Runs one CLI command in process under ``sys.setprofile`` and lists the library modules
whose code ran, leaving out ``cli/`` (every sub-command registers itself) and package
``__init__`` files, with each module's length::

    python benchmarks/module_walk.py fit data/pam_forces.csv --json /tmp/f.json --plot /tmp/f.png
    python benchmarks/module_walk.py simulate --excitation EM5 --duration 10 --plot /tmp/s.png
"""

from __future__ import annotations

import os
import statistics
import sys
from pathlib import Path


def walk(argv: list[str]) -> tuple[int, list[Path]]:
    """Run ``pamident ARGV`` and return its exit code and the library modules that ran."""
    import pamident
    from pamident.cli import main

    root = Path(pamident.__file__).parent
    seen: set[str] = set()

    def profile(frame, event, arg):
        if event == "call":
            seen.add(frame.f_code.co_filename)

    sys.setprofile(profile)
    try:
        code = main(argv)
    except SystemExit as exc:
        code = int(exc.code or 0)
    finally:
        sys.setprofile(None)
    mods = sorted(Path(f) for f in seen if f.startswith(str(root)))
    lib = [m for m in mods if "cli" not in m.relative_to(root).parts
           and m.name not in ("__init__.py", "_lazy.py")]
    return code, lib


def main(argv=None) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    code, lib = walk(list(argv if argv is not None else sys.argv[1:]))
    lines = [len(m.read_text(encoding="utf-8").splitlines()) for m in lib]
    for m, n in zip(lib, lines):
        print(f"{n:6d}  {m.parent.name}/{m.name}", file=sys.stderr)
    print(f"exit {code}: {len(lib)} library modules, median {statistics.median(lines):.0f} "
          f"lines, largest {max(lines)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Build the firmware with avr-gcc (``firmware/Makefile``) and read its size with avr-size.

``build()`` runs ``make`` in the firmware folder with a build folder of its own, so that
several builds (tests, notebooks, the CLI) never share files. It produces, for both variants
of the inverse muscle model, the AVR ELF and the host build of the same control step, and
the simavr harness. Missing tools give one line naming the Debian packages.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from pamident.errors import RunError, UsageError

from .twin import VARIANTS, TableSpec

__all__ = ["DEBIAN_PACKAGES", "F_CPU_HZ", "DEFAULT_RATE_HZ", "SOURCE_ENV", "source_dir",
           "missing_tools", "check_toolchain", "FirmwareBuild", "avr_size", "tool_versions",
           "run_host", "build"]

#: Debian packages of the toolchain (README "Firmware").
DEBIAN_PACKAGES = "gcc-avr avr-libc binutils-avr simavr libsimavr-dev"
#: CPU clock of the board [Hz].
F_CPU_HZ = 16_000_000
#: Loop rate the firmware's timer is built for by default [Hz].
DEFAULT_RATE_HZ = 1000.0
#: Environment variable naming another firmware source folder.
SOURCE_ENV = "PAMIDENT_FIRMWARE_SRC"
_SIMAVR_HEADER = Path("/usr/include/simavr/sim_avr.h")


def source_dir() -> Path:
    """The firmware sources: ``$PAMIDENT_FIRMWARE_SRC`` or the repository's ``firmware/``."""
    path = Path(os.environ.get(SOURCE_ENV) or Path(__file__).resolve().parents[3] / "firmware")
    if not (path / "Makefile").is_file():
        raise UsageError(f"{path}: no firmware sources (Makefile) there; run from a checkout of "
                         f"pamident or set {SOURCE_ENV}")
    return path


def missing_tools(harness: bool = True) -> list[str]:
    """Tools the build needs that are not installed (empty when all are there).

    Parameters
    ----------
    harness : bool
        Also require what the simavr harness needs (a host C compiler, libsimavr's headers).
    """
    need = ["make", "avr-gcc", "avr-size", "cc"]
    missing = [t for t in need if shutil.which(t) is None]
    if harness and not _SIMAVR_HEADER.exists():
        missing.append("libsimavr (headers)")
    return missing


def check_toolchain(harness: bool = True) -> None:
    """Raise one line naming the Debian packages if a tool is missing.

    Parameters
    ----------
    harness : bool
        Also require the simavr harness's tools.

    Raises
    ------
    RunError
        ``missing avr-gcc, ...: install the Debian packages gcc-avr avr-libc ...``.
    """
    missing = missing_tools(harness)
    if missing:
        raise RunError(f"missing {', '.join(missing)}: install the Debian packages "
                       f"{DEBIAN_PACKAGES} (apt-get install -y {DEBIAN_PACKAGES})")


@dataclass
class FirmwareBuild:
    """What one build produced.

    Parameters
    ----------
    folder : Path
        The build folder.
    elf, host : dict of str to Path
        Firmware ELF and host build of the control step, per variant.
    harness : Path
        The simavr harness.
    table_header : Path
        The ``pam_table.h`` the table variant was built with.
    flash_bytes, ram_bytes : dict of str to int
        Flash (.text + .data) and static RAM (.data + .bss) per variant [bytes], from
        avr-size; RAM excludes the stack.
    rate_hz : float
        Loop rate the timer was built for [Hz].
    table : TableSpec
        The grid of the lookup table.
    tools : dict
        Versions of avr-gcc and simavr.
    """

    folder: Path
    elf: dict
    host: dict
    harness: Path
    table_header: Path
    flash_bytes: dict
    ram_bytes: dict
    rate_hz: float
    table: TableSpec
    tools: dict = field(default_factory=dict)

    def cleanup(self) -> None:
        """Remove the build folder."""
        shutil.rmtree(self.folder, ignore_errors=True)


def _run(cmd, cwd=None) -> str:
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)
    except FileNotFoundError as exc:
        raise RunError(f"cannot run {cmd[0]}: {exc.strerror}; install the Debian packages "
                       f"{DEBIAN_PACKAGES}") from None
    except subprocess.TimeoutExpired:
        raise RunError(f"{' '.join(map(str, cmd[:2]))} took more than 300 s") from None
    if proc.returncode != 0:
        last = (proc.stderr.strip() or proc.stdout.strip() or "no output").splitlines()[-1]
        raise RunError(f"{' '.join(map(str, cmd[:3]))} failed: {last}")
    return proc.stdout


def avr_size(elf) -> tuple[int, int]:
    """Flash and static RAM of an AVR ELF [bytes], from ``avr-size -A``.

    Parameters
    ----------
    elf : path-like
        The firmware.

    Returns
    -------
    flash, ram : int
        .text + .data (the initialised data live in flash too) and .data + .bss.
    """
    sizes = {}
    for line in _run(["avr-size", "-A", str(elf)]).splitlines():
        m = re.match(r"^\.(text|data|bss)\s+(\d+)", line)
        if m:
            sizes[m.group(1)] = int(m.group(2))
    if "text" not in sizes:
        raise RunError(f"avr-size found no .text in {elf}")
    return sizes["text"] + sizes.get("data", 0), sizes.get("data", 0) + sizes.get("bss", 0)


def tool_versions() -> dict:
    """avr-gcc's and simavr's versions (what produced a measurement)."""
    out = {}
    try:
        out["avr-gcc"] = _run(["avr-gcc", "--version"]).splitlines()[0]
    except (RunError, IndexError):
        out["avr-gcc"] = "unknown"
    try:
        out["simavr"] = _run(["dpkg-query", "-W", "-f=${Version}", "simavr"]).strip()
    except RunError:
        out["simavr"] = "unknown"
    return out


def build(folder=None, *, muscle_json=None, rate_hz: float = DEFAULT_RATE_HZ,
          table: TableSpec | None = None, harness: bool = True) -> FirmwareBuild:
    """Build both firmware variants, their host builds and (optionally) the simavr harness.

    Parameters
    ----------
    folder : path-like, optional
        Build folder (default: a new temporary folder; remove it with
        :meth:`FirmwareBuild.cleanup`).
    muscle_json : path-like, optional
        Muscle from ``pamident fit --json`` (default: the shipped muscle).
    rate_hz : float
        Loop rate of the timer [Hz] (integer number of CPU cycles per period).
    table : TableSpec, optional
        Grid of the lookup table (default :class:`~pamident.firmware.twin.TableSpec` ``()``).
    harness : bool
        Also build the simavr harness.

    Returns
    -------
    FirmwareBuild
    """
    check_toolchain(harness)
    src = source_dir()
    table = table or TableSpec()
    if not (245.0 <= float(rate_hz) <= 100_000.0):
        raise UsageError(f"firmware loop rate must be 245 Hz to 100 kHz (Timer1 at the CPU "
                         f"clock), got {rate_hz:g} Hz")
    folder = Path(folder) if folder is not None else Path(tempfile.mkdtemp(prefix="pamident-fw-"))
    folder = folder.resolve()
    args = ["make", "-C", str(src), f"BUILD={folder}", f"PYTHON={sys.executable}",
            f"RATE_HZ={int(round(rate_hz))}", f"F_CPU={F_CPU_HZ}", *table.make_args()]
    if muscle_json is not None:
        args.append(f"MUSCLE={Path(muscle_json).resolve()}")
    _run(args + ["firmware", "host"] + (["harness"] if harness else []))
    flash, ram = {}, {}
    for v in VARIANTS:
        flash[v], ram[v] = avr_size(folder / v / "firmware.elf")
    return FirmwareBuild(folder=folder, elf={v: folder / v / "firmware.elf" for v in VARIANTS},
                         host={v: folder / v / "host_step" for v in VARIANTS},
                         harness=folder / "pil_harness", table_header=folder / "pam_table.h",
                         flash_bytes=flash, ram_bytes=ram, rate_hz=float(int(round(rate_hz))),
                         table=table, tools=tool_versions())


def run_host(host_exe, adc_z, adc_v):
    """DAC codes of the host build of the control step for arrays of ADC codes.

    Parameters
    ----------
    host_exe : path-like
        ``host_step`` of a variant.
    adc_z, adc_v : array_like of int
        ADC codes 0..1023.

    Returns
    -------
    dac1, dac2 : ndarray of uint16
    """
    import numpy as np

    pairs = np.column_stack([np.asarray(adc_z), np.asarray(adc_v)]).astype("<u2")
    try:
        proc = subprocess.run([str(host_exe)], input=pairs.tobytes(), capture_output=True,
                              timeout=120)
    except (FileNotFoundError, subprocess.TimeoutExpired) as exc:
        raise RunError(f"{host_exe}: {exc}") from None
    if proc.returncode != 0:
        raise RunError(f"{host_exe} failed with status {proc.returncode}")
    out = np.frombuffer(proc.stdout, "<u2").reshape(-1, 2)
    if out.shape[0] != pairs.shape[0]:
        raise RunError(f"{host_exe} answered {out.shape[0]} of {pairs.shape[0]} steps")
    return out[:, 0].copy(), out[:, 1].copy()

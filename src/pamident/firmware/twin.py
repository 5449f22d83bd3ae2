"""The Python twin of the firmware: the control step's arithmetic repeated in numpy float32.

The Atmega328p computes in IEEE binary32 (avr-gcc's ``float`` and ``double`` are both 32
bits). :class:`Twin` performs the operations of ``firmware/src/pam_control.c`` in the same
order, each rounded to binary32 by numpy, on the same constants
(:func:`pamident.firmware.params.firmware_constants`) and, for the table variant, on the
very table the firmware was built with (parsed from its ``pam_table.h``). What the twin
cannot repeat bit for bit is avr-libc's ``expf``, which is not correctly rounded: the twin
uses the correctly rounded value, so the ``expf`` variant can differ from the chip by one
DAC code where a command lies within an ulp of a rounding boundary (docs/firmware.md,
"Agreement"). The table variant uses only +, −, ×, ÷ and conversions, which avr-libc rounds
like IEEE, and agrees exactly.

:func:`model_codes` is the float64 reference: the library's own inverse model
(:func:`pamident.seat.control_law.command_pressures`) and output chain on the same readings.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pamident.errors import DataError, UsageError
from pamident.muscle.models import Muscle
from pamident.seat.control_law import ControlGains, command_pressures, desired_force, split_force
from pamident.seat.controller import ControllerProfile, dac_output, get_profile
from pamident.seat.mounting import Mounting
from pamident.seat.seat import default_valve
from pamident.seat.valves import ValveParams, pressure_to_voltage

from .params import as_float32, firmware_constants

__all__ = ["VARIANTS", "DAC_MAX", "ADC_MAX", "TableSpec", "LookupTable", "table_header",
           "lookup_table", "Twin", "model_codes"]

#: Variants of the inverse muscle model the firmware can be built with.
VARIANTS = ("expf", "table")
#: Largest DAC code (12 bits).
DAC_MAX = 4095
#: Largest ADC code (10 bits).
ADC_MAX = 1023

_F32 = np.float32


@dataclass(frozen=True)
class TableSpec:
    """Grid of the lookup table of the ``table`` variant (``pamident map`` options).

    Parameters
    ----------
    force_max : float
        Top of the force axis [N] (the axis starts at 0 N).
    n_force : int
        Force grid points.
    z_max_mm : float
        The z axis covers ±z_max_mm [mm].
    n_z : int
        Displacement grid points.
    """

    force_max: float = 650.0
    n_force: int = 27
    z_max_mm: float = 50.0
    n_z: int = 51

    @property
    def flash_bytes(self) -> int:
        """Flash taken by the two uint16 tables [bytes]."""
        return 2 * 2 * self.n_force * self.n_z

    def make_args(self) -> list[str]:
        """The firmware Makefile's variables for this grid."""
        return [f"TABLE_FORCE_MAX={self.force_max:g}", f"TABLE_N_FORCE={self.n_force}",
                f"TABLE_Z_MAX={self.z_max_mm:g}", f"TABLE_N_Z={self.n_z}"]


@dataclass(frozen=True)
class LookupTable:
    """The content of a ``pam_table.h`` as the firmware sees it.

    Parameters
    ----------
    muscle1, muscle2 : ndarray of uint16, shape (n_force, n_z)
        DAC codes.
    force_min, force_step : numpy.float32
        Force axis [N].
    z_min_mm, z_step_mm : numpy.float32
        Displacement axis [mm].
    set_level : int
        DAC code of the set level.
    """

    muscle1: np.ndarray
    muscle2: np.ndarray
    force_min: np.float32
    force_step: np.float32
    z_min_mm: np.float32
    z_step_mm: np.float32
    set_level: int

    @classmethod
    def from_header(cls, path, prefix: str = "pam_map") -> LookupTable:
        """Parse a header written by :meth:`pamident.seat.pressure_map.PressureMap.to_c_header`.

        Parameters
        ----------
        path : path-like
            The ``.h`` file.
        prefix : str
            Prefix of its identifiers.
        """
        text = Path(path).read_text(encoding="utf-8")
        P = prefix.upper()

        def macro(name):
            m = re.search(rf"#define {P}_{name} \(?([-+0-9.eE]+)f?\)?u?", text)
            if not m:
                raise DataError(f"{path}: no {P}_{name} in the table header")
            return m.group(1)

        def table(name, shape):
            m = re.search(rf"{prefix}_{name}\[{P}_N_FORCE\]\[{P}_N_Z\][^=]*=\s*\{{(.*?)\}};",
                          text, flags=re.S)
            if not m:
                raise DataError(f"{path}: no table {prefix}_{name}")
            values = np.array([int(x) for x in re.findall(r"\d+", m.group(1))], dtype=np.uint16)
            if values.size != shape[0] * shape[1]:
                raise DataError(f"{path}: table {prefix}_{name} has {values.size} entries, "
                                f"expected {shape[0]}×{shape[1]}")
            return values.reshape(shape)

        shape = (int(macro("N_FORCE")), int(macro("N_Z")))
        return cls(table("muscle1", shape), table("muscle2", shape),
                   _F32(macro("FORCE_MIN_N")), _F32(macro("FORCE_STEP_N")),
                   _F32(macro("Z_MIN_MM")), _F32(macro("Z_STEP_MM")), int(macro("CODE_SET_LEVEL")))

    def lookup(self, which: int, force_n, z_mm, rounded: bool = True) -> np.ndarray:
        """``pam_map_lookup`` of the header, in float32 (bilinear, clamped), vectorised.

        Parameters
        ----------
        which : int
            Muscle 1 or 2.
        force_n : array_like of float32
            Demanded tension [N].
        z_mm : array_like of float32
            Displacement [mm].
        rounded : bool
            Return the uint16 code (as the C function); False: the float32 value it is
            truncated from.
        """
        tab = self.muscle1 if which == 1 else self.muscle2
        nf, nz = tab.shape
        fi = (np.asarray(force_n, _F32) - self.force_min) / self.force_step
        zj = (np.asarray(z_mm, _F32) - self.z_min_mm) / self.z_step_mm
        fi = np.where(fi < _F32(0), _F32(0), fi)
        fi = np.where(fi > _F32(nf - 1), _F32(nf - 1), fi)
        zj = np.where(zj < _F32(0), _F32(0), zj)
        zj = np.where(zj > _F32(nz - 1), _F32(nz - 1), zj)
        i = np.minimum(np.trunc(fi).astype(np.int64), nf - 2)
        j = np.minimum(np.trunc(zj).astype(np.int64), nz - 2)
        a = fi - i.astype(_F32)
        b = zj - j.astype(_F32)
        c00, c01 = tab[i, j].astype(_F32), tab[i, j + 1].astype(_F32)
        c10, c11 = tab[i + 1, j].astype(_F32), tab[i + 1, j + 1].astype(_F32)
        one = _F32(1)
        r = (one - a) * ((one - b) * c00 + b * c01) + a * ((one - b) * c10 + b * c11) + _F32(0.5)
        return np.trunc(r).astype(np.uint16) if rounded else r


def table_header(spec: TableSpec, muscle: Muscle | None = None, path=None,
                 mounting: Mounting | None = None) -> Path:
    """Write the ``pam_table.h`` the firmware Makefile would write for ``spec``.

    Parameters
    ----------
    spec : TableSpec
        The grid.
    muscle : Muscle, optional
        The muscle (default: the shipped one).
    path : path-like, optional
        Destination (default: a file in a new temporary folder, left for the caller).
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, as the Makefile's
        ``pamident map``).
    """
    from pamident.seat.pressure_map import pressure_map

    muscle = muscle or Muscle()
    if path is None:
        path = Path(tempfile.mkdtemp(prefix="pamident-table-")) / "pam_table.h"
    force = np.linspace(0.0, spec.force_max, spec.n_force)
    z = np.linspace(-spec.z_max_mm, spec.z_max_mm, spec.n_z) * 1e-3
    pressure_map(muscle, force=force, z=z, mounting=mounting).to_c_header(path, "atmega328p")
    return Path(path)


def lookup_table(spec: TableSpec, muscle: Muscle | None = None,
                 mounting: Mounting | None = None) -> LookupTable:
    """The table the firmware would be built with for ``spec``, read back as it sees it.

    Parameters
    ----------
    spec : TableSpec
        The grid.
    muscle : Muscle, optional
        The muscle (default: the shipped one).
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default).
    """
    with tempfile.TemporaryDirectory(prefix="pamident-table-") as folder:
        return LookupTable.from_header(table_header(spec, muscle, Path(folder) / "pam_table.h",
                                                    mounting))


class Twin:
    """The firmware's control step in numpy float32 (see the module docstring).

    Parameters
    ----------
    variant : {"expf", "table"}
        Inverse muscle model the firmware was built with.
    muscle : Muscle, optional
        The muscle (default: the shipped one); ``expf`` needs the exponential model.
    table : LookupTable or path-like, optional
        The table of the ``table`` variant, or its header; default: the table of
        :class:`TableSpec` ``()`` for ``muscle``.
    profile : ControllerProfile or str
        The controller (default ``atmega328p``).
    gains : ControlGains, optional
        Control gains (default: the paper's).
    valve : ValveParams, optional
        The valve (default: as the simulator's).
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133; folded into
        ``PAM_L_C_M`` and into the default table).
    """

    def __init__(self, variant: str = "expf", muscle: Muscle | None = None, table=None,
                 profile: ControllerProfile | str = "atmega328p",
                 gains: ControlGains | None = None, valve: ValveParams | None = None,
                 mounting: Mounting | None = None):
        if variant not in VARIANTS:
            raise UsageError(f"firmware variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
        self.variant = variant
        self.muscle = muscle or Muscle()
        self.profile = get_profile(profile)
        self.gains = gains or ControlGains()
        self.valve = valve or default_valve(self.muscle)
        self.mounting = mounting or Mounting()
        if variant == "expf" and self.muscle.model.name != "exponential":
            raise UsageError(f"the expf variant computes the exponential muscle model; this "
                             f"muscle is {self.muscle.model.name!r}: use the table variant")
        self.constants = firmware_constants(self.profile, self.muscle, self.gains, self.valve,
                                            self.mounting)
        self.c = as_float32(self.constants)
        self.table: LookupTable | None = None
        if variant == "table":
            if table is None:
                table = lookup_table(TableSpec(), self.muscle, self.mounting)
            self.table = table if isinstance(table, LookupTable) else LookupTable.from_header(table)
        self._all: tuple[list[int], list[int]] | None = None
        self.set_level = int(self._code_from_pressure(np.array([self.c["PAM_P0_PA"]]))[0])

    # -- the pieces of pam_control.c --------------------------------------------------------
    def _code_from_pressure(self, p) -> np.ndarray:
        c = np.asarray(p, _F32) * self.c["PAM_CODE_PER_PA"] + _F32(0.5)
        code = np.trunc(np.where(c > _F32(0), c, _F32(0))).astype(np.uint16)
        return np.where(c >= _F32(DAC_MAX), DAC_MAX, code).astype(np.uint16)

    def _pressure_for(self, f, length) -> np.ndarray:
        c = self.c
        arg = (length - c["PAM_L_MIN_M"]) * c["PAM_INV_NU_PER_M"]
        # the correctly rounded exp: avr-libc's expf is within a few ulp of it
        e = np.exp(arg.astype(np.float64)).astype(_F32)
        g = c["PAM_GAIN_PA"] * (e - _F32(1))
        ok = g > _F32(0)
        p = np.full(f.shape, c["PAM_P_MAX_PA"], _F32)
        p[ok] = c["PAM_P0_PA"] + f[ok] / g[ok]
        return np.where(p > c["PAM_P_MAX_PA"], c["PAM_P_MAX_PA"], p)

    @property
    def _lut(self) -> LookupTable:
        """The table of the table variant."""
        assert self.table is not None  # the table variant always has one
        return self.table

    def _muscle(self, which: int, f, z) -> np.ndarray:
        if self.variant == "table":
            return self._lut.lookup(which, f, z * _F32(1000))
        length = self.c["PAM_L_C_M"] - z if which == 1 else self.c["PAM_L_C_M"] + z
        return self._code_from_pressure(self._pressure_for(f, length))

    def readings(self, adc_z, adc_v):
        """z [m], body velocity [m/s] and desired force [N] as the chip computes them (float32).

        Parameters
        ----------
        adc_z, adc_v : array_like of int
            ADC codes 0..1023 of the displacement and velocity sensors.
        """
        cz = _check_codes(adc_z, "adc_z").astype(_F32)
        cv = _check_codes(adc_v, "adc_v").astype(_F32)
        c = self.c
        z = c["PAM_Z_LO_M"] + cz * c["PAM_Z_PER_CODE_M"]
        v = c["PAM_V_LO_MPS"] + cv * c["PAM_V_PER_CODE_MPS"]
        f = c["PAM_MINUS_KA1"] * v - c["PAM_KA2"] * z
        return z, v, f

    def step(self, adc_z, adc_v):
        """DAC codes (muscle 1, muscle 2) for ADC codes, as the firmware computes them.

        Parameters
        ----------
        adc_z, adc_v : array_like of int
            ADC codes 0..1023 (arrays: one step per element).

        Returns
        -------
        dac1, dac2 : ndarray of uint16
        """
        z, _, f = self.readings(adc_z, adc_v)
        z, f = np.atleast_1d(z), np.atleast_1d(f)
        d1 = np.full(f.shape, self.set_level, np.uint16)
        d2 = d1.copy()
        pos, neg = f > _F32(0), f < _F32(0)
        if pos.any():
            d1[pos] = self._muscle(1, f[pos], z[pos])
        if neg.any():
            d2[neg] = self._muscle(2, -f[neg], z[neg])
        return d1, d2

    def unrounded(self, adc_z, adc_v):
        """The float32 value each DAC code is truncated from (code + 0.5 before truncation).

        A chip that differs from the twin by one code at a step should show a value within
        a few float32 ulp of an integer there: the rounding boundary the chip's ``expf``
        fell on the other side of.

        Parameters
        ----------
        adc_z, adc_v : array_like of int
            ADC codes 0..1023.

        Returns
        -------
        c1, c2 : ndarray of float32
            NaN where the muscle is at the set level (no computation).
        """
        z, _, f = self.readings(adc_z, adc_v)
        z, f = np.atleast_1d(z), np.atleast_1d(f)
        out = []
        for which, sel in ((1, f > _F32(0)), (2, f < _F32(0))):
            c = np.full(f.shape, np.nan, _F32)
            fs = f[sel] if which == 1 else -f[sel]
            if self.variant == "expf":
                length = (self.c["PAM_L_C_M"] - z[sel] if which == 1
                          else self.c["PAM_L_C_M"] + z[sel])
                c[sel] = self._pressure_for(fs, length) * self.c["PAM_CODE_PER_PA"] + _F32(0.5)
            else:
                c[sel] = self._lut.lookup(which, fs, z[sel] * _F32(1000), rounded=False)
            out.append(c)
        return out[0], out[1]

    def __call__(self, adc_z: int, adc_v: int) -> tuple[int, int]:
        """One step on scalars: ``(dac1, dac2)`` as ints (the co-simulation's interface).

        The step is a pure function of the two 10-bit codes, so it is evaluated once for
        all 1024 × 1024 of them (vectorised, ≈ 0.2 s) and then looked up.
        """
        if self._all is None:
            z, v = (a.ravel() for a in np.meshgrid(np.arange(ADC_MAX + 1), np.arange(ADC_MAX + 1),
                                                   indexing="ij"))
            d1, d2 = self.step(z, v)
            self._all = (d1.tolist(), d2.tolist())
        k = int(adc_z) * (ADC_MAX + 1) + int(adc_v)
        return self._all[0][k], self._all[1][k]

    def describe(self) -> str:
        """One line: which arithmetic this is."""
        what = ("expf (float32, correctly rounded exp)" if self.variant == "expf"
                else f"table {self._lut.muscle1.shape[0]}×{self._lut.muscle1.shape[1]} (float32 bilinear)")
        return f"Python twin of the Atmega328p firmware, inverse model {what}"


def _check_codes(codes, name: str) -> np.ndarray:
    a = np.asarray(codes)
    if a.dtype.kind not in "iu" or (a.size and (a.min() < 0 or a.max() > ADC_MAX)):
        raise UsageError(f"{name} must be integer ADC codes 0..{ADC_MAX}")
    return a


def model_codes(adc_z, adc_v, muscle: Muscle | None = None,
                profile: ControllerProfile | str = "atmega328p",
                gains: ControlGains | None = None, valve: ValveParams | None = None,
                mounting: Mounting | None = None):
    """DAC codes of the float64 model for the same readings (the library's own chain).

    The readings are decoded as :mod:`pamident.seat.controller` does (code·LSB/divider back to
    SI), then Eq. 2–3 (:func:`pamident.seat.control_law.desired_force`), the exact inverse
    model (:func:`pamident.seat.control_law.command_pressures`), Eq. 6 and the DAC rounding
    (:func:`pamident.seat.controller.dac_output`).

    Parameters
    ----------
    adc_z, adc_v : array_like of int
        ADC codes 0..1023.
    muscle : Muscle, optional
        The muscle (default: the shipped one).
    profile : ControllerProfile or str
        The controller (default ``atmega328p``).
    gains : ControlGains, optional
        Control gains (default: the paper's).
    valve : ValveParams, optional
        The valve (default: as the simulator's).
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default).

    Returns
    -------
    dac1, dac2 : ndarray of int
    """
    from pamident.seat.controller import reading_to_value

    profile = get_profile(profile)
    muscle = muscle or Muscle()
    valve = valve or default_valve(muscle)
    lsb = profile.adc_ref / 2**profile.adc_bits
    volts = [np.asarray(_check_codes(c, n), float) * lsb / profile.divider
             for c, n in ((adc_z, "adc_z"), (adc_v, "adc_v"))]
    z = reading_to_value(volts[0], profile.z_range, profile)
    v = reading_to_value(volts[1], profile.vel_range, profile)
    split = split_force(desired_force(v, z, gains))
    cmd = command_pressures(split.fax1, split.fax2, z, muscle, mounting)
    out = []
    for p in (cmd.p1, cmd.p2):
        u = dac_output(pressure_to_voltage(p, valve), profile, valve.u_max)
        out.append(np.rint(u / profile.dac_lsb).astype(int))
    return out[0], out[1]

"""Pressure maps of the inverse muscle model (paper Fig. 4) and a microcontroller lookup table.

The controller turns each muscle's demanded tension Fax_i ≥ 0 (paper Eq. 3) into an
absolute pressure through the inverse model (Eq. 4–5), then into a valve voltage through
Eq. 6 (u = p/km). Over a grid of demanded force F and displacement z this gives the two
surfaces pm1(F, z) and pm2(F, z) of paper Fig. 4 [1]_. Here they are computed with the
library's own pieces — :func:`pamident.seat.control_law.command_pressures` (inverse model and
its flags) and :mod:`pamident.seat.valves` (Eq. 6 and the valve's clipping) — so the map is
exactly what the simulated controller commands.

Conventions the paper does not state (docs/model/muscle.md):

* **Orientation.** Muscle 1 (pulls the body forward) is at length lc − z and muscle 2 at
  lc + z, lc = lm0·(1 − ε0) the mounted length (:class:`pamident.seat.mounting.Mounting`;
  the simulated controller uses the same lengths). The printed Eq. 4 has lm0 + z for
  muscle 1, which contradicts Eq. 1; with the printed form the two panels of Fig. 4 would
  swap their z axes. This module uses the physically consistent convention.
* **Set level.** At F = 0 the inverse model gives p0 (absolute, 1.01325 bar) at every z;
  Eq. 6 commands u = p0/km ≈ 1.013 V and the valve, which delivers gauge pressure km·u,
  holds both muscles at ≈ 1.013 bar gauge: the co-contraction "set level" that keeps the
  seat centred.
* **Saturation.** A cell is *saturated* when its demand exceeds what the valve delivers
  (absolute model pressure above the valve's 8 bar gauge maximum, or above the muscle's
  own maximum pressure), and *infeasible* when the muscle is at or below its maximum
  contraction, where it cannot pull at any pressure.

:meth:`PressureMap.to_c_header` writes the valve commands as DAC codes over a uniform
(F, z) grid for a microcontroller (the paper's Atmega328p computes the inverse model with
float ``exp()`` in the loop instead; a table trades 7–8 kB of flash for that time).

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024 (Eq. 4–6, Fig. 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pamident._payload import reading, with_provenance
from pamident.errors import UsageError
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.results import Provenance, Result
from pamident.seat.control_law import command_pressures
from pamident.seat.controller import ControllerProfile, dac_output, get_profile
from pamident.seat.mounting import Mounting
from pamident.seat.passive import PassiveParams
from pamident.seat.valves import ValveParams, pressure_to_voltage, valve_target
from pamident.units import BAR

__all__ = ["SUFFIXES", "default_force_max", "PressureMap", "pressure_map"]

#: Output formats of :meth:`PressureMap.save` (and ``pamident map -o``).
SUFFIXES = (".csv", ".png", ".pdf", ".svg", ".h")


def _axis(values, name: str, unit: str) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or a.size < 2:
        raise UsageError(f"{name} grid needs at least 2 values")
    if not (np.all(np.isfinite(a)) and np.all(np.diff(a) > 0)):
        raise UsageError(f"{name} grid must be finite and strictly increasing [{unit}]")
    return a


def _cfloat(x: float) -> str:
    """A C float literal for ``x`` (9 significant digits round-trip a float)."""
    text = f"{x:.9g}"
    if not any(ch in text for ch in ".en"):
        text += ".0"
    return text + "f"


def default_force_max(muscle: Muscle, mounting: Mounting | None = None) -> float:
    """Default top of the force axis [N]: the muscle's pull at its centred length and full
    pressure, rounded down to 50 N (184 N → 150 N for the shipped muscle on the default
    seat; 630 N → 600 N mounted at rest length).

    Parameters
    ----------
    muscle : Muscle
        The muscle model.
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default); the centred length is
        lm0·(1 − ε0).
    """
    centre = (Mounting() if mounting is None else mounting).centre_length(muscle)
    f = float(muscle.force(muscle.geometry.p_max, centre))
    return max(50.0 * math.floor(f / 50.0), 10.0) if f > 0 else 100.0


@dataclass
class PressureMap(Result):
    """Pressures and valve commands over a (force, displacement) grid (paper Fig. 4).

    Arrays are shaped (len(force), len(z)); index ``[i, j]`` is force[i], z[j].

    Parameters
    ----------
    force : ndarray
        Demanded tension of the muscle [N] (≥ 0).
    z : ndarray
        Suspension displacement [m].
    muscle : Muscle
        Muscle model used by the inverse.
    valve : ValveParams
        Valve of Eq. 6.
    p1, p2 : ndarray
        Absolute pressure the inverse model asks of muscle 1 / 2 [Pa] (clipped to the
        muscle's maximum).
    u1, u2 : ndarray
        Valve voltage, Eq. 6 [V] (clipped to the valve's input range).
    delivered1, delivered2 : ndarray
        Gauge pressure the valve delivers for that voltage [Pa] (clipped to 8 bar).
    saturated1, saturated2 : ndarray of bool
        Demand beyond what the valve (or muscle) can deliver.
    infeasible1, infeasible2 : ndarray of bool
        Pull demanded at or below maximum contraction.
    mounting : Mounting
        How the muscles are mounted (their lengths lc ∓ z).

    Notes
    -----
    A result (:mod:`pamident.results`, kind ``"pressure_map"``); ``to_dict`` is the
    ``map --json`` document plus the grids and the muscle in SI, from which ``from_dict``
    computes the map again. The figure is :func:`pamident.plotting.mapplot.pressure_map_plot`.
    """

    kind = "pressure_map"

    force: np.ndarray
    z: np.ndarray
    muscle: Muscle
    valve: ValveParams
    p1: np.ndarray = field(repr=False)
    p2: np.ndarray = field(repr=False)
    u1: np.ndarray = field(repr=False)
    u2: np.ndarray = field(repr=False)
    delivered1: np.ndarray = field(repr=False)
    delivered2: np.ndarray = field(repr=False)
    saturated1: np.ndarray = field(repr=False)
    saturated2: np.ndarray = field(repr=False)
    infeasible1: np.ndarray = field(repr=False)
    infeasible2: np.ndarray = field(repr=False)
    mounting: Mounting = field(default_factory=Mounting)

    # -- derived ------------------------------------------------------------------------
    def pressure(self, muscle: int, *, gauge: bool = False) -> np.ndarray:
        """Model pressure of muscle 1 or 2 [Pa], absolute (or gauge, p − p0).

        Parameters
        ----------
        muscle : int
            1 or 2.
        gauge : bool
            Subtract atmospheric pressure.
        """
        if muscle not in (1, 2):
            raise UsageError(f"muscle must be 1 or 2, got {muscle!r}")
        p = self.p1 if muscle == 1 else self.p2
        return p - self.muscle.geometry.p0 if gauge else p

    @property
    def set_level(self) -> dict:
        """The co-contraction set level at F = 0: model pressure, command, delivered pressure."""
        p = float(command_pressures(0.0, 0.0, 0.0, self.muscle, self.mounting).p1)
        u = float(pressure_to_voltage(p, self.valve))
        return {"pressure_abs_bar": p / BAR, "command_V": u,
                "delivered_gauge_bar": float(valve_target(u, self.valve)) / BAR}

    def _figures(self) -> dict:
        """Grid, model, valve, set level and the saturated/infeasible shares, in the layout
        of the ``map --json`` document (``[muscle 1, muscle 2]`` pairs, grids as
        ``[first, last, n]``)."""
        n = self.p1.size
        return {
            "force_N": [float(self.force[0]), float(self.force[-1]), int(self.force.size)],
            "z_mm": [float(self.z[0] * 1e3), float(self.z[-1] * 1e3), int(self.z.size)],
            "model": self.muscle.model.name,
            "params": self.muscle.params_json(),
            "constants": self.muscle.constants_json(),
            "mounting": self.mounting.to_dict(),
            "valve": self.valve.to_dict(),
            "set_level": self.set_level,
            "saturated_fraction": [float(self.saturated1.sum()) / n,
                                   float(self.saturated2.sum()) / n],
            "infeasible_fraction": [float(self.infeasible1.sum()) / n,
                                    float(self.infeasible2.sum()) / n],
            "max_pressure_abs_bar": [float(self.p1.max()) / BAR, float(self.p2.max()) / BAR],
        }

    def summary(self) -> dict:
        """Grid, set level, valve limit and the share of saturated/infeasible cells per muscle
        (flat: ``_1``/``_2`` suffixes name the muscle)."""
        s = self._figures()
        sl = s["set_level"]
        out = {"model": s["model"], "force_min_N": s["force_N"][0],
               "force_max_N": s["force_N"][1], "n_force": s["force_N"][2],
               "z_min_mm": s["z_mm"][0], "z_max_mm": s["z_mm"][1], "n_z": s["z_mm"][2],
               "valve_km_bar_per_V": self.valve.km / BAR,
               "valve_max_gauge_bar": self.valve.p_max_gauge / BAR,
               "set_level_pressure_abs_bar": sl["pressure_abs_bar"],
               "set_level_command_V": sl["command_V"],
               "set_level_delivered_gauge_bar": sl["delivered_gauge_bar"]}
        for key in ("saturated_fraction", "infeasible_fraction", "max_pressure_abs_bar"):
            stem, unit = (key[:-4], "_bar") if key.endswith("_bar") else (key, "")
            for k, value in enumerate(s[key], start=1):
                out[f"{stem}_{k}{unit}"] = value
        return out

    def report(self) -> str:
        """Grid, set level and saturated/infeasible shares, in words."""
        s = self._figures()
        sl = s["set_level"]
        return "\n".join([
            f"Pressure map ({s['model']} muscle model): F {s['force_N'][0]:g}–"
            f"{s['force_N'][1]:g} N × {s['force_N'][2]}, z {s['z_mm'][0]:g}–{s['z_mm'][1]:g} mm"
            f" × {s['z_mm'][2]}",
            f"  set level at F = 0: {sl['pressure_abs_bar']:.4g} bar absolute → "
            f"u = {sl['command_V']:.4g} V → {sl['delivered_gauge_bar']:.4g} bar gauge",
            f"  saturated cells: muscle 1 {100 * s['saturated_fraction'][0]:.1f} %, "
            f"muscle 2 {100 * s['saturated_fraction'][1]:.1f} %; infeasible: "
            f"{100 * s['infeasible_fraction'][0]:.1f} % / "
            f"{100 * s['infeasible_fraction'][1]:.1f} %",
        ])

    def _payload(self) -> dict:
        """:meth:`_figures`, the grids and the muscle in SI: the recipe of the map (it is
        computed again on reading, see :meth:`_from_payload`)."""
        g = self.muscle.geometry
        return {**self._figures(), "force_grid_N": self.force, "z_grid_m": self.z,
                "muscle_si": {"model": self.muscle.model.name, "params": dict(self.muscle.params),
                              "geometry": {"d_m": g.d_m, "l_m0": g.l_m0, "p0": g.p0,
                                           "p_max_gauge": g.p_max_gauge}}}

    @classmethod
    def _from_payload(cls, payload, provenance) -> PressureMap:
        """Compute the map again from its grids, muscle and valve (SI, hence exact)."""
        with reading(cls.kind):
            m = payload["muscle_si"]
            muscle = Muscle(m["model"], {k: float(v) for k, v in m["params"].items()},
                            MuscleGeometry(**{k: float(v) for k, v in m["geometry"].items()}))
            valve = ValveParams(**{k: float(v) for k, v in payload["valve"].items()})
            mounting = Mounting.from_dict(payload.get("mounting", {"contraction": 0.0}))
            pmap = pressure_map(muscle, force=payload["force_grid_N"], z=payload["z_grid_m"],
                                valve=valve, mounting=mounting)
        return with_provenance(pmap, provenance)

    # -- output -------------------------------------------------------------------------
    def to_frame(self):
        """Long table: one row per (force, z) cell with pressures, commands and flags.

        Returns
        -------
        pandas.DataFrame
            ``force_N``, ``displacement_mm``, ``p1_abs_bar``, ``p2_abs_bar``, ``u1_V``,
            ``u2_V``, ``p1_delivered_bar``, ``p2_delivered_bar`` (gauge),
            ``saturated1``, ``saturated2``, ``infeasible1``, ``infeasible2``.
        """
        import pandas as pd

        F, Z = np.meshgrid(self.force, self.z, indexing="ij")
        return pd.DataFrame({
            "force_N": F.ravel(),
            "displacement_mm": Z.ravel() * 1e3,
            "p1_abs_bar": self.p1.ravel() / BAR,
            "p2_abs_bar": self.p2.ravel() / BAR,
            "u1_V": self.u1.ravel(),
            "u2_V": self.u2.ravel(),
            "p1_delivered_bar": self.delivered1.ravel() / BAR,
            "p2_delivered_bar": self.delivered2.ravel() / BAR,
            "saturated1": self.saturated1.ravel(),
            "saturated2": self.saturated2.ravel(),
            "infeasible1": self.infeasible1.ravel(),
            "infeasible2": self.infeasible2.ravel(),
        })

    def _meta(self) -> dict:
        s = self._figures()
        return {
            "source": "pamident pressure map (inverse muscle model, paper Eq. 4-6, Fig. 4)",
            "model": s["model"],
            "params": ", ".join(f"{k}={v:.6g}" for k, v in s["params"].items()),
            "constants": ", ".join(f"{k}={v:.6g}" for k, v in s["constants"].items()),
            "valve_km_bar_per_V": self.valve.km / BAR,
            "orientation": f"muscle 1 at lc - z, muscle 2 at lc + z, lc = lm0*(1 - "
                           f"{self.mounting.contraction:g}) (docs/model/muscle.md#orientation)",
            "set_level": f"{s['set_level']['delivered_gauge_bar']:.5g} bar gauge at F = 0",
        }

    def to_csv(self, path) -> Path:
        """Write :meth:`to_frame` with a ``# key: value`` header (atomically).

        Parameters
        ----------
        path : path-like
            Destination CSV.
        """
        from pamident.io.csvio import write_commented_csv

        frame = self.to_frame()
        for c in ("saturated1", "saturated2", "infeasible1", "infeasible2"):
            frame[c] = frame[c].astype(int)
        return write_commented_csv(path, frame, self._meta())

    def dac_codes(self, profile: ControllerProfile | str = "atmega328p"):
        """Valve DAC codes of both muscles for a controller's output chain.

        Parameters
        ----------
        profile : ControllerProfile or str
            Controller whose DAC (bits, range) and amplifier turn codes into volts
            (default: the Atmega328p board, 12-bit 0–5 V DAC, ×2 amplifier).

        Returns
        -------
        code1, code2 : ndarray of uint16
            code = round(u / volts_per_code), clipped to the DAC range.
        volts_per_code : float
            Valve voltage per code step [V].
        """
        profile = get_profile(profile)
        if profile.mode != "sampled" or not profile.dac_bits or profile.dac_bits > 16:
            raise UsageError(f"controller {profile.name!r} has no DAC of 1-16 bits to build a "
                             "lookup table for")
        lsb = profile.dac_lsb
        codes = [np.rint(dac_output(u, profile, self.valve.u_max) / lsb).astype(np.uint16)
                 for u in (self.u1, self.u2)]
        return codes[0], codes[1], lsb

    def to_c_header(self, path, profile: ControllerProfile | str = "atmega328p",
                    prefix: str = "pam_map") -> Path:
        """Write the valve commands as a C lookup table of DAC codes (atomically).

        The header holds the grid axes (uniform: minimum and step), the scaling of the
        codes, one ``uint16_t [n_force][n_z]`` table per muscle (in flash on AVR through
        ``PROGMEM``) and a bilinear-interpolation function ``<prefix>_lookup``.

        Parameters
        ----------
        path : path-like
            Destination ``.h`` file.
        profile : ControllerProfile or str
            Controller whose DAC the codes are for (default ``atmega328p``).
        prefix : str
            Prefix of the C identifiers (a valid C identifier).
        """
        from pamident import __version__
        from pamident.io.outputs import write_text

        if not prefix.isidentifier() or not prefix.isascii():
            raise UsageError(f"prefix {prefix!r} is not a valid C identifier")
        for name, axis in (("force", self.force), ("z", self.z)):
            step = np.diff(axis)
            if np.max(np.abs(step - step.mean())) > 1e-9 * max(abs(step.mean()), 1e-300):
                raise UsageError(f"the {name} grid is not uniform; a C table needs a uniform grid")
        profile = get_profile(profile)
        code1, code2, lsb = self.dac_codes(profile)
        P = prefix.upper()
        nf, nz = self.force.size, self.z.size
        f0, df = float(self.force[0]), float(self.force[-1] - self.force[0]) / (nf - 1)
        z0, dz = float(self.z[0] * 1e3), float(self.z[-1] - self.z[0]) * 1e3 / (nz - 1)
        sl = self.set_level
        set_code = int(np.rint(float(dac_output(sl["command_V"], profile, self.valve.u_max)) / lsb))
        guard = f"{P}_H"
        params = ", ".join(f"{k} = {v:.6g}" for k, v in self.muscle.params_json().items())

        def table(name, codes):
            rows = ",\n".join("    {" + ", ".join(str(int(c)) for c in row) + "}"
                              for row in codes)
            return (f"static const uint16_t {prefix}_{name}[{P}_N_FORCE][{P}_N_Z] "
                    f"{P}_STORAGE = {{\n{rows}\n}};\n")

        text = f"""\
/* Pressure map of the two pneumatic muscles (paper Fig. 4) as valve DAC codes.
 * Generated by pamident {__version__} -- do not edit; regenerate with `pamident map -o FILE.h`.
 *
 * Muscle model: {self.muscle.model.name} ({params}); d_m = {self.muscle.geometry.d_m:g} m,
 * l_m0 = {self.muscle.geometry.l_m0:g} m, mounted at l_c = l_m0*(1 - {self.mounting.contraction:g}).
 * Muscle 1 is at l_c - z, muscle 2 at l_c + z.
 * Table entry [i][j] is the DAC code for a demanded tension force_N(i) = FORCE_MIN_N + i*FORCE_STEP_N
 * of that muscle at displacement z_mm(j) = Z_MIN_MM + j*Z_STEP_MM.
 * Scaling: valve voltage u = code * {P}_VOLTS_PER_CODE [V] ({profile.dac_bits}-bit DAC,
 * {profile.dac_range:g} V full scale, amplifier x{profile.amp_gain:g}); the valve delivers
 * {self.valve.km / BAR:g} bar gauge per volt (paper Eq. 6), clipped to {self.valve.p_max_gauge / BAR:g} bar.
 * Saturated cells (demand above {self.valve.p_max_gauge / BAR:g} bar) and cells where the muscle is fully
 * contracted hold the code of the largest pressure. F <= 0 gives the set level, code {set_code}.
 * Interpolate bilinearly between the four neighbouring entries (clamping to the grid edges),
 * as {prefix}_lookup() below does; read tables through {P}_READ (pgm_read_word on AVR).
 */
#ifndef {guard}
#define {guard}

#include <stdint.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define {P}_STORAGE PROGMEM
#define {P}_READ(addr) pgm_read_word(addr)
#else
#define {P}_STORAGE
#define {P}_READ(addr) (*(addr))
#endif

#define {P}_N_FORCE {nf}
#define {P}_N_Z {nz}
#define {P}_FORCE_MIN_N {_cfloat(f0)}
#define {P}_FORCE_STEP_N {_cfloat(df)}
#define {P}_Z_MIN_MM ({_cfloat(z0)})
#define {P}_Z_STEP_MM {_cfloat(dz)}
#define {P}_DAC_BITS {profile.dac_bits}
#define {P}_VOLTS_PER_CODE {_cfloat(lsb)}
#define {P}_CODE_SET_LEVEL {set_code}u

{table("muscle1", code1)}
{table("muscle2", code2)}
/* Bilinear interpolation in one table; force_N in N, z_mm in mm, clamped to the grid. */
static inline uint16_t {prefix}_lookup(const uint16_t table[{P}_N_FORCE][{P}_N_Z],
                                        float force_N, float z_mm)
{{
    float fi = (force_N - {P}_FORCE_MIN_N) / {P}_FORCE_STEP_N;
    float zj = (z_mm - {P}_Z_MIN_MM) / {P}_Z_STEP_MM;
    int i, j;
    float a, b, c00, c01, c10, c11;
    if (fi < 0.0f) fi = 0.0f;
    if (fi > (float)({P}_N_FORCE - 1)) fi = (float)({P}_N_FORCE - 1);
    if (zj < 0.0f) zj = 0.0f;
    if (zj > (float)({P}_N_Z - 1)) zj = (float)({P}_N_Z - 1);
    i = (int)fi;
    j = (int)zj;
    if (i > {P}_N_FORCE - 2) i = {P}_N_FORCE - 2;
    if (j > {P}_N_Z - 2) j = {P}_N_Z - 2;
    a = fi - (float)i;
    b = zj - (float)j;
    c00 = (float){P}_READ(&table[i][j]);
    c01 = (float){P}_READ(&table[i][j + 1]);
    c10 = (float){P}_READ(&table[i + 1][j]);
    c11 = (float){P}_READ(&table[i + 1][j + 1]);
    return (uint16_t)((1.0f - a) * ((1.0f - b) * c00 + b * c01)
                      + a * ((1.0f - b) * c10 + b * c11) + 0.5f);
}}

#endif /* {guard} */
"""
        return write_text(path, text)

    def plot(self, ax=None, *, gauge: bool = False, **style):
        """Filled contours of pm1 and pm2 over (z, F), saturated cells hatched (paper Fig. 4;
        :func:`pamident.plotting.mapplot.pressure_map_plot`).

        Parameters
        ----------
        ax : sequence of 2 matplotlib.axes.Axes, optional
            Axes for muscle 1 and muscle 2 (a new figure otherwise).
        gauge : bool
            Show gauge pressure p − p0 instead of the absolute model pressure (which is
            numerically the Eq. 6 command in V and the delivered gauge pressure in bar).
        **style
            Passed to the plot function (``cmap``, ``levels`` ...).

        Returns
        -------
        pamident.plotting.PamPlot
        """
        from pamident.plotting.mapplot import pressure_map_plot

        return pressure_map_plot(self, ax=ax, gauge=gauge, **style)

    def save(self, path, **kw) -> Path:
        """Write the map in the format given by the suffix of ``path`` (:data:`SUFFIXES`).

        Parameters
        ----------
        path : path-like
            ``.csv`` (table), ``.png``/``.pdf``/``.svg`` (figure) or ``.h`` (C table).
        **kw
            Passed to :meth:`to_c_header` for ``.h`` files.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".csv":
            return self.to_csv(path)
        if suffix == ".h":
            return self.to_c_header(path, **kw)
        if suffix in (".png", ".pdf", ".svg"):
            from pamident.io.outputs import save_figure

            handle = self.plot()
            try:
                return save_figure(path, handle.figure)
            finally:
                handle.close()
        raise UsageError(f"{path}: unknown output format {suffix or '(no suffix)'!r}; "
                         f"use one of {', '.join(SUFFIXES)}")


def pressure_map(muscle: Muscle | None = None, *, force=None, z=None,
                 valve: ValveParams | None = None, inputs=(),
                 mounting: Mounting | None = None) -> PressureMap:
    """Pressures pm1(F, z), pm2(F, z) of the inverse muscle model over a grid (paper Fig. 4).

    Parameters
    ----------
    muscle : Muscle, optional
        The muscle model (default: the shipped synthetic muscle).
    force : array_like, optional
        Demanded tensions [N], increasing, ≥ 0 (default 51 values from 0 to
        :func:`default_force_max` of the mounted muscle).
    z : array_like, optional
        Displacements [m], increasing (default 37 values over the free stroke ±zb = ±18 mm).
    valve : ValveParams, optional
        Valve of Eq. 6 (default km = 1 bar/V, 0–10 V, 8 bar).
    inputs : sequence of path-like
        Files the muscle was read from (a fit JSON), recorded with their sha256 in the
        map's provenance.
    mounting : Mounting, optional
        How the muscles are mounted (default: the seat's default, ε0 = 0.133, as the
        simulated controller; a :class:`pamident.seat.seat.Seat`'s ``mounting``).

    Returns
    -------
    PressureMap

    Examples
    --------
    >>> pmap = pressure_map()
    >>> s = pmap.summary()
    >>> s["n_force"], s["n_z"], s["force_max_N"]
    (51, 37, 150.0)
    """
    muscle = Muscle() if muscle is None else muscle
    valve = ValveParams() if valve is None else valve
    mounting = Mounting() if mounting is None else mounting
    if force is None:
        force = np.linspace(0.0, default_force_max(muscle, mounting), 51)
    if z is None:
        zb = PassiveParams().zb
        z = np.linspace(-zb, zb, 37)
    force = _axis(force, "force", "N")
    z = _axis(z, "z", "m")
    if force[0] < 0:
        raise UsageError("force grid must be ≥ 0 N: a muscle only pulls (paper Eq. 3)")
    if np.max(np.abs(z)) >= muscle.geometry.l_m0:
        raise UsageError(f"|z| must stay below the rest length l_m0 = {muscle.geometry.l_m0:g} m")
    F, Z = np.meshgrid(force, z, indexing="ij")
    # The same call the controller makes, once per muscle with its own demand.
    cmd1 = command_pressures(F, 0.0 * F, Z, muscle, mounting)
    cmd2 = command_pressures(0.0 * F, F, Z, muscle, mounting)
    p1, p2 = cmd1.p1, cmd2.p2
    u1, u2 = pressure_to_voltage(p1, valve), pressure_to_voltage(p2, valve)
    d1, d2 = valve_target(u1, valve), valve_target(u2, valve)
    # The valve saturates where the command asks for more than it delivers.
    sat1 = cmd1.saturated[..., 0] | (valve.km * u1 > valve.p_max_gauge) | (p1 / valve.km > valve.u_max)
    sat2 = cmd2.saturated[..., 1] | (valve.km * u2 > valve.p_max_gauge) | (p2 / valve.km > valve.u_max)
    pmap = PressureMap(force=force, z=z, muscle=muscle, valve=valve, p1=p1, p2=p2, u1=u1,
                       u2=u2, delivered1=d1, delivered2=d2, saturated1=sat1, saturated2=sat2,
                       infeasible1=cmd1.infeasible[..., 0], infeasible2=cmd2.infeasible[..., 1],
                       mounting=mounting)
    settings = {"model": muscle.model.name, "muscle_params": muscle.params_json(),
                "mounting": mounting.to_dict(),
                "force_N": [float(force[0]), float(force[-1]), int(force.size)],
                "z_m": [float(z[0]), float(z[-1]), int(z.size)], "valve": valve.to_dict()}
    return with_provenance(pmap, Provenance.of(inputs, settings))

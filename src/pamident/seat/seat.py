"""The seat as one object: muscle, passive parts, gains, valves, controller and mounting.

A :class:`Seat` composes the parameter families of the active seat suspension, each a
:class:`pamident.params.ParamSet` (or, for the muscle, a model with its own specs): the
muscle, the passive parts, the control gains, the valves, the controller hardware and the
mounting of the muscles (:class:`pamident.seat.mounting.Mounting`). It is what
:func:`pamident.seat.plant.simulate`, the pressure maps, the sweeps and the command line
take, and it serialises one way. Every parameter has a dotted name (``passive.kc``,
``gains.ka1``, ``valve.tau``, ``controller.rate``, ``muscle.nu_m``, ``muscle.d_m``,
``mounting.contraction``) and, where it is unique across the families, a short name
(``kc``, ``ka1``, ``tau``, ``nu_m``, ``contraction``); values given by name through
:meth:`Seat.with_text` are in the JSON units of the parameter's spec (the units of the fit and simulate JSON files),
values given through :meth:`Seat.with_` are SI (see ``docs/conventions.md#parameters``).

Examples
--------
>>> seat = Seat()
>>> seat.get("kc")
5000.0
>>> stiffer = seat.with_(kc=6000.0, ka1=800.0)
>>> stiffer.passive.kc, stiffer.gains.ka1
(6000.0, 800.0)
>>> seat.with_text({"passive.zb": "0.02"}).passive.zb
0.02
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from pamident.errors import DataError, UsageError
from pamident.muscle.models import Muscle, MuscleGeometry
from pamident.params import ParamSpec
from pamident.seat.control_law import ControlGains
from pamident.seat.controller import ControllerProfile, get_profile
from pamident.seat.mounting import Mounting
from pamident.seat.passive import PassiveParams
from pamident.seat.valves import ValveParams

__all__ = ["Seat", "default_valve", "FAMILIES"]

#: The families of a seat, in the order of its fields and of its JSON.
FAMILIES = ("muscle", "passive", "gains", "valve", "controller", "mounting")


def default_valve(muscle: Muscle) -> ValveParams:
    """The default valve for ``muscle``: delivering at most the muscle's rated pressure.

    Eq. 6 maps the absolute pressure of the inverse model to a gauge command, so the
    valve's own clip is what keeps a muscle rated below 8 bar within its rating.

    Parameters
    ----------
    muscle : Muscle
        The muscle the valve feeds.
    """
    return ValveParams(p_max_gauge=min(ValveParams.p_max_gauge, muscle.geometry.p_max_gauge))


@dataclass(frozen=True)
class Seat:
    """An active seat suspension: everything :func:`pamident.seat.plant.simulate` needs
    besides the platform motion.

    Parameters
    ----------
    muscle : Muscle
        Model, parameters and geometry of both muscles (default: the shipped synthetic
        muscle).
    passive : PassiveParams
        Springs, bumpers, friction and the body mass.
    gains : ControlGains
        Gains of the desired-force law (Eq. 2–3).
    valve : ValveParams, optional
        Valve map and dynamics (default: :func:`default_valve` of the muscle, re-derived
        when the muscle changes through :meth:`with_`).
    controller : ControllerProfile or str
        Controller hardware profile or its name (:data:`pamident.seat.controller.PROFILES`).
    mounting : Mounting
        How the muscles are mounted: their pre-contraction with the seat centred (default
        ε0 = 0.133, inferred from the paper's text, docs/model/calibration.md).

    Examples
    --------
    >>> seat = Seat(controller="crio9074").with_(kc=6000.0)
    >>> seat.get("passive.kc"), seat.controller.name
    (6000.0, 'crio9074')
    >>> Seat.from_dict(seat.to_dict()) == seat
    True
    """

    muscle: Muscle = field(default_factory=Muscle)
    passive: PassiveParams = field(default_factory=PassiveParams)
    gains: ControlGains = field(default_factory=ControlGains)
    if TYPE_CHECKING:
        # given as None (derived from the muscle) and by name, held as the objects
        # (__post_init__); the real defaults and constructor are those of the else branch
        valve: ValveParams = field(default_factory=ValveParams)
        controller: ControllerProfile = field(default_factory=get_profile)
        _valve_derived: bool = field(init=False)

        def __init__(self, muscle: Muscle = ..., passive: PassiveParams = ...,
                     gains: ControlGains = ..., valve: ValveParams | None = None,
                     controller: ControllerProfile | str = ...,
                     mounting: Mounting = ...) -> None: ...
    else:
        valve: ValveParams | None = None
        controller: ControllerProfile | str = "atmega328p"
    mounting: Mounting = field(default_factory=Mounting)

    def __post_init__(self):
        checks = (("muscle", Muscle), ("passive", PassiveParams), ("gains", ControlGains),
                  ("mounting", Mounting))
        for name, cls in checks:
            if not isinstance(getattr(self, name), cls):
                raise UsageError(f"seat {name} must be a {cls.__name__}, got "
                                 f"{type(getattr(self, name)).__name__}")
        derived = self.valve is None
        if derived:
            object.__setattr__(self, "valve", default_valve(self.muscle))
        elif not isinstance(self.valve, ValveParams):
            raise UsageError(f"seat valve must be a ValveParams, got {type(self.valve).__name__}")
        object.__setattr__(self, "_valve_derived", derived)
        object.__setattr__(self, "controller", get_profile(self.controller))

    # -- parameters by name -------------------------------------------------------------
    def parameters(self) -> dict[str, ParamSpec]:
        """Every parameter of the seat by dotted name, with its spec (the muscle's model
        parameters and geometry included)."""
        out: dict[str, ParamSpec] = {}
        for spec in self.muscle.model.specs:
            out[f"muscle.{spec.name}"] = spec
        for spec in MuscleGeometry.specs():
            out[f"muscle.{spec.name}"] = spec
        for family in FAMILIES[1:]:
            for spec in type(getattr(self, family)).specs():
                out[f"{family}.{spec.name}"] = spec
        return out

    def resolve(self, name: str) -> str:
        """The dotted name of a parameter given dotted or by its unique short name.

        Parameters
        ----------
        name : str
            ``"passive.kc"``, ``"passive__kc"`` or ``"kc"``.

        Raises
        ------
        UsageError
            No such parameter, or a short name several families share.
        """
        specs = self.parameters()
        dotted = name.replace("__", ".")
        if dotted in specs:
            return dotted
        matches = [k for k in specs if k.split(".", 1)[1] == dotted]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise UsageError(f"parameter {name!r} is ambiguous: say {' or '.join(matches)}")
        raise UsageError(f"the seat has no parameter {name!r}; parameters are "
                         f"{', '.join(_short_names(specs))}")

    def get(self, name: str) -> Any:
        """A parameter's value [SI] by dotted or short name.

        Parameters
        ----------
        name : str
            Parameter name.
        """
        family, key = self.resolve(name).split(".", 1)
        if family == "muscle":
            if key in self.muscle.params:
                return self.muscle.params[key]
            return getattr(self.muscle.geometry, key)
        return getattr(getattr(self, family), key)

    def with_(self, **changes) -> Seat:
        """A copy with parameters (SI) or whole families replaced.

        Parameters
        ----------
        **changes
            Whole families by name (``passive=PassiveParams(...)``,
            ``controller="crio9074"``) or single parameters by short or dotted name with
            ``__`` for the dot (``kc=6000.0``, ``passive__kc=6000.0``,
            ``controller__adc_bits=12``).
        """
        families = {k: v for k, v in changes.items() if k in FAMILIES}
        grouped: dict[str, dict[str, Any]] = {}
        for name, value in changes.items():
            if name in FAMILIES:
                continue
            family, key = self.resolve(name).split(".", 1)
            if family in families:
                raise UsageError(f"{name} given together with a whole {family}")
            grouped.setdefault(family, {})[key] = value
        if "muscle" in grouped:
            families["muscle"] = self._muscle_with(grouped.pop("muscle"))
        for family, values in grouped.items():
            current = getattr(self, family)
            families[family] = (get_profile(current, **values) if family == "controller"
                                else current.replace(**values))
        if self._valve_derived and "valve" not in families:
            families["valve"] = None      # keep the valve derived from the (new) muscle
        return dataclasses.replace(self, **families)

    def with_text(self, assignments: Mapping[str, str]) -> Seat:
        """A copy with parameters given as text in JSON units (``--set NAME=VALUE``).

        Parameters
        ----------
        assignments : mapping of str to str
            Parameter name (dotted or short) → value as typed, in the unit of the JSON
            files (``beta_m`` in degrees, lengths in metres, pressures of the geometry in
            bar, everything else SI); a range is ``LOW:HIGH``.
        """
        specs = self.parameters()
        changes = {}
        for name, text in assignments.items():
            dotted = self.resolve(name)
            if dotted.replace(".", "__") in changes:
                raise UsageError(f"{dotted} given twice")
            changes[dotted.replace(".", "__")] = specs[dotted].parse(str(text))
        return self.with_(**changes)

    def _muscle_with(self, values: Mapping[str, Any]) -> Muscle:
        model_keys = {k: v for k, v in values.items() if k in self.muscle.params}
        geometry_keys = {k: v for k, v in values.items() if k not in model_keys}
        muscle = self.muscle.with_params(**model_keys) if model_keys else self.muscle
        if geometry_keys:
            muscle = dataclasses.replace(muscle, geometry=muscle.geometry.replace(**geometry_keys))
        return muscle

    def lengths(self, z):
        """Lengths (l1, l2) [m] of the seat's muscles at displacement ``z`` [m], mounted
        (:meth:`pamident.seat.mounting.Mounting.lengths`).

        Parameters
        ----------
        z : array_like
            Suspension displacement, body minus platform [m].
        """
        return self.mounting.lengths(self.muscle, z)

    # -- serialisation ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: each family in its JSON units (the muscle as in the fit JSON)."""
        return {"muscle": self.muscle.to_dict(), "passive": self.passive.to_dict(),
                "gains": self.gains.to_dict(), "valve": self.valve.to_dict(),
                "controller": self.controller.to_dict(), "mounting": self.mounting.to_dict()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Seat:
        """Inverse of :meth:`to_dict`; absent families take their defaults.

        Parameters
        ----------
        data : mapping
            What :meth:`to_dict` wrote (or the ``parameters`` of a simulate JSON).
        """
        if not isinstance(data, Mapping):
            raise DataError("a seat must be a JSON object with muscle, passive, gains, "
                            "valve, controller and mounting")
        kw: dict[str, Any] = {}
        if "muscle" in data:
            kw["muscle"] = Muscle.from_dict(data["muscle"])
        for name, cls_ in (("passive", PassiveParams), ("gains", ControlGains),
                           ("valve", ValveParams), ("controller", ControllerProfile),
                           ("mounting", Mounting)):
            if name in data:
                kw[name] = cls_.from_dict(data[name])
        return cls(**kw)

    def describe(self) -> str:
        """One line per family, for reports."""
        p, g, v = self.passive, self.gains, self.valve
        return "\n".join([
            f"muscle: {self.muscle.model.name}, "
            + ", ".join(f"{k} = {s:.4g}" for k, s in self.muscle.params_json().items()),
            f"passive: m1 {p.m1:g} kg, kc {p.kc:g} N/m, zb {p.zb * 1e3:g} mm, "
            f"kb {p.kb:g} N/m, kb3 {p.kb3:g} N/m³, cb {p.cb:g} N·s/m, "
            f"Fd0 {p.fd0:g} N, v0 {p.v0 * 1e3:g} mm/s, c {p.c:g} N·s/m",
            f"gains: ka1 {g.ka1:g} N·s/m, ka2 {g.ka2:g} N/m",
            f"valve: km {v.km / 1e5:g} bar/V, tau {v.tau * 1e3:g} ms, dead time "
            f"{v.dead_time * 1e3:g} ms, up to {v.p_max_gauge / 1e5:g} bar",
            f"controller: {self.controller}",
            f"mounting: muscles pre-contracted by {self.mounting.contraction:g} with the seat "
            f"centred (lc = {self.mounting.centre_length(self.muscle) * 1e3:.4g} mm)",
        ])


def _short_names(specs: Mapping[str, ParamSpec]) -> list[str]:
    """Short names where unique, dotted names otherwise (for messages)."""
    counts: dict[str, int] = {}
    for dotted in specs:
        short = dotted.split(".", 1)[1]
        counts[short] = counts.get(short, 0) + 1
    return [d.split(".", 1)[1] if counts[d.split(".", 1)[1]] == 1 else d for d in specs]

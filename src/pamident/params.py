"""One parameter model: a spec for every parameter, and parameter sets built from specs.

Every family of parameters — the muscle models, the passive parts, the control gains,
the valves, the controller profiles — declares its parameters as :class:`ParamSpec`
entries: name, symbol, default, bounds, SI unit, the unit used in JSON files and on the
command line, and a line of description (the pattern of lmfit's ``Parameter``). A
:class:`ParamSet` is a frozen dataclass whose fields carry their spec (declared with
:func:`param`); it validates itself from the specs, serialises one way
(:meth:`ParamSet.to_dict` / :meth:`ParamSet.from_dict`, in JSON units) and copies with
:meth:`ParamSet.replace`. The :class:`pamident.seat.seat.Seat` composes the families and
addresses every parameter by a dotted name (``passive.kc``) or, where unique, its short
name (``kc``). See ``docs/conventions.md#parameters``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any, ClassVar

from pamident.errors import DataError, UsageError

__all__ = ["ParamSpec", "ParamSet", "param"]

_KINDS = ("float", "int", "str", "range")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: what it is, its unit, its bounds and its default.

    Values are SI inside the library (``unit``); ``json_scale`` converts to the unit used
    in JSON files and on the command line (``json_unit``), e.g. radians → degrees.

    Parameters
    ----------
    name : str
        Identifier used in code, JSON, ``--fix`` and ``--set`` (``beta_m``, ``kc``).
    symbol : str
        Symbol of the paper or of the docs (``βm``, ``kc``).
    default : float, int, str or tuple
        Default / prior value [unit].
    min, max : float
        Bounds [unit] (of the fit, and of what is accepted). For a ``range`` they bound
        both ends.
    unit : str
        SI unit inside the library (``"1"`` for dimensionless).
    json_unit : str, optional
        Unit in JSON files and on the command line (default: ``unit``).
    json_scale : float
        Factor from ``unit`` to ``json_unit``.
    description : str
        What the parameter means, in words.
    strict : bool
        ``min`` itself is excluded (the value must be > min).
    kind : {"float", "int", "str", "range"}
        Type of value: a real number, a whole number, a word from ``choices``, or a
        ``(low, high)`` pair with high > low.
    choices : tuple of str
        The accepted words of a ``str`` parameter.

    Examples
    --------
    >>> spec = ParamSpec("kc", "kc", 5000.0, 0.0, 1e6, "N/m", description="spring rate")
    >>> spec.validate(6000)
    6000.0
    >>> spec.parse("7e3")
    7000.0
    """

    name: str
    symbol: str = ""
    default: Any = 0.0
    min: float = -math.inf
    max: float = math.inf
    unit: str = "1"
    json_unit: str | None = None
    json_scale: float = 1.0
    description: str = ""
    strict: bool = False
    kind: str = "float"
    choices: tuple[str, ...] = ()

    def __post_init__(self):
        if self.json_unit is None:
            object.__setattr__(self, "json_unit", self.unit)
        if self.kind not in _KINDS:
            raise UsageError(f"parameter kind must be one of {', '.join(_KINDS)}, got {self.kind!r}")

    def _scale(self, value: float, inverse: bool = False) -> float:
        # A factor below one such as 1/BAR is applied as a division by its reciprocal so
        # that SI → JSON → SI is exact (101325 Pa / 1e5 * 1e5 == 101325, whereas
        # 101325 * 1e-5 / 1e-5 is not).
        scale = self.json_scale
        divisor = round(1.0 / scale) if scale < 1 else 0
        if divisor and abs(divisor * scale - 1.0) < 1e-12:
            return value * divisor if inverse else value / divisor
        return value / scale if inverse else value * scale

    def to_json(self, value):
        """Value in JSON units.

        Parameters
        ----------
        value : float, int, str or tuple
            Value in SI units.
        """
        if self.kind == "range":
            return [self._scale(float(v)) for v in value]
        if self.kind == "float":
            return self._scale(float(value))
        return value

    def from_json(self, value):
        """Value in SI units.

        Parameters
        ----------
        value : float, int, str or sequence
            Value in JSON units.
        """
        if self.kind == "range":
            return tuple(self._scale(float(v), inverse=True) for v in value)
        if self.kind == "float":
            return self._scale(float(value), inverse=True)
        return value

    def bounds_text(self) -> str:
        """The accepted interval in JSON units, for messages (``[0, inf)``)."""
        lo = "-inf" if self.min == -math.inf else f"{self._scale(self.min):g}"
        hi = "inf" if self.max == math.inf else f"{self._scale(self.max):g}"
        return f"{'(' if self.strict or self.min == -math.inf else '['}{lo}, {hi}" \
               f"{')' if self.max == math.inf else ']'}"

    def validate(self, value, what: str = "parameter"):
        """``value`` checked against the spec and coerced to its kind [SI].

        Parameters
        ----------
        value : object
            Candidate value [SI].
        what : str
            The family's name in messages (``"passive parameter"``).

        Raises
        ------
        UsageError
            Naming the parameter, the value and what is accepted.
        """
        label = f"{what} {self.name}"
        if self.kind == "str":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                allowed = f"one of {', '.join(self.choices)}" if self.choices else "a word"
                raise UsageError(f"{label} must be {allowed}, got {value!r}")
            return value
        if self.kind == "range":
            try:
                lo, hi = (float(v) for v in value)
            except (TypeError, ValueError):
                raise UsageError(f"{label} must be (min, max), got {value!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise UsageError(f"{label} must be (min, max) with max > min, got {value!r}")
            return (lo, hi)
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, Integral):
                if isinstance(value, Real) and float(value).is_integer():
                    value = int(float(value))
                else:
                    raise UsageError(f"{label} must be a whole number, got {value!r}")
            if not self.min <= value <= self.max:
                raise UsageError(f"{label} must be an integer in {self.bounds_text()}, "
                                 f"got {value!r}")
            return int(value)
        number = (not isinstance(value, bool) and isinstance(value, Real)
                  and math.isfinite(value))
        if self.min == 0 and self.strict and not (number and value > 0):
            raise UsageError(f"{label} must be a positive number, got {value!r}")
        if self.min == 0 and not self.strict and not (number and value >= 0):
            raise UsageError(f"{label} must be a finite number ≥ 0, got {value!r}")
        if not number:
            raise UsageError(f"{label} must be a finite number, got {value!r}")
        value = float(value)
        if value < self.min or value > self.max or (self.strict and value <= self.min):
            raise UsageError(f"{label} = {self.to_json(value):g} {self.json_unit} is outside "
                             f"{self.bounds_text()}")
        return value

    def parse(self, text: str):
        """Value [SI] from command-line text in JSON units (``--set kc=6000``).

        Parameters
        ----------
        text : str
            The text after ``=``; a range is ``LOW:HIGH``.
        """
        text = text.strip()
        try:
            if self.kind == "str":
                return text
            if self.kind == "range":
                lo, _, hi = text.partition(":")
                return self.from_json((float(lo), float(hi)))
            if self.kind == "int":
                number = float(text)
                if not number.is_integer():
                    raise ValueError
                return int(number)
            return self.from_json(float(text))
        except ValueError:
            kind = {"int": "a whole number", "range": "LOW:HIGH"}.get(self.kind, "a number")
            raise UsageError(f"{self.name}={text!r}: expected {kind}"
                             f"{' in ' + self.json_unit if self.json_unit and self.json_unit != '1' else ''}") \
                from None


def param(default, unit: str = "1", *, symbol: str = "", min: float = -math.inf,
          max: float = math.inf, description: str = "", json_unit: str | None = None,
          json_scale: float = 1.0, strict: bool = False, kind: str | None = None,
          choices: tuple[str, ...] = ()):
    """A dataclass field of a :class:`ParamSet` carrying its :class:`ParamSpec`.

    Parameters
    ----------
    default : float, int, str or tuple
        Default value [SI].
    unit : str
        SI unit.
    symbol : str
        Symbol in the docs.
    min, max : float
        Accepted bounds [SI].
    description : str
        What the parameter means.
    json_unit : str, optional
        Unit in JSON and on the command line (default: ``unit``).
    json_scale : float
        Factor from ``unit`` to ``json_unit``.
    strict : bool
        ``min`` excluded.
    kind : str, optional
        ``"float"``, ``"int"``, ``"str"`` or ``"range"`` (default: from ``default``).
    choices : tuple of str
        Accepted words of a ``str`` parameter.
    """
    if kind is None:
        kind = ("str" if isinstance(default, str) else "range" if isinstance(default, tuple)
                else "int" if isinstance(default, int) and not isinstance(default, bool)
                else "float")
    spec = ParamSpec("", symbol, default, min, max, unit, json_unit, json_scale, description,
                     strict, kind, tuple(choices))
    return dataclasses.field(default=default, metadata={"spec": spec})


class ParamSet:
    """Base of the frozen parameter dataclasses (fields declared with :func:`param`).

    Subclasses set ``family`` (the name used in dotted paths, ``"passive"``) and
    ``what`` (the name used in messages, ``"passive parameter"``).

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Spring(ParamSet):
    ...     family = "spring"
    ...     k: float = param(1000.0, "N/m", min=0.0, description="stiffness")
    >>> Spring(k=2000.0).to_dict()
    {'k': 2000.0}
    >>> Spring.spec("k").unit
    'N/m'
    """

    family: ClassVar[str] = ""
    what: ClassVar[str] = "parameter"
    #: Keys ``to_dict`` adds that ``from_dict`` ignores (derived quantities).
    derived_keys: ClassVar[tuple[str, ...]] = ()
    # set on the subclasses (by @dataclass, by specs()); declared for the type checker
    __dataclass_fields__: ClassVar[dict[str, Any]]
    _specs_cache: ClassVar[tuple[ParamSpec, ...]]

    def __post_init__(self):
        for spec in self.specs():
            value = spec.validate(getattr(self, spec.name), self.what)
            object.__setattr__(self, spec.name, value)

    @classmethod
    def specs(cls) -> tuple[ParamSpec, ...]:
        """The specs of every parameter, in declaration order."""
        cached = cls.__dict__.get("_specs_cache")
        if cached is None:
            cached = tuple(dataclasses.replace(f.metadata["spec"], name=f.name)
                           for f in dataclasses.fields(cls) if "spec" in f.metadata)
            cls._specs_cache = cached
        return cached

    @classmethod
    def spec(cls, name: str) -> ParamSpec:
        """The spec of one parameter.

        Parameters
        ----------
        name : str
            Parameter name.

        Raises
        ------
        UsageError
            No such parameter (naming the ones there are).
        """
        for s in cls.specs():
            if s.name == name:
                return s
        raise UsageError(f"{cls.family or cls.__name__} has no parameter {name!r}; it has "
                         f"{', '.join(s.name for s in cls.specs())}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Parameter names in declaration order."""
        return tuple(s.name for s in cls.specs())

    def values(self) -> dict[str, Any]:
        """Parameter values [SI] by name."""
        return {s.name: getattr(self, s.name) for s in self.specs()}

    def as_dict(self) -> dict[str, Any]:
        """Alias of :meth:`values` (the spelling older code uses)."""
        return self.values()

    def to_dict(self) -> dict[str, Any]:
        """Parameters in JSON units, JSON-ready (ranges as lists)."""
        return {s.name: s.to_json(getattr(self, s.name)) for s in self.specs()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]):
        """Build from :meth:`to_dict` output (JSON units); missing keys take defaults.

        Parameters
        ----------
        data : mapping
            Parameter values in JSON units.

        Raises
        ------
        DataError
            A key that is not a parameter of this family, or a value it refuses.
        """
        if not isinstance(data, Mapping):
            raise DataError(f"{cls.family or cls.__name__} parameters must be a JSON object")
        names = set(cls.names())
        unknown = sorted(k for k in data if k not in names and k not in cls.derived_keys)
        if unknown:
            raise DataError(f"{cls.family or cls.__name__}: unknown parameter(s) "
                            f"{', '.join(unknown)}; known: {', '.join(cls.names())}")
        try:
            return cls(**{k: cls.spec(k).from_json(v) for k, v in data.items() if k in names})
        except (UsageError, TypeError, ValueError) as exc:
            raise DataError(f"{cls.family or cls.__name__}: {exc}") from None

    def replace(self, **changes):
        """A copy with some parameters replaced [SI], validated.

        Parameters
        ----------
        **changes
            New values by parameter name.
        """
        for name in changes:
            self.spec(name)
        return dataclasses.replace(self, **changes)

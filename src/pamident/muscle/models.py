"""Pneumatic artificial muscle (McKibben muscle) force models.

The force of one muscle at absolute pressure ``p`` [Pa] and length ``l`` [m]. Every model
shipped here is affine in the gauge pressure,

    F(p, l) = max(g(l)·(p − p0) − e(l), 0),

with a model-specific *pressure gain* ``g(l)`` [N/Pa] that is zero at and below the
muscle's maximum contraction and an *elastic term* ``e(l)`` [N], the pressure-independent
part of the force (the bladder's elastic resistance): a muscle pulls only above the
threshold pressure e(l)/g(l). The paper's models are linear in pressure
(:attr:`MuscleModel.pressure_linear`, e = 0). That makes the inverse (pressure for a
demanded force, paper Eq. 4–5) exact: ``p = p0 + (F + e(l)) / g(l)``. A model that is not
affine in pressure only needs to implement :meth:`MuscleModel.force`; the base class
inverts it by bisection.

Models (:data:`MODELS`):

``exponential`` (default)
    The paper's Eq. 4–5 as reconstructed in docs/model/muscle.md#reconstruction [1]_:
    g(l) = (π/4)·dm²·(2/tan²βm − 1)·[exp((l − ηm·lm0)/νm) − 1] / μm.
``weibull``
    The other reading of the flattened Eq. 4 (docs/model/muscle.md#weibull-reading):
    g(l) = (π/4)·dm²·(1 − 2·tan²βm)·[1 − exp(−(l/(ηm·lm0))^νm)] / μm, νm dimensionless.
``tondu_lopez``
    Tondu & Lopez [2]_: g(l) = (π/4)·dm²·[a·(1 − k·ε)² − b], ε = 1 − l/lm0,
    a = 3/tan²α0, b = 1/sin²α0; k lumps the end effects.
``chou_hannaford``
    Chou & Hannaford [3]_: Tondu–Lopez with k = 1 (ideal cylinder, no end effects).
``tondu_lopez_elastic``, ``sarosi`` (in :data:`ALL_MODELS`, not :data:`MODELS`)
    Models with a contraction-dependent threshold pressure (an elastic term), for real
    fluidic muscles: :mod:`pamident.muscle.threshold`.

Orientation (docs/model/muscle.md#orientation): muscle 1 pulls the body forward and so is at
length ``lm0 − z``; muscle 2 at ``lm0 + z``. The printed Eq. 4 has ``lm0 + z`` for muscle 1,
which contradicts Eq. 1; this module uses the physically consistent convention.

References
----------
.. [1] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 14(14), 6385, 2024. doi:10.3390/app14146385
.. [2] B. Tondu, P. Lopez, "Modeling and control of McKibben artificial muscle robot
   actuators", IEEE Control Systems Magazine 20(2), 15–38, 2000.
.. [3] C.-P. Chou, B. Hannaford, "Measurement and modeling of McKibben pneumatic
   artificial muscles", IEEE Trans. Robotics and Automation 12(1), 90–102, 1996.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from pamident.errors import DataError, UsageError
from pamident.params import ParamSet, ParamSpec, param
from pamident.units import BAR, P_ATM

__all__ = ["MuscleGeometry", "ParamSpec", "InversePressure", "MuscleModel",
           "ExponentialModel", "WeibullModel", "TonduLopezModel", "ChouHannafordModel",
           "MODELS", "ALL_MODELS", "DEFAULT_MODEL", "get_model", "MuscleParams", "Muscle"]

#: Largest argument handed to exp() (keeps force finite even times 1e7 Pa; e^500 ≈ 1e217).
_EXP_CAP = 500.0


@dataclass(frozen=True)
class MuscleGeometry(ParamSet):
    """Fixed geometry and ratings of one muscle (not fitted).

    Parameters
    ----------
    d_m : float
        Muscle (inner) diameter [m].
    l_m0 : float
        Muscle length with the suspension centred, z = 0 [m].
    p0 : float
        Atmospheric pressure [Pa].
    p_max_gauge : float
        Maximum operating gauge pressure [Pa] (8 bar for the shipped muscle).

    Examples
    --------
    >>> g = MuscleGeometry(d_m=0.020, l_m0=0.400)
    >>> round(g.area * 1e6, 1)        # cross-section [mm²]
    314.2
    >>> g.to_dict()["p_max_gauge"]    # in JSON units: bar
    8.0
    """

    family = "geometry"
    what = "muscle geometry"

    d_m: float = param(0.010, "m", symbol="dm", min=0.0, strict=True,
                       description="muscle (inner) diameter")
    l_m0: float = param(0.250, "m", symbol="lm0", min=0.0, strict=True,
                        description="muscle length with the suspension centred")
    p0: float = param(P_ATM, "Pa", symbol="p0", min=0.0, strict=True, json_unit="bar",
                      json_scale=1.0 / BAR, description="atmospheric pressure")
    p_max_gauge: float = param(8.0 * BAR, "Pa", symbol="pmax", min=0.0, strict=True,
                               json_unit="bar", json_scale=1.0 / BAR,
                               description="maximum operating gauge pressure")

    @property
    def area(self) -> float:
        """Nominal cross-section (π/4)·dm² [m²]."""
        return math.pi / 4.0 * self.d_m**2

    @property
    def p_max(self) -> float:
        """Maximum absolute pressure [Pa]."""
        return self.p0 + self.p_max_gauge


class InversePressure(NamedTuple):
    """Result of an inverse-model evaluation (arrays broadcast from the inputs).

    Attributes
    ----------
    pressure : ndarray
        Absolute pressure to command [Pa], clipped to [p0, p_max].
    saturated : ndarray of bool
        The demand needs more than ``p_max`` (the pressure was clipped).
    infeasible : ndarray of bool
        A positive force was demanded at a length at or below maximum contraction, where
        the muscle cannot pull at any pressure (``pressure`` is then ``p_max``).
    """

    pressure: np.ndarray
    saturated: np.ndarray
    infeasible: np.ndarray


def _deg(x: float) -> float:
    return math.radians(x)


class MuscleModel:
    """Interface of a muscle force model.

    Subclasses define :attr:`name`, :attr:`specs` and either :meth:`gain` (with
    :meth:`elastic` for models with a threshold pressure: affine in gauge pressure) or
    :meth:`force`. Parameters are passed as keyword arguments in SI units, named as in
    :attr:`specs`.
    """

    #: Name in :data:`~pamident.muscle.models.MODELS`, JSON files and ``--model``.
    name: ClassVar[str] = ""
    #: One line: where the model comes from and what its length factor is.
    description: ClassVar[str] = ""
    #: The fitted parameters, in the order of the paper.
    specs: ClassVar[tuple[ParamSpec, ...]] = ()
    #: True when force is max(g(l)·(p − p0) − e(l), 0): the exact inverse, and the
    #: simulator's tabulated gains and elastic terms.
    pressure_affine: ClassVar[bool] = True
    #: True when, moreover, e(l) = 0: force is (p − p0)·g(l) (the paper's models), which
    #: enables the lumped-gain analysis and the firmware's float-exp controller.
    pressure_linear: ClassVar[bool] = True

    # -- parameters ---------------------------------------------------------------------
    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of the parameters, in the order of :attr:`specs`."""
        return tuple(s.name for s in self.specs)

    def spec(self, name: str) -> ParamSpec:
        """The :class:`ParamSpec` called ``name`` (a :class:`~pamident.errors.UsageError`
        naming the model's parameters otherwise).

        Parameters
        ----------
        name : str
            Parameter name.
        """
        for s in self.specs:
            if s.name == name:
                return s
        raise UsageError(
            f"model {self.name!r} has no parameter {name!r}; it has {', '.join(self.param_names)}"
        )

    def defaults(self) -> dict[str, float]:
        """Default (prior) parameter values [SI]."""
        return {s.name: s.default for s in self.specs}

    def check_params(self, params: Mapping[str, float]) -> dict[str, float]:
        """Complete ``params`` with defaults and check names, finiteness and bounds.

        Parameters
        ----------
        params : mapping
            Parameter values [SI].
        """
        out = self.defaults()
        for k, v in params.items():
            spec = self.spec(k)
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v)):
                raise UsageError(f"parameter {k} must be a finite number, got {v!r}")
            if not (spec.min <= v <= spec.max):
                raise UsageError(
                    f"parameter {k} = {spec.to_json(v):g} {spec.json_unit} is outside "
                    f"[{spec.to_json(spec.min):g}, {spec.to_json(spec.max):g}]"
                )
            out[k] = float(v)
        return out

    # -- physics ------------------------------------------------------------------------
    def gain(self, length, geometry: MuscleGeometry, **params) -> np.ndarray:
        """Pressure gain dF/dp at ``length`` [N/Pa]; zero at and below maximum contraction.

        Parameters
        ----------
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        raise NotImplementedError(f"model {self.name!r} is not affine in pressure")

    def elastic(self, length, geometry: MuscleGeometry, **params) -> np.ndarray:
        """Elastic term e(l) [N]: the pressure-independent force the gain must overcome.

        Positive where the bladder resists (the muscle pulls only above the threshold
        gauge pressure e/g), negative where it pulls by itself (stretched beyond rest).
        Zero for the models linear in pressure.

        Parameters
        ----------
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        return np.zeros(np.shape(length))

    def threshold_pressure(self, length, geometry: MuscleGeometry, **params) -> np.ndarray:
        """Gauge pressure below which the muscle pulls nothing, e(l)/g(l) [Pa] (≥ 0; inf
        where the gain vanishes).

        Parameters
        ----------
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        g = np.asarray(self.gain(length, geometry, **params), dtype=float)
        e = np.asarray(self.elastic(length, geometry, **params), dtype=float)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = np.where(g > 0, np.maximum(e, 0.0) / np.where(g > 0, g, 1.0), np.inf)
        return out

    def force(self, pressure, length, geometry: MuscleGeometry, **params) -> np.ndarray:
        """Tension of one muscle [N] (≥ 0).

        Parameters
        ----------
        pressure : array_like
            Absolute pressure in the muscle [Pa].
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        gauge = np.maximum(np.asarray(pressure, dtype=float) - geometry.p0, 0.0)
        if self.pressure_linear:
            return gauge * self.gain(length, geometry, **params)
        g, e = self.affine(length, geometry, **params)
        return np.maximum(gauge * g - e, 0.0)

    def affine(self, length, geometry: MuscleGeometry, **params) -> tuple[np.ndarray, np.ndarray]:
        """Gain g(l) [N/Pa] and elastic term e(l) [N] together (models may share work).

        Parameters
        ----------
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        return self.gain(length, geometry, **params), self.elastic(length, geometry, **params)

    def min_length(self, geometry: MuscleGeometry, **params) -> float:
        """Length of maximum contraction [m]: no force at or below it at any pressure.

        Parameters
        ----------
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        raise NotImplementedError

    def inverse_pressure(self, force, length, geometry: MuscleGeometry,
                         **params) -> InversePressure:
        """Absolute pressure that makes the muscle pull with ``force`` at ``length``.

        For the affine models p = p0 + (F + e(l))/g(l), exact; where the elastic term
        alone pulls more than demanded (e < −F) the muscle is vented (p0).

        Parameters
        ----------
        force : array_like
            Demanded tension [N]; values ≤ 0 give ``p0`` (a muscle cannot push).
        length : array_like
            Muscle length [m].
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].

        Returns
        -------
        InversePressure
            Pressure [Pa, absolute] clipped to [p0, p_max], with saturation and
            infeasibility flags. Never NaN.

        Examples
        --------
        The pressure for a demanded force gives that force back:

        >>> m = Muscle()
        >>> inv = m.model.inverse_pressure(300.0, 0.24, m.geometry, **m.params)
        >>> round(float(m.force(inv.pressure, 0.24)), 6), bool(inv.saturated)
        (300.0, False)
        """
        force = np.asarray(force, dtype=float)
        length = np.asarray(length, dtype=float)
        force, length = np.broadcast_arrays(force, length)
        want = force > 0
        if self.pressure_affine:
            g = self.gain(length, geometry, **params)
            need = np.where(want, force, 0.0)
            if not self.pressure_linear:
                e = np.asarray(self.elastic(length, geometry, **params), dtype=float)
                # a stretched bladder that alone pulls the demand needs no air
                want = want & (force > -e)
                need = need + e
            infeasible = want & ~(g > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                p = np.where(want & (g > 0), geometry.p0 + need / np.where(g > 0, g, 1.0),
                             geometry.p0)
        else:
            p, infeasible = self._bisect_pressure(force, length, geometry, params)
        p = np.where(infeasible, geometry.p_max, p)
        # a demand needing exactly the rated pressure is not saturated (one rounding error)
        saturated = want & (p > geometry.p_max * (1 + 1e-12))
        p = np.clip(p, geometry.p0, geometry.p_max)
        return InversePressure(p, saturated | infeasible, infeasible)

    def _bisect_pressure(self, force, length, geometry, params, iters: int = 60):
        """Inverse by bisection on pressure (force is monotonic in pressure)."""
        lo = np.full(force.shape, geometry.p0)
        hi = np.full(force.shape, geometry.p_max)
        f_hi = self.force(hi, length, geometry, **params)
        infeasible = (force > 0) & ~(f_hi > 0)
        beyond = (force > 0) & (f_hi < force) & ~infeasible
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            above = self.force(mid, length, geometry, **params) >= force
            hi = np.where(above, mid, hi)
            lo = np.where(above, lo, mid)
        p = np.where(force > 0, hi, geometry.p0)
        # Mark demands beyond p_max as saturated by returning a pressure above it.
        p = np.where(beyond, geometry.p_max * (1 + 1e-9) + 1.0, p)
        return p, infeasible


class ExponentialModel(MuscleModel):
    """Paper Eq. 4–5 as reconstructed (docs/model/muscle.md#reconstruction); the default.

    g(l) = (π/4)·dm²·(2/tan²βm − 1)·[exp((l − ηm·lm0)/νm) − 1] / μm for l > ηm·lm0, else 0.
    """

    name = "exponential"
    description = "Maciejewski et al. 2024, Eq. 4-5 (reconstructed): exponential length factor"
    specs = (
        ParamSpec("beta_m", "βm", _deg(23.0), _deg(5.0), _deg(54.0), "rad", "deg",
                  180.0 / math.pi, "braid angle from the muscle axis at rest"),
        ParamSpec("mu_m", "μm", 3.8, 0.05, 200.0, "1", "1", 1.0,
                  "force scaling (dimensionless)"),
        ParamSpec("eta_m", "ηm", 0.75, 0.30, 0.99, "1", "1", 1.0,
                  "length at maximum contraction / lm0"),
        ParamSpec("nu_m", "νm", 0.040, 0.001, 1.0, "m", "m", 1.0,
                  "length constant of the exponential stretch factor"),
    )

    @staticmethod
    def braid_term(beta_m: float) -> float:
        """Ideal McKibben factor 2/tan²βm − 1 (positive for βm < 54.7°)."""
        return 2.0 / math.tan(beta_m) ** 2 - 1.0

    # a model takes exactly its own parameters (the base's **params)
    def gain(self, length, geometry, *, beta_m, mu_m, eta_m, nu_m):  # type: ignore[override]
        length = np.asarray(length, dtype=float)
        arg = np.minimum((length - eta_m * geometry.l_m0) / nu_m, _EXP_CAP)
        stretch = np.where(arg > 0, np.expm1(np.maximum(arg, 0.0)), 0.0)
        return geometry.area * self.braid_term(beta_m) * stretch / mu_m

    def min_length(self, geometry, *, eta_m, **_):  # type: ignore[override]
        return eta_m * geometry.l_m0

    @staticmethod
    def lumped_gain(geometry: MuscleGeometry, *, beta_m, mu_m, eta_m, nu_m) -> float:
        """Lumped gain G [N/Pa]: pair force F1 − F2 = −2·G·(p − p0)·sinh(z/νm).

        See docs/model/muscle.md#identifiability.

        G = (π/4)·dm²·(2/tan²βm − 1)/μm · exp((1 − ηm)·lm0/νm).
        """
        return (geometry.area * ExponentialModel.braid_term(beta_m) / mu_m
                * math.exp(min((1.0 - eta_m) * geometry.l_m0 / nu_m, _EXP_CAP)))


class WeibullModel(MuscleModel):
    """The Weibull-type reading of the flattened Eq. 4 (docs/model/muscle.md#weibull-reading).

    g(l) = (π/4)·dm²·(1 − 2·tan²βm)·[1 − exp(−(l/(ηm·lm0))^νm)] / μm, with νm
    dimensionless. It keeps ηm identifiable from pair data but gives it no physical
    meaning (the muscle never reaches zero force at a finite length).
    """

    name = "weibull"
    description = "Weibull-type reading of Eq. 4: 1 - exp(-(l/(eta*l0))^nu) length factor"
    specs = (
        ParamSpec("beta_m", "βm", _deg(23.0), _deg(1.0), _deg(35.0), "rad", "deg",
                  180.0 / math.pi, "braid angle (factor 1 − 2·tan²βm > 0 needs βm < 35.3°)"),
        ParamSpec("mu_m", "μm", 0.04, 1e-4, 100.0, "1", "1", 1.0,
                  "force scaling (dimensionless)"),
        ParamSpec("eta_m", "ηm", 1.0, 0.2, 5.0, "1", "1", 1.0,
                  "scale length / lm0"),
        ParamSpec("nu_m", "νm", 4.0, 0.2, 50.0, "1", "1", 1.0,
                  "Weibull shape exponent (dimensionless)"),
    )

    # a model takes exactly its own parameters (the base's **params)
    def gain(self, length, geometry, *, beta_m, mu_m, eta_m, nu_m):  # type: ignore[override]
        length = np.maximum(np.asarray(length, dtype=float), 0.0)
        braid = 1.0 - 2.0 * math.tan(beta_m) ** 2
        ratio = np.minimum(length / (eta_m * geometry.l_m0), 1e6)
        return geometry.area * braid * (-np.expm1(-(ratio**nu_m))) / mu_m

    def min_length(self, geometry, **_):
        return 0.0


class TonduLopezModel(MuscleModel):
    """Tondu & Lopez (2000): F = (π/4)·dm²·(p − p0)·[a·(1 − k·ε)² − b].

    ε = 1 − l/lm0 is the contraction, a = 3/tan²α0, b = 1/sin²α0, and k ≥ 1 lumps the
    end effects that make a real muscle contract less than the ideal cylinder. Force is
    zero for contractions beyond ε_max = (1 − sqrt(b/a))/k.
    """

    name = "tondu_lopez"
    description = "Tondu & Lopez 2000: ideal McKibben cylinder with end-effect factor k"
    specs: ClassVar[tuple[ParamSpec, ...]] = (
        ParamSpec("alpha_0", "α0", _deg(23.0), _deg(5.0), _deg(54.0), "rad", "deg",
                  180.0 / math.pi, "initial braid angle"),
        ParamSpec("k", "k", 1.4, 0.5, 10.0, "1", "1", 1.0,
                  "end-effect correction of the contraction"),
    )

    def _k(self, params) -> float:
        return params["k"]

    def gain(self, length, geometry, **params):
        alpha_0 = params["alpha_0"]
        k = self._k(params)
        eps = 1.0 - np.asarray(length, dtype=float) / geometry.l_m0
        a = 3.0 / math.tan(alpha_0) ** 2
        b = 1.0 / math.sin(alpha_0) ** 2
        r = 1.0 - k * eps
        g = geometry.area * (a * r**2 - b)
        # cut at min_length itself so gain and the infeasibility flag agree to the last bit
        return np.where(np.asarray(length, dtype=float) > self.min_length(geometry, **params), g, 0.0)

    def min_length(self, geometry, **params):
        alpha_0 = params["alpha_0"]
        k = self._k(params)
        eps_max = (1.0 - math.sqrt(1.0 / (3.0 * math.cos(alpha_0) ** 2))) / k
        return geometry.l_m0 * (1.0 - eps_max)


class ChouHannafordModel(TonduLopezModel):
    """Chou & Hannaford (1996): the ideal McKibben cylinder (Tondu–Lopez with k = 1)."""

    name = "chou_hannaford"
    description = "Chou & Hannaford 1996: ideal McKibben cylinder"
    specs = (TonduLopezModel.specs[0],)

    def _k(self, params) -> float:
        return 1.0


#: The models linear in pressure (the paper's reading and its classic alternatives), by name.
MODELS: dict[str, MuscleModel] = {
    m.name: m for m in (ExponentialModel(), WeibullModel(), TonduLopezModel(), ChouHannafordModel())
}
#: Every model the library has, by name: :data:`MODELS` and the threshold models of
#: :mod:`pamident.muscle.threshold` (which add themselves when imported, at the end of this
#: module). ``--model auto`` chooses among these.
ALL_MODELS: dict[str, MuscleModel] = dict(MODELS)
#: Name of the model used when none is given (the paper's, as reconstructed).
DEFAULT_MODEL = "exponential"


def get_model(name: str | MuscleModel) -> MuscleModel:
    """Look up a model by name (or pass a model instance through).

    Parameters
    ----------
    name : str or MuscleModel
        A key of :data:`ALL_MODELS`.

    Returns
    -------
    MuscleModel

    Examples
    --------
    >>> list(ALL_MODELS)
    ['exponential', 'weibull', 'tondu_lopez', 'chou_hannaford', 'tondu_lopez_elastic', 'sarosi']
    >>> [s.name for s in get_model("exponential").specs]
    ['beta_m', 'mu_m', 'eta_m', 'nu_m']
    """
    if isinstance(name, MuscleModel):
        return name
    try:
        return ALL_MODELS[name]
    except KeyError:
        raise UsageError(
            f"unknown muscle model {name!r}; choose one of {', '.join(ALL_MODELS)}"
        ) from None


@dataclass(frozen=True)
class MuscleParams:
    """Parameters of the default (``exponential``) model, paper symbols βm, μm, ηm, νm.

    Parameters
    ----------
    beta_m : float
        Braid angle from the muscle axis at rest [rad].
    mu_m : float
        Force scaling [-].
    eta_m : float
        Length at maximum contraction as a fraction of lm0 [-].
    nu_m : float
        Length constant of the stretch factor [m].

    The defaults are the ground truth of the shipped synthetic muscle
    (docs/model/muscle.md#defaults):
    βm = 23°, μm = 3.8, ηm = 0.75, νm = 40 mm.
    """

    beta_m: float = _deg(23.0)
    mu_m: float = 3.8
    eta_m: float = 0.75
    nu_m: float = 0.040

    def as_dict(self) -> dict[str, float]:
        """The parameters as keyword arguments of the model [SI]."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Muscle:
    """A muscle model with its parameters and geometry: the thing the simulator uses.

    Parameters
    ----------
    model : MuscleModel or str
        The force model (see :data:`MODELS`).
    params : mapping of str to float
        Model parameters [SI]; missing ones take the model's defaults.
    geometry : MuscleGeometry

    Examples
    --------
    >>> m = Muscle()                       # the shipped synthetic muscle
    >>> round(float(m.force(m.geometry.p0 + 8e5, 0.25)))
    630
    """

    if TYPE_CHECKING:
        # given by name or as the object, the model is held as the object (__post_init__)
        model: MuscleModel

        def __init__(self, model: MuscleModel | str = ..., params: Mapping[str, float] = ...,
                     geometry: MuscleGeometry = ...) -> None: ...
    else:
        model: MuscleModel | str = DEFAULT_MODEL
    params: Mapping[str, float] = field(default_factory=dict)
    geometry: MuscleGeometry = field(default_factory=MuscleGeometry)

    def __post_init__(self):
        model = get_model(self.model)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "params", model.check_params(dict(self.params)))

    # -- one muscle -------------------------------------------------------------------
    def force(self, pressure, length) -> np.ndarray:
        """Tension [N] at absolute ``pressure`` [Pa] and ``length`` [m]."""
        return self.model.force(pressure, length, self.geometry, **self.params)

    def gain(self, length) -> np.ndarray:
        """Pressure gain dF/dp [N/Pa] at ``length`` [m]."""
        return self.model.gain(length, self.geometry, **self.params)

    def elastic(self, length) -> np.ndarray:
        """Elastic term e [N] at ``length`` [m] (zero for the paper's models)."""
        return self.model.elastic(length, self.geometry, **self.params)

    def threshold_pressure(self, length) -> np.ndarray:
        """Gauge pressure [Pa] below which the muscle pulls nothing, at ``length`` [m]."""
        return self.model.threshold_pressure(length, self.geometry, **self.params)

    def inverse_pressure(self, force, length) -> InversePressure:
        """Absolute pressure [Pa] for a demanded tension [N] at ``length`` [m]."""
        return self.model.inverse_pressure(force, length, self.geometry, **self.params)

    @property
    def min_length(self) -> float:
        """Length at maximum contraction [m]."""
        return self.model.min_length(self.geometry, **self.params)

    # -- the antagonistic pair ----------------------------------------------------------
    def lengths(self, z):
        """Lengths (l1, l2) [m] of muscle 1 (pulls forward) and 2 at displacement ``z`` [m]."""
        z = np.asarray(z, dtype=float)
        return self.geometry.l_m0 - z, self.geometry.l_m0 + z

    def single_force(self, muscle: int, pressure_gauge, z) -> np.ndarray:
        """Tension [N] of muscle 1 or 2 at gauge ``pressure_gauge`` [Pa] and displacement z [m]."""
        if muscle not in (1, 2):
            raise UsageError(f"muscle must be 1 or 2, got {muscle!r}")
        length = self.lengths(z)[muscle - 1]
        return self.force(np.asarray(pressure_gauge, dtype=float) + self.geometry.p0, length)

    def pair_force(self, pressure_gauge, z) -> np.ndarray:
        """Load-cell force [N] holding the body at ``z`` [m], both muscles at one gauge pressure [Pa].

        The convention of docs/formats.md#pam-forces-csv: the force the load cell applies,
        F2(p, lm0 + z) − F1(p, lm0 − z), which rises with z like a spring.
        """
        return self.single_force(2, pressure_gauge, z) - self.single_force(1, pressure_gauge, z)

    # -- serialisation (the JSON of `pamident fit`, docs/cli.md#pamident-fit) ---------
    def params_json(self) -> dict[str, float]:
        """Parameters in JSON units (βm in degrees, νm in metres)."""
        return {k: self.model.spec(k).to_json(v) for k, v in self.params.items()}

    def constants_json(self) -> dict[str, float]:
        """Geometry in JSON units: ``d_m``, ``l_m0`` [m], ``p0``, ``p_max_gauge`` [bar]."""
        return self.geometry.to_dict()

    def to_dict(self) -> dict:
        """``model``, ``params`` (``value`` and ``unit``, JSON units) and ``constants``."""
        return {
            "model": self.model.name,
            "params": {k: {"value": v, "unit": self.model.spec(k).json_unit}
                       for k, v in self.params_json().items()},
            "constants": self.constants_json(),
        }

    @classmethod
    def from_dict(cls, data: Mapping) -> Muscle:
        """Build from a fit JSON (or :meth:`to_dict`) — JSON units, see docs/cli.md#pamident-fit."""
        try:
            model = get_model(data.get("model", DEFAULT_MODEL))
            raw = data["params"]
            values = {}
            for name, entry in raw.items():
                value = entry["value"] if isinstance(entry, Mapping) else entry
                values[name] = model.spec(name).from_json(float(value))
            constants = data.get("constants", {})
            known = set(MuscleGeometry.names())
            geometry = MuscleGeometry.from_dict({k: float(v) for k, v in constants.items()
                                                 if k in known})
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise DataError(f"not a muscle description (fit JSON): missing or bad {exc}") from None
        return cls(model, values, geometry)

    @classmethod
    def from_json(cls, path) -> Muscle:
        """Read the JSON written by ``pamident fit --json``."""
        path = Path(path)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise DataError(f"{path}: no such file") from None
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DataError(f"{path}: not a JSON file ({exc.__class__.__name__})") from None
        if not isinstance(data, Mapping):
            raise DataError(f"{path}: expected a JSON object with 'model' and 'params'")
        try:
            return cls.from_dict(data)
        except (DataError, UsageError) as exc:
            # out-of-bounds values and bad geometry too: name the file they came from
            raise DataError(f"{path}: {exc}") from None

    def with_params(self, **params) -> Muscle:
        """A copy with some parameters replaced [SI]."""
        return replace(self, params={**self.params, **params})


# The threshold models subclass the ones above and register themselves in MODELS when
# their module runs; importing it here makes every model available from this module.
import pamident.muscle.threshold  # noqa: E402,F401

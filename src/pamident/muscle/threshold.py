"""Muscle models with a threshold pressure: a gain and an elastic term (real fluidic muscles).

Isometric tests of real McKibben muscles (a 10 mm Festo fluidic muscle held at 0–13 %
contraction while the pressure is swept, docs/model/muscle.md#threshold-models) show a
force close to linear in pressure *above a threshold pressure that rises with contraction*
and zero below it. A model that is a pressure term times a length term (every model of
:mod:`pamident.muscle.models` that the paper's reading allows) cannot follow that. The
models here are affine in gauge pressure,

    F(p, l) = max(g(l)·(p − p0) − e(l), 0),

with a pressure gain g(l) [N/Pa] and an elastic term e(l) [N]: the virtual-work balance of
a McKibben muscle with the strain energy of its bladder, F = −(p − p0)·dV/dl + (bladder
term), whose second part does not depend on pressure (Chou & Hannaford [2]_, their
"nonlinear elastic" model). The threshold pressure is e(l)/g(l).

Models
------
``tondu_lopez_elastic`` (5 parameters)
    The gain of Tondu & Lopez [1]_, g = (π/4)·dm²·[a·(1 − k·ε)² − b], a = 3/tan²α0,
    b = 1/sin²α0, ε = 1 − l/lm0, and the bladder's elastic resistance written as a
    pressure over the nominal cross-section,

        e = (π/4)·dm²·[pe0 + pe1·(1 − exp(−ε/εe))]     (ε ≥ 0),

    a resistance pe0 at rest length that grows with contraction and saturates over the
    contraction scale εe. Stretched beyond rest length (ε < 0) the bracket continues
    linearly, pe0 + pe1·ε/εe, down to zero. The saturating form of the elastic term is this
    project's choice (docs/model/muscle.md#threshold-models): the references give the
    structure, not this function.
``sarosi`` (6 parameters)
    The empirical force function of Sárosi et al. [3]_ for Festo fluidic muscles,
    F = (a·p + b)·exp(c·κ) + d·p·κ + e·p + f (p gauge, κ contraction), with its
    coefficients divided by the nominal cross-section (so that one set of bounds suits
    every diameter) and written so that all six are positive and the gain cannot grow
    with contraction:

        g = (π/4)·dm²·[η' + α·(1 − exp(−γε) − γε) − δ'·ε],
        e = (π/4)·dm²·[φ − β·exp(−γε)],

    i.e. a = −α·A, b = β·A, c = −γ/100, d = −(αγ + δ')·A/100, e = (α + η')·A,
    f = −φ·A with A the cross-section (p in bar, κ in %). Published for contraction
    ≥ 0; for ε < 0 the exponential continues linearly (1 − γε). The defaults are the
    published DMSP-10 coefficients converted this way.

In both the elastic term is a resistance, e ≥ 0: a muscle at atmospheric pressure pulls
nothing (passive tension of a muscle stretched beyond rest length, outside the tests these
models are fitted to, would need a term of its own). Every parameter is positive, as the
identifiability analysis in ln-parameter space (:mod:`pamident.identification.identifiability`)
needs.

References
----------
.. [1] B. Tondu, P. Lopez, "Modeling and control of McKibben artificial muscle robot
   actuators", IEEE Control Systems Magazine 20(2), 15–38, 2000.
.. [2] C.-P. Chou, B. Hannaford, "Measurement and modeling of McKibben pneumatic
   artificial muscles", IEEE Trans. Robotics and Automation 12(1), 90–102, 1996.
.. [3] J. Sárosi, I. Bíró, J. Németh, L. Cveticanin, "Dynamic modeling of a pneumatic
   muscle actuator with two-direction motion", Mechanism and Machine Theory 85, 25–34,
   2015.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pamident.muscle.models import ALL_MODELS, MuscleModel, ParamSpec, TonduLopezModel
from pamident.units import BAR

__all__ = ["TonduLopezElasticModel", "SarosiModel"]

_BAR_SPEC: dict[str, Any] = dict(unit="Pa", json_unit="bar", json_scale=1.0 / BAR)


def _contraction(length, geometry) -> np.ndarray:
    """ε = 1 − l/lm0 [-] (positive when the muscle is shorter than at rest)."""
    return 1.0 - np.asarray(length, dtype=float) / geometry.l_m0


class TonduLopezElasticModel(TonduLopezModel):
    """Tondu–Lopez gain with a saturating elastic (bladder) term: a threshold pressure.

    g(l) = (π/4)·dm²·[a·(1 − k·ε)² − b] (zero beyond ε_max = (1 − sqrt(b/a))/k) and
    e(l) = (π/4)·dm²·[pe0 + pe1·(1 − exp(−ε/εe))] (see the module docstring).
    """

    name = "tondu_lopez_elastic"
    description = ("Tondu & Lopez 2000 gain with a saturating elastic (bladder) term: "
                   "threshold pressure rising with contraction")
    pressure_linear = False
    specs = (*TonduLopezModel.specs,
        ParamSpec("p_e0", "pe0", 5.0 * BAR, 0.0, 50.0 * BAR, **_BAR_SPEC,
                  description="bladder's elastic resistance at rest length, over the nominal "
                              "cross-section"),
        ParamSpec("p_e1", "pe1", 20.0 * BAR, 0.0, 300.0 * BAR, **_BAR_SPEC,
                  description="growth of the elastic resistance with contraction (its "
                              "saturated increase)"),
        ParamSpec("eps_e", "εe", 0.05, 0.002, 1.0, "1", "1", 1.0,
                  "contraction scale over which the elastic resistance saturates"),
    )

    def elastic(self, length, geometry, **params):
        return self._elastic(_contraction(length, geometry), geometry, params)

    @staticmethod
    def _elastic(eps, geometry, params):
        x = eps / params["eps_e"]
        # 1 − exp(−x) for x > 0, continued by its tangent x beyond rest length
        shape = np.where(x > 0, -np.expm1(-np.maximum(x, 0.0)), x)
        shape *= params["p_e1"]
        shape += params["p_e0"]
        np.maximum(shape, 0.0, out=shape)
        shape *= geometry.area
        return shape

    def affine(self, length, geometry, **params):
        length = np.asarray(length, dtype=float)
        eps = 1.0 - length / geometry.l_m0
        a = 3.0 / math.tan(params["alpha_0"]) ** 2
        b = 1.0 / math.sin(params["alpha_0"]) ** 2
        g = geometry.area * (a * (1.0 - params["k"] * eps) ** 2 - b)
        g = np.where(length > self.min_length(geometry, **params), g, 0.0)
        return g, self._elastic(eps, geometry, params)


class SarosiModel(MuscleModel):
    """Sárosi et al. (2015) force function, coefficients per nominal cross-section.

    g = (π/4)·dm²·[η' + α·(1 − exp(−γε) − γε) − δ'·ε] and e = (π/4)·dm²·[φ − β·exp(−γε)]
    (≥ 0), ε the contraction (see the module docstring).
    """

    name = "sarosi"
    description = ("Sarosi et al. 2015: empirical (a p + b) exp(c k) + d p k + e p + f "
                   "force function of Festo fluidic muscles")
    pressure_linear = False
    # Published DMSP-10 coefficients (p in bar, κ in %) a = -9.2194, b = 203.70,
    # c = -0.34221, d = -3.2256, e = 109.20, f = -208.37, divided by (π/4)·(10 mm)².
    specs = (
        ParamSpec("alpha", "α", 1.1739, 0.0, 100.0, "1", "1", 1.0,
                  "gain lost at rest length, decaying with contraction (-a/area)"),
        ParamSpec("beta", "β", 25.936 * BAR, 0.0, 500.0 * BAR, **_BAR_SPEC,
                  description="elastic pull at rest length, decaying with contraction (b/area)"),
        ParamSpec("gamma", "γ", 34.221, 0.1, 1000.0, "1", "1", 1.0,
                  "decay rate of the exponential terms per unit contraction (-100 c)"),
        ParamSpec("delta", "δ'", 0.898, 0.0, 2000.0, "1", "1", 1.0,
                  "gain lost per unit contraction beyond the exponential's (-100 d/area - αγ)"),
        ParamSpec("eta", "η'", 12.730, 0.0, 200.0, "1", "1", 1.0, strict=True,
                  description="gain at rest length over the cross-section (e/area - α)"),
        ParamSpec("phi", "φ", 26.531 * BAR, 0.0, 500.0 * BAR, **_BAR_SPEC,
                  description="constant elastic resistance (-f/area)"),
    )

    @staticmethod
    def _decay(eps, gamma):
        """exp(−γε) for ε ≥ 0, its tangent 1 − γε beyond rest length."""
        return np.where(eps > 0, np.exp(-gamma * np.maximum(eps, 0.0)), 1.0 - gamma * eps)

    def gain(self, length, geometry, *, alpha, beta, gamma, delta, eta, phi):  # type: ignore[override]
        eps = _contraction(length, geometry)
        g = eta + alpha * (1.0 - self._decay(eps, gamma) - gamma * eps) - delta * eps
        return geometry.area * np.maximum(g, 0.0)

    def elastic(self, length, geometry, *, alpha, beta, gamma, delta, eta, phi):  # type: ignore[override]
        eps = _contraction(length, geometry)
        return geometry.area * np.maximum(phi - beta * self._decay(eps, gamma), 0.0)

    def affine(self, length, geometry, *, alpha, beta, gamma, delta, eta, phi):  # type: ignore[override]
        eps = _contraction(length, geometry)
        decay = self._decay(eps, gamma)
        g = eta + alpha * (1.0 - decay - gamma * eps) - delta * eps
        return (geometry.area * np.maximum(g, 0.0),
                geometry.area * np.maximum(phi - beta * decay, 0.0))

    def min_length(self, geometry, **params):
        """Length at which the gain vanishes on shortening [m] (0 if it never does).

        The gain falls monotonically with contraction, so the crossing is bisected.

        Parameters
        ----------
        geometry : MuscleGeometry
        **params : float
            Model parameters [SI].
        """
        def pulls(eps: float) -> bool:
            return bool(self.gain(geometry.l_m0 * (1.0 - eps), geometry, **params) > 0)

        if not pulls(0.0):
            return geometry.l_m0
        if pulls(1.0):
            return 0.0
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if pulls(mid):
                lo = mid
            else:
                hi = mid
        return float(geometry.l_m0 * (1.0 - hi))


def _register() -> None:
    # ALL_MODELS lives in pamident.muscle.models, which imports this module at its end so
    # every model is registered whichever module is imported first.
    for model in (TonduLopezElasticModel(), SarosiModel()):
        ALL_MODELS.setdefault(model.name, model)


_register()

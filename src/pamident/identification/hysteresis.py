"""A hysteresis term for the muscle fit: loading and unloading branches fitted together.

Real muscles pull differently while their force is being raised (*loading*: stretched at a
held pressure, inflated at a held length) and while it falls (*unloading*) — friction in
the braid and the bladder's losses. The fit can state that as one term (``--hysteresis``,
``fit_muscle(..., hysteresis=True)``):

    F_measured = F_model · (1 + s·χ),   s = +1 loading, −1 unloading, 0 unknown,

per muscle, so that a pair row (muscle 2 stretched while muscle 1 shortens) reads
F2 − F1 + s·χ·(F1 + F2). The band is a fraction χ of the tension — Coulomb friction pressed
by the tension through the braid; zero where the muscle is slack, below its threshold
pressure — and is reported in newtons (its largest half-width over the data, and at the
largest tension). χ may take either sign (a muscle whose venting branch lies above its
inflating one has χ < 0).

The muscle handed to the simulator is the model without the band (its mean): the
simulator, the pressure map and the controller's inverse use the same curve either way.
Without the term (the default) the fit passes between the branches and the lack-of-fit
verdict counts the band as scatter (:mod:`pamident.identification.adequacy`).

:class:`HystereticModel` wraps any model of :data:`pamident.muscle.models.ALL_MODELS`,
adding the parameter ``hysteresis`` (χ) to its specs, so that every stage of the fit
(global search, identifiability analysis, uncertainty) treats χ like any other parameter.
"""

from __future__ import annotations

import numpy as np

from pamident.muscle.models import MuscleModel, ParamSpec

__all__ = ["HYSTERESIS", "HystereticModel", "branch_signs", "band_newtons"]

#: The hysteresis parameter χ: half-width of the band as a fraction of the tension.
HYSTERESIS = ParamSpec("hysteresis", "χ", 0.0, -0.5, 0.5, "1", "1", 1.0,
                       "half-width of the loading/unloading band as a fraction of the tension "
                       "(+ loading, − unloading)")


class HystereticModel(MuscleModel):
    """A muscle model with the hysteresis parameter χ added (see the module docstring).

    Parameters
    ----------
    base : MuscleModel
        The model without hysteresis.
    """

    def __init__(self, base: MuscleModel):
        self.base = base
        # what models declare per class, this wrapper takes per instance from its base
        vars(self).update(name=base.name, description=base.description,
                          specs=(*tuple(base.specs), HYSTERESIS),
                          pressure_affine=base.pressure_affine,
                          pressure_linear=base.pressure_linear)

    def base_params(self, params) -> dict:
        """The base model's parameters out of ``params`` (χ dropped).

        Parameters
        ----------
        params : mapping
            Parameters [SI], χ included.
        """
        return {k: params[k] for k in self.base.param_names if k in params}

    def gain(self, length, geometry, **params):
        return self.base.gain(length, geometry, **self.base_params(params))

    def elastic(self, length, geometry, **params):
        return self.base.elastic(length, geometry, **self.base_params(params))

    def force(self, pressure, length, geometry, **params):
        return self.base.force(pressure, length, geometry, **self.base_params(params))

    def min_length(self, geometry, **params):
        return self.base.min_length(geometry, **self.base_params(params))


def branch_signs(branch) -> np.ndarray:
    """s = +1 (loading), −1 (unloading), 0 (unknown) of every row.

    Parameters
    ----------
    branch : array_like of str
        ``"loading"``, ``"unloading"`` or ``""``.
    """
    b = np.asarray(branch, dtype=object)
    return np.where(b == "loading", 1.0, np.where(b == "unloading", -1.0, 0.0))


def band_newtons(chi: float, tension) -> dict:
    """The band in newtons: its largest half-width and the tension it occurs at.

    Parameters
    ----------
    chi : float
        The fitted χ [-].
    tension : array_like
        Modelled tension (sum of both muscles for pair rows) at every row [N].

    Returns
    -------
    dict
        ``max_half_width_N`` (|χ|·largest tension) and ``at_tension_N``.
    """
    t = np.asarray(tension, dtype=float)
    peak = float(np.max(t)) if t.size else 0.0
    return {"max_half_width_N": abs(float(chi)) * peak, "at_tension_N": peak}

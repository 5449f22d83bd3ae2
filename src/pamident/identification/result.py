"""The result of a fit, the same for the muscle and the passive fits.

:class:`FitResult` is the base of :class:`~pamident.identification.muscle.MuscleFit` and
:class:`~pamident.identification.passive.PassiveFit` on the result protocol of
:mod:`pamident.results`, with one vocabulary (``docs/identification.md``):

``params``
    The parameter table, one :class:`FittedParam` per parameter: ``value`` and ``stderr``
    [SI] (``None`` where not defined), ``vary`` and ``status`` — one of ``fitted``,
    ``fixed``, ``prior``, ``fitted given priors``, ``not identified``, ``consistent with
    zero`` (:func:`~pamident.identification.identifiability.parameter_status`).
``identifiability``
    What the data determine (:class:`~pamident.identification.identifiability.Identifiability`),
    with the verdict in words.
``rms_error_N``, ``max_error_N``, ``max_relative_error``, ``statistics``
    How well the model reproduces the data (``statistics``: ``chisqr``, ``redchi``,
    ``aic``, ``bic``, ``ndata``, ``nvarys``, ``nfev``, ``success``, ``message``).
``summary()``, ``report()``, ``to_dict()`` / ``from_dict()``, ``provenance``, ``plot()``
    The protocol; the report has one layout for both fits (header, parameter table in
    engineering units, errors, statistics, the verdict, notes), and the JSON one set of
    keys for the shared quantities.

A fit read back from its JSON has no data in memory: :meth:`FitResult.require_data`
re-reads them from the input file its provenance names (refusing a file whose sha256
changed), so that it can still be plotted.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pamident._payload import as_float
from pamident.errors import DataError
from pamident.identification.identifiability import (
    Identifiability,
    display_unit,
    parameter_status,
)
from pamident.identification.uncertainty import conf_interval
from pamident.params import ParamSpec
from pamident.results import Provenance, Result, sha256_of

__all__ = ["FittedParam", "FitResult", "summary_key"]


def _fmt(x: float, digits: int = 4) -> str:
    return f"{x:.{digits}g}"


def summary_key(name: str, unit: str | None) -> str:
    """Summary key of a parameter with its JSON unit (``beta_m_deg``, ``kc_N_per_m``).

    Parameters
    ----------
    name : str
        Parameter name.
    unit : str or None
        Its unit in JSON (``"1"``, ``""`` or None for dimensionless: no suffix).
    """
    if not unit or unit == "1":
        return name
    return f"{name}_" + unit.replace("/", "_per_").replace("*", "").replace("^", "")


@dataclass(frozen=True)
class FittedParam:
    """One row of a fit's parameter table.

    Parameters
    ----------
    name : str
        Parameter name.
    value : float
        Value [SI] (fitted, fixed, or the prior).
    stderr : float or None
        Standard error [SI]; ``None`` where not defined (fixed, from a prior, not identified).
    vary : bool
        Whether the final fit varied it.
    status : str
        One of :data:`~pamident.identification.identifiability.STATUSES`.
    spec : ParamSpec
        What the parameter is (symbol, units, description).
    """

    name: str
    value: float
    stderr: float | None
    vary: bool
    status: str
    spec: ParamSpec

    def to_dict(self) -> dict[str, Any]:
        """The JSON entry: value and stderr in JSON units, vary, unit, status, symbol."""
        s = self.spec
        return {"value": s.to_json(self.value),
                "stderr": None if self.stderr is None else s.to_json(self.stderr),
                "vary": bool(self.vary), "unit": s.json_unit, "status": self.status,
                "symbol": s.symbol, "description": s.description}


class FitResult(Result):
    """Base of the fit results (see the module docstring).

    A subclass holds the attributes ``values``, ``stderr``, ``vary`` (dicts by parameter
    name, SI), ``identifiability``, ``statistics``, ``rms_error_N``, ``max_error_N``,
    ``max_relative_error``, ``notes``, ``correlations`` (``{a: {b: r}}``), ``data`` and
    ``fitted_force`` (``None`` when read back from JSON), ``result`` and ``minimizer``
    (the final lmfit fit, ``None`` when read back), and implements :meth:`specs`,
    ``_measured_force``, ``_read_data``, ``_predict`` and the report's
    ``_title``, ``_data_text``, ``_settings_text``, ``_error_lines``.
    """

    # the attributes every subclass holds (declared for the type checker, not fields)
    values: dict[str, float]
    stderr: dict[str, float | None]
    vary: dict[str, bool]
    identifiability: Identifiability
    statistics: dict[str, Any]
    rms_error_N: float
    max_error_N: float
    max_relative_error: float
    notes: list[str]
    correlations: dict[str, dict[str, float]]
    data: Any
    fitted_force: np.ndarray | None
    result: Any
    minimizer: Any
    _provenance: Provenance | None

    # -- what a fit provides ------------------------------------------------------------
    def specs(self) -> tuple[ParamSpec, ...]:
        """Specs of the parameters of the table, in order."""
        raise NotImplementedError

    def spec(self, name: str) -> ParamSpec:
        """The spec of one parameter.

        Parameters
        ----------
        name : str
            Parameter name.
        """
        for s in self.specs():
            if s.name == name:
                return s
        raise KeyError(name)

    def _measured_force(self) -> np.ndarray:
        raise NotImplementedError

    def _read_data(self, path: str):
        raise NotImplementedError

    def _predict(self, data) -> np.ndarray:
        raise NotImplementedError

    # -- the shared vocabulary ----------------------------------------------------------
    @property
    def params(self) -> dict[str, FittedParam]:
        """The parameter table: value, stderr [SI], vary and status per parameter."""
        return {s.name: FittedParam(s.name, float(self.values[s.name]), self.stderr.get(s.name),
                                    bool(self.vary.get(s.name, False)),
                                    parameter_status(s.name, self.identifiability), s)
                for s in self.specs()}

    @property
    def chisqr(self) -> float:
        """Sum of squared residuals of the final fit (in the fit's residual units)."""
        return self.statistics["chisqr"]

    @property
    def redchi(self) -> float:
        """Reduced chi-square of the final fit."""
        return self.statistics["redchi"]

    @property
    def aic(self) -> float:
        """Akaike information criterion of the final fit."""
        return self.statistics["aic"]

    @property
    def bic(self) -> float:
        """Bayesian information criterion of the final fit."""
        return self.statistics["bic"]

    @property
    def success(self) -> bool:
        """Whether the optimiser reported convergence."""
        return bool(self.statistics["success"])

    @property
    def message(self) -> str:
        """The optimiser's message."""
        return str(self.statistics["message"])

    @property
    def residuals(self) -> np.ndarray:
        """Model minus measurement at the data points [N]."""
        self.require_data()
        return self.fitted_force - self._measured_force()

    def correlation(self, a: str, b: str) -> float | None:
        """Correlation coefficient of two fitted parameters (``None`` if not defined).

        Parameters
        ----------
        a, b : str
            Parameter names.
        """
        return self.correlations.get(a, {}).get(b)

    def require_data(self):
        """The fitted data; for a fit read from JSON, re-read from its input file.

        Raises
        ------
        DataError
            The data came from no file, the file is gone, or it changed since the fit
            (its sha256 differs from the provenance).
        """
        if self.data is not None:
            return self.data
        inputs = self.provenance.inputs
        if not inputs:
            raise DataError(f"this {self.kind.replace('_', ' ')} was read back without its "
                            "data, which came from no file: plot it where it was fitted")
        source = inputs[0]
        if not Path(source.path).is_file():
            raise DataError(f"{source.path}: the data of this fit are no longer there")
        if sha256_of(source.path) != source.sha256:
            raise DataError(f"{source.path} changed since the fit (sha256 differs); fit it again")
        self.data = self._read_data(source.path)
        self.fitted_force = self._predict(self.data)
        return self.data

    def conf_interval(self, sigmas: Sequence[float] = (1, 2)) -> dict:
        """Profile-likelihood confidence intervals of the varied parameters, guarded.

        lmfit's ``conf_interval`` fails with bounds and near-flat directions (lmfit issues
        #64, #308, #936). When it fails, the intervals are taken from the covariance
        (value ± k·stderr) and ``"method"`` says so
        (:func:`pamident.identification.uncertainty.conf_interval`).

        Parameters
        ----------
        sigmas : sequence of float
            Confidence levels in standard deviations.

        Returns
        -------
        dict
            ``{"method": "profile" | "covariance", "reason": str, "intervals":
            {name: [(probability, bound), ...]}}`` [SI], bounds from the lowest up, the
            fitted value in the middle as probability 0.
        """
        stderr = {k: self.stderr.get(k) for k, v in self.vary.items() if v}
        return conf_interval(self.minimizer, self.result, self.values, stderr, sigmas,
                             to_si=self._fit_units())

    def _fit_units(self) -> dict[str, float] | None:
        """Factors from the minimizer's units to SI (None: the minimizer works in SI)."""
        return None

    # -- the protocol -------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """Key figures: data size, errors, statistics, identifiability, every parameter.

        Parameter values are in JSON units, keyed with the unit (``nu_m_m``,
        ``beta_m_deg``, ``kc_N_per_m``), with ``<key>_stderr`` beside each.
        """
        st = self.statistics
        out: dict[str, Any] = {
            "n_points": int(st["ndata"]), "n_varied": int(st["nvarys"]),
            "rms_error_N": self.rms_error_N, "max_error_N": self.max_error_N,
            "max_relative_error": self.max_relative_error,
            "chisqr": st["chisqr"], "redchi": st["redchi"], "aic": st["aic"],
            "bic": st["bic"], "success": bool(st["success"]),
            "identified": self.identifiability.identified,
            "n_not_identified": len(self.identifiability.confounded),
        }
        for p in self.params.values():
            entry = p.to_dict()
            key = summary_key(p.name, p.spec.json_unit)
            out[key] = entry["value"]
            out[f"{key}_stderr"] = entry["stderr"]
        return out

    def report(self) -> str:
        """A printable table in engineering units (βm in °, νm in mm, kc in kN/m) and the
        verdict, in the layout shared by every fit."""
        lines = [self._title(), *self._warning_lines(), f"data: {self._data_text()}",
                 self._settings_text(), ""]
        lines += self._table()
        lines.append("")
        lines += self._error_lines()
        st = self.statistics
        lines.append(f"chi-square {_fmt(st['chisqr'], 4)}, reduced {_fmt(st['redchi'], 4)}, "
                     f"AIC {st['aic']:.1f}, BIC {st['bic']:.1f} "
                     f"({st['ndata']} points, {st['nvarys']} varied)")
        lines.append("")
        lines.append(self.identifiability.sentence)
        lines += self._verdict_lines()
        lines += [f"note: {note}" for note in self.notes]
        return "\n".join(lines)

    def _table(self) -> list[str]:
        shown = {s.name: display_unit(s) for s in self.specs()}
        uw = max([5, *(len(u) for _, u in shown.values())])
        lines = [f"  {'parameter':<10} {'value':>12} {'stderr':>12}  {'unit':<{uw}} status"]
        for p in self.params.values():
            scale, unit = shown[p.name]
            se = "—" if p.stderr is None else _fmt(p.stderr * scale, 3)
            lines.append(f"  {p.spec.symbol:<10} {_fmt(p.value * scale, 6):>12} {se:>12}  "
                         f"{unit:<{uw}} {p.status}")
        for c in self.identifiability.combinations:
            se = "—" if c["stderr"] is None else _fmt(c["stderr_display"], 3)
            lines.append(f"  {c['symbol']:<10} {_fmt(c['value_display'], 6):>12} {se:>12}  "
                         f"{c['unit']:<{uw}} determined combination {c['formula']}")
        return lines

    def _title(self) -> str:
        raise NotImplementedError

    def _data_text(self) -> str:
        raise NotImplementedError

    def _settings_text(self) -> str:
        raise NotImplementedError

    def _error_lines(self) -> list[str]:
        raise NotImplementedError

    def _warning_lines(self) -> list[str]:
        """Lines right under the title that the reader must not miss (none by default)."""
        return []

    def _verdict_lines(self) -> list[str]:
        """Lines after the identifiability verdict (none by default)."""
        return []

    def _shared_payload(self) -> dict[str, Any]:
        """The JSON keys every fit has (``params``, errors, ``identifiability`` ...)."""
        source = self.provenance.inputs[0].path if self.provenance.inputs else None
        return {
            "params": {k: p.to_dict() for k, p in self.params.items()},
            "n_points": int(self.statistics["ndata"]),
            "rms_error_N": self.rms_error_N,
            "max_error_N": self.max_error_N,
            "max_relative_error": self.max_relative_error,
            "identifiability": self.identifiability.to_dict(self.spec),
            "statistics": dict(self.statistics),
            "notes": list(self.notes),
            "source": getattr(self, "source", None) or source,
            "pamident_version": self.provenance.version,
        }

    @staticmethod
    def _shared_fields(payload, specs) -> dict[str, Any]:
        """Constructor arguments common to every fit, from a payload (SI values)."""
        params = payload["params"]
        by_name = {s.name: s for s in specs}
        return {
            "values": {k: by_name[k].from_json(e["value"]) for k, e in params.items()},
            "stderr": {k: None if e["stderr"] is None else by_name[k].from_json(e["stderr"])
                       for k, e in params.items()},
            "vary": {k: bool(e["vary"]) for k, e in params.items()},
            "rms_error_N": as_float(payload["rms_error_N"]),
            "max_error_N": as_float(payload.get("max_error_N")),
            "max_relative_error": as_float(payload["max_relative_error"]),
            "statistics": dict(payload["statistics"]),
            "notes": list(payload.get("notes", [])),
        }

    @staticmethod
    def _provenance_of(source, parameters: dict, seed: int | None) -> Provenance:
        """Provenance of a fit: the input file (hashed) when the data came from one."""
        path = Path(str(source)) if source else None
        inputs = [path] if path is not None and path.is_file() else []
        return Provenance.of(inputs, parameters, seed)


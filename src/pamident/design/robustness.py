"""Robustness: the uncertainty of identified parameters carried to SEAT and travel.

A fit (of the muscle, of the passive parts) determines its parameters only within a
covariance. :func:`monte_carlo` draws seats from that distribution
(:class:`ParameterUncertainty`) and simulates each draw with the gains to compare, on
each class, in batches of the compiled kernel (locally or on dask, as the sweeps); the
spread of SEAT and max |z| over the draws is the band drawn in the figures
(:meth:`RobustnessResult.bands`).

How a fit feeds it: take the fit's parameter values and covariance in SI units, with the
parameter names the seat knows (``muscle.nu_m``, ``passive.kc``) —
``ParameterUncertainty.from_covariance(mean, cov, names)`` — or, from the standard errors
and correlations a fit reports (``fit.values``, ``fit.stderr``, ``fit.correlations`` of
``MuscleFit`` and ``PassiveFit``, prefixed with their family),
``ParameterUncertainty.from_stderr(mean, stderr, correlations)``. Parameters a fit did
not determine (stderr None) are held at their values. This adapter depends on nothing
but those numbers (``docs/design.md``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pamident.design.executors import evaluate, make_tasks, open_executor
from pamident.errors import DataError, UsageError
from pamident.results import Provenance, Result

__all__ = ["ParameterUncertainty", "RobustnessResult", "monte_carlo", "BAND"]

#: Quantiles of the band drawn in the figures (5 % and 95 %, median between).
BAND = (0.05, 0.5, 0.95)
_MAX_REJECTS = 100


@dataclass(frozen=True)
class ParameterUncertainty:
    """A multivariate normal distribution of seat parameters [SI].

    Parameters
    ----------
    names : tuple of str
        Seat parameters, dotted (``muscle.nu_m``) or by unique short name.
    mean : tuple of float
        Their values [SI].
    cov : numpy.ndarray
        Their covariance [SI²], symmetric positive semi-definite.
    """

    names: tuple
    mean: tuple
    cov: np.ndarray

    def __post_init__(self):
        cov = np.array(self.cov, dtype=float)
        n = len(self.names)
        if len(self.mean) != n or cov.shape != (n, n):
            raise UsageError(f"ParameterUncertainty needs {n} means and an {n}×{n} covariance, "
                             f"got {len(self.mean)} and {cov.shape}")
        if not np.all(np.isfinite(cov)) or not np.allclose(cov, cov.T, rtol=1e-9, atol=0):
            raise UsageError("the covariance must be finite and symmetric")
        if n and np.min(np.linalg.eigvalsh(cov)) < -1e-9 * max(np.max(np.diag(cov)), 1e-300):
            raise UsageError("the covariance is not positive semi-definite")
        object.__setattr__(self, "cov", cov)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "mean", tuple(float(m) for m in self.mean))

    @classmethod
    def from_covariance(cls, mean: Mapping[str, float], cov, names: Sequence[str] | None = None
                        ) -> ParameterUncertainty:
        """From parameter values and their covariance.

        Parameters
        ----------
        mean : mapping of str to float
            Parameter name → value [SI].
        cov : array_like
            Covariance [SI²] in the order of ``names``.
        names : sequence of str, optional
            The order of ``cov`` (default: the order of ``mean``).
        """
        names = tuple(names) if names is not None else tuple(mean)
        missing = [n for n in names if n not in mean]
        if missing:
            raise UsageError(f"no mean value for {', '.join(missing)}")
        return cls(names, tuple(float(mean[n]) for n in names), np.asarray(cov, dtype=float))

    @classmethod
    def from_stderr(cls, mean: Mapping[str, float], stderr: Mapping[str, float | None],
                    correlations: Mapping | None = None) -> ParameterUncertainty:
        """From standard errors and correlation coefficients, as fits report them.

        Parameters
        ----------
        mean : mapping of str to float
            Parameter name → value [SI] (a parameter without a standard error is held).
        stderr : mapping of str to float or None
            Parameter name → standard error [SI]; None or absent: not determined, held.
        correlations : mapping, optional
            Correlation coefficients, nested (``{a: {b: r}}``, as ``MuscleFit``) or by
            pair (``{"a,b": r}`` or ``{(a, b): r}``, as ``PassiveFit``).
        """
        known = {n: float(se) for n in mean if (se := stderr.get(n)) is not None
                 and math.isfinite(float(se)) and float(se) > 0}
        names = tuple(known)
        sd = np.array(list(known.values()))
        corr = np.eye(len(names))
        for a, b, r in _pairs(correlations or {}):
            if a in names and b in names:
                i, j = names.index(a), names.index(b)
                corr[i, j] = corr[j, i] = float(r)
        return cls(names, tuple(float(mean[n]) for n in names), corr * np.outer(sd, sd))

    def sample(self, n: int, seed: int = 0, seat=None) -> list[dict[str, float]]:
        """``n`` seeded draws [SI], each within the parameters' bounds.

        A draw outside a parameter's accepted bounds (a negative stiffness, a braid angle
        beyond its range) is replaced by the next one of the same random stream, so the
        draws stay a deterministic function of ``seed``.

        Parameters
        ----------
        n : int
            Number of draws.
        seed : int
            Seed.
        seat : Seat, optional
            The seat whose parameter bounds apply (default: the shipped seat).

        Raises
        ------
        DataError
            Most draws fall outside the bounds (the distribution does not fit the seat).
        """
        from pamident.seat.seat import Seat

        seat = seat if seat is not None else Seat()
        specs = seat.parameters()
        dotted = [seat.resolve(name) for name in self.names]
        values, vectors = np.linalg.eigh(self.cov)
        root = vectors * np.sqrt(np.clip(values, 0.0, None))
        rng = np.random.default_rng(seed)
        mean = np.array(self.mean)
        out: list[dict[str, float]] = []
        rejects = 0
        while len(out) < n:
            draw = mean + root @ rng.standard_normal(len(mean))
            try:
                for name, value in zip(dotted, draw):
                    specs[name].validate(float(value))
            except UsageError:
                rejects += 1
                if rejects > _MAX_REJECTS + 10 * n:
                    raise DataError("most draws of the parameter distribution fall outside "
                                    "the parameters' bounds; check the means and covariance"
                                    ) from None
                continue
            out.append({name: float(v) for name, v in zip(dotted, draw)})
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (SI)."""
        return {"names": list(self.names), "mean": list(self.mean), "cov": self.cov.tolist()}


def _pairs(correlations: Mapping):
    for key, value in correlations.items():
        if isinstance(value, Mapping):
            for other, r in value.items():
                yield key, other, r
        elif isinstance(key, tuple):
            yield key[0], key[1], value
        else:
            a, _, b = str(key).partition(",")
            yield a.strip(), b.strip(), value


@dataclass
class RobustnessResult(Result):
    """Monte Carlo of a seat's parameter uncertainty: one row per draw, gains and class.

    Parameters
    ----------
    settings : dict
        Draws, seed, gains, classes, record, the distribution and the seat.
    rows : list of dict
        ``draw``, ``gains`` (label), ``ka1``, ``ka2``, ``excitation`` and the run's figures.
    elapsed : float
        Wall time [s].
    _provenance : pamident.results.Provenance, optional
        Set when the result is read back from its JSON.
    """

    settings: dict
    rows: list
    elapsed: float = 0.0
    _provenance: Provenance | None = field(default=None, repr=False, compare=False)

    kind = "robustness"

    @property
    def provenance(self) -> Provenance:
        """The study's settings and seed."""
        return self._provenance or Provenance((), self.settings, self.settings.get("seed"))

    def to_frame(self):
        """The rows as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.rows)

    def bands(self, metrics: Sequence[str] = ("seat", "max_abs_z_mm")):
        """Quantiles :data:`BAND` of each metric per class and gains.

        Parameters
        ----------
        metrics : sequence of str
            Columns.

        Returns
        -------
        pandas.DataFrame
            Indexed by (excitation, gains); columns ``<metric>_q05``, ``_q50``, ``_q95``.
        """
        frame = self.to_frame()
        out = {}
        for metric in metrics:
            grouped = frame.groupby(["excitation", "gains"], sort=False)[metric]
            for q in BAND:
                out[f"{metric}_q{round(q * 100):02d}"] = grouped.quantile(q)
        import pandas as pd

        return pd.DataFrame(out)

    def summary(self) -> dict[str, Any]:
        """Draws, and per class and gains the 5–95 % range of SEAT (flat)."""
        out: dict[str, Any] = {"draws": self.settings["draws"], "rows": len(self.rows),
                               "elapsed_s": round(self.elapsed, 3)}
        for (exc, gains), row in self.bands().iterrows():
            key = f"{exc}_{gains}".replace(" ", "_").replace("/", "_")
            out[f"seat_q05_{key}"] = float(row["seat_q05"])
            out[f"seat_q95_{key}"] = float(row["seat_q95"])
        return out

    def report(self) -> str:
        """The bands in a table."""
        lines = [f"robustness: {self.settings['draws']} draws of "
                 f"{', '.join(self.settings['uncertainty']['names'])} "
                 f"(seed {self.settings['seed']}), {self.settings['duration_s']:g} s per run"]
        for (exc, gains), r in self.bands().iterrows():
            lines.append(f"  {exc} {gains}: SEAT {r['seat_q50']:.3f} "
                         f"[{r['seat_q05']:.3f}, {r['seat_q95']:.3f}], max |z| "
                         f"{r['max_abs_z_mm_q50']:.1f} [{r['max_abs_z_mm_q05']:.1f}, "
                         f"{r['max_abs_z_mm_q95']:.1f}] mm")
        return "\n".join(lines)

    def plot(self, ax=None, **style):
        """SEAT and max |z| per class and gains with their 5–95 % bands
        (:func:`pamident.plotting.designplot.band_plot`).

        Parameters
        ----------
        ax : sequence of two matplotlib Axes, optional
            Draw there.
        **style
            Passed to the plot function.
        """
        from pamident.plotting.designplot import band_plot

        return band_plot(self.bands(), ax=ax, **style)

    def _payload(self) -> dict[str, Any]:
        return {"summary": self.summary(), "settings": self.settings, "rows": self.rows,
                "elapsed_s": self.elapsed}

    @classmethod
    def _from_payload(cls, payload, provenance):
        return cls(dict(payload["settings"]), [dict(r) for r in payload["rows"]],
                   float(payload.get("elapsed_s", 0.0)), _provenance=provenance)


def monte_carlo(base, uncertainty: ParameterUncertainty, *,
                gains: Mapping[str, tuple | Mapping[str, tuple]] | None = None,
                excitations: Sequence[str] = ("EM3", "EM5", "EM6"), draws: int = 64,
                seed: int = 0, duration: float = 60.0, workers: int = 1, scheduler=None,
                progress: Callable | None = None, internal_rate: float = 10_000.0
                ) -> RobustnessResult:
    """Simulate seats drawn from ``uncertainty`` with each gain pair on each class.

    Parameters
    ----------
    base : Seat or None
        The seat whose parameters are drawn (default: the shipped seat).
    uncertainty : ParameterUncertainty
        The distribution of the uncertain parameters.
    gains : mapping of str to (float, float), optional
        Label → (ka1 [N·s/m], ka2 [N/m]); default the paper's ``{"paper 600/900":
        (600, 900)}``. A class may have its own pair: label → {class: (ka1, ka2)}.
    excitations : sequence of str
        ISO 7096 classes.
    draws : int
        Number of seats drawn (the same draws for every gains and class).
    seed : int
        Seed of the draws, the excitations and the controller's jitter and noise.
    duration : float
        Record length [s].
    workers : int
        Local processes.
    scheduler : str or distributed.Client, optional
        Run on a dask cluster instead.
    progress : callable, optional
        ``progress(done, total)``.
    internal_rate : float
        Internal integration rate [Hz].

    Returns
    -------
    RobustnessResult
    """
    from pamident.seat.seat import Seat
    from pamident.signals.excitation import get_class

    t0 = time.perf_counter()
    base = base if base is not None else Seat()
    gains = dict(gains) if gains else {"paper 600/900": (600.0, 900.0)}
    names = tuple(get_class(e).name for e in excitations)
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 2:
        raise UsageError(f"draws must be a whole number ≥ 2, got {draws!r}")
    samples = uncertainty.sample(draws, seed, base)
    inputs: dict[str, list] = {}
    for name in names:
        inputs[name] = []
        for label, pair in gains.items():
            ka1, ka2 = pair[name] if isinstance(pair, Mapping) else pair
            for d, sample in enumerate(samples):
                changes = {k.replace(".", "__"): v for k, v in sample.items()}
                changes.update(gains__ka1=float(ka1), gains__ka2=float(ka2))
                inputs[name].append((len(inputs[name]), {"draw": d, "gains": label,
                                                         "ka1": float(ka1), "ka2": float(ka2)},
                                     changes))
    tasks = make_tasks(base, names, inputs, duration, seed, internal_rate)
    with open_executor(workers, scheduler) as executor:
        rows = evaluate(tasks, executor, progress=progress)
    settings = {"draws": draws, "seed": int(seed), "excitation": list(names),
                "duration_s": float(duration),
                "gains": {k: (dict(v) if isinstance(v, Mapping) else list(v))
                          for k, v in gains.items()},
                "uncertainty": uncertainty.to_dict(), "internal_rate_Hz": float(internal_rate),
                "seat": base.to_dict()}
    return RobustnessResult(settings, rows, time.perf_counter() - t0)

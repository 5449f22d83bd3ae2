"""Model choice for the muscle fit: every model fitted, the best kept by BIC.

``pamident fit FILE --model auto`` (:func:`select_model`) fits every model of
:data:`pamident.muscle.models.ALL_MODELS` to the same data — the paper's linear family and
the threshold models — and keeps the one with the lowest Bayesian information criterion
[1]_, BIC = n·ln(χ²/n) + k·ln(n), which charges each varied parameter ln(n) so that a
model with more parameters must earn its place. Every model sees the same residual
(relative to each curve's force range, or in newtons), so their BIC compare. The fit
returned carries the table in ``comparison`` (``model``, ``aic``, ``bic``,
``rms_error_N``, ``max_relative_error``, ``n_varied``, ``lack_of_fit``, ``chosen``).

A single fit whose residuals show lack of fit (:mod:`pamident.identification.adequacy`)
names the model that does describe the data (:func:`name_better_model`, what
``pamident fit`` does when the verdict is lack of fit).

References
----------
.. [1] G. Schwarz, "Estimating the dimension of a model", Annals of Statistics 6(2),
   461–464, 1978.
"""

from __future__ import annotations

from collections.abc import Sequence

from pamident.errors import DataError, RunError
from pamident.identification.progress import Progress, span

__all__ = ["CRITERIA", "select_model", "name_better_model", "comparison_rows"]

#: Information criteria the choice can use.
CRITERIA = ("bic", "aic")


def _fit_all(data, names, kwargs, progress=None) -> tuple[dict, list[str]]:
    """Fits of every model that can be fitted, and notes for those that cannot."""
    from pamident.identification.muscle import fit_muscle

    fits, notes = {}, []
    for i, name in enumerate(names):
        part = span(progress, i / len(names), (i + 1) / len(names),
                    f"model {i + 1} of {len(names)}, {name}")
        try:
            fits[name] = fit_muscle(data, model=name, progress=part, **kwargs)
        except (DataError, RunError) as exc:   # e.g. more parameters than points
            notes.append(f"model {name} could not be fitted: {exc}")
    return fits, notes


def comparison_rows(fits, chosen: str | None, criterion: str = "bic") -> list[dict]:
    """The comparison table, best first: one dict per fitted model.

    Parameters
    ----------
    fits : mapping of str to MuscleFit
        Fits of the models to the same data.
    chosen : str or None
        The model kept (marked ``chosen``).
    criterion : {"bic", "aic"}
        Sort key.

    Returns
    -------
    list of dict
        ``model``, ``aic``, ``bic``, ``rms_error_N``, ``max_relative_error``,
        ``n_varied``, ``lack_of_fit``, ``chosen``.
    """
    rows = [{"model": name, "aic": fit.aic, "bic": fit.bic, "rms_error_N": fit.rms_error_N,
             "max_relative_error": fit.max_relative_error,
             "n_varied": int(fit.statistics["nvarys"]), "lack_of_fit": fit.lack_of_fit,
             "chosen": name == chosen} for name, fit in fits.items()]
    return sorted(rows, key=lambda r: r[criterion])


def select_model(data, models: Sequence[str] | None = None, *, criterion: str = "bic",
                 progress: Progress | None = None, **kwargs):
    """Fit every model and keep the best by an information criterion.

    Parameters
    ----------
    data : ForceData
        Measurements (:func:`pamident.identification.muscle.fit_muscle`).
    models : sequence of str, optional
        Model names (default: all of :data:`pamident.muscle.models.ALL_MODELS`).
    criterion : {"bic", "aic"}
        The criterion (lowest wins).
    progress : callable, optional
        ``progress(fraction, label)`` as the fits go (one share per model,
        :mod:`pamident.identification.progress`).
    **kwargs
        Passed to :func:`~pamident.identification.muscle.fit_muscle` (``hysteresis``,
        ``error``, ``seed`` ...).

    Returns
    -------
    MuscleFit
        The chosen model's fit, with ``comparison`` filled (and every fit in
        ``alternatives``) and, when even it shows lack of fit, the verdict saying that no
        model describes the data.

    Raises
    ------
    UsageError
        Unknown criterion or model.
    RunError
        No model could be fitted.

    Examples
    --------
    >>> from pamident.muscle.forcedata import read_pam_forces
    >>> fit = select_model(read_pam_forces("data/pam_isometric.csv"),
    ...                    models=["exponential", "tondu_lopez_elastic"], starts=0)
    >>> fit.model.name, [row["model"] for row in fit.comparison]
    ('tondu_lopez_elastic', ['tondu_lopez_elastic', 'exponential'])
    """
    from pamident.errors import UsageError
    from pamident.muscle.models import ALL_MODELS, get_model

    if criterion not in CRITERIA:
        raise UsageError(f"criterion must be one of {', '.join(CRITERIA)}, got {criterion!r}")
    names = list(models) if models is not None else list(ALL_MODELS)
    for name in names:
        get_model(name)
    fits, notes = _fit_all(data, names, kwargs, progress)
    if not fits:
        raise RunError("no muscle model could be fitted to these data: " + "; ".join(notes))
    best = min(fits, key=lambda n: getattr(fits[n], criterion))
    fit = fits[best]
    fit.comparison = comparison_rows(fits, best, criterion)
    fit.alternatives = fits
    fit.notes = [*fit.notes, *notes,
                 f"model chosen by {criterion.upper()} among {', '.join(fits)}"]
    if fit.lack_of_fit:
        fit.adequacy = fit.adequacy.naming(None)
    return fit


def name_better_model(fit, data, models: Sequence[str] | None = None, *,
                      progress: Progress | None = None, **kwargs):
    """Name, in a lack-of-fit verdict, the model that describes the data better.

    The other models are fitted with the fit's own settings; the best by BIC among those
    without lack of fit and with a lower BIC is named in ``fit.adequacy`` (and
    ``fit.comparison`` gets the table). A fit that describes its data is returned as is.

    Parameters
    ----------
    fit : MuscleFit
        A fit (of ``data``).
    data : ForceData
        Its data.
    models : sequence of str, optional
        Models to try (default: all others of :data:`pamident.muscle.models.ALL_MODELS`).
    progress : callable, optional
        ``progress(fraction, label)`` as the other models are fitted.
    **kwargs
        Passed to :func:`~pamident.identification.muscle.fit_muscle`.

    Returns
    -------
    MuscleFit
        ``fit``, updated.
    """
    from pamident.muscle.models import ALL_MODELS

    if not fit.lack_of_fit:
        return fit
    names = [n for n in (models if models is not None else ALL_MODELS) if n != fit.model.name]
    s = fit.settings
    options = {"error": s.error, "loss": s.loss, "starts": s.starts, "seed": s.seed,
               "hysteresis": s.hysteresis, **kwargs}
    others, _ = _fit_all(data, names, options, progress)
    candidates = [n for n, f in others.items() if not f.lack_of_fit and f.bic < fit.bic]
    better = min(candidates, key=lambda n: others[n].bic) if candidates else None
    fit.adequacy = fit.adequacy.naming(better, fit.bic - others[better].bic if better else None)
    fit.alternatives = {fit.model.name: fit, **others}
    fit.comparison = comparison_rows(fit.alternatives, fit.model.name)
    return fit

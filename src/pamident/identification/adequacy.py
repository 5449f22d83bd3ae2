"""Does the model describe the data? A lack-of-fit verdict that does not depend on the model.

A fit can be the best a model allows and still be wrong: a pressure term times a length
term cannot follow the threshold pressure of a real muscle, and its residuals then carry a
pattern — the same sign along a whole curve, long runs, a misfit far above the noise. The
verdict compares the residuals with the scatter the *data* show, whatever the model
(docs/model/muscle.md#lack-of-fit):

1. **Cells.** Within each curve the rows at one point — one displacement of an isobaric
   curve, one pressure level of an isometric one — form a cell. Repeats fall in the same
   cell; so do both branches unless the model states a hysteresis term, in which case
   each branch has its own cells. A model without hysteresis can at best pass between
   the branches, so for it the loading/unloading band is scatter, not misfit.
2. **Noise.** The scatter within cells (pure error) per curve, standardising its
   residuals. Where the cells hold one row each (no repeats), the point-to-point scatter
   of the residuals along the curve stands in (second differences, which a smooth misfit
   does not reach).
3. **Lack of fit.** The classical test [1]_: the cell means of the standardised
   residuals should scatter as the noise does; their mean square over the cells, per
   degree of freedom (cells − varied parameters), is the ratio R (≈ 1 for a model that
   describes the data) with an F test of it.
4. **Pattern.** Wald–Wolfowitz runs of the residual sign along each curve [2]_ (too few
   runs: a systematic shape), and the mean standardised residual per pressure and per
   length (a systematic sign).

``lack_of_fit`` is true when the misfit is both significant (F test p < 10⁻³) and large
(R ≥ :data:`LOF_RATIO`: the systematic part at least as large as the noise itself); the
runs and signs are reported in the sentence as the evidence.

References
----------
.. [1] N. R. Draper, H. Smith, *Applied Regression Analysis*, 3rd ed., Wiley, 1998,
   §2.1 "Lack of fit and pure error".
.. [2] A. Wald, J. Wolfowitz, "On a test whether two samples are from the same
   population", Annals of Mathematical Statistics 11(2), 147–162, 1940.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pamident._payload import as_float
from pamident.units import BAR

__all__ = ["LOF_RATIO", "LOF_P_VALUE", "Adequacy", "assess", "runs_z"]

#: Ratio of the misfit's mean square to the noise's above which a significant misfit is
#: lack of fit.
LOF_RATIO = 2.0
#: p-value below which the misfit is significant.
LOF_P_VALUE = 1e-3
#: |z| of a mean standardised residual that counts as a systematic sign.
_SIGN_Z = 3.0


@dataclass
class Adequacy:
    """The lack-of-fit verdict of one fit (see the module docstring).

    Parameters
    ----------
    lack_of_fit : bool
        The residuals show structure the noise cannot explain.
    sentence : str
        The verdict in words.
    ratio : float
        Mean square of the standardised cell means per degree of freedom (≈ 1 when the
        model describes the data).
    p_value : float
        Of the F test of ``ratio``.
    df_lack_of_fit, df_pure_error : int
        Degrees of freedom of the test.
    noise_from : str
        ``"repeats"``, ``"repeats and the loading/unloading band"`` or
        ``"point-to-point scatter"``.
    noise_rms_N : float
        The noise the residuals are compared with (rms over the curves) [N].
    misfit_rms_N : float
        The systematic part of the residuals (rms of the cell means beyond the noise) [N].
    runs : dict
        ``curves``, ``too_few`` (curves with runs z < −3) and ``z`` (combined).
    systematic : dict
        ``by_pressure`` and ``by_length``: ``groups`` and ``one_sided`` (|z| > 3).
    better_model : str or None
        A model that describes the data better, when one was tried (model choice).
    """

    lack_of_fit: bool
    sentence: str
    ratio: float
    p_value: float
    df_lack_of_fit: int
    df_pure_error: int
    noise_from: str
    noise_rms_N: float
    misfit_rms_N: float
    runs: dict = field(default_factory=dict)
    systematic: dict = field(default_factory=dict)
    better_model: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON ``adequacy`` object."""
        return {"lack_of_fit": bool(self.lack_of_fit), "sentence": self.sentence,
                "ratio": self.ratio, "p_value": self.p_value,
                "df_lack_of_fit": int(self.df_lack_of_fit),
                "df_pure_error": int(self.df_pure_error), "noise_from": self.noise_from,
                "noise_rms_N": self.noise_rms_N, "misfit_rms_N": self.misfit_rms_N,
                "runs": dict(self.runs), "systematic": dict(self.systematic),
                "better_model": self.better_model}

    @classmethod
    def from_dict(cls, data: Mapping) -> Adequacy:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        data : mapping
            An ``adequacy`` object.
        """
        return cls(bool(data["lack_of_fit"]), str(data["sentence"]), as_float(data["ratio"]),
                   as_float(data["p_value"]), int(data["df_lack_of_fit"]),
                   int(data["df_pure_error"]), str(data["noise_from"]),
                   as_float(data["noise_rms_N"]), as_float(data["misfit_rms_N"]),
                   dict(data.get("runs", {})), dict(data.get("systematic", {})),
                   data.get("better_model"))

    def naming(self, better: str | None, bic_gain: float | None = None) -> Adequacy:
        """A copy naming the better model in the sentence.

        Parameters
        ----------
        better : str or None
            The better model (``None``: none was found).
        bic_gain : float, optional
            How much lower its BIC is.
        """
        if not self.lack_of_fit:
            return self
        if better is None:
            text = " None of the other models describes them better."
        else:
            gain = f" (BIC lower by {bic_gain:.0f})" if bic_gain is not None else ""
            text = f" The {better} model describes them better{gain}: fit it with --model {better}."
        return replace(self, better_model=better, sentence=self.sentence + text)


def runs_z(signs) -> float:
    """Wald–Wolfowitz z of the number of runs of a ± sequence (negative: too few runs).

    Parameters
    ----------
    signs : array_like
        Signs (> 0, < 0; zeros are dropped) in their order along the curve.

    Returns
    -------
    float
        (runs − expected)/sd; 0 when either sign is missing.

    Examples
    --------
    >>> runs_z([1, 1, 1, 1, 1, -1, -1, -1, -1, -1]) < -2      # one shape, two runs
    True
    """
    s = np.sign(np.asarray(signs, dtype=float))
    s = s[s != 0]
    n_pos, n_neg = int(np.sum(s > 0)), int(np.sum(s < 0))
    n = n_pos + n_neg
    if n_pos == 0 or n_neg == 0 or n < 3:
        return 0.0
    runs = 1 + int(np.sum(s[1:] != s[:-1]))
    mean = 1 + 2 * n_pos * n_neg / n
    var = 2 * n_pos * n_neg * (2 * n_pos * n_neg - n) / (n**2 * (n - 1))
    return float((runs - mean) / math.sqrt(var)) if var > 0 else 0.0


def _groups(values, tol: float) -> np.ndarray:
    """Group index of every value: sorted values more than ``tol`` apart start a new group."""
    order = np.argsort(values, kind="stable")
    step = np.concatenate([[0], (np.diff(values[order]) > tol).astype(int)])
    index = np.empty(values.size, dtype=int)
    index[order] = np.cumsum(step)
    return index


def _cells(problem, idx, by_branch: bool) -> np.ndarray:
    """Cell of every row of one curve (0, 1, ...): the point along the swept variable (and
    the branch)."""
    if problem.protocol == "isometric":
        point = _groups(problem.pressure[idx] / BAR, 0.05)
    else:
        point = _groups(problem.z[idx] * 1e3, 1e-3)
    if by_branch:
        point = point * 3 + np.select([problem.branch[idx] == "loading",
                                       problem.branch[idx] == "unloading"], [0, 1], 2)
    return np.unique(point, return_inverse=True)[1].ravel()


def _second_difference_sigma(r, order) -> float:
    """Noise σ from second differences of residuals along the curve (iid: var = 6σ²)."""
    x = r[order]
    if x.size < 4:
        return float("nan")
    d2 = x[2:] - 2 * x[1:-1] + x[:-2]
    return float(np.sqrt(np.mean(d2**2) / 6.0))


def _curve_noise(problem, r, idx, cell):
    """(σ of the curve [N], pure-error degrees of freedom, whether repeats gave it)."""
    sizes = np.bincount(cell)
    means = np.bincount(cell, weights=r) / np.maximum(sizes, 1)
    ss = float(np.sum((r - means[cell]) ** 2))
    df = int(np.sum(sizes[sizes > 1] - 1))
    if df >= 3:
        return math.sqrt(ss / df), df, True
    swept = problem.pressure[idx] if problem.protocol == "isometric" else problem.z[idx]
    sigma = float("nan")
    for b in np.unique(problem.branch[idx]):   # along each branch, in swept order
        sel = problem.branch[idx] == b
        order = np.argsort(swept[sel], kind="stable")
        s = _second_difference_sigma(r[sel], order)
        if math.isfinite(s):
            sigma = s if not math.isfinite(sigma) else math.hypot(sigma, s) / math.sqrt(2)
    return sigma, max(idx.size // 2, 1), False


def _pattern(problem, u, cell_means, cell_order) -> tuple[dict, dict]:
    """Runs per curve and systematic signs by pressure and by length."""
    zs = [runs_z(np.sign(means[order])) for means, order in zip(cell_means, cell_order)]
    runs = {"curves": len(zs), "too_few": int(sum(z < -3.0 for z in zs)),
            "z": float(np.sum(zs) / math.sqrt(len(zs))) if zs else 0.0}

    def one_sided(key) -> dict:
        groups = np.unique(key)
        count = 0
        for k in groups:
            uk = u[key == k]
            if uk.size >= 3 and abs(uk.mean()) * math.sqrt(uk.size) > _SIGN_Z:
                count += 1
        return {"groups": int(groups.size), "one_sided": count}

    pressure_key = np.round(problem.pressure / BAR / 0.5)
    length_key = np.round(problem.z * 1e3 / 2.0)
    return runs, {"by_pressure": one_sided(pressure_key), "by_length": one_sided(length_key)}


def assess(problem, fitted, n_varied: int, model_name: str) -> Adequacy:
    """The lack-of-fit verdict of a fit (see the module docstring).

    Parameters
    ----------
    problem : MuscleProblem
        The fitted problem (its data, curves, protocol and whether the model has the
        hysteresis term).
    fitted : ndarray
        Model force of every row [N].
    n_varied : int
        Parameters varied in the final fit.
    model_name : str
        Named in the sentence.

    Returns
    -------
    Adequacy
    """
    from scipy.stats import f as f_dist

    by_branch = bool(problem.hysteretic)
    r = np.asarray(fitted, dtype=float) - problem.force
    u = np.zeros(problem.n)
    sum_sq, n_cells, df_pe = 0.0, 0, 0
    noise_sq, misfit_sq, from_repeats = [], [], []
    cell_means, cell_order = [], []
    for _, _, idx, _ in problem.curves:
        if idx.size == 0:
            continue
        cell = _cells(problem, idx, by_branch)
        sigma, df, repeats = _curve_noise(problem, r[idx], idx, cell)
        if not (sigma > 0 and math.isfinite(sigma)):
            sigma = max(float(np.std(r[idx])), 1e-12)
        u[idx] = r[idx] / sigma
        sizes = np.bincount(cell)
        keys = np.arange(sizes.size)
        means = np.bincount(cell, weights=u[idx]) / sizes
        sum_sq += float(np.sum(sizes * means**2))
        n_cells += keys.size
        df_pe += df
        noise_sq.append(sigma**2 * idx.size)
        misfit_sq.append(max(float(np.sum(sizes * (means * sigma) ** 2)) - sigma**2 * keys.size,
                             0.0))
        from_repeats.append(repeats)
        # cells in the order of the swept variable (one branch after the other)
        swept = problem.pressure[idx] if problem.protocol == "isometric" else problem.z[idx]
        centre = np.bincount(cell, weights=swept) / sizes
        branch_of = np.zeros(keys.size)
        if by_branch:
            code = np.select([problem.branch[idx] == "loading",
                              problem.branch[idx] == "unloading"], [0, 1], 2)
            branch_of[cell] = code
        cell_order.append(np.lexsort((centre, branch_of)))
        cell_means.append(means)
    df_lof = max(n_cells - int(n_varied), 1)
    ratio = sum_sq / df_lof
    p_value = float(f_dist.sf(ratio, df_lof, max(df_pe, 1)))
    runs, systematic = _pattern(problem, u, cell_means, cell_order)
    noise_rms = math.sqrt(sum(noise_sq) / max(problem.n, 1))
    misfit_rms = math.sqrt(sum(misfit_sq) / max(problem.n, 1))
    if all(from_repeats):
        noise_from = ("repeats" if by_branch or not np.any(problem.branch != "")
                      else "repeats and the loading/unloading band")
    elif any(from_repeats):
        noise_from = "repeats where there are any, point-to-point scatter elsewhere"
    else:
        noise_from = "point-to-point scatter"
    lack = bool(p_value < LOF_P_VALUE and ratio >= LOF_RATIO)
    out = Adequacy(lack, "", float(ratio), p_value, int(df_lof), int(df_pe), noise_from,
                   noise_rms, misfit_rms, runs, systematic)
    out.sentence = _sentence(out, model_name, problem.protocol)
    return out


def _sentence(a: Adequacy, model: str, protocol: str) -> str:
    """The verdict in words."""
    noise = f"the scatter of the data ({a.noise_from}, {a.noise_rms_N:.3g} N rms)"
    if not a.lack_of_fit:
        return (f"The {model} model describes these data: its residuals scatter like "
                f"{noise} (lack-of-fit ratio {a.ratio:.2g}, ≈ 1 expected).")
    sides = a.systematic
    along = "pressure" if protocol == "isometric" else "displacement"
    return (f"LACK OF FIT: the {model} model does not describe these data. Its residuals "
            f"carry a systematic part of {a.misfit_rms_N:.3g} N rms beyond {noise} "
            f"(lack-of-fit ratio {a.ratio:.3g}, p = {a.p_value:.1g}); "
            f"{a.runs.get('too_few', 0)} of {a.runs.get('curves', 0)} curves have too few "
            f"sign runs along the {along} axis, and the residual keeps one sign at "
            f"{sides['by_pressure']['one_sided']} of {sides['by_pressure']['groups']} "
            f"pressures and {sides['by_length']['one_sided']} of "
            f"{sides['by_length']['groups']} lengths.")

"""The sampling clock behind a time column: rate, jitter, and whether it is uniform.

A recorder's clock ticks uniformly, but the time column that reaches pamident has been
printed with limited digits (a 400 Hz logger stamping to 1 ms steps 2 and 3 ms; a
``%.8g`` column of a 2048 Hz record resolves 10 µs past 100 s) or stored as float32.
Judging uniformity from the spread of the steps refuses such files although nothing is
wrong with them. :func:`clock` instead fits the line t = t0 + k·Δt through all stamps
(least squares on the sample index k, as a digitiser's time base is estimated [1]_) and accepts the clock when every stamp lies within
the resolution the column was written with — half a unit of its last printed digit, or
one float32 spacing — of that line. It reports the residuals as jitter (rms, max) and
gives the rate as the shortest decimal number the stamps are consistent with
(400 Hz rather than 399.9987 Hz), falling back to the fitted 1/Δt.

A gap (a lost buffer) or a drifting clock leaves residuals far beyond the resolution, and
is refused with the step where it happens.

References
----------
.. [1] IEEE Std 1057-2017, "Standard for Digitizing Waveform Recorders", §4.4 (time-base
   errors estimated from a fitted uniform time base).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pamident.errors import DataError

__all__ = ["Clock", "clock", "printed_resolution", "rate_from_step", "MAX_TIME_S"]

#: Stamps inspected to tell how many digits a time column was printed with.
_DIGIT_SAMPLE = 2000
#: Largest time stamp taken as seconds of a record [s] (about 30 000 years).
MAX_TIME_S = 1e12


@dataclass(frozen=True)
class Clock:
    """A uniform sampling clock fitted to a time column.

    Parameters
    ----------
    fs_Hz : float
        Sampling rate [Hz].
    start_s : float
        Time of the first sample on the fitted clock [s].
    samples : int
        Number of stamps.
    jitter_rms_s : float
        Rms of the stamps about the fitted clock [s].
    jitter_max_s : float
        Largest deviation of a stamp from the fitted clock [s].
    resolution_s : float
        Largest resolution of the column (printed digits or float32 spacing) [s].
    exact : bool
        True when ``fs_Hz`` is a short decimal the stamps are consistent with, False when
        it is the least-squares slope.
    """

    fs_Hz: float
    start_s: float
    samples: int
    jitter_rms_s: float
    jitter_max_s: float
    resolution_s: float
    exact: bool

    @property
    def step_s(self) -> float:
        """Sampling interval 1/fs [s]."""
        return 1.0 / self.fs_Hz

    def to_dict(self) -> dict:
        """JSON-ready dict of the fields."""
        return {"fs_Hz": self.fs_Hz, "start_s": self.start_s, "samples": self.samples,
                "jitter_rms_s": self.jitter_rms_s, "jitter_max_s": self.jitter_max_s,
                "resolution_s": self.resolution_s, "exact": self.exact}


def _digits(values: np.ndarray) -> tuple[int, int]:
    """(most decimals, most significant digits) of the shortest repr of ``values``."""
    decimals, significant = 0, 1
    for v in values.tolist():
        text = repr(float(v)).lower().lstrip("-")
        mantissa, _, exp = text.partition("e")
        whole, _, frac = mantissa.partition(".")
        frac = frac.rstrip("0")
        digits = (whole + frac).lstrip("0")
        e = int(exp) if exp else 0
        decimals = max(decimals, len(frac) - e)
        significant = max(significant, len(digits))
    return decimals, significant


def printed_resolution(values):
    """Resolution [same unit as values] with which each value was written.

    The column is taken as printed with a fixed number of decimals or of significant
    digits, whichever explains it (the shortest representation of the parsed numbers
    recovers the digits written; a sample of the values is inspected); values that are
    exact float32 numbers get the float32 spacing; values needing 16 or more digits were
    never printed and get the float64 spacing.

    Parameters
    ----------
    values : array_like
        The column.

    Returns
    -------
    float or ndarray
        The resolution (a unit of the last digit): one number when it is the same for
        every value, else one per value.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.size == 0:
        return 0.0
    pick = v[np.unique(np.linspace(0, v.size - 1, min(v.size, _DIGIT_SAMPLE)).astype(int))]
    mag = np.abs(v)
    decimals, significant = _digits(pick)
    if significant > 9 and np.array_equal(pick.astype(np.float32).astype(float), pick):
        f32 = v.astype(np.float32)
        if np.array_equal(f32.astype(float), v):  # stored as float32, not short decimals
            return np.spacing(np.abs(f32)).astype(float)
    if significant >= 16:
        return np.spacing(mag)
    q_abs = 10.0 ** (-decimals)
    top = float(np.max(mag))
    if top == 0 or 10.0 ** (np.floor(np.log10(top)) - significant + 1) <= q_abs:
        return q_abs  # fixed decimals explain every value
    with np.errstate(divide="ignore"):
        expo = np.floor(np.log10(np.where(mag > 0, mag, 1.0)))
    q_rel = np.where(mag > 0, 10.0 ** (expo - significant + 1), 0.0)
    return np.maximum(q_abs, q_rel)


def rate_from_step(step: str | float, fallback: float | None = None) -> float:
    """Sampling rate [Hz] from a printed sampling interval (LVM ``Delta_X``, ``dt``).

    The rate is the shortest decimal whose interval rounds to the digits printed:
    ``"0.000977"`` (1/1024 printed to 6 decimals) gives 1024 Hz, ``"3.906250E-5"``
    gives 25600 Hz.

    Parameters
    ----------
    step : str or float
        The interval as written [s] (a float is taken at its shortest repr).
    fallback : float, optional
        Returned when no short decimal fits (default ``1/step``).
    """
    text = str(step).strip().replace(",", ".")
    value = float(text)
    if not (np.isfinite(value) and value > 0):
        raise DataError(f"sampling interval {step!r} is not a positive number")
    mantissa = text.lower().split("e")[0]
    exp = int(text.lower().split("e")[1]) if "e" in text.lower() else 0
    frac = mantissa.partition(".")[2]
    half = 0.5 * 10.0 ** (exp - len(frac))
    lo, hi = 1.0 / (value + half), 1.0 / max(value - half, 1e-300)
    for sig in range(1, 13):
        cand = float(f"{1.0 / value:.{sig}g}")
        if lo <= cand <= hi:
            return cand
    return fallback if fallback is not None else 1.0 / value


def clock(time_s, source: str = "time series", resolution=None) -> Clock:
    """Fit a uniform clock to a time column and check the stamps keep to it.

    The stamps are accepted when a uniform clock printed (or stored) at their resolution
    q reproduces them: every stamp within q/2 of a line t0 + k·Δt, and no step more than
    q away from Δt (a lost sample in a column printed to the step itself moves the
    stamps by a whole q).

    Parameters
    ----------
    time_s : array_like
        Time stamps [s].
    source : str
        Named in error messages (the file, the column).
    resolution : float or array_like, optional
        Resolution of the stamps [s] when known (default: ``printed_resolution``).

    Returns
    -------
    Clock

    Raises
    ------
    DataError
        Fewer than 2 stamps, non-finite or non-increasing stamps, or stamps off the fitted
        clock by more than their resolution (a gap, a drift, an irregular logger) — naming
        the step where it happens.
    """
    t = np.asarray(time_s, dtype=float).reshape(-1)
    n = t.size
    if n < 2:
        raise DataError(f"{source}: needs at least 2 samples, got {n}")
    if not np.all(np.isfinite(t)):
        i = int(np.argmax(~np.isfinite(t)))
        raise DataError(f"{source}: time_s has a missing/non-finite value at sample {i + 1}")
    dt = np.diff(t)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise DataError(f"{source}: time_s must increase; it does not at sample {i + 1}")
    span = max(abs(t[0]), abs(t[-1]))
    if span > MAX_TIME_S:
        raise DataError(f"{source}: time_s reaches {span:.3g}, not seconds of a record "
                        "(clock ticks or an epoch time?); give time in seconds from the start")
    k = np.arange(n, dtype=float)
    step = (t[-1] - t[0]) / (n - 1)
    ulp = 8.0 * float(np.spacing(max(abs(t[0]), abs(t[-1]))))
    resid = t - (t[0] + step * k)
    if max(float(np.max(resid)), -float(np.min(resid))) <= ulp:
        return _on_the_line(t[0], step, resid, n, ulp)
    q = printed_resolution(t) if resolution is None else np.asarray(resolution, dtype=float)
    tol = 0.5 * q + ulp  # half a unit of the last digit written
    q_step = (np.maximum(q[1:], q[:-1]) if np.ndim(q) else q) * (1.0 - 1e-9)
    # a witness: the shortest decimal rate, else the weighted least-squares slope
    found = _short_rate(t, k, tol, 1.0 / step)
    if found is None:
        b = _wls_slope(t, k, tol)
        a = _offset(t - b * k, tol)
        if a is not None:
            found = (1.0 / b, a, False)
        elif n <= 20000 and _line_fits(t, k, tol):
            found = (1.0 / b, float(np.median(t - b * k)), False)
    if found is not None and np.all(np.abs(dt - 1.0 / found[0]) < q_step + ulp):
        return _fitted(t, k, 1.0 / found[0], found[1], q, n, tol, exact=found[2])
    step = 1.0 / found[0] if found is not None else _wls_slope(t, k, tol)
    j = int(np.argmax(np.abs(dt - step) - q_step))
    off = int(np.sum(np.abs(dt - step) >= q_step + 0.01 * step))
    dev = t - (t[0] + step * k)
    dev = float(np.max(dev) - np.min(dev))
    many = f"; {off} steps are off" if off > 1 else ""
    raise DataError(
        f"{source}: time_s is not uniformly sampled: the step at sample {j + 1} "
        f"(t = {t[j]:.6g} s) is {dt[j]:.4g} s where the clock ticks every {step:.4g} s{many} "
        f"(the stamps depart from a uniform clock by up to {dev:.3g} s, the column resolves "
        f"{np.max(q):.3g} s); resample it to a constant rate first")


def _wls_slope(t, k, tol) -> float:
    """Least-squares slope of t on k, each stamp weighted by 1/tol²."""
    w = np.broadcast_to(1.0 / np.square(tol), t.shape)
    sw = float(np.sum(w))
    if not (np.isfinite(sw) and sw > 0):
        w, sw = np.ones_like(t), float(t.size)
    kc = float(np.dot(w, k)) / sw
    tc = float(np.dot(w, t)) / sw
    dk = k - kc
    return float(np.dot(w * dk, t - tc)) / float(np.dot(w * dk, dk))


def _offset(off, tol):
    """An offset a with |off - a| <= tol everywhere, or None when there is none."""
    if np.ndim(tol) == 0:
        lo, hi = float(np.max(off)) - float(tol), float(np.min(off)) + float(tol)
    else:
        lo, hi = float(np.max(off - tol)), float(np.min(off + tol))
    return 0.5 * (lo + hi) if lo <= hi else None


def _short_rate(t, k, tol, fs_fit):
    """(rate, offset, True) for the shortest decimal rate the stamps fit, or None."""
    n = t.size
    pick = np.unique(np.linspace(0, n - 1, min(n, _DIGIT_SAMPLE)).astype(int))
    for sig in range(1, 13):
        cand = float(f"{fs_fit:.{sig}g}")
        sub = tol[pick] if np.ndim(tol) else tol
        if not cand > 0 or _offset(t[pick] - k[pick] / cand, sub) is None:
            continue
        a = _offset(t - k / cand, tol)
        if a is not None:
            return cand, a, True
    return None


def _line_fits(t, k, tol) -> bool:
    """Whether some line a + b·k passes within ``tol`` of every stamp (a 2-variable LP)."""
    from scipy.optimize import linprog

    a_ub = np.concatenate([np.column_stack([np.ones_like(k), k]),
                           -np.column_stack([np.ones_like(k), k])])
    tol = np.broadcast_to(tol, t.shape)
    b_ub = np.concatenate([t + tol, -(t - tol)])
    res = linprog(np.zeros(2), A_ub=a_ub, b_ub=b_ub, bounds=[(None, None)] * 2,
                  method="highs")
    return bool(res.status == 0)


def _on_the_line(start, step, resid, n, ulp) -> Clock:
    """The clock of stamps that lie on a line to rounding: its shortest decimal rate.

    A candidate rate is taken when its line stays within a float64 rounding of the fitted
    one over the whole record, which needs no further pass over the stamps.
    """
    fs, exact = 1.0 / step, False
    for sig in range(1, 16):
        cand = float(f"{1.0 / step:.{sig}g}")
        if cand > 0 and abs(1.0 / cand - step) * (n - 1) <= ulp:
            fs, exact = cand, True
            break
    return Clock(fs, float(start), n, float(np.sqrt(np.dot(resid, resid) / n)),
                 max(float(np.max(resid)), -float(np.min(resid))), ulp, exact)


def _fitted(t, k, step, start, q, n, tol, exact=None) -> Clock:
    """The clock: the shortest decimal rate the stamps fit, else the given slope."""
    found = _short_rate(t, k, tol, 1.0 / step) if exact is None else None
    if found is not None:
        fs, start, exact = found
    else:
        fs, exact = 1.0 / step, bool(exact)
    r = t - (start + k / fs)
    return Clock(fs, float(start), n, float(np.sqrt(np.dot(r, r) / n)),
                 float(max(np.max(r), -np.min(r))), float(np.max(q)), exact)

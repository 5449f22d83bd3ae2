"""ISO 2631-1 whole-body vibration metrics: frequency weightings, a_w, VDV, MTVV, SEAT.

The weightings are the product of four analog sections (ISO 2631-1:1997 Annex A [1]_; the
same parameters are tabulated in ISO 8041-1 [2]_) in the Laplace variable s = j·2πf:

* band-limiting high-pass, 2nd-order Butterworth, f1 = 0.4 Hz:
  H_h = s² / (s² + ω1·s/Q1 + ω1²), Q1 = 1/√2;
* band-limiting low-pass, 2nd-order Butterworth, f2 = 100 Hz:
  H_l = ω2² / (s² + ω2·s/Q2 + ω2²), Q2 = 1/√2;
* acceleration–velocity transition: H_t = (1 + s/ω3) / (1 + s/(Q4·ω4) + s²/ω4²);
* upward step: H_s = (s² + ω5·s/Q5 + ω5²) / (s² + ω6·s/Q6 + ω6²), which tends to 1 at high
  frequency and to (ω5/ω6)² at low frequency (multiplying it once more by (ω6/ω5)², a known
  slip, would give |Wk(4 Hz)| = 1.93 instead of 0.967).

Wd (horizontal, x/y): f3 = f4 = 2 Hz, Q4 = 0.63, no upward step. Wk (vertical, z):
f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91 (docs/model/analysis.md#comfort-metrics).
The reference magnitudes |Wd| = 1.011, 0.890, 0.512, 0.253 at 1, 2, 4, 8 Hz follow.

Time histories are weighted by a causal digital filter (:func:`weighting_sos`) built section
by section with the bilinear transform, each section pre-warped at its own natural frequency,
and run at 1 kHz or faster (slower records are upsampled first, :func:`weight`);
the metrics follow ISO 2631-1 §6 [1]_: weighted rms a_w, the vibration dose value
VDV = (∫a_w⁴ dt)^¼, the maximum transient vibration value MTVV (maximum of the running rms
with a linear 1 s integration window) and the crest factor max|a_w|/a_w. SEAT, the seat
effective amplitude transmissibility of ISO 10326-1 [3]_, is the ratio of the weighted rms
on the seat to that on the platform, in the time domain or from the two PSDs.

References
----------
.. [1] ISO 2631-1:1997, Mechanical vibration and shock — Evaluation of human exposure to
       whole-body vibration — Part 1: General requirements (Annex A; Table 3; §6.3).
.. [2] ISO 8041-1:2017, Human response to vibration — Measuring instrumentation — Part 1
       (Table B.1: weighting parameters).
.. [3] ISO 10326-1:2016, Mechanical vibration — Laboratory method for evaluating vehicle
       seat vibration — Part 1: Basic requirements (SEAT).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pamident.errors import DataError, DataWarning, UsageError, positive_number

__all__ = ["WeightingParams", "WEIGHTINGS", "K_FACTORS", "get_weighting", "k_factor",
           "weighting_response", "weighting_sos", "weight", "weighted_rms", "vdv", "mtvv",
           "crest_factor", "comfort_metrics", "seat", "seat_from_weighted_rms",
           "seat_from_psd", "weighted_rms_rows"]

_BUTTERWORTH_Q = 1.0 / math.sqrt(2.0)

#: A section whose natural frequency is above this fraction of fs is not pre-warped
#: (tan() diverges at Nyquist); plain bilinear is used and accuracy drops above ≈ fs/5.
_PREWARP_LIMIT = 0.4

#: Slowest rate [Hz] :func:`weight` runs the filter at: slower records are upsampled by an
#: integer factor first, because the bilinear compression of the frequency axis makes the
#: filter at the record's own rate read 3 % low at 20 Hz for fs = 200 Hz (13 % at 100 Hz).
_MIN_FILTER_RATE = 1000.0


@dataclass(frozen=True)
class WeightingParams:
    """Parameters of one ISO 2631-1 / ISO 8041 frequency weighting.

    Parameters
    ----------
    name : str
        Symbol, e.g. ``"Wd"``.
    f3 : float
        Zero of the acceleration–velocity transition [Hz] (``inf``: no zero).
    f4 : float
        Pole of the acceleration–velocity transition [Hz].
    q4 : float
        Quality factor of the transition pole pair [-].
    f5 : float
        Zero pair of the upward step [Hz] (``inf`` with ``f6 = inf``: no step).
    q5 : float
        Quality factor of the upward-step zeros [-].
    f6 : float
        Pole pair of the upward step [Hz].
    q6 : float
        Quality factor of the upward-step poles [-].
    f1 : float
        Band-limiting high-pass corner [Hz] (0.4 Hz for the ISO 2631-1 weightings).
    f2 : float
        Band-limiting low-pass corner [Hz] (100 Hz).
    q1 : float
        Quality factor of the high-pass [-] (Butterworth 1/√2).
    q2 : float
        Quality factor of the low-pass [-] (Butterworth 1/√2).
    gain : float
        Overall gain K [-] (1 for Wd and Wk).
    axis : str
        Axes it applies to (information only).
    """

    name: str
    f3: float
    f4: float
    q4: float
    f5: float = math.inf
    q5: float = 1.0
    f6: float = math.inf
    q6: float = 1.0
    f1: float = 0.4
    f2: float = 100.0
    q1: float = _BUTTERWORTH_Q
    q2: float = _BUTTERWORTH_Q
    gain: float = 1.0
    axis: str = ""


#: The principal ISO 2631-1 weightings used here (docs/model/analysis.md#comfort-metrics).
WEIGHTINGS = {
    "Wd": WeightingParams("Wd", f3=2.0, f4=2.0, q4=0.63, axis="x, y (horizontal)"),
    "Wk": WeightingParams("Wk", f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91,
                          axis="z (vertical)"),
}

#: Multiplying factors k of ISO 2631-1 for a seated person (§7.2.3 health, §8.2.2 comfort
#: at the seat surface). The paper's horizontal comfort analysis uses k = 1.
K_FACTORS = {
    "health": {"x": 1.4, "y": 1.4, "z": 1.0},
    "comfort": {"x": 1.0, "y": 1.0, "z": 1.0},
}


def get_weighting(weighting="Wd") -> WeightingParams:
    """Resolve a weighting given by name (``"Wd"``, ``"Wk"``) or as :class:`WeightingParams`.

    Parameters
    ----------
    weighting : str or WeightingParams
        The weighting.
    """
    if isinstance(weighting, WeightingParams):
        return weighting
    try:
        return WEIGHTINGS[str(weighting)]
    except KeyError:
        raise UsageError(
            f"unknown frequency weighting {weighting!r}; choose one of {', '.join(WEIGHTINGS)}"
        ) from None


def k_factor(axis: str, purpose: str = "health") -> float:
    """ISO 2631-1 multiplying factor k for a seated person.

    Parameters
    ----------
    axis : str
        ``"x"``, ``"y"`` or ``"z"``.
    purpose : str
        ``"health"`` (k_x = k_y = 1.4, k_z = 1) or ``"comfort"`` (all 1 at the seat surface).
    """
    try:
        return K_FACTORS[purpose][axis]
    except KeyError:
        raise UsageError(
            f"no k factor for axis {axis!r} and purpose {purpose!r}; axes x, y, z, "
            f"purposes {', '.join(K_FACTORS)}"
        ) from None


def _analog_sections(w: WeightingParams):
    """(b, a, f_warp) per section, polynomials in s, highest power first."""
    w1, w2, w4 = (2 * math.pi * f for f in (w.f1, w.f2, w.f4))
    sections = [
        ([1.0, 0.0, 0.0], [1.0, w1 / w.q1, w1 * w1], w.f1),
        ([0.0, 0.0, w2 * w2], [1.0, w2 / w.q2, w2 * w2], w.f2),
    ]
    # transition (1 + s/ω3)/(1 + s/(Q4 ω4) + s²/ω4²), multiplied through by ω4²
    zero = 0.0 if math.isinf(w.f3) else w4 * w4 / (2 * math.pi * w.f3)
    sections.append(([0.0, zero, w4 * w4], [1.0, w4 / w.q4, w4 * w4], w.f4))
    if not (math.isinf(w.f5) and math.isinf(w.f6)):
        w5, w6 = 2 * math.pi * w.f5, 2 * math.pi * w.f6
        sections.append(([1.0, w5 / w.q5, w5 * w5], [1.0, w6 / w.q6, w6 * w6],
                         math.sqrt(w.f5 * w.f6)))
    return sections


def weighting_response(f, weighting="Wd") -> np.ndarray:
    """Analog frequency response W(j·2πf) of an ISO 2631-1 weighting.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz] (≥ 0).
    weighting : str or WeightingParams
        ``"Wd"`` (horizontal) or ``"Wk"`` (vertical), or custom parameters.

    Returns
    -------
    numpy.ndarray of complex
        The response (same shape as ``f``); ``abs()`` gives the weighting factor.
    """
    w = get_weighting(weighting)
    s = 2j * math.pi * np.asarray(f, dtype=float)
    h = np.full(s.shape, complex(w.gain))
    for b, a, _ in _analog_sections(w):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


@lru_cache(maxsize=64)
def _sos(fs: float, w: WeightingParams) -> np.ndarray:
    from scipy.signal import bilinear

    rows = []
    for b, a, f_warp in _analog_sections(w):
        if f_warp < _PREWARP_LIMIT * fs:
            w0 = 2 * math.pi * f_warp
            c = w0 / math.tan(w0 / (2 * fs))  # s = c (z-1)/(z+1) maps ω0 exactly
        else:
            c = 2 * fs
        bz, az = bilinear(b, a, fs=c / 2)
        bz = np.pad(bz, (3 - len(bz), 0)) if len(bz) < 3 else bz
        az = np.pad(az, (3 - len(az), 0)) if len(az) < 3 else az
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    sos = np.array(rows)
    sos[0, :3] *= w.gain
    return sos


def weighting_sos(fs: float, weighting="Wd") -> np.ndarray:
    """Digital (second-order sections) realisation of a weighting at sampling rate ``fs``.

    Each analog section is mapped by the bilinear transform pre-warped at its own natural
    frequency (0.4 Hz, 100 Hz, f4, and √(f5·f6) for the step), so every corner lands
    exactly where the standard puts it. What remains is the bilinear compression of the
    frequency axis, which grows as (f/fs)². Measured against :func:`weighting_response`
    (Wd and Wk alike): at fs = 1 kHz the magnitude is within 0.13 % and the phase within
    0.6° up to 20 Hz (1.4 % and 1° at 80 Hz); at fs = 2 kHz within 0.03 % up to 20 Hz
    (0.36 % at 80 Hz); at fs = 500 Hz within 0.5 % up to 20 Hz (5.8 % at 80 Hz). Below
    fs = 250 Hz the 100 Hz band limit cannot be pre-warped and the response is poor above
    ≈ fs/5. Seat vibration lies below 20 Hz, so fs ≥ 500 Hz is enough there; :func:`weight`
    therefore upsamples records slower than 1 kHz before filtering.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"``, ``"Wk"`` or custom parameters.

    Returns
    -------
    numpy.ndarray
        Array of shape (n_sections, 6) for :func:`scipy.signal.sosfilt`.
    """
    fs = positive_number(fs, "sampling rate")
    return _sos(fs, get_weighting(weighting)).copy()


def _check_signal(acc, name="acceleration", rows: bool = False) -> np.ndarray:
    x = np.asarray(acc, dtype=float)
    if x.ndim != (2 if rows else 1) and not (rows and x.ndim == 1):
        shape = "2-D array (one record per row) or a 1-D" if rows else "1-D"
        raise DataError(f"{name} must be a {shape} array, got shape {x.shape}")
    if x.shape[-1] < 2:
        raise DataError(f"{name} needs at least 2 samples, got {x.shape[-1]}")
    bad = ~np.isfinite(x)
    if bad.any():
        first = np.unravel_index(int(np.argmax(bad)), x.shape)[-1]
        raise DataError(f"{name} has {int(bad.sum())} non-finite value(s), first at sample "
                        f"{int(first)}; fill or drop them first")
    return x


def weight(acc, fs: float, weighting="Wd") -> np.ndarray:
    """Frequency-weighted acceleration a_w(t) through the causal filter :func:`weighting_sos`.

    The filter starts at rest, as a measuring instrument does (ISO 8041). A record that
    starts abruptly therefore begins with a transient: after a sine at 8 Hz switched on at
    zero, the first peaks of a_w are 40 % above the steady amplitude, which shows in the
    crest factor and MTVV of short records (no padding cures this in general: any prefix
    that is not the true past of the signal has its own transient). Fade records in, or
    discard the first seconds, where it matters.

    A record sampled below 1 kHz is first upsampled by the smallest integer factor that
    reaches 1 kHz (polyphase FIR interpolation, :func:`scipy.signal.resample_poly`), filtered
    there and read back at its own samples: the filter's bilinear frequency warping would
    otherwise make a_w of a 20 Hz tone 3 % low at fs = 200 Hz and 13 % low at 100 Hz; with
    it, tones up to 20 Hz come out within 0.2 % of |W(f)| at any rate from 10 Hz up (what is
    left above 20 Hz is the 1 kHz filter's own warping, e.g. 2 % low at 90 Hz).

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²], uniformly sampled (1-D; :func:`weighted_rms_rows` takes many
        records at once).
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` (x, y) or ``"Wk"`` (z).

    Returns
    -------
    numpy.ndarray
        Weighted acceleration [m/s²], same length as ``acc``.
    """
    return _weight_last_axis(_check_signal(acc), fs, weighting)


def _weight_last_axis(x: np.ndarray, fs: float, weighting) -> np.ndarray:
    """:func:`weight` along the last axis of a checked array (each row as on its own)."""
    from scipy.signal import resample_poly, sosfilt

    fs, w = positive_number(fs, "sampling rate"), get_weighting(weighting)
    up = max(1, math.ceil(_MIN_FILTER_RATE / fs - 1e-9))
    if up == 1:
        return sosfilt(_sos(fs, w), x, axis=-1)
    # a_w has no content above the record's Nyquist frequency, so every up-th sample of the
    # filtered, upsampled signal is a_w at the record's own instants
    fine = resample_poly(x, up, 1, axis=-1, window=_interpolator(up))
    return sosfilt(_sos(fs * up, w), fine, axis=-1)[..., ::up]


@lru_cache(maxsize=16)
def _interpolator(up: int) -> np.ndarray:
    """FIR of the ×``up`` interpolation in :func:`weight` (flat within 0.05 % to 0.45·fs).

    Twice the length and a steeper Kaiser window than :func:`scipy.signal.resample_poly`'s
    default, whose pass band droops by 8 % at 0.45·fs.
    """
    from scipy.signal import firwin

    return firwin(2 * 20 * up + 1, 1.0 / up, window=("kaiser", 6.0))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x)))


def weighted_rms(acc, fs: float, weighting="Wd") -> float:
    """Frequency-weighted rms acceleration a_w [m/s²] (ISO 2631-1 eq. 1).

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²].
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    """
    return _rms(weight(acc, fs, weighting))


def weighted_rms_rows(acc, fs: float, weighting="Wd") -> np.ndarray:
    """a_w [m/s²] of many records of one length, the rows of a 2-D array.

    One filter call for all rows; each row's a_w is, to the last digit, the
    :func:`weighted_rms` it has on its own (the batched simulations rely on it).

    Parameters
    ----------
    acc : array_like, shape (K, n)
        Accelerations [m/s²], one record per row.
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.

    Returns
    -------
    numpy.ndarray, shape (K,)
    """
    x = _check_signal(acc, rows=True)
    aw = _weight_last_axis(x.reshape(-1, x.shape[-1]), fs, weighting)
    return np.array([_rms(np.ascontiguousarray(row)) for row in aw])


def _vdv(aw: np.ndarray, fs: float) -> float:
    # ∑a⁴ as the dot product of the squares: one pass that squares, no power function
    # on every sample (numpy's ** 4 calls pow per element; benchmarks/bench_sweep.py)
    squared = np.square(aw)
    return float((np.dot(squared, squared) / fs) ** 0.25)


def vdv(acc, fs: float, weighting="Wd") -> float:
    """Vibration dose value VDV = (∫ a_w⁴ dt)^¼ [m/s^1.75] (ISO 2631-1 eq. 5).

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²].
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    """
    fs = positive_number(fs, "sampling rate")
    return _vdv(weight(acc, fs, weighting), fs)


def _mtvv(aw: np.ndarray, fs: float, window: float) -> float:
    n = int(round(window * fs))
    if not window > 0 or n < 1:
        raise UsageError(f"MTVV window must be positive and at least one sample, got {window} s")
    if n > aw.size:
        raise DataError(f"record of {aw.size / fs:.3g} s is shorter than the MTVV window of "
                        f"{window:g} s")
    c = np.concatenate([[0.0], np.cumsum(aw * aw)])
    running = (c[n:] - c[:-n]) / n
    # cumulative-sum differences can dip a hair below zero on silent stretches
    return float(np.sqrt(max(float(running.max()), 0.0)))


def mtvv(acc, fs: float, weighting="Wd", window: float = 1.0) -> float:
    """Maximum transient vibration value [m/s²] (ISO 2631-1 eq. 3–4).

    The maximum of the running rms of a_w with linear integration over ``window``
    seconds (τ = 1 s recommended by the standard).

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²].
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    window : float
        Integration time τ [s].
    """
    fs = positive_number(fs, "sampling rate")
    return _mtvv(weight(acc, fs, weighting), fs, window)


def _crest(aw: np.ndarray) -> float:
    rms = _rms(aw)
    return float(np.max(np.abs(aw)) / rms) if rms > 0 else math.nan


def crest_factor(acc, fs: float, weighting="Wd") -> float:
    """Crest factor max|a_w| / a_w of the weighted acceleration [-] (ISO 2631-1 §6.2.1).

    NaN for a signal that is identically zero.

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²].
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    """
    return _crest(weight(acc, fs, weighting))


def comfort_metrics(acc, fs: float, weighting="Wd", *, k: float = 1.0,
                    mtvv_window: float = 1.0) -> dict:
    """All ISO 2631-1 metrics of one acceleration record (the signal is weighted once).

    Parameters
    ----------
    acc : array_like
        Acceleration [m/s²].
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    k : float
        Multiplying factor applied to a_w, VDV and MTVV (ISO 2631-1 §7.2.3: use
        ``k_factor("x")`` = 1.4 for health assessment of horizontal seat vibration;
        1 for comfort, the default).
    mtvv_window : float
        Integration time of the running rms for MTVV [s].

    Returns
    -------
    dict
        ``aw_mps2`` [m/s²], ``vdv`` [m/s^1.75], ``mtvv`` [m/s²] (NaN, with a
        :class:`~pamident.errors.DataWarning`, for a record shorter than ``mtvv_window``),
        ``crest_factor`` [-], ``k``, ``weighting``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 60, 1 / 200)
    >>> m = comfort_metrics(np.sin(2 * np.pi * t), 200.0)   # 1 Hz, 1 m/s² amplitude
    >>> round(m["aw_mps2"], 2)                              # |Wd(1 Hz)| / √2
    0.71
    """
    fs = positive_number(fs, "sampling rate")
    w = get_weighting(weighting)
    aw = weight(acc, fs, w)
    if mtvv_window > 0 and int(round(mtvv_window * fs)) > aw.size:
        # one metric undefined is no reason to refuse the others
        warnings.warn(f"record of {aw.size / fs:.3g} s is shorter than the {mtvv_window:g} s "
                      f"MTVV window: MTVV not computed", DataWarning, stacklevel=1)
        mtvv_value = math.nan
    else:
        mtvv_value = k * _mtvv(aw, fs, mtvv_window)
    return {
        "aw_mps2": k * _rms(aw),
        "vdv": k * _vdv(aw, fs),
        "mtvv": mtvv_value,
        "crest_factor": _crest(aw),
        "k": float(k),
        "weighting": w.name,
    }


def seat(platform_acc, body_acc, fs: float, weighting="Wd") -> float:
    """SEAT in the time domain: a_w(seat) / a_w(platform) [-] (ISO 10326-1).

    Parameters
    ----------
    platform_acc : array_like
        Platform (floor) acceleration [m/s²].
    body_acc : array_like
        Seat/body acceleration [m/s²], same sampling.
    fs : float
        Sampling rate [Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    """
    return seat_from_weighted_rms(weighted_rms(platform_acc, fs, weighting),
                                  weighted_rms(body_acc, fs, weighting))


def seat_from_weighted_rms(aw_platform: float, aw_body: float) -> float:
    """SEAT from two weighted rms values [-]; raises :class:`~pamident.errors.DataError` if the platform is still.

    Parameters
    ----------
    aw_platform : float
        Weighted rms of the platform [m/s²].
    aw_body : float
        Weighted rms of the body/seat [m/s²].
    """
    if not aw_platform > 0:
        raise DataError("platform weighted rms is zero: SEAT is undefined")
    return float(aw_body / aw_platform)


def seat_from_psd(f, g_platform, g_body, weighting="Wd") -> float:
    """SEAT from PSDs: sqrt(∫ G_body·|W|² df / ∫ G_platform·|W|² df) [-].

    Parameters
    ----------
    f : array_like
        Frequencies [Hz], increasing.
    g_platform : array_like
        Platform acceleration PSD [(m/s²)²/Hz].
    g_body : array_like
        Body/seat acceleration PSD [(m/s²)²/Hz].
    weighting : str or WeightingParams
        ``"Wd"`` or ``"Wk"``.
    """
    f = np.asarray(f, dtype=float)
    w2 = np.abs(weighting_response(f, weighting)) ** 2
    num = np.trapezoid(np.asarray(g_body, dtype=float) * w2, f)
    den = np.trapezoid(np.asarray(g_platform, dtype=float) * w2, f)
    if not den > 0:
        raise DataError("weighted platform PSD integrates to zero: SEAT is undefined")
    return float(np.sqrt(num / den))

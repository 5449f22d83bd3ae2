"""ISO 7096 input spectral classes EM1–EM9 as data: filters, the class table, bands.

ISO 7096 [1]_ defines each input spectral class by a target acceleration PSD

    G(f) = G0 · |H_HP(f)|² · |H_LP(f)|²

with analog Butterworth high- and low-pass filters (:func:`butterworth_gain2`), and by an
rms target measured through a band-pass (the *measuring band*). The table
:data:`CLASSES` keeps the values as the public HVLab toolbox implements them [2]_
(``hvtestspectrum.m`` for the PSDs, ``hvtestsignal.m`` for the rms targets and measuring
bands); an independent transcription of ``hvtestspectrum.m`` agrees row by row (HVLab's
time-domain generator builds the order-1 low-pass of EM5 as a second-order section with a
zero at its pole and Q = 0.5, which reduces to the same first-order magnitude). The standard's own table is not
public and could not be checked directly. The paper [3]_ uses EM3, EM5 and EM6 in the
horizontal direction, band-limited to 0.5–5, 0.5–12.5 and 0.5–20 Hz (:data:`PAPER_BANDS`),
at a level it does not state: the rms targets here are the standard's, for *vertical*
input, and :data:`HORIZONTAL_LEVELS` holds the factor on them with which each of the
paper's classes is applied to the seat horizontally, inferred from the paper's text
(:func:`horizontal_level`, docs/model/calibration.md).

Records of a class are synthesised by :func:`pamident.signals.excitation.synthesize`
(every name here is also importable from :mod:`pamident.signals.excitation`).

References
----------
.. [1] ISO 7096:2020, Earth-moving machinery — Laboratory evaluation of operator seat
   vibration (input spectral classes; tolerance of the input PSD).
.. [2] C. Lewis, HVLab HRV Toolbox, ISVR, University of Southampton: ``hvtestspectrum.m``
   (issue 1.1, 2009) and ``hvtestsignal.m`` (issue 2.1, 2010).
.. [3] I. Maciejewski, S. Pecolt, A. Błażejewski, T. Krzyzynski, S. Glowinski,
   "Controller of Pneumatic Muscles Implemented in Active Seat Suspension",
   Appl. Sci. 2024, 14(14), 6385, doi:10.3390/app14146385 — §4 and Fig. 13.
"""

from __future__ import annotations

import itertools
import math
import operator
from dataclasses import asdict, dataclass

import numpy as np

from pamident.errors import UsageError

__all__ = ["ExcitationClass", "CLASSES", "PAPER_BANDS", "HORIZONTAL_LEVELS",
           "HORIZONTAL_LEVEL_SOURCE", "DEFAULT_BAND_LO", "DEFAULT_BAND_FRACTION",
           "PSD_TOLERANCE", "butterworth_q", "butterworth_gain2", "get_class", "resolve_band",
           "horizontal_level"]

#: Q of the second-order sections of the analog Butterworth filters, as HVLab [2] lists
#: them (rounded to 3–4 digits; other orders are computed exactly).
_BUTTERWORTH_Q = {2: (0.7071,), 4: (0.541, 1.306), 8: (0.510, 0.601, 0.900, 2.563)}

#: Order of the measuring band-pass: an 8-pole high-pass and an 8-pole low-pass [2].
_MEASURING_ORDER = 8

#: Lower edge of the measuring band [Hz], and its upper edge for classes whose low-pass is
#: of order 4 or more / of order 1–2 [2].
_MEASURING_LO = 0.89
_MEASURING_HI_STEEP = 11.22
_MEASURING_HI_GENTLE = 17.78

#: Default band of the classes the paper does not use: from 0.5 Hz (the paper's lower
#: edge for all three of its signals) to where G falls below this fraction of its maximum.
DEFAULT_BAND_LO = 0.5
DEFAULT_BAND_FRACTION = 0.01

#: Tolerance of the input PSD: G ± this fraction of max(G) [1, 2].
PSD_TOLERANCE = 0.1


def butterworth_q(order: int) -> tuple[float, ...]:
    """Quality factors of the second-order sections of an analog Butterworth filter.

    Parameters
    ----------
    order : int
        Filter order (≥ 1). An odd order adds one first-order section, which has no Q.

    Returns
    -------
    tuple of float
        One Q [-] per second-order section. Orders 2, 4 and 8 return the rounded values of
        HVLab uses [2]; other orders the exact
        Q_k = 1 / (2·sin((2k − 1)·π / (2n))).
    """
    order = operator.index(order)
    if order < 1:
        raise UsageError(f"Butterworth order must be at least 1, got {order}")
    if order in _BUTTERWORTH_Q:
        return _BUTTERWORTH_Q[order]
    return tuple(1.0 / (2.0 * math.sin((2 * k - 1) * math.pi / (2 * order)))
                 for k in range(1, order // 2 + 1))


def butterworth_gain2(f, order: int, fc: float, kind: str) -> np.ndarray:
    """Squared magnitude of an analog Butterworth filter built from its sections.

    Parameters
    ----------
    f : array_like
        Frequency [Hz].
    order : int
        Filter order; second-order sections with the Q of :func:`butterworth_q`, plus one
        first-order section when the order is odd (the EM5 low-pass is of order 1).
    fc : float
        Cut-off frequency [Hz].
    kind : {"low", "high"}
        Low-pass or high-pass.

    Returns
    -------
    numpy.ndarray
        |H(j·2πf)|² [-], same shape as ``f``.
    """
    if kind not in ("low", "high"):
        raise UsageError(f"filter kind must be 'low' or 'high', got {kind!r}")
    x2 = (np.asarray(f, dtype=float) / float(fc)) ** 2
    # the section gains in real arithmetic: |s²+ω s/Q+ω²|² = ω⁴·((1−x²)² + x²/Q²)
    gain = np.ones_like(x2)
    for q in butterworth_q(order):
        den = (1.0 - x2) ** 2 + x2 / (q * q)
        gain = gain * ((x2 * x2) / den if kind == "high" else 1.0 / den)
    if order % 2:
        gain = gain * (x2 / (1.0 + x2) if kind == "high" else 1.0 / (1.0 + x2))
    return gain


@dataclass(frozen=True)
class ExcitationClass:
    """One ISO 7096 input spectral class (one row of the table of [1], [2]), kept as data.

    Parameters
    ----------
    name : str
        Class name (``"EM1"`` … ``"EM9"``).
    machines : str
        The machines the class stands for.
    hp_order : int
        Order of the Butterworth high-pass.
    hp_fc : float
        Cut-off of the high-pass [Hz].
    lp_order : int
        Order of the Butterworth low-pass.
    lp_fc : float
        Cut-off of the low-pass [Hz].
    g0 : float
        PSD level G0 [(m/s²)²/Hz].
    rms_target : float
        Target rms acceleration through the measuring band [m/s²].
    confirmed : bool
        True when the paper confirms the machine name (EM3, EM5, EM6); the others come
        from the HVLab toolbox and the list of machines in the standard's scope only.

    Notes
    -----
    The rms target and G0 are independent columns of the table. For eight classes the
    rms that G0 implies through the measuring band agrees with the target within 0.4 %;
    EM7 does not: its G0 = 9.25 gives 2.255 m/s², not 2.36 (:meth:`computed_rms`). In the
    HVLab toolbox the EM7 PSD is identical, filter for filter and in G0, to that of the
    agricultural class ``ag1`` (ISO 5007), whose rms target is 2.26 m/s²; the EM7 G0 is
    probably a copy of it, and G0 ≈ 10.1 would be consistent with 2.36 m/s². The table is
    kept as published; synthesis scales to the rms target by default (``level="rms"``).
    """

    name: str
    machines: str
    hp_order: int
    hp_fc: float
    lp_order: int
    lp_fc: float
    g0: float
    rms_target: float
    confirmed: bool

    def psd(self, f) -> np.ndarray:
        """Target PSD G(f) of the class, full band [(m/s²)²/Hz].

        Parameters
        ----------
        f : array_like
            Frequency [Hz] (≥ 0).
        """
        f = np.asarray(f, dtype=float)
        return (self.g0 * butterworth_gain2(f, self.hp_order, self.hp_fc, "high")
                * butterworth_gain2(f, self.lp_order, self.lp_fc, "low"))

    def measuring_band(self) -> tuple[float, float]:
        """Band [Hz] of the 8-pole band-pass through which the rms target is measured.

        0.89–11.22 Hz for classes with a low-pass of order 4 or more, 0.89–17.78 Hz for
        the others (the rule of HVLab's ``hvtestsignal.m`` [2]).
        """
        hi = _MEASURING_HI_STEEP if self.lp_order >= 4 else _MEASURING_HI_GENTLE
        return (_MEASURING_LO, hi)

    def measuring_gain2(self, f) -> np.ndarray:
        """Squared magnitude of the measuring band-pass at ``f`` [Hz] [-]."""
        lo, hi = self.measuring_band()
        return (butterworth_gain2(f, _MEASURING_ORDER, lo, "high")
                * butterworth_gain2(f, _MEASURING_ORDER, hi, "low"))

    def peak(self) -> tuple[float, float]:
        """Frequency [Hz] and value [(m/s²)²/Hz] of the maximum of G."""
        from scipy.optimize import minimize_scalar

        # the filters are unimodal in log f between the cut-offs, so a bounded search on a
        # bracket found by a coarse grid is enough
        grid = np.geomspace(0.1, 200.0, 2001)
        i = int(np.argmax(self.psd(grid)))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        res = minimize_scalar(lambda lf: -float(self.psd(math.exp(lf))),
                              bounds=(math.log(lo), math.log(hi)), method="bounded",
                              options={"xatol": 1e-10})
        f_peak = math.exp(res.x)
        return f_peak, float(self.psd(f_peak))

    def default_band(self) -> tuple[float, float]:
        """Band [Hz] used when none is given.

        The paper's band for EM3, EM5 and EM6 (:data:`PAPER_BANDS`); for the other classes
        from 0.5 Hz to where G falls below 1 % of its maximum above the peak, rounded up to
        0.5 Hz and capped at the measuring band's upper edge. The paper defines no band for
        them; this rule keeps ≥ 99.9 % of the rms while bounding the stroke.
        """
        if self.name in PAPER_BANDS:
            return PAPER_BANDS[self.name]
        from scipy.optimize import brentq

        f_peak, g_max = self.peak()
        level = DEFAULT_BAND_FRACTION * g_max
        f_top = f_peak
        while self.psd(f_top) > level:
            f_top *= 2.0
        f_cross = brentq(lambda f: float(self.psd(f)) - level, f_peak, f_top, xtol=1e-9)
        hi = min(math.ceil(f_cross * 2.0) / 2.0, self.measuring_band()[1])
        return (DEFAULT_BAND_LO, hi)

    def computed_rms(self, band=None) -> float:
        """Rms acceleration [m/s²] that G0 implies through the measuring band.

        Parameters
        ----------
        band : tuple of float, optional
            Restrict G to ``(lo, hi)`` [Hz] first (a band-limited signal); default the
            full band, which is what the table's rms target refers to.
        """
        from scipy.integrate import quad

        lo, hi = (0.0, 20.0 * self.measuring_band()[1]) if band is None else band
        breaks = sorted(p for p in (self.hp_fc, self.lp_fc, *self.measuring_band())
                        if lo < p < hi)
        edges = [lo, *breaks, hi]
        total = 0.0
        for a, b in itertools.pairwise(edges):
            value, _ = quad(lambda f: float(self.psd(f) * self.measuring_gain2(f)), a, b,
                            limit=200, epsabs=0.0, epsrel=1e-10)
            total += value
        return math.sqrt(total)

    def to_dict(self) -> dict:
        """The row as a JSON-ready dict (units: Hz, (m/s²)²/Hz, m/s²)."""
        return asdict(self)


def _row(name, machines, hp, lp, g0, rms, confirmed):
    return ExcitationClass(name, machines, hp[0], hp[1], lp[0], lp[1], g0, rms, confirmed)


#: The nine ISO 7096 input spectral classes (values as in HVLab [2]).
CLASSES: dict[str, ExcitationClass] = {c.name: c for c in (
    _row("EM1", "articulated dumpers", (4, 1.5), (4, 2.5), 2.82, 1.71, False),
    _row("EM2", "scrapers", (4, 1.5), (4, 3.0), 2.72, 2.05, False),
    _row("EM3", "wheel loaders > 4500 kg", (4, 1.5), (4, 3.0), 1.93, 1.73, True),
    _row("EM4", "graders", (4, 1.5), (4, 3.0), 0.60, 0.96, False),
    _row("EM5", "wheel dozers", (4, 1.5), (1, 3.5), 1.11, 1.94, True),
    _row("EM6", "crawler dozers / loaders", (2, 6.5), (2, 9.0), 0.79, 1.65, True),
    _row("EM7", "compact loaders", (8, 3.0), (8, 3.5), 9.25, 2.36, False),
    _row("EM8", "compact dumpers", (4, 3.0), (2, 3.0), 1.45, 1.05, False),
    _row("EM9", "skid-steer loaders", (4, 3.5), (2, 4.0), 2.10, 1.63, False),
)}

#: Bands [Hz] to which the paper limits its three signals (§4, Fig. 13 and 15).
PAPER_BANDS = {"EM3": (0.5, 5.0), "EM5": (0.5, 12.5), "EM6": (0.5, 20.0)}

#: Factor on the ISO 7096 (vertical) rms target with which each of the paper's classes is
#: applied to the seat horizontally [-]. Inferred from the paper's text: the calibration
#: of docs/model/calibration.md (optimum 0.6239, 0.5300, 0.5818, rounded), which keeps the
#: paper's ranking of input power (EM3 the highest, EM6 the lowest). Classes the paper does
#: not use are applied at their ISO level (factor 1).
HORIZONTAL_LEVELS = {"EM3": 0.624, "EM5": 0.53, "EM6": 0.582}
#: Where :data:`HORIZONTAL_LEVELS` come from, as recorded in the JSON of ``pamident simulate``.
HORIZONTAL_LEVEL_SOURCE = "horizontal level inferred from the paper's text (docs/model/calibration.md)"


def horizontal_level(name) -> float:
    """Factor on a class's ISO rms target with which it is applied to the seat horizontally [-].

    ISO 7096 states its rms targets for vertical vibration; the paper applies EM3, EM5 and
    EM6 horizontally and gives no level. ``pamident simulate --excitation CLASS`` (and
    :func:`pamident.paper.experiment.paper_simulations`) apply this factor unless a scale is given,
    while ``pamident excite`` keeps the ISO rms.

    Parameters
    ----------
    name : str or ExcitationClass
        The class.

    Returns
    -------
    float
        :data:`HORIZONTAL_LEVELS` of the class, 1 for a class the paper does not use.

    Examples
    --------
    >>> horizontal_level("EM3"), horizontal_level("em1")
    (0.624, 1.0)
    """
    return float(HORIZONTAL_LEVELS.get(get_class(name).name, 1.0))


def get_class(name) -> ExcitationClass:
    """The :class:`ExcitationClass` called ``name`` (case-insensitive).

    Parameters
    ----------
    name : str or ExcitationClass
        A class name such as ``"EM5"``, or a class (returned as is, so that custom classes
        built by the caller go through the same code).
    """
    if isinstance(name, ExcitationClass):
        return name
    key = str(name).strip().upper()
    if key not in CLASSES:
        raise UsageError(f"unknown excitation class {name!r}; choose one of "
                         f"{', '.join(CLASSES)}")
    return CLASSES[key]


def resolve_band(name, band=None, fs: float | None = None) -> tuple[float, float]:
    """Check a band or pick the class's default one.

    Parameters
    ----------
    name : str or ExcitationClass
        The class (its :meth:`~ExcitationClass.default_band` is used when ``band`` is None).
    band : tuple of float, optional
        ``(lo, hi)`` [Hz] with 0 < lo < hi.
    fs : float, optional
        Sampling rate [Hz]; when given, hi must lie below fs/2.

    Returns
    -------
    tuple of float
        ``(lo, hi)`` [Hz].
    """
    cls = get_class(name)
    if band is None:
        lo, hi = cls.default_band()
    else:
        try:
            lo, hi = (float(v) for v in band)
        except (TypeError, ValueError):
            raise UsageError(f"band must be two numbers LO HI in Hz, got {band!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise UsageError(f"band edges must be finite, got {lo:g}–{hi:g} Hz")
        if lo <= 0:
            raise UsageError(f"band lower edge must be > 0 Hz (the stroke is unbounded "
                             f"otherwise), got {lo:g} Hz")
        if lo >= hi:
            raise UsageError(f"band lower edge {lo:g} Hz must be below its upper edge "
                             f"{hi:g} Hz")
    if fs is not None and hi >= fs / 2:
        raise UsageError(f"band upper edge {hi:g} Hz must be below fs/2 = {fs / 2:g} Hz; "
                         f"raise the sampling rate or lower the band")
    return (lo, hi)

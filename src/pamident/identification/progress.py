"""Progress of long fits: the callback a fit calls, and how one part maps onto the whole.

A fit that takes seconds (``pamident fit --model auto`` fits six models, each from several
starts) reports how far it is through a *progress callback*
``progress(fraction, label)``: ``fraction`` of the whole work done, from 0 to 1 and never
decreasing, and ``label`` the step in words (``"weibull: start 3 of 5"``). The library
never prints; the command line turns the calls into a line on standard error
(``pamident.cli.progress``). A fit made of parts hands each part :func:`span`, which
maps the part's own 0–1 onto its share of the whole.

Examples
--------
>>> seen = []
>>> part = span(lambda f, label: seen.append((round(f, 2), label)), 0.5, 1.0, "weibull")
>>> part(0.5, "start 1 of 2")
>>> seen
[(0.75, 'weibull: start 1 of 2')]
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Progress", "span", "step"]

#: ``progress(fraction, label)``: fraction of the whole done [0–1] and the step in words.
Progress = Callable[[float, str], None]


def span(progress: Progress | None, start: float, stop: float,
         prefix: str = "") -> Progress | None:
    """The callback of a part of the work that runs from ``start`` to ``stop`` of the whole.

    Parameters
    ----------
    progress : callable or None
        The whole's callback (``None``: no progress wanted, and ``None`` is returned).
    start, stop : float
        Share of the whole at which the part begins and ends [0–1].
    prefix : str
        Put before the part's labels (``"weibull"`` gives ``"weibull: ..."``).

    Returns
    -------
    callable or None
        ``part(fraction, label)`` with the part's own fraction [0–1].
    """
    if progress is None:
        return None

    def part(fraction: float, label: str) -> None:
        f = min(max(float(fraction), 0.0), 1.0)
        progress(start + f * (stop - start), f"{prefix}: {label}" if prefix else label)

    return part


def step(progress: Progress | None, fraction: float, label: str) -> None:
    """Call ``progress(fraction, label)`` if there is a callback.

    Parameters
    ----------
    progress : callable or None
        The callback.
    fraction : float
        Fraction done [0–1].
    label : str
        The step in words.
    """
    if progress is not None:
        progress(fraction, label)

"""numba's ``numba_extensions`` entry point: registers pamident's scalar helpers.

numba calls :func:`init` once, before it compiles anything in a process, so that code
compiled anywhere (``numba.njit(passive_force_scalar)``) can call the helpers of
:mod:`pamident.seat.passive` without pamident importing numba itself at import time.
"""

from __future__ import annotations

__all__ = ["init"]


def init() -> None:
    """Register the scalar helpers of :mod:`pamident.seat.passive` with numba."""
    from pamident.seat.passive import register_numba

    register_numba()

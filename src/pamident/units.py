"""Physical constants and unit factors shared by every module (SI inside the library)."""

from __future__ import annotations

__all__ = ["P_ATM", "BAR", "MM"]

#: Atmospheric pressure [Pa].
P_ATM = 101325.0
#: Pascal per bar.
BAR = 1e5
#: Metres per millimetre.
MM = 1e-3

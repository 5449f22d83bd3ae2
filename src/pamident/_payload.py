"""Helpers for writing and reading the JSON body of a result (``_payload``/``_from_payload``).

JSON has no NaN, no complex numbers and no arrays: :func:`pamident.io.outputs.to_json_text`
writes NaN as ``null`` and arrays as lists, so reading a result back needs the inverse of
both, and a clear error when a key is missing. Shared by the result classes of
:mod:`pamident.signals` and :mod:`pamident.seat` (see :mod:`pamident.results`).
"""

from __future__ import annotations

import contextlib
import math
from typing import Any

import numpy as np

from pamident.errors import DataError

__all__ = ["as_array", "as_float", "as_complex", "nan_for_none", "with_provenance", "reading"]


def as_array(values, dtype=float) -> np.ndarray:
    """A JSON list back as an array (``null`` → NaN for floats).

    Parameters
    ----------
    values : list
        What the JSON held.
    dtype : numpy dtype
        Element type (``float``, ``bool`` ...).
    """
    return np.asarray(values, dtype=dtype)


def as_float(value) -> float:
    """A JSON number back as a float (``null`` → NaN).

    Parameters
    ----------
    value : float or None
        What the JSON held.
    """
    return math.nan if value is None else float(value)


def as_complex(real, imag) -> np.ndarray:
    """A complex array from its parts, exactly (``re + 1j*im`` would turn a NaN in one part
    into NaN in both).

    Parameters
    ----------
    real, imag : list or array_like
        Real and imaginary parts (``null`` → NaN).
    """
    out = np.empty(np.shape(real), dtype=complex)
    out.real, out.imag = as_array(real), as_array(imag)
    return out


def nan_for_none(obj: Any) -> Any:
    """Copy of a JSON tree with every ``null`` replaced by NaN (numbers written as NaN).

    Parameters
    ----------
    obj : dict, list or scalar
        A JSON tree whose nulls all stand for NaN.
    """
    if obj is None:
        return math.nan
    if isinstance(obj, dict):
        return {k: nan_for_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [nan_for_none(v) for v in obj]
    return obj


def with_provenance(result, provenance):
    """Attach what produced ``result`` (frozen dataclasses too) and return the result.

    Parameters
    ----------
    result : pamident.results.Result
        The result.
    provenance : pamident.results.Provenance
        What produced it.
    """
    object.__setattr__(result, "_provenance", provenance)
    return result


@contextlib.contextmanager
def reading(kind: str):
    """Context in which a missing or malformed key of a result file becomes a DataError.

    Parameters
    ----------
    kind : str
        The result kind, for the message.
    """
    try:
        yield
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        raise DataError(f"not a complete {kind} result: missing or bad {exc}") from None

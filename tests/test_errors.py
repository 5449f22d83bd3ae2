"""The validators behind the parameter sets (ParamSpec.validate) and positive_number."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from pamident.errors import UsageError
from pamident.params import ParamSet, param


def _thing(positive):
    """A two-parameter set with ``a``/``b`` > 0 where ``positive`` names them (True: both)."""
    strict = {"a", "b"} if positive is True else set(positive)

    @dataclass(frozen=True)
    class Thing(ParamSet):
        what = "thing"
        a: object = param(1.0, min=0.0, strict="a" in strict)
        b: object = param(0.0 if "b" not in strict else 1.0, min=0.0, strict="b" in strict)

    return Thing


@pytest.mark.parametrize("a, b, positive, message", [
    (math.nan, 0.0, (), "a must be a finite number ≥ 0, got nan"),
    (1.0, -1e-9, (), "b must be a finite number ≥ 0"),
    (True, 0.0, (), "a must be a finite number"),          # a bool is not a number here
    ("1", 0.0, (), "a must be a finite number"),
    (1.0, 0.0, ("b",), "b must be a positive number, got 0.0"),
    (-2.0, 1.0, True, "a must be a positive number, got -2.0"),
])
def test_refused(a, b, positive, message):
    with pytest.raises(UsageError, match=message.replace("(", r"\(")):
        _thing(positive)(a, b)


@pytest.mark.parametrize("a, b", [(1.0, 0.0), (np.float32(2.5), 3), (np.int64(1), np.float64(0.0))])
def test_accepted(a, b):
    thing = _thing(("a",))(a, b)
    assert (thing.a, thing.b) == (float(a), float(b))
    assert type(thing.a) is float and type(thing.b) is float   # coerced to plain floats


def test_only_the_declared_parameters_are_checked():
    @dataclass(frozen=True)
    class Thing(ParamSet):
        a: float = param(1.0, min=0.0)
        b: float = math.inf            # a plain field, no spec: not validated

    assert Thing().b == math.inf


@pytest.mark.parametrize("value, message", [
    ("abc", "rate must be a number, got 'abc'"),
    (None, "rate must be a number, got None"),
    (0.0, "rate must be a finite number > 0, got 0.0"),
    (-3, "rate must be a finite number > 0, got -3"),
    (math.inf, "rate must be a finite number > 0, got inf"),
    (math.nan, "rate must be a finite number > 0, got nan"),
])
def test_positive_number_refuses(value, message):
    from pamident.errors import positive_number

    with pytest.raises(UsageError, match=message):
        positive_number(value, "rate")


def test_positive_number_converts():
    from pamident.errors import positive_number

    assert positive_number("2.5", "x") == 2.5 and positive_number(np.int64(3), "x") == 3.0

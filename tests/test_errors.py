"""check_numbers: the one validator behind the parameter dataclasses."""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from pamident.errors import UsageError, check_numbers


@dataclass
class _P:
    a: object = 1.0
    b: object = 0.0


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
        check_numbers(_P(a, b), "thing", positive=positive)


@pytest.mark.parametrize("a, b", [(1.0, 0.0), (np.float32(2.5), 3), (np.int64(1), np.float64(0.0))])
def test_accepted(a, b):
    check_numbers(_P(a, b), "thing", positive=("a",))


def test_only_the_named_attributes_are_checked():
    check_numbers(_P(1.0, math.inf), "thing", names=["a"])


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

"""Passive sub-system law: the scalar (numba) and vectorised forms agree; physics signs."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import UsageError
from pamident.seat.passive import (
    PassiveParams,
    bumper_force,
    load_cell_force,
    passive_force,
    passive_force_scalar,
)

P = PassiveParams()
z_st = st.floats(-0.04, 0.04, allow_nan=False)
v_st = st.floats(-1.0, 1.0, allow_nan=False)


@given(z_st, v_st)
def test_scalar_equals_vectorised(z, v):
    assert passive_force_scalar(z, v, *P.force_args()) == pytest.approx(
        float(passive_force(z, v, P)), rel=1e-12, abs=1e-9)


@given(z_st, v_st)
def test_odd_symmetry(z, v):
    assert float(passive_force(-z, -v, P)) == pytest.approx(-float(passive_force(z, v, P)), abs=1e-9)


def test_bumper_only_beyond_free_stroke():
    z = np.array([-0.025, -0.018, 0.0, 0.017, 0.02])
    fb = bumper_force(z, 0.0, P)
    law = lambda d: P.kb * d + P.kb3 * d**3  # noqa: E731 - the progressive buffer law
    np.testing.assert_allclose(fb, [law(0.007), 0.0, 0.0, 0.0, -law(0.002)])
    assert P.kb3 > 0   # the default buffers are progressive (inferred, docs/model/calibration.md)


def test_static_spring_and_friction_levels():
    # quasi-static, inside the free stroke: load cell = kc*z ± Fd0 by direction
    z = 0.01
    up = float(load_cell_force(z, +1.0, P))
    down = float(load_cell_force(z, -1.0, P))
    assert up - down == pytest.approx(2 * P.fd0, rel=1e-6)
    assert 0.5 * (up + down) == pytest.approx(P.kc * z)


def test_numba_compiles_the_same_law():
    numba = pytest.importorskip("numba")
    f = numba.njit(passive_force_scalar)
    for z, v in [(0.03, -0.2), (-0.019, 0.05), (0.001, 0.0)]:
        assert f(z, v, *P.force_args()) == pytest.approx(passive_force_scalar(z, v, *P.force_args()))


@pytest.mark.parametrize("kw", [{"m1": 0.0}, {"kc": -1.0}, {"v0": float("nan")}])
def test_bad_params(kw):
    with pytest.raises(UsageError):
        PassiveParams(**kw)

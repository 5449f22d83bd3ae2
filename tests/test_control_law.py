"""Desired force (Eq. 2-3), its split between the muscles, and the inverse muscle model."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pamident.errors import UsageError
from pamident.muscle.models import Muscle
from pamident.seat.control_law import ControlGains, command_pressures, desired_force, split_force
from pamident.seat.mounting import Mounting
from pamident.units import BAR

M = Muscle()
force_st = st.floats(-2000.0, 2000.0, allow_nan=False)
z_st = st.floats(-0.018, 0.018, allow_nan=False)


def test_paper_gains_and_formula():
    g = ControlGains()
    assert (g.ka1, g.ka2) == (600.0, 900.0)
    # F* = -ka1*v - ka2*z at two hand-computed points
    assert float(desired_force(0.1, 0.0)) == pytest.approx(-60.0)
    assert float(desired_force(0.0, -0.01)) == pytest.approx(9.0)


@given(st.floats(-1, 1), st.floats(-0.05, 0.05), st.floats(-1, 1), st.floats(-0.05, 0.05))
def test_desired_force_is_linear_and_opposes_motion(v1, z1, v2, z2):
    g = ControlGains(ka1=600.0, ka2=900.0)
    total = desired_force(v1 + v2, z1 + z2, g)
    assert float(total) == pytest.approx(float(desired_force(v1, z1, g) + desired_force(v2, z2, g)),
                                         abs=1e-9)
    # the demand never adds energy: it has the opposite sign of ka1*v + ka2*z
    assert float(desired_force(v1, z1, g)) * (600.0 * v1 + 900.0 * z1) <= 1e-12


@given(force_st)
def test_split_is_exact_and_single_sided(f):
    s = split_force(f)
    assert float(s.fax1) >= 0 and float(s.fax2) >= 0
    assert float(s.fax1) * float(s.fax2) == 0.0
    assert float(s.fax1 - s.fax2) == f


@given(st.floats(0.0, 400.0), z_st)
def test_inverse_model_produces_the_demanded_tension(f, z):
    cmd = command_pressures(f, 0.0, z, M)
    l1, _ = Mounting().lengths(M, z)      # the inverse uses the seat's (default) mounting
    achieved = float(M.force(cmd.p1, l1))
    if cmd.saturated[0]:  # more than 8 bar needed: the muscle gives its most, which is less
        assert float(cmd.p1) == M.geometry.p_max and achieved < f
    else:
        assert achieved == pytest.approx(f, rel=1e-9, abs=1e-9)
    assert float(cmd.p2) == M.geometry.p0  # the other muscle stays at the set level


def test_zero_demand_is_the_set_level_and_saturation_is_flagged():
    cmd = command_pressures([0.0, 1e5], [0.0, 0.0], 0.0, M)
    np.testing.assert_allclose(cmd.p1, [M.geometry.p0, M.geometry.p0 + 8 * BAR])
    assert cmd.saturated[:, 0].tolist() == [False, True]


def test_pull_below_maximum_contraction_is_infeasible():
    z = 0.07  # l1 = lm0 - z = 0.18 m < eta_m*lm0 = 0.1875 m
    cmd = command_pressures(50.0, 0.0, z, M)
    assert bool(cmd.infeasible[0]) and not bool(cmd.infeasible[1])


@pytest.mark.parametrize("kw", [{"ka1": -1.0}, {"ka2": float("nan")}])
def test_bad_gains(kw):
    with pytest.raises(UsageError):
        ControlGains(**kw)

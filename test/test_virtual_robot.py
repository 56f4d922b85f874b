"""Definition 2 and VR tracking control (eqs. 6-10)."""

import math

import numpy as np
import pytest

from formation_ros.core.kinematics import rk4_step
from formation_ros.core.virtual_robot import (SingularClearanceError, check_clearance,
                                              formation_error, virtual_robot_pose,
                                              virtual_robot_rates, vr_input_matrix,
                                              vr_tracking_control)


@pytest.mark.parametrize('r,l', [(6.0, 6.0), (-6.0, 6.0), (3.0, -8.0)])
@pytest.mark.parametrize('theta', [0.0, 1.1, -2.5])
def test_vr_kinematics_match_a_finite_difference_of_eq6(r, l, theta):
    pose, u, h = (1.0, 2.0, theta), (1.3, -0.7), 1e-6
    plus = virtual_robot_pose(rk4_step(pose, u, h), r, l)
    minus = virtual_robot_pose(rk4_step(pose, (-u[0], -u[1]), h), r, l)
    fd = [(a - b) / (2 * h) for a, b in zip(plus, minus)]
    np.testing.assert_allclose(virtual_robot_rates(pose, u, r, l), fd, atol=1e-6)


@pytest.mark.parametrize('theta', np.linspace(-3, 3, 7))
@pytest.mark.parametrize('r,l', [(6.0, 6.0), (-2.0, 0.5), (1.0, -3.0)])
def test_det_Bv_equals_l(theta, r, l):
    assert np.linalg.det(np.array(vr_input_matrix(theta, r, l))) == pytest.approx(l, abs=1e-12)


def test_l_zero_is_refused():
    with pytest.raises(SingularClearanceError, match='l = 0'):
        check_clearance(6.0, 0.0, 'follower1.clearance')


def test_formation_error_decays_exponentially_at_rate_lambda():
    # eq. (10): z_e(t) = exp(-lambda t) z_e(0), component by component
    gain, r, l, dt = (2.0, 3.5), -6.0, 6.0, 1e-4
    ref, follower = (0.0, 0.0, math.pi / 2), (10.0, 2.0, 3 * math.pi / 4)
    z0 = formation_error(follower, ref, r, l)
    for k in range(10000):
        v_r = 5.0
        u = vr_tracking_control(follower, ref, v_r, r, l, gain)
        follower = rk4_step(follower, u, dt)
        ref = rk4_step(ref, (v_r, 0.0), dt)
    z = formation_error(follower, ref, r, l)
    expected = [z0[0] * math.exp(-gain[0]), z0[1] * math.exp(-gain[1])]
    # zero-order hold of u over dt: error O(dt) relative to z0
    np.testing.assert_allclose(z, expected, atol=1e-3 * max(map(abs, z0)))
    assert abs(z[1]) < abs(z0[1]) * 0.05

"""Eq. (1) and its integrator."""

import math

import numpy as np
import pytest

from formation_ros.core.kinematics import (finite_command, quaternion_to_yaw, rk4_step,
                                           unicycle_rates, wire_heading, wrap_angle,
                                           yaw_to_quaternion)


def exact_arc(pose, u, t):
    x, y, th = pose
    v, w = u
    if w == 0.0:
        return (x + v * t * math.cos(th), y + v * t * math.sin(th), th)
    return (x + v / w * (math.sin(th + w * t) - math.sin(th)),
            y - v / w * (math.cos(th + w * t) - math.cos(th)), th + w * t)


@pytest.mark.parametrize('u', [(5.0, 0.0), (2.0, 1.3), (-1.0, -4.0), (0.0, 2.0)])
def test_rk4_follows_the_exact_arc(u):
    pose, dt = (1.0, -2.0, 0.7), 1e-3
    for _ in range(1000):
        pose = rk4_step(pose, u, dt)
    ref = exact_arc((1.0, -2.0, 0.7), u, 1.0)
    np.testing.assert_allclose(pose[:2], ref[:2], atol=1e-9)
    assert abs(wrap_angle(pose[2] - ref[2])) < 1e-12
    assert -math.pi < pose[2] <= math.pi


def test_rates_satisfy_the_nonholonomic_constraints():
    # eqs. (2), (3): no sideways slip, forward speed v
    for th in np.linspace(-3, 3, 13):
        xd, yd, _ = unicycle_rates((0.0, 0.0, th), (1.7, 0.4))
        assert abs(xd * math.sin(th) - yd * math.cos(th)) < 1e-12
        assert abs(xd * math.cos(th) + yd * math.sin(th) - 1.7) < 1e-12


def test_quaternion_round_trip():
    for yaw in np.linspace(-math.pi + 1e-9, math.pi, 101):
        q = yaw_to_quaternion(yaw)
        assert abs(math.hypot(*q) - 1.0) < 1e-15
        assert abs(wrap_angle(quaternion_to_yaw(*q) - yaw)) < 1e-14
        assert abs(wire_heading(yaw) - yaw) < 1e-14 or abs(abs(yaw) - math.pi) < 1e-9


def test_non_finite_commands_are_never_integrated():
    assert finite_command((1.0, 2.0)) == ((1.0, 2.0), True)
    for bad in [(math.nan, 0.0), (0.0, math.inf), (-math.inf, math.nan)]:
        assert finite_command(bad) == ((0.0, 0.0), False)

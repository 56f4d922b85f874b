"""The virtual robot (Definition 2, eqs. 6-7) and VR tracking control (eqs. 8-10).

``clearance = (r, l)``: r along the rear-wheel axis, l longitudinal. A follower whose VR sits
on the reference tracks it with that clearance.
"""

import math

from .jit import jitable


class SingularClearanceError(ValueError):
    """l = 0 makes B_v singular (det B_v = l): the VR law (9) is not defined."""


def check_clearance(r, l, name='clearance'):
    """Refuse a clearance for which eq. (9) is undefined or not a number."""
    if not (math.isfinite(r) and math.isfinite(l)):
        raise ValueError(f'{name}: (r, l) must be finite numbers, got ({r}, {l})')
    if l == 0.0:
        raise SingularClearanceError(
            f'{name}: l = 0 makes B_v singular (det B_v = l, eq. 7); choose l != 0')


@jitable
def virtual_robot_pose(pose, r, l):
    """Eq. (6): the VR of a follower at ``pose``; its heading is the follower's."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    return (x - r * s + l * c, y + r * c + l * s, theta)


@jitable
def follower_pose_for(vr_position, theta, r, l):
    """Inverse of eq. (6): where a follower of heading theta stands, its VR at ``vr_position``."""
    c, s = math.cos(theta), math.sin(theta)
    return (vr_position[0] + r * s - l * c, vr_position[1] - r * c - l * s, theta)


@jitable
def vr_input_matrix(theta, r, l):
    """Eq. (7): B_v, with z_v_dot = B_v u; det B_v = l."""
    c, s = math.cos(theta), math.sin(theta)
    return ((c, -r * c - l * s), (s, -r * s + l * c))


@jitable
def virtual_robot_rates(pose, u, r, l):
    """Eq. (7): (x_v_dot, y_v_dot, theta_v_dot) for input u = (v, omega)."""
    (b11, b12), (b21, b22) = vr_input_matrix(pose[2], r, l)
    v, omega = u
    return (b11 * v + b12 * omega, b21 * v + b22 * omega, omega)


@jitable
def formation_error(pose, reference_pose, r, l):
    """Eq. (8): z_e = z_v - z_r, the VR's position error against the reference."""
    xv, yv, _ = virtual_robot_pose(pose, r, l)
    return (xv - reference_pose[0], yv - reference_pose[1])


@jitable(inline=True)
def vr_tracking_control(pose, reference_pose, v_r, r, l, gain):
    """Eq. (9): u = B_v^-1 (b_r v_r - lambda z_e), with lambda = diag(gain).

    Under (9) the error obeys z_e_dot = -lambda z_e, so z_e(t) = exp(-lambda t) z_e(0) (eq. 10).
    Returns (v, omega). ``l`` must be non-zero (see ``check_clearance``).
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    ex, ey = formation_error(pose, reference_pose, r, l)
    th_r = reference_pose[2]
    wx = v_r * math.cos(th_r) - gain[0] * ex
    wy = v_r * math.sin(th_r) - gain[1] * ey
    # closed-form inverse of B_v (det = l)
    v = ((l * c - r * s) * wx + (r * c + l * s) * wy) / l
    omega = (c * wy - s * wx) / l
    return (v, omega)

"""Unicycle kinematics (eq. 1) and the fixed-step integrator every robot shares.

A pose is a sequence ``(x, y, theta)`` of three floats, an input a sequence ``(v, omega)``.
Functions return plain tuples of floats: the runner calls them ~10^6 times a run, and a
small numpy array costs more to build than the arithmetic it holds.
"""

import math

from .limits import limit_command

TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Wrap an angle to (-pi, pi] with atan2(sin, cos), as Robotarium does."""
    return math.atan2(math.sin(angle), math.cos(angle))


def unicycle_rates(pose, u):
    """Eq. (1): q_dot = B(theta) u, B = [[cos, 0], [sin, 0], [0, 1]]."""
    theta = pose[2]
    v, omega = u
    return (v * math.cos(theta), v * math.sin(theta), omega)


def rk4_step(pose, u, dt):
    """One RK4 step of eq. (1) under a command held for ``dt``; the heading is wrapped.

    The input is constant over the step (zero-order hold, as a mobile base applies a
    ``cmd_vel``), so only theta varies inside the stages.
    """
    x, y, theta = pose
    v, omega = u
    h = 0.5 * dt
    th2 = theta + h * omega
    th4 = theta + dt * omega
    c1, s1 = math.cos(theta), math.sin(theta)
    c2, s2 = math.cos(th2), math.sin(th2)
    c4, s4 = math.cos(th4), math.sin(th4)
    # stages 2 and 3 see the same heading because theta_dot = omega does not depend on x, y
    k = dt * v / 6.0
    return (
        x + k * (c1 + 4.0 * c2 + c4),
        y + k * (s1 + 4.0 * s2 + s4),
        math.atan2(math.sin(th4), math.cos(th4)),
    )


def yaw_to_quaternion(yaw):
    """Planar heading to a unit quaternion (x, y, z, w) about +z."""
    h = 0.5 * yaw
    return (0.0, 0.0, math.sin(h), math.cos(h))


def quaternion_to_yaw(qx, qy, qz, qw):
    """Heading about +z of a quaternion (x, y, z, w); exact for planar rotations."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def wire_heading(yaw):
    """The heading a node reads after it travelled as a quaternion in nav_msgs/Odometry.

    The offline runner passes headings through this so that it sees the very floats the
    node graph sees, and the two agree to the last bits.
    """
    return quaternion_to_yaw(*yaw_to_quaternion(yaw))


def finite_command(u):
    """A command fit to integrate: (u, True) if both entries are finite, else ((0, 0), False).

    The integrator never sees a NaN or an infinity; the caller counts the rejection.
    """
    v, omega = u
    if math.isfinite(v) and math.isfinite(omega):
        return (v, omega), True
    return (0.0, 0.0), False


def actuate(u, u_prev, dt, sc):
    """What a base applies for a received command: a non-finite one is refused (the last
    good command holds) and the scenario's actuator limits are applied.
    Returns ((v, omega), accepted)."""
    v, omega = u
    ok = math.isfinite(v) and math.isfinite(omega)
    if not ok:
        v, omega = u_prev
    if sc.v_max > 0 or sc.omega_max > 0 or sc.accel_max > 0 or sc.alpha_max > 0:
        return limit_command((v, omega), u_prev, dt, sc.v_max, sc.omega_max, sc.accel_max,
                             sc.alpha_max)[0], ok
    return (v, omega), ok

"""Unicycle kinematics (eq. 1) and the fixed-step integrator every robot shares.

A pose is a sequence ``(x, y, theta)`` of three floats, an input a sequence ``(v, omega)``.
Functions return plain tuples of floats (jitable: the engine compiles them, the nodes call
them as Python).
"""

import math

from .jit import jitable

TWO_PI = 2.0 * math.pi


@jitable
def wrap_angle(angle):
    """Wrap an angle to (-pi, pi] with atan2(sin, cos), as Robotarium does."""
    return math.atan2(math.sin(angle), math.cos(angle))


@jitable
def unicycle_rates(pose, u):
    """Eq. (1): q_dot = B(theta) u, B = [[cos, 0], [sin, 0], [0, 1]]."""
    theta = pose[2]
    v, omega = u
    return (v * math.cos(theta), v * math.sin(theta), omega)


@jitable(inline=True)
def rk4_step_trig(pose, c1, s1, u, dt):
    """One RK4 step of eq. (1) under a command held for ``dt``, given (c1, s1) = (cos, sin)
    of the pose's heading; returns (the next pose, cos and sin of its heading), so a caller
    that keeps them computes two fewer sines a step. The heading is wrapped to (-pi, pi].

    The input is constant over the step (zero-order hold, as a mobile base applies a
    ``cmd_vel``), so only theta varies inside the stages.
    """
    x, y, theta = pose
    v, omega = u
    h = 0.5 * dt
    th2 = theta + h * omega
    th4 = theta + dt * omega
    c2, s2 = math.cos(th2), math.sin(th2)
    c4, s4 = math.cos(th4), math.sin(th4)
    # stages 2 and 3 see the same heading because theta_dot = omega does not depend on x, y
    k = dt * v / 6.0
    nxt = (x + k * (c1 + 4.0 * c2 + c4), y + k * (s1 + 4.0 * s2 + s4), th4)
    if th4 > math.pi or th4 <= -math.pi:
        th4 = math.atan2(s4, c4)        # wrapped only when it left (-pi, pi]: atan2 is dear
        nxt = (nxt[0], nxt[1], th4)
        c4, s4 = math.cos(th4), math.sin(th4)
    return nxt, c4, s4


@jitable
def rk4_step(pose, u, dt):
    """rk4_step_trig of a pose alone: the next pose."""
    return rk4_step_trig(pose, math.cos(pose[2]), math.sin(pose[2]), u, dt)[0]


@jitable
def yaw_to_quaternion(yaw):
    """Planar heading to a unit quaternion (x, y, z, w) about +z."""
    h = 0.5 * yaw
    return (0.0, 0.0, math.sin(h), math.cos(h))


@jitable
def quaternion_to_yaw(qx, qy, qz, qw):
    """Heading about +z of a quaternion (x, y, z, w); exact for planar rotations."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


@jitable
def wire_heading(yaw):
    """The heading a node reads after it travelled as a quaternion in nav_msgs/Odometry.

    The offline runner passes headings through this so that it sees the very floats the
    node graph sees, and the two agree to the last bits.
    """
    qx, qy, qz, qw = yaw_to_quaternion(yaw)
    return quaternion_to_yaw(qx, qy, qz, qw)


@jitable
def finite_command(u):
    """A command fit to integrate: (u, True) if both entries are finite, else ((0, 0), False).

    The integrator never sees a NaN or an infinity; the caller counts the rejection.
    """
    v, omega = u
    if math.isfinite(v) and math.isfinite(omega):
        return (v, omega), True
    return (0.0, 0.0), False

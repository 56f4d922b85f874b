"""Actuator limits, as a mobile base's controller applies them (ros2_control's
diff_drive_controller: velocity, then acceleration limits). A limit <= 0 is off."""

import math


def limit_command(u, u_prev, dt, v_max=0.0, omega_max=0.0, accel_max=0.0, alpha_max=0.0):
    """(v, omega) within |v| <= v_max, |omega| <= omega_max and, from the previous command,
    |dv/dt| <= accel_max, |domega/dt| <= alpha_max; returns ((v, omega), limited)."""
    v, w = u
    v0, w0 = v, w
    if v_max > 0:
        v = max(-v_max, min(v_max, v))
    if omega_max > 0:
        w = max(-omega_max, min(omega_max, w))
    if accel_max > 0:
        step = accel_max * dt
        v = max(u_prev[0] - step, min(u_prev[0] + step, v))
    if alpha_max > 0:
        step = alpha_max * dt
        w = max(u_prev[1] - step, min(u_prev[1] + step, w))
    return (v, w), (v != v0 or w != w0)


def limits_active(sc):
    return any(x > 0 for x in (sc.v_max, sc.omega_max, sc.accel_max, sc.alpha_max))


def clip(value, bound):
    """Clip to [-bound, bound]; a bound <= 0 or not finite leaves it."""
    if bound > 0 and math.isfinite(bound):
        return max(-bound, min(bound, value))
    return value

"""Checks on what arrives from the outside: each returns None when the value is usable, or
the name of the first field that is not (for a warning that names it)."""

import math

QUATERNION_TOLERANCE = 1e-3     # |q| may differ from 1 by this much (float32 sources)


def bad_twist_field(v, omega):
    """'linear.x' or 'angular.z' if not finite."""
    if not math.isfinite(v):
        return 'linear.x'
    if not math.isfinite(omega):
        return 'angular.z'
    return None


def bad_pose_field(x, y, qx, qy, qz, qw, tolerance=QUATERNION_TOLERANCE):
    """A non-finite position or orientation, or a quaternion that is not of unit norm."""
    for name, val in (('position.x', x), ('position.y', y), ('orientation.x', qx),
                      ('orientation.y', qy), ('orientation.z', qz), ('orientation.w', qw)):
        if not math.isfinite(val):
            return name
    if abs(math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw) - 1.0) > tolerance:
        return 'orientation (not a unit quaternion)'
    return None


def bad_state_field(x, y, theta, v, omega):
    """The first of 'x', 'y', 'theta', 'v', 'omega' that is not finite (a robot's state as a
    follower hears it)."""
    for name, val in (('x', x), ('y', y), ('theta', theta), ('v', v), ('omega', omega)):
        if not math.isfinite(val):
            return name
    return None


def bad_stamp(stamp_ns, now_ns, max_age, max_lead):
    """'header.stamp' if older than max_age or ahead of now by more than max_lead [s];
    a limit <= 0 disables its check."""
    dt = (now_ns - stamp_ns) * 1e-9
    if max_age > 0 and dt > max_age:
        return 'header.stamp (too old)'
    if max_lead > 0 and -dt > max_lead:
        return 'header.stamp (in the future)'
    return None

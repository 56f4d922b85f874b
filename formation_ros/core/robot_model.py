"""The robot model: what a base does with a command over one step (the sim node and the
engine both step robots with ``model_step``).

One model today, the unicycle (eq. 1, RK4 under a zero-order hold). Another model is one
more module with a ``*_step(pose, trig, u, u_prev, dt, limits)`` of the same shape, a code
in ``MODELS`` and a branch in ``model_step`` (DEVELOPERS.md, "Extending"). ``trig`` is
(cos, sin) of the pose's heading, which the caller keeps with the pose (``heading_trig``).
"""

import math

from .jit import jitable
from .kinematics import rk4_step_trig
from .limits import apply_limits

UNICYCLE = 0
MODELS = {'unicycle': UNICYCLE}


@jitable(inline=True)
def actuate(u, u_prev, dt, limits):
    """What a base applies for a received command: a non-finite one is refused (the last
    good command holds) and the actuator limits act. Returns ((v, omega), accepted)."""
    ok = math.isfinite(u[0]) and math.isfinite(u[1])
    if not ok:
        u = (u_prev[0], u_prev[1])
    return apply_limits(u, u_prev, dt, limits)[0], ok


def heading_trig(pose):
    """(cos, sin) of a pose's heading: what model_step takes with the pose."""
    return (math.cos(pose[2]), math.sin(pose[2]))


@jitable(inline=True)
def unicycle_step(pose, trig, u, u_prev, dt, limits):
    """(next pose, its heading's (cos, sin), the command applied, accepted) of a unicycle
    base."""
    applied, ok = actuate(u, u_prev, dt, limits)
    nxt, c, s = rk4_step_trig(pose, trig[0], trig[1], applied, dt)
    return nxt, (c, s), applied, ok


@jitable(inline=True)
def model_step(model, pose, trig, u, u_prev, dt, limits):
    """One step of the scenario's robot model ``model`` (a code of MODELS)."""
    return unicycle_step(pose, trig, u, u_prev, dt, limits)

"""The robot model: what a base does with a command over one step (the sim node and the
engine both step robots with ``model_step``).

One model today, the unicycle (eq. 1, RK4 under a zero-order hold). Another model is one
more module with a ``*_step(pose, u, u_prev, dt, limits)`` of the same shape, a code in
``MODELS`` and a branch in ``model_step`` (DEVELOPERS.md, "Extending").
"""

import math

from .jit import jitable
from .kinematics import rk4_step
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


@jitable(inline=True)
def unicycle_step(pose, u, u_prev, dt, limits):
    """(next pose, the command applied, accepted) of a unicycle base."""
    applied, ok = actuate(u, u_prev, dt, limits)
    return rk4_step(pose, applied, dt), applied, ok


@jitable(inline=True)
def model_step(model, pose, u, u_prev, dt, limits):
    """One step of the scenario's robot model ``model`` (a code of MODELS)."""
    return unicycle_step(pose, u, u_prev, dt, limits)

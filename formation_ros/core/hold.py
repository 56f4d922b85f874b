"""What a follower keeps of the robots it hears (jitable): each one's last state and when it
was heard, held for a time-out (twist_mux-style). ``held_t[m]`` is the time, ``held[m]`` =
(x, y, theta, v, cos theta, sin theta); the follower's command, its safety filters and the
engine all read it so. The heading's cos and sin are kept with it: taken once where a pose is
heard, not by every filter against every robot it holds (R, not R^2, a step)."""

import math
import typing

from .jit import jitable

HELD_FLOATS = 6             # x, y, theta, v, cos theta, sin theta
H_COS, H_SIN = 4, 5


class Heard(typing.NamedTuple):
    """What a follower holds of the robots it hears, as its filters read it at ``now``:
    ``held_t[m]``, ``held[m]`` (hold_put) and the time-out after which it is missing."""

    held_t: object
    held: object
    timeout: float
    now: float


@jitable
def hold_put(held_t, held, m, t, pose, v, trig):
    """Keep robot m's state (pose, v) heard at time t; ``trig``: the (cos, sin) of its
    heading."""
    held_t[m] = t
    held[m][0] = pose[0]
    held[m][1] = pose[1]
    held[m][2] = pose[2]
    held[m][3] = v
    held[m][H_COS] = trig[0]
    held[m][H_SIN] = trig[1]


def held_rows(states):
    """``held`` rows of the states (x, y, theta, v) of every robot, as hold_put keeps them
    (a filter's caller that builds what it holds by hand)."""
    return [[x, y, th, v, math.cos(th), math.sin(th)] for x, y, th, v in states]


@jitable
def hold_fresh(held_t, m, now, timeout):
    """Is robot m's last state at most ``timeout`` old (twist_mux-style hold)?"""
    return now - held_t[m] <= timeout + 1e-12


@jitable(inline=True)
def heard_fresh(heard, m):
    """hold_fresh of robot m in a Heard."""
    return hold_fresh(heard.held_t, m, heard.now, heard.timeout)

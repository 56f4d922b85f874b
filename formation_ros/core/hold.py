"""What a follower keeps of the robots it hears (jitable): each one's last state and when it
was heard, held for a time-out (twist_mux-style). ``held_t[m]`` is the time, ``held[m]`` =
(x, y, theta, v); the follower's command, its safety filters and the engine all read it so."""

from .jit import jitable


@jitable(inline=True)
def hold_put(held_t, held, m, t, pose, v):
    """Keep robot m's state (pose, v) heard at time t."""
    held_t[m] = t
    held[m][0] = pose[0]
    held[m][1] = pose[1]
    held[m][2] = pose[2]
    held[m][3] = v


@jitable(inline=True)
def hold_fresh(held_t, m, now, timeout):
    """Is robot m's last state at most ``timeout`` old (twist_mux-style hold)?"""
    return now - held_t[m] <= timeout + 1e-12

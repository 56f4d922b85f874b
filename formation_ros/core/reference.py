"""The reference robot's command: its smooth path (assumption iii), then the actuator limits.
The engine and the reference node both call ``reference_command``."""

import math

from .jit import jitable
from .limits import apply_limits

STRAIGHT, CIRCLE, SINE = 0, 1, 2
PATHS = ('straight', 'circle', 'sine')


@jitable(inline=True)
def path_command(kind, u_r, sine_amplitude, sine_period, t):
    """(v_r, omega_r) at time t: straight (omega 0), circle (u_r), or a sine on omega."""
    v, w = u_r[0], u_r[1]
    if kind == SINE:
        k = 2.0 * math.pi / sine_period
        return (v, w + sine_amplitude * k * math.cos(k * t))
    if kind == STRAIGHT:
        return (v, 0.0)
    return (v, w)


@jitable(inline=True)
def reference_command(kind, u_r, sine_amplitude, sine_period, t, previous, dt, limits):
    """The path's command at t within the actuator limits (from the previous command)."""
    return apply_limits(path_command(kind, u_r, sine_amplitude, sine_period, t), previous,
                        dt, limits)[0]

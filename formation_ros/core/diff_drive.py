"""A differential-drive base: two wheels ``wheel_base`` apart, each at most
``wheel_speed_max``, each following its commanded speed with a first-order lag of time
constant ``motor_time_constant`` (0: at once). A robot model of robot_model.py's registry.

Over one step of a command u = (v, omega), within the base's speed limits (limits.actuate:
v_max, omega_max):

- the wheel targets w_r,l = v +- omega b / 2 are scaled together into |w| <= wheel_speed_max
  (the curvature v / omega kept, as the Robotarium's unicycle-to-wheels map does);
- each wheel speed w relaxes to its target, w(t) = w_t + (w_0 - w_t) exp(-t / tau): over the
  step it moves with the mean  w_t + (w_0 - w_t) (tau / dt) (1 - exp(-dt / tau))  and ends at
  w_t + (w_0 - w_t) exp(-dt / tau);
- the speed cannot change faster than accel_max (v) and alpha_max (omega), as a motor's
  torque limits it: an end speed beyond that is held to it, and the step's mean speed is then
  the ramp's (the limits act on the speed the base has, the one state a model keeps: on the
  lagging speed, a limiter of the command would ramp the command by accel_max dt from where
  the wheels lag behind, and the base would creep up to speed at a fiftieth of accel_max);
- the pose is the unicycle's (eq. 1, RK4) under the mean (v, omega) of the wheels, and the
  speed the base reports (its odometry twist, the next step's starting speed) is the end's.

``response``: the mean speed over the next step is k u + (1 - k) u_0 per axis, k = 1 -
(tau / dt) (1 - exp(-dt / tau)) (the wheel saturation, not affine, is left to the box).
"""

import math

from .jit import jitable
from .kinematics import rk4_step_trig
from .limits import actuate
from .params import Param

NAME = 'diff_drive'
PARAMETERS = {
    'wheel_base': Param('double', 'diff_drive: the distance between the two wheels [m]', 0.5,
                        low=0.0),
    'wheel_speed_max': Param('double', 'diff_drive: the largest speed of each wheel, |v| + '
                             'wheel_base |omega| / 2 <= it [m/s]; 0 is off', 0.0, low=0.0,
                             low_open=False),
    'motor_time_constant': Param('double', 'diff_drive: the time constant of the first-order '
                                 "lag of each wheel's speed [s]; 0: at once", 0.0, low=0.0,
                                 low_open=False),
}


def own_parameters(sc):
    """(wheel_base, wheel_speed_max, motor_time_constant) of a Scenario."""
    return (sc.wheel_base, sc.wheel_speed_max, sc.motor_time_constant)


@jitable(inline=True)
def lag_factors(dt, tau):
    """(the share of the way to its target a wheel's mean speed over dt goes, the share its
    speed at the end goes): (1 - (tau / dt)(1 - e), 1 - e), e = exp(-dt / tau); (1, 1) when
    tau is 0."""
    if tau <= 0.0:
        return 1.0, 1.0
    e = math.exp(-dt / tau)
    return 1.0 - (tau / dt) * (1.0 - e), 1.0 - e


# inlined: in a loop of steps (the barriers' commands in flight) its exponential is then
# taken once (robot_model.model_predict_flight)
@jitable(inline=True)
def step(pose, trig, u, u_prev, dt, limits, own):
    """(next pose, its heading's (cos, sin), the speed the base ends the step with,
    accepted) for the command ``u`` from the speed ``u_prev`` (module docstring)."""
    b, w_max, tau = own
    target, ok = actuate(u, u_prev, dt, (limits[0], limits[1], 0.0, 0.0))
    half = 0.5 * b
    wr, wl = target[0] + half * target[1], target[0] - half * target[1]
    top = max(abs(wr), abs(wl))
    if w_max > 0.0 and top > w_max:             # both wheels scaled: the curvature kept
        wr, wl = wr * (w_max / top), wl * (w_max / top)
    wr0, wl0 = u_prev[0] + half * u_prev[1], u_prev[0] - half * u_prev[1]
    k_mean, k_end = lag_factors(dt, tau)
    mr, ml = wr0 + k_mean * (wr - wr0), wl0 + k_mean * (wl - wl0)
    er, el = wr0 + k_end * (wr - wr0), wl0 + k_end * (wl - wl0)
    v_mean, v_end = _torque_limited(u_prev[0], 0.5 * (mr + ml), 0.5 * (er + el), limits[2], dt)
    w_mean, w_end = _torque_limited(u_prev[1], (mr - ml) / b, (er - el) / b, limits[3], dt)
    nxt, c, s = rk4_step_trig(pose, trig[0], trig[1], (v_mean, w_mean), dt)
    return nxt, (c, s), (v_end, w_end), ok


@jitable(inline=True)
def _torque_limited(start, mean, end, rate, dt):
    """(mean, end) of a speed over a step, its change from ``start`` at most ``rate`` dt
    (rate <= 0: no limit); a held change ramps, so its mean is the ramp's."""
    if rate <= 0.0 or abs(end - start) <= rate * dt:
        return mean, end
    held = start + math.copysign(rate * dt, end - start)
    return 0.5 * (start + held), held


# the share of the wheels' speed budget a fitted command keeps for turning at the least
TURN_RESERVE = 0.3


@jitable
def fit(u, own):
    """The command within the wheel limit, the speed first: the base would scale both
    wheels (the curvature kept) and lose the speed a follower needs to keep up; here omega
    gives way down to TURN_RESERVE of the budget, then the speed."""
    b, w_max, _ = own
    v, w = u
    if w_max <= 0.0 or abs(v) + 0.5 * b * abs(w) <= w_max:
        return (v, w)
    turn = max(w_max - abs(v), TURN_RESERVE * w_max) / (0.5 * b)
    w = max(-turn, min(turn, w))
    top = w_max - 0.5 * b * abs(w)
    return (max(-top, min(top, v)), w)


@jitable
def response(u_prev, dt, own):
    """(k_v, c_v, k_omega, c_omega) of the mean speed over the next step (module
    docstring)."""
    k, _ = lag_factors(dt, own[2])
    return k, (1.0 - k) * u_prev[0], k, (1.0 - k) * u_prev[1]

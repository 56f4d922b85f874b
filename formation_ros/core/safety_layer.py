"""The last safety layer of the designed strategy: a speed barrier on each follower's command
(safety filter 'speed_barrier'; jitable, run by the follower itself on what it hears).

A body is the circle of radius D about the robot's position, which moves only with v: a
unicycle turning in place cannot touch anyone. So the layer leaves omega alone and bounds v
by one barrier per robot j it hears, with h_ij = rho_ij - 2 D - margin and
n_ij = (p_i - p_j) / rho_ij:

    dh/dt = v_i (e_i . n_ij) - v_j (e_j . n_ij) >= -gamma h_ij

(a discrete-time-safe rate when gamma dt << 1). Responsibility is shared as in the
Robotarium's decentralized barrier certificates: of two followers, each takes half,
v_i (e_i . n_ij) >= -gamma h_ij / 2 (which v_i = 0 always meets while h >= 0); where both
hear the same speeds and poses (no camera, no command in flight, a base that does not
brake) and move the same way (their heard velocities' dot product positive), each takes
its half about the pair's mean velocity along n as heard, u_n = (v_i e_i + v_j e_j) . n /
2, the same number for both: v_i (e_i . n_ij) >= u_n - gamma h_ij / 2, so the halves
still add up to the pair's condition and a follower close behind another keeps the pace
(the plain split held it to gamma h / 2 toward one driving away: crowds in ranks settled
a second later; docs/comparison.md, session 21). The reference
never yields, so against it the follower takes all, with the reference's heard velocity.
Theorem 1 gets a barrier of the same form: h_r = R_bar - margin - rho_ir, with
d rho_ir/dt = v_i (e_i . n_ir) - v_r (e_r . n_ir) <= gamma h_r (the follower's alone).
Each barrier is a half-line of v, so the closest admissible v to the nominal one is a clip
to an interval: an exact QP of one variable, no solver. If the interval is empty (the
reference closes in while another robot blocks the way) the robot stands (v = 0: its own
motion then brings it nearer no one) and says so (a 'filter_stop' episode).

A base that cannot change its speed at once (an acceleration limit ``accel_max``, a motor
lag tau: the model's response) needs room to change it. Against the reference (which does
not filter) the follower takes all, on the braking-distance barrier of the closing speed
c = -d rho/dt (Wang, Ames, Egerstedt 2017, for a base that decelerates the closing at
a_e = accel_max |e_i . n_ij| after the lag):

    H = h - c+ tau - c+^2 / (2 a_e),   H(next) >= (1 - gamma dt) H

(``closing_bound``: a bound on the next closing speed, a half-line of v), and with an
acceleration limit on room to stop on any path, since the heading turns faster than the
base brakes (``stopping_interval``, concave in the next v: an interval of it):

    S = h - v^2 / (2 accel_max) - |v| (tau + c_r+ / accel_max),   S(next) >= (1 - gamma dt) S

(c_r+ the reference's speed toward the follower while it brakes). Two followers keep their
stop points apart: each braking to rest along its heading travels l(v) = tau v + v |v| /
(2 accel_max) (``stop_travel``), and B = |s_i - s_j| - 2 D - margin on the stop points
s = p + l e. Braking hardest leaves a stop point where it is, so the decay's slack
(1 - gamma dt) B, at its own rate (``stop_point_rate``), is split in halves that either
can always keep (``stop_point_bound``: B is convex in l, its tangent a lower bound, so a
half-line of l, one of v). Two robots abreast in a train then keep their slots (the
any-path form, each on half of h, held a follower behind another 0.5 m off its slot at
5 m/s, 1.5 m with a 0.1 s lag, and stood crowds for good). Braking does not move a stop
point sideways; steering does, so the layer bounds omega too: a robot may not turn its stop
point into another's faster than its half of the slack allows when it brakes hardest
(``steer_bound``, the heading's tangent).

A barrier below zero (in the margin) may not fall further but need not rise at once
(``decay``). A robot that no speed serves, or that the barriers hold at a stand, turns in
place to face along the line to the robot that holds it (from there a speed takes it away).
Theorem 1's range barrier, with limits, takes the reference's travel away while the
follower turns to face along the line to it (``align_time``), and its opening on every
heading the base turns through while it stops (``turn_while_stopping``): a base that cannot
stop turning at once swings on outward while it brakes. Under a camera a gap shrinks
by the other's travel in a frame's age, the range's by both robots', and the robot goes no
faster toward another, on any heading it may have had in that age, than its share of the
gap covers in it. Without limits, lag or camera all of this is the barrier above, bit for
bit.
"""

import math
import typing

from .camera import camera_of, frame_age
from .collision import REF
from .hold import H_COS, H_SIN, heard_fresh
from .jit import jitable, norm2
from .kinematics import TWO_PI
from .params import Param
from .robot_model import base_of, model_predict_flight, model_response, speed_lag

NAME = 'speed_barrier'
PARAMETERS = {
    'stop_point_rate': Param('double', "safety_filter 'speed_barrier' on a base that brakes: "
                             "the rate of the barrier that keeps two followers' stop points "
                             'apart, B(next) >= (1 - rate dt) B [1/s] (0: safety_rate)', 0.0,
                             low=0.0, low_open=False),
    'sidestep_turn': Param('double', "safety_filter 'speed_barrier' on a base that brakes: "
                           'the turn [rad/s] added away from the follower whose stop point '
                           'holds this one more than sidestep_speed_gap below a forward '
                           'nominal speed, within the steer bound (0: none)', 0.0,
                           low=0.0, low_open=False),
    'sidestep_speed_gap': Param('double', "safety_filter 'speed_barrier': how far below its "
                                'nominal speed [m/s] another follower must hold a follower '
                                'for sidestep_turn to act', 2.0, low=0.0, low_open=False),
}


class StopPoints(typing.NamedTuple):
    """How the layer treats two followers' stop points on a base that brakes: the barrier's
    ``rate`` [1/s] (0: gamma, read in speed_barrier) and the sidestep, ``turn`` [rad/s]
    (0: none) where another follower holds one more than ``speed_gap`` [m/s] below its
    nominal (_sidestep_turn)."""

    rate: float
    turn: float
    speed_gap: float


# the defaults: the stop points' barrier at gamma, no sidestep
AT_GAMMA = StopPoints(0.0, 0.0, 2.0)


def own_parameters(sc):
    """(the age a camera frame can reach before the next arrives [s]: its period and its
    latency, 0 without a camera (camera.py); the base's speed lag [s]
    (robot_model.speed_lag); StopPoints of ``stop_point_rate``, ``sidestep_turn`` and
    ``sidestep_speed_gap``)."""
    return (frame_age(camera_of(sc)), speed_lag(base_of(sc), sc.period),
            StopPoints(sc.stop_point_rate, sc.sidestep_turn, sc.sidestep_speed_gap))

# [m/s] a barrier that holds a robot below this holds it at a stand
STAND_SPEED = 0.05
# [rad/s per rad] a robot that stands turns to face along the line to the robot blocking it
ESCAPE_GAIN = 5.0
# [rad] the heading's uncertainty in a camera's frame beyond its turning (its noise)
HEADING_SLACK = 0.05
# a bearing this close to perpendicular gives no bound on v (the robot cannot change rho)
PERPENDICULAR = 1e-9
# [rad] how far outside a heading's sweep a bearing must be for _bearings to skip its
# atan2: its e . n then misses cos(arc / 2) by at least ~1e-13, far above the ~1e-15 of
# the rounding in either test, so the skip never changes a result
BEARING_SLACK = 1e-6


@jitable(inline=True)
def _bound(a, b, m, lo, hi, lo_by, hi_by):
    """The half-line a v >= b (robot m's barrier) cut into the interval [lo, hi]."""
    if a > PERPENDICULAR:
        if b / a > lo:
            return b / a, hi, m, hi_by
    elif a < -PERPENDICULAR:
        if b / a < hi:
            return lo, b / a, lo_by, m
    return lo, hi, lo_by, hi_by


@jitable
def decay(H, gamma, dt):
    """A braking barrier's H(next) >= decay H: 1 - gamma dt while H >= 0; once H < 0 (in
    the margin, or too fast for it) H may not fall further, and need not rise at once,
    which a base that cannot change speed at once could not do (from rest, speeding away
    at accel_max adds to the gap what it adds to the braking distance)."""
    return 1.0 - gamma * dt if H >= 0.0 else 1.0


@jitable
def closing_bound(h, c, a_e, lag, gamma, dt):
    """The largest closing speed c' over the next step that keeps the braking-distance
    barrier H = h - c+ lag - c+^2 / (2 a_e) decaying no faster than (1 - gamma dt) H (``decay``),
    from the gap h and the closing speed c now (module docstring); a_e = inf: no
    acceleration limit (c' (dt + lag) <= h - (1 - gamma dt) H)."""
    cp = max(c, 0.0)
    brake = cp * lag + (0.5 * cp * cp / a_e if a_e < math.inf else 0.0)
    room = h - decay(h - brake, gamma, dt) * (h - brake)        # h - (1 - gamma dt) H
    if room <= 0.0 or a_e == math.inf:    # no braking term left: c' (dt + lag) <= room
        return room / (dt + lag)
    t = dt + lag
    return a_e * (-t + math.sqrt(t * t + 2.0 * room / a_e))


@jitable
def stopping_interval(A, K, B, C):
    """The v with -A v^2 - K |v| + B v + C >= 0 (A > 0, K >= 0): the stopping barrier's
    interval (lo, hi), lo > hi when none (module docstring)."""
    lo, hi = math.inf, -math.inf
    for sgn in (1.0, -1.0):         # the side v >= 0, then v <= 0 (w = -v >= 0)
        b = sgn * B - K
        disc = b * b + 4.0 * A * C
        if disc < 0.0:
            continue
        r = math.sqrt(disc)
        w1, w2 = (b - r) / (2.0 * A), (b + r) / (2.0 * A)
        if w2 < 0.0:
            continue
        w1 = max(w1, 0.0)
        a1, a2 = (w1, w2) if sgn > 0 else (-w2, -w1)
        lo, hi = min(lo, a1), max(hi, a2)
    return lo, hi


@jitable
def stop_travel(V, A, K, dt):
    """How far a base at speed V goes over the next step and then braking to rest along
    its heading (signed: backwards for V < 0): (dt + K) V + A V |V|, A = 1 / (2 accel_max),
    K its speed lag."""
    return (dt + K) * V + A * V * abs(V)


@jitable
def stop_speed(travel, A, K, dt):
    """The speed V whose stop_travel is ``travel`` (its inverse: stop_travel increases)."""
    b = dt + K
    if A == 0.0:
        return travel / b
    return math.copysign((math.sqrt(b * b + 4.0 * A * abs(travel)) - b) / (2.0 * A), travel)


@jitable
def half_decayed(B_now, gamma, dt):
    """The least stop-point barrier one follower of a pair may leave after its step: B now
    less half of what decay lets it fall (the other follower spends the other half)."""
    return 0.5 * (1.0 + decay(B_now, gamma, dt)) * B_now


@jitable
def stop_point_bound(gap, e, travel_hold, B_now, off, gamma, dt):
    """The stop-point barrier of two followers over one step of this one: B = |gap + l e| -
    off, l its stop_travel at heading e, gap from the other's stop point to this robot's
    position; this one may let B fall by half of what decay allows, B >= (1 + decay) B_now
    / 2 (the other the other half: braking hardest never moves a stop point, so either can
    always keep its half). B is convex in l, so its tangent at travel_hold bounds it from
    below: (slope g, rhs) of the half-line g l >= rhs, g ~ 0 when l does not change B."""
    sx, sy = gap[0] + travel_hold * e[0], gap[1] + travel_hold * e[1]
    dist = norm2(sx, sy)
    if dist == 0.0:
        return 0.0, 0.0
    g = (sx * e[0] + sy * e[1]) / dist
    return g, half_decayed(B_now, gamma, dt) - (dist - off) + g * travel_hold


@jitable
def stop_point_gap(me, held, m_trig, ahead, body, brake):
    """Of this follower (``me`` = x, y, cos and sin of its heading where its command acts,
    its speed) and the follower ``held`` (``m_trig``: its heading's cos and sin; moved on
    ``ahead`` at its heard velocity): (the gap from that one's stop point to this one's
    position, the stop-point barrier's offset, B now). ``body`` = (2 D + margin, a camera
    frame's age): the offset is the bodies' and the other's travel in that age; ``brake``
    = (A, the speed lag) of stop_travel."""
    x, y, c, s, v_now = me
    A, lag = brake
    vm = held[3]
    m_stop = stop_travel(vm, A, lag, 0.0)
    gx = x - held[0] - (vm * ahead + m_stop) * m_trig[0]
    gy = y - held[1] - (vm * ahead + m_stop) * m_trig[1]
    r_now = stop_travel(v_now, A, lag, 0.0)
    off = body[0] + body[1] * abs(vm)
    B_now = norm2(gx + r_now * c, gy + r_now * s) - off
    return (gx, gy), off, B_now


@jitable
def steer_bound(me, heard, n, ahead, body, brake, V_brake, gamma, dt):
    """The turn rates (lo, hi) of the base over the next step that keep each stop-point
    barrier of this follower (stop_point_bound; ``me``, ``body``, ``brake`` as
    stop_point_gap's) within its half when it brakes hardest (to ``V_brake`` next step):
    braking alone cannot move a stop point sideways, so a fast robot may not steer its stop
    point into another's faster than the pair's slack allows (linear in the turn: the
    heading's tangent)."""
    e0, e1 = me[2], me[3]
    travel = stop_travel(V_brake, brake[0], brake[1], dt)
    lo, hi = -math.inf, math.inf
    for m in range(len(heard.held)):
        if m == n or m == REF or not heard_fresh(heard, m):
            continue
        held = heard.held[m]
        gap, off, B_now = stop_point_gap(me, held, (held[H_COS], held[H_SIN]), ahead, body,
                                         brake)
        gx, gy = gap
        sx, sy = gx + travel * e0, gy + travel * e1
        dist = norm2(sx, sy)
        if dist == 0.0:
            continue
        g = travel * (-sx * e1 + sy * e0) / dist * dt      # dB per unit of turn rate
        need = half_decayed(B_now, gamma, dt) - (dist - off)
        if g > PERPENDICULAR:
            lo = max(lo, need / g)
        elif g < -PERPENDICULAR:
            hi = min(hi, need / g)
    return lo, hi


@jitable
def range_steer_bound(me, ref, ahead, brake, V_brake, common, dt):
    """The turn rates (lo, hi) of the base over the next step that keep Theorem 1's stop
    point (``me``, ``brake`` as stop_point_gap's; braking hardest, to ``V_brake``) within
    what the range's barrier may lose in a step, G = R_bar - margin - |s - p_r|, G(next) >=
    decay G (``ref``: the reference as held, moved on ``ahead`` at its heard velocity, and
    a step's travel of it taken off): braking cannot move a stop point sideways, so a fast
    robot may not steer it outward faster than the slack allows (the heading's tangent)."""
    x, y, c, s, v_now = me
    A, lag = brake
    margin, gamma, R_bar = common
    vr = ref[3]
    px, py = ref[0] + vr * ref[H_COS] * ahead, ref[1] + vr * ref[H_SIN] * ahead
    r_now = stop_travel(v_now, A, lag, 0.0)
    G_now = R_bar - margin - norm2(x + r_now * c - px, y + r_now * s - py)
    travel = stop_travel(V_brake, A, lag, dt)
    sx, sy = x + travel * c - px, y + travel * s - py
    dist = norm2(sx, sy)
    lo, hi = -math.inf, math.inf
    if dist == 0.0:
        return lo, hi
    g = travel * (-sx * s + sy * c) / dist * dt        # d|s - p_r| per unit of turn rate
    room = R_bar - margin - dist - abs(vr) * dt - decay(G_now, gamma, dt) * G_now
    if g > PERPENDICULAR:
        hi = room / g
    elif g < -PERPENDICULAR:
        lo = room / g
    return lo, hi


@jitable
def range_stop_interval(d, e, v_now, brake, R_room, gamma, dt):
    """The stop travels (lo, hi) along heading ``e`` over the next step that keep Theorem
    1's stop point, braking to rest on a straight path, within what the range's barrier may
    lose in a step: G = R_room - |d + l e|, G(next) >= decay G (``d``: the robot's position
    from the reference's; ``brake`` as stop_point_gap's; ``R_room`` = R_bar - margin). The
    radial barrier misses a stop path that runs across the line to the reference: it bends
    away from it by l^2 / (2 rho) (a follower 22 m off at 16 m/s reached 25.16 m of 25).
    Braking hardest leaves the stop point where it is, so 0 is always kept inside."""
    A, lag = brake
    l_now = stop_travel(v_now, A, lag, 0.0)
    G_now = R_room - norm2(d[0] + l_now * e[0], d[1] + l_now * e[1])
    reach = R_room - decay(G_now, gamma, dt) * G_now
    de = d[0] * e[0] + d[1] * e[1]
    r = math.sqrt(max(de * de - (d[0] * d[0] + d[1] * d[1]) + reach * reach, 0.0))
    return min(-de - r, 0.0), max(-de + r, 0.0)


@jitable
def align_time(base, e_n):
    """How long a base whose heading has e . n = ``e_n`` takes to face along the line n
    (forwards or back): a turn at alpha_max from rest and back to rest, 2 sqrt(err /
    alpha_max), or at omega_max; 0 with neither limit."""
    err = math.acos(min(1.0, abs(e_n)))
    alpha, omega = base.limits[3], base.limits[1]
    if alpha > 0.0:
        return 2.0 * math.sqrt(err / alpha)
    if omega > 0.0:
        return err / omega
    return 0.0


@jitable
def turn_mod(x):
    """x % (2 pi), Python's float modulo bit for bit, without its fmod when |x| < 2 pi
    (fmod then returns x itself, so the modulo is x or x + 2 pi): the bearings' test
    takes two a robot heard a step."""
    if 0.0 < x < TWO_PI:
        return x
    if -TWO_PI < x < 0.0:
        return x + TWO_PI
    return x % TWO_PI


@jitable
def turn_while_stopping(base, w, v, lag):
    """How far the heading of a base braking hardest from (v, ``w``) turns while it still
    moves: its turn goes on for its lag ``lag`` [s], then brakes at alpha_max (stops at once
    without it), while it moves for lag + |v| / accel_max. The chord to its stop point
    lies among the headings from its own to this much further (under pi): half of it on an
    arc of one curvature, up to all of it where the turn stops before the robot does."""
    accel, alpha = base.limits[2], base.limits[3]
    t_move = lag + (abs(v) / accel if accel > 0.0 else 0.0)
    turn = w * min(t_move, lag)
    rest = t_move - lag
    if rest > 0.0 and alpha > 0.0:
        t_b = min(rest, abs(w) / alpha)
        turn += w * t_b - math.copysign(0.5 * alpha * t_b * t_b, w)
    return turn


@jitable
def _sweep(theta, w, lag, rest=0.0):
    """The headings the robot has while a command acts, theta to theta + omega lag (and
    ``rest`` further: the turn its base makes while it brakes), as _bearings reads them:
    (cos, sin) at both ends, the arc's start, its length, and the cosine of half of it and
    BEARING_SLACK (-inf when that passes pi). The same for every robot heard: taken once a
    step, not once a robot (their sines were most of the filter's time)."""
    end = theta + w * lag
    arc = abs(w * lag)
    if rest != 0.0:             # (only then: a sweep without rest stays bit for bit)
        end += rest
        arc = abs(end - theta)
    half = 0.5 * arc + BEARING_SLACK
    return ((math.cos(theta), math.sin(theta)), (math.cos(end), math.sin(end)),
            min(theta, end), arc, math.cos(half) if half < math.pi else -math.inf)


@jitable
def _bearings(sweep, nx, ny):
    """The least and greatest e . n over the headings of ``sweep`` (_sweep)."""
    (c1, s1), (c2, s2), start, arc, near = sweep
    a1 = c1 * nx + s1 * ny
    a2 = c2 * nx + s2 * ny
    lo, hi = min(a1, a2), max(a1, a2)
    # the bearing of n (e . n = 1) or its opposite (-1) inside the swept arc. Inside, n is
    # within half the arc of an end, where e . n >= cos(arc / 2); an end's e . n below
    # ``near`` is that much further off than the rounding of either test, so the atan2
    # (the dearest part of the filter's pairs) is taken only when it can find n inside
    if arc > 0.0 and (hi >= near or -lo >= near):
        rel = turn_mod(math.atan2(ny, nx) - start)
        if rel <= arc:
            hi = 1.0
        if turn_mod(rel + math.pi) <= arc:
            lo = -1.0
    return lo, hi


@jitable
def speed_barrier(nominal, me, heard, flight, D, common, dt, base, age=0.0, lag=0.0,
                  stops=AT_GAMMA):
    """(v, omega, the robot whose barrier bound v or -1 when v passes unchanged, whether no
    v met every barrier so that it stands) for the ``nominal`` (v, omega) of follower
    ``me`` = (its index, its pose, its last command v, omega), from the robots it holds
    (``heard``: ``held[m]`` = x, y, theta, v, cos and sin of theta heard at ``held_t[m]``);
    ``common`` = (margin, gamma, R_bar), R_bar > 0 adds the range barrier. Commands act
    len(sent) steps of ``dt`` late (``flight``: the commands this follower sent that have not
    acted yet). The barriers are taken where the command will act: the follower's pose after
    those commands (the base's model steps them), the others moved on at their heard velocity;
    on the velocity the base's model gives for the command (model_response); and for every
    heading it turns through during its own step (a barrier linear in e . n holds over an
    interval of it when it holds at its two ends). ``age``: how old a camera's pose can be;
    each gap is then taken that much of the other's travel smaller, and the robot's speed kept
    to what its share of the gap covers in that time (its own pose is as old).
    ``lag``: the base's speed lag [s] (robot_model.speed_lag). ``stops``: StopPoints, the
    stop points' barrier rate and the sidestep: a follower another follower's stop point
    holds more than its speed gap below a forward nominal turns that much away from it."""
    v, w = nominal
    n, own = me[0], me[1]
    margin, gamma, R_bar = common
    gamma_stop = stops.rate if stops.rate > 0.0 else gamma
    nd = len(flight[0])
    pose, trig = (own[0], own[1], own[2]), (math.cos(own[2]), math.sin(own[2]))
    pose, trig, u_prev = model_predict_flight(base, pose, trig, (me[2], me[3]), flight, dt)
    x, y, th = pose
    k_v, c_v, k_w, c_w = model_response(base, u_prev, dt)
    accel = base.limits[2]
    braking = accel > 0.0 or lag > 0.0
    # the reciprocal split needs both robots to hear the same speeds and poses: no camera's
    # age, no command in flight
    reciprocal = not braking and age == 0.0 and nd == 0
    v_now = u_prev[0]
    ahead = nd * dt
    me_stop = (x, y, math.cos(th), math.sin(th), v_now)
    body = (2.0 * D + margin, age)
    brake = (0.5 / accel if accel > 0.0 else 0.0, lag)
    w_lo, w_hi = -math.inf, math.inf
    if braking and k_w != 0.0:
        # steer no faster toward another's stop point than braking can answer: braking
        # hardest, the base's speed on a command of 0 within one step of accel_max
        V_brake = c_v
        if accel > 0.0:
            V_brake = min(v_now + accel * dt, max(v_now - accel * dt, c_v))
        w_lo, w_hi = steer_bound(me_stop, heard, n, ahead, body, brake, V_brake, gamma_stop,
                                 dt)
        if R_bar > 0.0 and heard_fresh(heard, REF):
            r_lo, r_hi = range_steer_bound(me_stop, heard.held[REF], ahead, brake, V_brake,
                                           common, dt)
            w_lo, w_hi = max(w_lo, r_lo), min(w_hi, r_hi)
        w = steer_within(w, (w_lo, w_hi, k_w, c_w))
    # the headings of this step, the same against every robot heard (_sweep): its own
    # step; braking, to the reference's range, those its base turns through while it stops
    # too (``stop_turn``: its opening swings on while it brakes, turn_while_stopping); and
    # under a camera every heading it may have had since its pose was taken (turning at
    # its rate, and the heading's noise). Where no base brakes that rate is the one it was
    # sent, not the new command's (which acts from now on, in ``turn``): the reference,
    # which yields only for a base that brakes, would drive into a robot that the new rate
    # holds at a stand (docs/real_bases.md, session 16); a braking base keeps the new
    # command's, which held crowds under (d) together better
    w_e = k_w * w + c_w
    turn = _sweep(th, w_e, dt)
    stop_turn = _sweep(th, w_e, dt, turn_while_stopping(base, w_e, v_now, lag)) if braking \
        else turn
    seen = ((1.0, 0.0), (1.0, 0.0), 0.0, 0.0, -math.inf)
    if age > 0.0:
        span = abs(w_e if braking else u_prev[1]) * age + HEADING_SLACK
        seen = _sweep(th - span, 2.0 * span, 1.0)
    lo, hi = -math.inf, math.inf
    lo_by, hi_by = -1, -1
    for m in range(len(heard.held)):
        if m == n or not heard_fresh(heard, m):
            continue
        held = heard.held[m]
        vm, ctm, stm = held[3], held[H_COS], held[H_SIN]
        dx = x - held[0] - vm * ctm * ahead
        dy = y - held[1] - vm * stm * ahead
        rho = norm2(dx, dy)
        if rho == 0.0:
            continue
        nx, ny = dx / rho, dy / rho
        h = rho - 2.0 * D - margin
        if age > 0.0:
            # a pose up to ``age`` old: m may be that much travel nearer, and this robot
            # (whose own pose is as old) no faster toward m than its share of the gap
            # covers in that time, on any heading it may have had meanwhile (turning at
            # its rate, and the heading's noise)
            h -= age * abs(vm)
            cap = max((1.0 if m == REF else 0.5) * h, 0.0) / age
            u_lo, u_hi = _bearings(seen, nx, ny)
            if u_hi > 0.0 and -cap > lo:        # backwards would close in
                lo, lo_by = -cap, m
            if u_lo < 0.0 and cap < hi:         # forwards would close in
                hi, hi_by = cap, m
        a_lo, a_hi, toward, c_max, c_out = 0.0, 0.0, 0.0, 0.0, 0.0
        if m == REF or not braking:
            # of two followers under braking the stop points' barrier alone bounds v:
            # their bearings over the step and closing speeds are not read
            a_lo, a_hi = _bearings(turn, nx, ny)
            toward = vm * (ctm * nx + stm * ny)     # m's speed along n
        # the bearings of the range's opening (its own sweep only where a base brakes)
        r_lo, r_hi = _bearings(stop_turn, nx, ny) if braking and m == REF else (a_lo, a_hi)
        h_out = 0.0
        if m == REF:
            h_out = R_bar - margin - rho        # the range barrier's gap
            if age > 0.0:                       # both may be a frame's travel farther
                h_out -= age * (abs(vm) + abs(v_now))
            if braking:
                # a base that must first turn to face along the line to the reference
                # falls that long behind a reference driving away
                h_out -= max(-toward, 0.0) * (align_time(
                    base, turn[0][0] * nx + turn[0][1] * ny) + lag)
        if not braking:
            c_max = gamma * h if m == REF else 0.5 * gamma * h
            c_out = gamma * h_out
        elif m == REF:
            # the closing speed decelerates at accel_max |e . n| at the least, none if the
            # sweep crosses the perpendicular
            a_e = (accel if accel > 0.0 else math.inf) * (
                0.0 if a_lo < 0.0 < a_hi else min(abs(a_lo), abs(a_hi)))
            a_e = max(a_e, 1e-9)
            own = max(-v_now * a_lo, -v_now * a_hi)         # its own share of the closing
            # the reference never yields: the follower takes all of it
            c_max = closing_bound(h, toward + own, a_e, lag, gamma, dt)
            c_out = closing_bound(h_out, -toward - min(-v_now * r_lo, -v_now * r_hi), a_e,
                                  lag, gamma, dt)
        if m == REF or not braking:
            # the closing speed toward m at most c_max (of two followers: this one's own
            # half): a V >= b on the base's V = k_v v + c_v
            b = toward - c_max if m == REF else -c_max
            if m != REF and reciprocal and v_now * vm * (trig[0] * ctm + trig[1] * stm) > 0.0:
                # two moving the same way: each its half about their mean velocity along
                # n as heard (module docstring); the test and the mean are the same for
                # both, so they split alike. (On every pair, crossings settled later: the
                # one chased is held to its half about the mean too)
                b += 0.5 * (toward + v_now * (trig[0] * nx + trig[1] * ny))
            lo, hi, lo_by, hi_by = _bound(a_lo * k_v, b - a_lo * c_v, m, lo, hi, lo_by, hi_by)
            lo, hi, lo_by, hi_by = _bound(a_hi * k_v, b - a_hi * c_v, m, lo, hi, lo_by, hi_by)
        if braking and m == REF and accel > 0.0:
            # room to stop on any path, the reference's travel toward it while it brakes
            # taken on; at both ends of the heading's sweep, on V = k_v v + c_v
            A = 0.5 / accel
            K = lag + max(toward, 0.0) / accel
            S_now = h - A * v_now * v_now - K * abs(v_now)
            C = h - dt * toward - decay(S_now, gamma, dt) * S_now
            for a_end in (a_lo, a_hi):
                s_lo, s_hi = stopping_interval(A, K, dt * a_end, C)
                if s_lo > s_hi:                 # no speed keeps room to stop: stand
                    lo, hi, lo_by, hi_by = math.inf, -math.inf, m, m
                    break
                s_lo, s_hi = (s_lo - c_v) / k_v, (s_hi - c_v) / k_v
                if s_lo > lo:
                    lo, lo_by = s_lo, m
                if s_hi < hi:
                    hi, hi_by = s_hi, m
            if R_bar > 0.0:
                # Theorem 1's stop point on a straight stop path, at both ends of the step's
                # headings (the reference where the command acts, not moved on: its travel
                # away is the range barrier's and the reference's yield)
                for e in (turn[0], turn[1]):
                    g_lo, g_hi = range_stop_interval((dx, dy), e, v_now, brake,
                                                     R_bar - margin, gamma, dt)
                    s_lo = (stop_speed(g_lo, brake[0], lag, dt) - c_v) / k_v
                    s_hi = (stop_speed(g_hi, brake[0], lag, dt) - c_v) / k_v
                    if s_lo > lo:
                        lo, lo_by = s_lo, m
                    if s_hi < hi:
                        hi, hi_by = s_hi, m
        elif braking:
            # two followers keep their stop points apart (each braking to rest along its
            # heading): stop_point_bound at both ends of this one's heading sweep
            A = brake[0]
            gap, off, B_now = stop_point_gap(me_stop, held, (ctm, stm), ahead, body, brake)
            travel_hold = stop_travel(v_now, A, lag, dt)
            for e in (turn[0], turn[1]):       # at th and th + w_e dt
                g, rhs = stop_point_bound(gap, e, travel_hold, B_now, off, gamma_stop, dt)
                if g > PERPENDICULAR:
                    s_lo = (stop_speed(rhs / g, A, lag, dt) - c_v) / k_v
                    if s_lo > lo:
                        lo, lo_by = s_lo, m
                elif g < -PERPENDICULAR:
                    s_hi = (stop_speed(rhs / g, A, lag, dt) - c_v) / k_v
                    if s_hi < hi:
                        hi, hi_by = s_hi, m
        if m == REF and R_bar > 0.0:
            # the range barrier: h = R_bar - margin - rho, the opening speed at most c_out
            br = c_out + toward
            lo, hi, lo_by, hi_by = _bound(-r_lo * k_v, -br + r_lo * c_v, m, lo, hi, lo_by,
                                          hi_by)
            lo, hi, lo_by, hi_by = _bound(-r_hi * k_v, -br + r_hi * c_v, m, lo, hi, lo_by,
                                          hi_by)
    if lo <= v <= hi:
        return v, w, -1, False
    # a robot held at a stand turns to face along the line to the robot that holds it: a
    # braking base beside it would stand there for good; under a camera, a robot turning on
    # at its nominal's rate keeps its headings' sweep over a frame's age across the
    # perpendicular to it, capped toward it both ways, while it may come at the robot
    escape = braking or age > 0.0
    steer = (w_lo, w_hi, k_w if braking else 0.0, c_w)
    if lo > hi:                     # no v meets them all: stand (it approaches no one)
        if escape and lo_by >= 0:
            return 0.0, _escape_turn(heard.held[lo_by], x, y, th, steer), lo_by, True
        return 0.0, w, lo_by, True
    v_f, by = (lo, lo_by) if v < lo else (hi, hi_by)
    if escape and abs(v_f) < STAND_SPEED:
        # held at a stand all the same (beside the robot, facing across the line to it):
        # turn as a robot that no speed serves
        return v_f, _escape_turn(heard.held[by], x, y, th, steer), by, False
    if age > 0.0 and by == REF and not braking:
        # held to v_f by the reference (which does not yield for it here: it takes all of
        # the gap): turning no faster than keeps the headings it may have over a frame's age
        # on their side of the perpendicular to it, so the speed asked stays one that every
        # heading of that sweep makes. (Of two followers each takes half, and the bound
        # made more pairs cycle: docs/real_bases.md, session 16)
        w_e = _camera_turn(heard.held[by], x, y, th, k_w * w + c_w, age)
        w = (w_e - c_w) / k_w if k_w != 0.0 else w
    if braking and by > REF and stops.turn > 0.0 and v > 0.0 and v - v_f > stops.speed_gap:
        # held behind or beside another follower well below its nominal: steer off the line
        # to it, since passing needs that stop points' barrier to fall faster than its rate
        # lets it (docs/comparison.md, session 27)
        return v_f, _sidestep_turn(heard.held[by], x, y, th, w, stops.turn, steer), by, False
    return v_f, w, by, False


@jitable
def _sidestep_turn(held, x, y, th, w, turn, steer):
    """The command ``w`` and ``turn`` [rad/s] more away from the side the follower ``held``
    is on (to its left: to the right), within ``steer`` (steer_within's)."""
    left = math.cos(th) * (held[1] - y) - math.sin(th) * (held[0] - x) > 0.0
    return steer_within(w - turn if left else w + turn, steer)


@jitable
def _camera_turn(held, x, y, th, w_e, age):
    """The turn rate ``w_e`` of the base, within what keeps its heading's sweep over a
    frame's ``age`` (and HEADING_SLACK) half way off the perpendicular to the robot
    ``held`` (all the way, the next step's sweep would touch it)."""
    dx, dy = x - held[0], y - held[1]
    rho = norm2(dx, dy)
    if rho == 0.0:
        return w_e
    e_n = abs(math.cos(th) * dx + math.sin(th) * dy) / rho
    cap = max(0.5 * math.asin(min(e_n, 1.0)) - HEADING_SLACK, 0.0) / age
    return min(max(w_e, -cap), cap)


@jitable
def _escape_turn(held, x, y, th, steer):
    """The turn rate of a robot at a stand that faces along the line to the robot ``held``
    blocking it (ahead or behind, the nearer), from where a speed takes it away: beside that
    robot, on the nominal omega, a base would stand there for good. ``steer`` = (lo, hi) of
    the base's turn rate (steer_bound's), and its response k_w, c_w: a braking base still
    moving would swing its stop point into another's (a contact, docs/real_bases.md,
    session 18), so the turn stays within them."""
    err = math.atan2(y - held[1], x - held[0]) - th
    err = (err + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    return steer_within(ESCAPE_GAIN * err, steer)


@jitable
def steer_within(w, steer):
    """The command ``w`` whose turn rate on the base (k_w w + c_w) is nearest it within
    [lo, hi] (their middle when lo > hi), ``steer`` = (lo, hi, k_w, c_w); ``w`` where
    k_w = 0 (no bound: a base that does not brake)."""
    lo, hi, k_w, c_w = steer
    if k_w == 0.0:
        return w
    w_e = k_w * w + c_w
    if lo > hi:
        w_e = 0.5 * (lo + hi)
    elif w_e < lo:
        w_e = lo
    elif w_e > hi:
        w_e = hi
    return (w_e - c_w) / k_w


@jitable(inline=True)
def filter_command(nominal, me, heard, flight, D, box, dt, base, common, own):
    """The filter stage's entry (safety_filter.py): speed_barrier."""
    return speed_barrier(nominal, me, heard, flight, D, common, dt, base, own[0], own[1],
                         own[2])

"""The reference yields (jitable): on a base that cannot change its speed at once, a follower
can be where no speed of its own keeps it clear of the reference coming at it (it needs time
to get away, the reference does not wait). Then the only motion that avoids the contact is
the reference slowing; assumption (iii) gives way to safety. The supervisor, which sees
every robot, decides it each step on what it observes; the reference node (and the engine)
then command v = 0 on the path's omega, which the base's limiter turns into braking at
accel_max.

The reference yields for follower n while the two are within R_bar, the reference moves
toward it (n is ahead of it on its path), and the room between them does not cover both
stopping displacements plus the next steps' travel:

    rho - 2 D - margin / 2 < b(v_n) + b(v_r) + (|v_n| + |v_r|) (tau + 2 dt),
    b(v) = v^2 / (2 accel_max) + |v| tau;

and for Theorem 1, when n is behind the reference (which drives away from it) and the room
left to R_bar does not cover the same, with n's speed away from the reference (a follower
held at a stand by another, or turning to face the reference, falls behind a reference
that does not wait):

    R_bar - margin / 2 - rho < b(v_n away) + b(v_r) + (|v_n| + |v_r|) (tau + 2 dt).

(tau the base's speed lag, from its model's response: safety_layer.py). Half the barrier
filters' margin: the follower's own barrier acts first, the reference only when that does
not suffice. It resumes its path's speed (within its limits) when every follower ahead
would have that half margin of room with the reference at its path's speed again.
Events: 'reference_yield' when it starts (other: the follower), 'reference_resume' when it
ends. Under a strategy without ``yields`` or without an acceleration limit it never yields
(the reference then follows its path exactly, assumption iii).
"""

import math
import typing

from .collision import REF, robot_distance
from .events import K_REF_RESUME, K_REF_YIELD, emit
from .jit import jitable
from .robot_model import base_of, speed_lag
from .safety_layer import stop_travel
from .strategy import strategy_of


class YieldRules(typing.NamedTuple):
    """When the reference yields: on, the body radius D, the margin kept (half the
    filters'), accel_max, the base's speed lag [s], R_bar, the period and the path's
    speed."""

    on: bool
    D: float
    margin: float
    accel: float
    lag: float
    R_bar: float
    dt: float
    v_path: float           # the path's speed (assumption iii), the one it resumes


def yield_rules_of(sc):
    """The YieldRules of a Scenario (module docstring)."""
    lag = speed_lag(base_of(sc), sc.period)
    on = bool(strategy_of(sc).yields and sc.accel_max > 0.0)
    return YieldRules(on, float(sc.D), 0.5 * float(sc.safety_margin), float(sc.accel_max),
                      float(lag), float(sc.R_bar), float(sc.period),
                      abs(float(sc.path.u_r[0])))


@jitable(inline=True)
def stopping_displacement(v, accel, lag):
    """How far a base at speed v goes while it brakes at accel after its lag (the safety
    layer's stop_travel, unsigned)."""
    return abs(stop_travel(v, 0.5 / accel, lag, 0.0))


@jitable
def yield_for(obs, speeds, rules, was):
    """The follower the reference must yield for at this step (module docstring), the
    one with the least room; -1 when none. Yielding already (``was`` >= 0), it goes on
    until every follower ahead would have ``rules.margin`` of room with the reference back
    at its path's speed (so that resuming does not bring the yield straight back)."""
    xr, yr, thr = obs[REF][0], obs[REF][1], obs[REF][2]
    vr = abs(speeds[REF][0]) if was < 0 else rules.v_path
    b_r = stopping_displacement(vr, rules.accel, rules.lag)
    best, best_room = -1, math.inf
    for n in range(1, len(obs)):
        rho = robot_distance(obs[n], obs[REF])
        if rho > rules.R_bar or rho == 0.0:
            continue
        vn = speeds[n][0]
        travel = (abs(vn) + vr) * (rules.lag + 2.0 * rules.dt)
        if rules.v_path * (math.cos(thr) * (obs[n][0] - xr) +
                           math.sin(thr) * (obs[n][1] - yr)) > 0.0:
            # ahead of the reference (on its path's side of it): it comes at n
            room = rho - 2.0 * rules.D - rules.margin - stopping_displacement(
                vn, rules.accel, rules.lag) - b_r - travel
        else:
            # behind it: the reference drives away from n, which must not fall beyond
            # R_bar (Theorem 1) while it brakes its own speed away and the reference its
            ux, uy = (xr - obs[n][0]) / rho, (yr - obs[n][1]) / rho
            away = max(-vn * (math.cos(obs[n][2]) * ux + math.sin(obs[n][2]) * uy), 0.0)
            room = rules.R_bar - rules.margin - rho - stopping_displacement(
                away, rules.accel, rules.lag) - b_r - travel
        if room < best_room:
            best, best_room = n, room
    if (was < 0 and best_room < 0.0) or (was >= 0 and best_room < rules.margin):
        return best
    return -1


@jitable(inline=True)
def reference_yield_update(t, obs, speeds, rules, yielding, events):
    """The supervisor's yield decision of this step into ``yielding[0]`` (the follower
    yielded for, -1 none), with its events when it starts or ends."""
    if not rules.on:                # a strategy that does not yield, or no acceleration limit
        return
    was = yielding[0]
    n = yield_for(obs, speeds, rules, was)
    if n >= 0 and was < 0:
        emit(events, K_REF_YIELD, t, REF, n)
    elif n < 0 and was >= 0:
        emit(events, K_REF_RESUME, t, REF, was)
    yielding[0] = n

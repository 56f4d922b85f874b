"""The switching logic of Fig. 1, for any number of followers, and its events.

At every sampling step every pair is checked with eq. (5). Of a colliding pair the robot
with the lower priority (the larger number; the reference never yields) switches from VR
tracking to l-l control for T_r, then back to VR; its leaders and the paper's P_x are
yielding.py's. The strategy ``paper`` is that; ``lookahead`` designs P_x and T_r of each
phase (lookahead.py) and keeps checking a robot in l-l (switching_update's docstring);
on a base that brakes it yields at a collision only where the pair closes in, else once
held (strategy.capabilities_of: the row ``closing``).

``switching_update`` is the logic (jitable: the engine compiles it into its step loop);
``SwitchingLogic`` keeps its state for a caller that speaks in robot names (the supervisor
node) and calls it compiled on its own where numba is there (a design in Python takes
seconds), else as Python, on the same arrays. Robots are indices in the scenario's order (0
is the reference).
"""

import dataclasses
import math
import sys

import numpy as np

from .accessible_area import CASES
from .events import (EF_LD0, EF_LD1, EF_LERR, EF_LF0, EF_LF1, EF_T, EF_THETA_A, EF_THETA_B,
                     EF_TR, EF_TX, EF_TY, EI_CASE, EI_DESIGN, EI_IN_AREA, EI_KIND, EI_L1, EI_L2,
                     EI_OTHER, EI_ROBOT, K_RANGE_GUARD, K_RETURN, K_STALLED, K_SWITCH,
                     K_UNRESOLVED, KINDS, RANGE_GUARD, RETURN_TO_VR, STALLED, STATUS_NAMES,
                     SWITCH_TO_LL, UNRESOLVED, emit, new_buffers)
from .jit import jitable, norm2
from .ll_control import ll_distances
from .collision import REF
from .ll_phase import (LL, S_CASE, S_CHECK_E, S_CHECK_N, S_CHECK_SUM, S_CHECK_T, S_DESIGN,
                       S_FREE_T, S_IN_AREA, S_LD0, S_LD1, S_RETRY_T, S_WAIT_T0, S_YIELD_FOR,
                       S_T0, S_THETA_A, S_THETA_B, S_TR, S_TX, S_TY, SW_FLOATS, SW_INTS, VR,
                       Formation, SwitchingRules, SwitchState)
from .lookahead import ROLL_FLOATS, lookahead_design, lookahead_of
from .strategy import capabilities_of
from .virtual_robot import formation_error, vr_tracking_control
from .yielding import (AUTO, DESIGNS, FIXED, LOOKAHEAD, LOOKAHEAD_FALLBACK,
                       assign_target, closing_on_higher, colliding_with_higher,
                       colliding_with_new,
                       formation_target, leaders_for, target_geometry)

__all__ = ['Event', 'LLAssignment', 'RETURN_TO_VR', 'SWITCH_TO_LL', 'UNRESOLVED',
           'SwitchingLogic', 'formation_target', 'switching_update']

# a phase ends at the first step with t - t_start >= T_r (up to float rounding of k * dt)
PHASE_END_TOLERANCE = 1e-9
# the progress check (_stalled): every STALL_TIME [s], a robot in VR whose |z_e| (under
# odometry noise its mean over the steps of the last STALL_WINDOW [s] before the checkpoint,
# three camera frames at 30 Hz) is above STALL_ERROR [m] and above STALL_RATIO of its last
# check has stalled
STALL_TIME, STALL_ERROR, STALL_RATIO, STALL_WINDOW = 1.0, 1.0, 0.9, 0.1
# held (_held): a robot whose speed heard has been below HOLD_SHARE of the speed VR asks
# (at least HOLD_SPEED [m/s]) for HOLD_TIME [s] while its |z_e| is above STALL_ERROR
HOLD_SHARE, HOLD_SPEED, HOLD_TIME = 0.5, 1.0, 0.25
# closing (on_closing): a colliding pair whose centre distance falls faster than
# CLOSING_SPEED [m/s] on the speeds heard is closing in (their paths cross)
CLOSING_SPEED = 1.0
# (waits) a robot in VR whose design kept no rollout stays in VR, under its safety filter,
# and is designed for again FALLBACK_WAIT [s] later (HOLD_TIME's span: not tuned), for up to
# STALL_TIME; then it takes the fallback
FALLBACK_WAIT = 0.25


@dataclasses.dataclass(frozen=True)
class LLAssignment:
    """What the supervisor tells a yielding robot: l-l with these leaders and targets."""

    robot: str
    leaders: tuple          # (leader 1, leader 2), by priority
    l_desired: tuple        # (l_13^d, l_23^d)
    t_start: float
    case: str               # 'outside' / 'inside' (sec. 3.4, theta_a < theta_b)
    design: str             # 'fixed', 'auto', 'auto-fallback', 'lookahead', ...
    target: tuple           # P_x, the point robot 3's controlled point reaches
    target_in_area: bool    # P_x inside the accessible area (exact geometry)
    theta_a: float
    theta_b: float
    T_r: float = math.nan   # the phase's reaching time (the scenario's T_r but lookahead)


@dataclasses.dataclass(frozen=True)
class Event:
    """A row of the collision table (kind switch_to_ll) or another mode change."""

    kind: str
    t: float
    robot: str
    leaders: tuple = ()
    l_desired: tuple = ()
    case: str = ''
    design: str = ''
    target: tuple = ()
    target_in_area: bool = False
    theta_a: float = math.nan
    theta_b: float = math.nan
    other: str = ''         # the robot it collided with
    l_final: tuple = ()     # return_to_vr: (l_13, l_23) at the end of the phase
    l_error: float = math.nan
    T_r: float = math.nan   # switch_to_ll, return_to_vr: the phase's reaching time

    def as_dict(self):
        out = dataclasses.asdict(self)
        for key in ('leaders', 'l_desired', 'target', 'l_final'):
            out[key] = list(out[key])
        for key in ('theta_a', 'theta_b', 'l_error', 'T_r'):
            if math.isnan(out[key]):
                out[key] = None
        return out


@jitable
def _phase_row(events, row, n, leaders, phase_f, phase_i):
    """Copy robot n's l-l phase into event row ``row``."""
    ev_i, ev_f = events.ints, events.floats
    ev_i[row][EI_L1] = leaders[n][0]
    ev_i[row][EI_L2] = leaders[n][1]
    ev_i[row][EI_CASE] = phase_i[n][S_CASE]
    ev_i[row][EI_DESIGN] = phase_i[n][S_DESIGN]
    ev_i[row][EI_IN_AREA] = phase_i[n][S_IN_AREA]
    ev_f[row][EF_LD0] = phase_f[n][S_LD0]
    ev_f[row][EF_LD1] = phase_f[n][S_LD1]
    ev_f[row][EF_TX] = phase_f[n][S_TX]
    ev_f[row][EF_TY] = phase_f[n][S_TY]
    ev_f[row][EF_THETA_A] = phase_f[n][S_THETA_A]
    ev_f[row][EF_THETA_B] = phase_f[n][S_THETA_B]
    ev_f[row][EF_TR] = phase_f[n][S_TR]


@jitable(inline=True)
def _stalled(t, n, poses, clearance, noisy, phase_f):
    """The progress check of robot n in VR, every STALL_TIME: is its |z_e| above
    STALL_ERROR and not below STALL_RATIO of the last checkpoint's (under eq. 10 alone it
    falls to exp(-lambda STALL_TIME) of it)? A safety layer that holds a robot back, or a
    path that grazes another robot without a collision (eq. 5), stalls it.
    With odometry noise declared (``noisy``) |z_e| is its mean over the steps from
    STALL_TIME - STALL_WINDOW after the last checkpoint to this one (the checkpoint's among
    them): heading noise sigma moves a slot's VR by sigma |(r, l)| (0.44 m at 50 m under
    0.5 deg), and single samples past STALL_ERROR stalled robots in formation; a mean over
    the whole span lagged a robot the layer let go within it (docs/comparison.md, session
    25). Without noise the checkpoint's own |z_e|, as before."""
    since = t - phase_f[n][S_CHECK_T]
    due = since >= STALL_TIME - PHASE_END_TOLERANCE
    window = noisy and since >= STALL_TIME - STALL_WINDOW - PHASE_END_TOLERANCE
    if not (due or window):
        return False
    ex, ey = formation_error(poses[n], poses[REF], clearance[n][0], clearance[n][1])
    err = norm2(ex, ey)
    if window:
        phase_f[n][S_CHECK_SUM] += err
        phase_f[n][S_CHECK_N] += 1.0
    if not due:
        return False
    if noisy:
        err = phase_f[n][S_CHECK_SUM] / phase_f[n][S_CHECK_N]
    last = phase_f[n][S_CHECK_E]
    _check_afresh(t, n, phase_f)
    phase_f[n][S_CHECK_E] = err
    return last > 0.0 and err > STALL_ERROR and err > STALL_RATIO * last


@jitable(inline=True)
def _check_afresh(t, n, phase_f):
    """Begin robot n's next span of the progress check (_stalled) at t."""
    phase_f[n][S_CHECK_T] = t
    phase_f[n][S_CHECK_SUM] = 0.0
    phase_f[n][S_CHECK_N] = 0.0


@jitable(inline=True)
def _held(t, n, poses, twists, clearance, look, phase_f):
    """Has robot n been held back for HOLD_TIME: its |z_e| above STALL_ERROR, and its speed
    the way eq. (9) asks below HOLD_SHARE of the one it asks (capped by the base's, at least
    HOLD_SPEED, with the reference's speed as heard) since ``phase_f[n][S_FREE_T]``? What
    holds it is not read (the supervisor hears speeds, not the follower's filter): the
    safety layer, mostly; a robot that turns in place or lost its inputs counts too, and it
    yields only where it collides (eq. 5). The clock runs whether or not it collides.
    (A time, not one step: a robot that starts at rest, or accelerates within its limits,
    is slower than VR asks for a moment without being held; on a base with an acceleration
    limit HOLD_TIME plus the time it takes to reach the speed asked from rest: more than it
    needs to pass HOLD_SHARE of it, on purpose, and without the motor lag.)"""
    ex, ey = formation_error(poses[n], poses[REF], clearance[n][0], clearance[n][1])
    v_vr, _ = vr_tracking_control(poses[n], poses[REF], twists[REF][0], clearance[n][0],
                                  clearance[n][1], look.gain)
    asked = min(abs(v_vr), look.v_cap)
    # the speed it has the way VR asks (a robot driven the other way is not getting there)
    along = twists[n][0] if v_vr >= 0.0 else -twists[n][0]
    if norm2(ex, ey) <= STALL_ERROR or asked < HOLD_SPEED or along >= HOLD_SHARE * asked:
        phase_f[n][S_FREE_T] = t
        return False
    # on a base with an acceleration limit, the time it needs to reach that speed from rest
    accel = look.base.limits.accel_max
    reach = asked / accel if accel > 0.0 else 0.0
    return t - phase_f[n][S_FREE_T] >= HOLD_TIME + reach - PHASE_END_TOLERANCE


@jitable(inline=True)
def _progress_check(t, poses, formation, noisy, mode, phase_f, phase_i, reach, events):
    """Every follower in VR whose progress check (_stalled) fails this step has stalled
    (event 'stalled', its other the robot that yields for it): the lower-priority robot
    that holds it back (_blocker, within ``reach`` = 2 (D + d) + D: the barrier keeps a robot
    with room to brake a little beyond eq. 5's circles, so nobody collides) yields for it
    (assumption iv); with none, it yields itself if it has two higher-priority robots to
    follow. ``phase_i[n][S_YIELD_FOR]``: whom robot n yields for this step; ``noisy``: the
    poses heard carry odometry noise (_stalled)."""
    prio, by_prio, clearance = formation
    R = len(by_prio)
    for j in range(R):
        phase_i[by_prio[j]][S_YIELD_FOR] = -1
    for j in range(1, R):
        n = by_prio[j]
        if mode[n] != VR or not _stalled(t, n, poses, clearance, noisy, phase_f):
            continue
        holder = _blocker(n, poses, prio, clearance, REF, reach)
        emit(events, K_STALLED, t, n, holder)
        if holder >= 0:
            phase_i[holder][S_YIELD_FOR] = n
        elif j >= 2:
            phase_i[n][S_YIELD_FOR] = n


@jitable(inline=True)
def _held_by_lower(t, poses, twists, formation, mode, phase_f, phase_i, reach, look, events):
    """(lower_yields) Every follower in VR held back (_held) by a lower-priority robot
    (_blocker) has that robot yield for it at once, as a stall does after the progress
    check's two checkpoints (event 'stalled', its other the robot that yields): the lower
    robot yields (assumption iv), not up to 2 STALL_TIME later."""
    prio, by_prio, clearance = formation
    for j in range(1, len(by_prio)):
        n = by_prio[j]
        if mode[n] != VR or not _held(t, n, poses, twists, clearance, look, phase_f):
            continue
        holder = _blocker(n, poses, prio, clearance, REF, reach)
        # (a holder that waits for its next design, FALLBACK_WAIT, is asked again then)
        if holder >= 0 and phase_i[holder][S_YIELD_FOR] < 0 and mode[holder] == VR and \
                t >= phase_f[holder][S_RETRY_T]:
            emit(events, K_STALLED, t, n, holder)
            phase_i[holder][S_YIELD_FOR] = n


@jitable
def _blocker(n, poses, prio, clearance, ref, reach):
    """The robot that holds stalled robot n back, if it is of lower priority: the robot
    nearest n within ``reach`` on n's side toward its formation target, -1 when there is
    none or it is the reference or of higher priority (then n yields itself)."""
    tx, ty = formation_target(poses[ref], clearance[n])[:2]
    dx, dy = tx - poses[n][0], ty - poses[n][1]
    near, best = -1, reach
    for m in range(len(poses)):
        ox, oy = poses[m][0] - poses[n][0], poses[m][1] - poses[n][1]
        rho = norm2(ox, oy)
        if m != n and rho < best and ox * dx + oy * dy > 0.0:
            near, best = m, rho
    if near < 0 or near == ref or prio[near] < prio[n]:
        return -1
    return near


@jitable
def _nearer_pair(lo, a, b, a0, b0, poses, d):
    """Are leaders a, b nearer robot lo than its leaders a0, b0 by more than d (the
    farther of each pair; d is the hysteresis that keeps two robots at nearly the same
    distance from taking turns)?"""
    if a < 0:
        return False
    return _farther(lo, a, b, poses) < _farther(lo, a0, b0, poses) - d


@jitable
def _farther(lo, i, j, poses):
    """The distance from robot lo of the farther of robots i, j."""
    return max(norm2(poses[i][0] - poses[lo][0], poses[i][1] - poses[lo][1]),
               norm2(poses[j][0] - poses[lo][0], poses[j][1] - poses[lo][1]))


@jitable(inline=True)
def switching_update(t, poses, twists, formation, rules, look, state, events):
    """Fig. 1 at time t for every robot (``poses[i]`` = (x, y, theta) of robot i, ``twists[i]``
    = (v, omega) as heard: where the lookahead's rollouts start their bases): phases
    that reached their T_r end (return_to_vr), then, in priority order, a robot in VR that
    collides with a higher-priority one (eq. 5) switches to l-l (switch_to_ll) or, with
    fewer than two possible leaders, stays in VR (unresolved, said once per episode).
    What the strategy does (``rules.caps``, strategy.py): without ``switches`` nobody
    switches; without ``on_collision`` a collision alone does not make a robot yield, but
    with ``on_hold`` a colliding robot in VR that has been held (_held) does, and with
    ``on_closing`` one that closes in on the higher one or is inside 2 D + margin
    (yielding.closing_on_higher);
    without ``designs`` P_x is the paper's (sec. 3.4, by rules.design) and T_r fixed,
    with it P_x and T_r by lookahead_design (``look``: its numbers); with ``guards``
    a robot in l-l that collides with a higher-priority robot other than its leaders, so
    that its leaders would now be a pair nearer by more than d, switches again, to a new
    phase; a phase that carries its robot beyond R_bar - D from the reference ends there
    (range_guard, then return_to_vr), and a robot that far stays in VR, which brings it
    back, before it may switch again; when a robot in VR stalls (_progress_check) the
    lower-priority robot that holds it back, or else the robot itself, switches as if it
    collided (stalled, then switch_to_ll); without it a robot in l-l is not checked.
    ``formation``: priorities and slots; ``state``: SwitchState; events go to ``events``.
    (Inlined into the step loop: called, its bundles' ~130 words were copied onto the stack
    at every step, ~70 ns of a 0.5 us step; docs/performance.md.)"""
    caps = rules.caps
    if not caps.switches:           # every robot tracks its VR; a safety filter guards
        return
    prio, by_prio, clearance = formation
    mode, leaders, phase_f, phase_i, unresolved = (state.mode, state.leaders, state.phase_f,
                                                   state.phase_i, state.unresolved)
    D, d, R_bar = rules.D, rules.d, rules.R_bar
    ref = REF
    R = len(by_prio)
    guard = R_bar - D                   # the range guard (as the lookahead's rollouts')
    for j in range(R):
        n = by_prio[j]
        if mode[n] != LL:
            continue
        # the range guard (Theorem 1): a phase that carries its robot to within D of
        # R_bar ends early
        early = caps.guards and norm2(poses[n][0] - poses[ref][0],
                                      poses[n][1] - poses[ref][1]) > guard
        if early:
            emit(events, K_RANGE_GUARD, t, n, ref)
        if early or t - phase_f[n][S_T0] >= phase_f[n][S_TR] - PHASE_END_TOLERANCE:
            a, b = leaders[n][0], leaders[n][1]
            lf = ll_distances(poses[n], (poses[a], poses[b]), D)
            err = max(abs(lf[0] - phase_f[n][S_LD0]), abs(lf[1] - phase_f[n][S_LD1]))
            row = emit(events, K_RETURN, t, n, -1)
            if row >= 0:
                _phase_row(events, row, n, leaders, phase_f, phase_i)
                events.floats[row][EF_LF0] = lf[0]
                events.floats[row][EF_LF1] = lf[1]
                events.floats[row][EF_LERR] = err
            mode[n] = VR
            _check_afresh(t, n, phase_f)        # the progress check starts afresh
            phase_f[n][S_CHECK_E] = 0.0
            phase_f[n][S_FREE_T] = t            # and the hold's clock
    if caps.guards:
        reach = 2.0 * (D + d) + D
        _progress_check(t, poses, formation, rules.noisy, mode, phase_f, phase_i, reach,
                        events)
        if caps.lower_yields:
            _held_by_lower(t, poses, twists, formation, mode, phase_f, phase_i, reach, look,
                           events)
    for j in range(R):
        lo = by_prio[j]
        # the stalled robot it yields for (itself, or one it holds back): _progress_check
        stall = phase_i[lo][S_YIELD_FOR] if caps.guards else -1
        held = (caps.on_hold and j > 0 and mode[lo] == VR and
                _held(t, lo, poses, twists, clearance, look, phase_f))
        held = held or (caps.on_closing and j > 0 and mode[lo] == VR and
                        closing_on_higher(j, poses, twists, by_prio, D, d, CLOSING_SPEED,
                                          2.0 * D + look.margin))
        if stall < 0 and not ((caps.on_collision or held) and
                              colliding_with_higher(j, poses, by_prio, D, d)):
            unresolved[lo] = 0
            continue
        if mode[lo] == LL and (not caps.guards or not colliding_with_new(
                j, poses, by_prio, D, d, leaders[lo][0], leaders[lo][1])):
            continue
        a, b, other = leaders_for(j, poses, prio, by_prio, D, d, R_bar)
        if other < 0:                   # stalled, not colliding: the robot it holds back,
            other = a if stall == lo else stall     # or for its own stall its nearer leader
        if mode[lo] == LL and not _nearer_pair(lo, a, b, leaders[lo][0], leaders[lo][1],
                                               poses, d):
            continue                    # its leaders are still the right ones
        if caps.guards and norm2(poses[lo][0] - poses[ref][0],
                                 poses[lo][1] - poses[ref][1]) > guard:
            continue                    # VR first brings it back within range
        found, des, target, l_desired = False, rules.design, (0.0, 0.0), (0.0, 0.0)
        case, theta_a, theta_b, inside = 0, 0.0, 0.0, False
        T_phase = rules.T_r
        if a >= 0 and not caps.designs:
            found, des, target, l_desired, case, theta_a, theta_b, inside = assign_target(
                (lo, a, b), poses, clearance, rules, rules.design)
        elif a >= 0:
            if mode[lo] == VR and t < phase_f[lo][S_RETRY_T]:
                continue
            found, kept, target, l_desired, T_phase = lookahead_design(
                (lo, j, a, b, stall if stall != lo else -1), t, poses, twists, formation,
                rules, look, state)
            if caps.waits and found and not kept and mode[lo] == VR:
                # a wait goes on while the designs that fail come within STALL_TIME of each
                # other (a stall is checked every STALL_TIME); after STALL_TIME of it the
                # fallback is taken, so that a robot no rollout can get out still moves
                if phase_f[lo][S_RETRY_T] == 0.0 or t - phase_f[lo][S_RETRY_T] > STALL_TIME:
                    phase_f[lo][S_WAIT_T0] = t      # (0: it has never waited)
                if t - phase_f[lo][S_WAIT_T0] < STALL_TIME:
                    phase_f[lo][S_RETRY_T] = t + FALLBACK_WAIT
                    continue
            des = LOOKAHEAD if kept else LOOKAHEAD_FALLBACK
            if found:
                case, theta_a, theta_b, inside = target_geometry((lo, a, b), poses, clearance,
                                                                 rules, target)
        if not found:
            if unresolved[lo] == 0:
                emit(events, K_UNRESOLVED, t, lo, other)
                unresolved[lo] = 1
            continue
        unresolved[lo] = 0
        mode[lo] = LL
        leaders[lo][0] = a
        leaders[lo][1] = b
        phase_f[lo][S_T0] = t
        phase_f[lo][S_LD0] = l_desired[0]
        phase_f[lo][S_LD1] = l_desired[1]
        phase_f[lo][S_TX] = target[0]
        phase_f[lo][S_TY] = target[1]
        phase_f[lo][S_THETA_A] = theta_a
        phase_f[lo][S_THETA_B] = theta_b
        phase_f[lo][S_TR] = T_phase
        phase_i[lo][S_CASE] = case
        phase_i[lo][S_DESIGN] = des
        phase_i[lo][S_IN_AREA] = 1 if inside else 0
        row = emit(events, K_SWITCH, t, lo, other)
        if row >= 0:
            _phase_row(events, row, lo, leaders, phase_f, phase_i)


def decode_events(names, ev_i, ev_f, count):
    """The first ``count`` rows of the event buffers as Event objects."""
    out = []
    for row in range(min(count, len(ev_i))):
        ei, ef = ev_i[row], ev_f[row]
        kind = KINDS[int(ei[EI_KIND])]
        robot = names[int(ei[EI_ROBOT])]
        other = int(ei[EI_OTHER])
        if kind in (SWITCH_TO_LL, RETURN_TO_VR):
            phase = dict(leaders=(names[int(ei[EI_L1])], names[int(ei[EI_L2])]),
                         l_desired=(float(ef[EF_LD0]), float(ef[EF_LD1])),
                         case=CASES[int(ei[EI_CASE])], design=DESIGNS[int(ei[EI_DESIGN])],
                         target=(float(ef[EF_TX]), float(ef[EF_TY])),
                         target_in_area=bool(ei[EI_IN_AREA]),
                         theta_a=float(ef[EF_THETA_A]), theta_b=float(ef[EF_THETA_B]),
                         T_r=float(ef[EF_TR]))
            if kind == SWITCH_TO_LL:
                out.append(Event(kind, float(ef[EF_T]), robot, other=names[other], **phase))
            else:
                out.append(Event(kind, float(ef[EF_T]), robot,
                                 l_final=(float(ef[EF_LF0]), float(ef[EF_LF1])),
                                 l_error=float(ef[EF_LERR]), **phase))
        elif kind in (UNRESOLVED, RANGE_GUARD, STALLED):
            out.append(Event(kind, float(ef[EF_T]), robot,
                             other=names[other] if other >= 0 else ''))
        elif kind == 'input_lost':
            out.append(Event(kind, float(ef[EF_T]), robot, other=STATUS_NAMES[other]))
        elif kind in ('filtered', 'filter_stop', 'reference_yield', 'reference_resume') and \
                other >= 0:
            out.append(Event(kind, float(ef[EF_T]), robot, other=names[other]))
        else:
            out.append(Event(kind, float(ef[EF_T]), robot))
    return out


def assignment_of(names, i, leaders, phase_f, phase_i):
    """Robot i's l-l phase as the LLAssignment the supervisor sends."""
    return LLAssignment(
        robot=names[i], leaders=(names[int(leaders[i][0])], names[int(leaders[i][1])]),
        l_desired=(float(phase_f[i][S_LD0]), float(phase_f[i][S_LD1])),
        t_start=float(phase_f[i][S_T0]),
        case=CASES[int(phase_i[i][S_CASE])], design=DESIGNS[int(phase_i[i][S_DESIGN])],
        target=(float(phase_f[i][S_TX]), float(phase_f[i][S_TY])),
        target_in_area=bool(phase_i[i][S_IN_AREA]), theta_a=float(phase_f[i][S_THETA_A]),
        theta_b=float(phase_f[i][S_THETA_B]), T_r=float(phase_f[i][S_TR]))


def design_code(sc):
    """The P_x design of a Scenario as the engine's code (FIXED or AUTO)."""
    return AUTO if sc.target_design == 'auto' else FIXED


def rules_of(sc):
    """The SwitchingRules of a Scenario."""
    return SwitchingRules(capabilities_of(sc), design_code(sc), sc.D, sc.d, sc.R_bar,
                          sc.T_r, tuple(sc.l_desired), sc.target_margin,
                          any(sc.odom_noise))


def formation_of(sc):
    """The Formation of a Scenario, as arrays (the engine's and SwitchingLogic's)."""
    prio = [rb.priority for rb in sc.robots]
    return Formation(np.array(prio, dtype=np.int64),
                     np.array(sorted(range(len(prio)), key=prio.__getitem__), dtype=np.int64),
                     np.array(clearances(sc), dtype=float))


def new_switch_state(R, batch=()):
    """The SwitchState of R robots in VR, as arrays of shape ``batch`` + (R, ...) (the
    engine's samples: ``batch`` = (S,))."""
    i8 = np.int64
    lead = tuple(batch) + (R,)
    return SwitchState(mode=np.full(lead, VR, i8), leaders=np.full(lead + (2,), -1, i8),
                       phase_f=np.zeros(lead + (SW_FLOATS,)),
                       phase_i=np.zeros(lead + (SW_INTS,), i8), unresolved=np.zeros(lead, i8),
                       roll=np.zeros(lead + (ROLL_FLOATS,)), roll_t=np.zeros(lead))


def clearances(sc):
    """(r, l) of every robot in the scenario's order, (0, 0) for the reference."""
    return [rb.clearance or (0.0, 0.0) for rb in sc.robots]


# switching_update compiled (engine.compiled), once per process: SwitchingLogic.switching
_COMPILED = None


def compile_switching(scenario):
    """Compile the supervisor's switching logic for ``scenario``'s bundles into the engine's
    cache (once: later SwitchingLogic loads it); True when it is compiled."""
    return SwitchingLogic(scenario, compile=True).compiled


class SwitchingLogic:
    """Fig. 1 for N robots, for a caller that speaks in names (the supervisor node).
    ``update(t, poses, twists)`` once per sampling step with {name: (x, y, theta)} and
    {name: (v, omega)}; ``modes`` holds
    the current LLAssignment of each robot in l-l, None for VR (by priority). The state and
    the events are arrays of the engine's types, which ``switching`` (switching_update,
    compiled or itself: _switching) changes in place; the poses, twists and formation it
    is given are arrays compiled, lists in Python (which reads numpy's scalars slowly: 0.74
    against 0.17 ms a step at 24 followers, docs/performance.md)."""

    def __init__(self, scenario, compile=None):
        sc = self.sc = scenario
        self.names = [rb.name for rb in sc.robots]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.formation = formation_of(sc)
        self.rules = rules_of(sc)
        self.look = lookahead_of(sc)
        R = len(self.names)
        self.state = new_switch_state(R)
        self.buffers = new_buffers(2 * R)
        self.modes = {self.names[i]: None for i in self.formation.by_prio}
        self.switching = self._switching(compile)
        self.compiled = self.switching is not switching_update
        if not self.compiled:
            self.formation = Formation(*(a.tolist() for a in self.formation))

    def _arguments(self, t, poses, twists):
        """switching_update's arguments at t: ``poses`` (R, 3) and ``twists`` (R, 2) in the
        scenario's order."""
        return (t, poses, twists, self.formation, self.rules, self.look, self.state,
                self.buffers)

    def _switching(self, compile=None):
        """switching_update compiled for this logic's arguments (at construction) where
        numba is and FORMATION_JIT is not 0, when it is cached (then it loads in 0.4 s) or
        ``compile`` asks; else switching_update itself, and where a design can happen one
        line says so (a design in Python stalls a 100 Hz loop for seconds). A node does not
        compile on its own: 40-85 s at its start would stall a graph's start (a run script's
        processes wait for each other; test_faults' 60 s to start was missed so);
        ``compile_switching`` compiles it once."""
        global _COMPILED
        from . import engine            # (it imports this module)
        if not engine.jit_enabled() or compile is False:
            return switching_update
        if not compile and not engine.compiled_cached(switching_update):
            if self.rules.caps.designs:
                print("formation: the supervisor's switching logic runs as Python (not "
                      'compiled yet: formation_ros.core.switching.compile_switching, or '
                      'bash scripts/setup.sh, compiles it once)', file=sys.stderr, flush=True)
            return switching_update
        if _COMPILED is None:
            _COMPILED = engine.compiled(switching_update, "the supervisor's switching logic",
                                        '40 s')
        if _COMPILED is None:           # no numba
            return switching_update
        import numba
        R = len(self.names)
        _COMPILED.compile(tuple(numba.typeof(a) for a in self._arguments(
            0.0, np.zeros((R, 3)), np.zeros((R, 2)))))
        return _COMPILED

    @property
    def mode(self):
        return self.state.mode

    def update(self, t, poses, twists=None):
        """Advance the logic to time t given every robot's pose and twist ({name: (v,
        omega)}; None: every robot at rest); returns this step's events."""
        events = self.buffers
        events.count[0] = 0
        seen = [poses[n] for n in self.names]
        heard = [twists[n] if twists else (0.0, 0.0) for n in self.names]
        if self.compiled:
            seen, heard = np.array(seen, dtype=float), np.array(heard, dtype=float)
        self.switching(*self._arguments(float(t), seen, heard))
        n = events.count[0]
        if n == 0:
            return []
        if n > len(events.ints):
            raise RuntimeError('switching: more events in a step than robots twice')
        st = self.state
        out = decode_events(self.names, events.ints, events.floats, n)
        for ev in out:
            i = self.index[ev.robot]
            if ev.kind == SWITCH_TO_LL:
                self.modes[ev.robot] = assignment_of(self.names, i, st.leaders, st.phase_f,
                                                     st.phase_i)
            elif ev.kind == RETURN_TO_VR:
                self.modes[ev.robot] = None
        return out

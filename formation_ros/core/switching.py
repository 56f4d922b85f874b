"""The switching logic of Fig. 1, for any number of followers, and its events.

At every sampling step every pair is checked with eq. (5). Of a colliding pair the robot
with the lower priority (the larger number; the reference never yields) switches from VR
tracking to l-l control for T_r, then back to VR; its leaders and the paper's P_x are
yielding.py's. The strategy ``paper`` is that; ``lookahead`` designs P_x and T_r of each
phase (lookahead.py) and keeps checking a robot in l-l (switching_update's docstring).

``switching_update`` is the logic (jitable: the engine compiles it, the supervisor node calls
it as Python); ``SwitchingLogic`` keeps its state for a caller that speaks in robot names.
Robots are indices in the scenario's order (0 is the reference).
"""

import dataclasses
import math

from .accessible_area import CASES
from .events import (EF_LD0, EF_LD1, EF_LERR, EF_LF0, EF_LF1, EF_T, EF_THETA_A, EF_THETA_B,
                     EF_TR, EF_TX, EF_TY, EI_CASE, EI_DESIGN, EI_IN_AREA, EI_KIND, EI_L1, EI_L2,
                     EI_OTHER, EI_ROBOT, K_RANGE_GUARD, K_RETURN, K_STALLED, K_SWITCH,
                     K_UNRESOLVED, KINDS, RANGE_GUARD, RETURN_TO_VR, STALLED, STATUS_NAMES,
                     SWITCH_TO_LL, UNRESOLVED, emit, new_buffers)
from .jit import jitable, norm2
from .ll_control import ll_distances
from .ll_phase import (LL, S_CASE, S_CHECK_E, S_CHECK_T, S_DESIGN, S_IN_AREA, S_LD0, S_LD1,
                       S_T0, S_THETA_A, S_THETA_B, S_TR, S_TX, S_TY, SW_FLOATS, SW_INTS, VR)
from .lookahead import ROLL_FLOATS, lookahead_design, lookahead_numbers
from .virtual_robot import formation_error
from .yielding import (AUTO, DESIGNS, FIXED, LOOKAHEAD, LOOKAHEAD_FALLBACK,
                       assign_target, colliding_with_higher, colliding_with_new,
                       formation_target, leaders_for, target_geometry)

__all__ = ['Event', 'LLAssignment', 'RETURN_TO_VR', 'SWITCH_TO_LL', 'UNRESOLVED',
           'SwitchingLogic', 'formation_target', 'switching_update']

# a phase ends at the first step with t - t_start >= T_r (up to float rounding of k * dt)
PHASE_END_TOLERANCE = 1e-9
# the lookahead's progress check (_stalled): every STALL_TIME [s], a robot in VR whose
# |z_e| is above STALL_ERROR [m] and above STALL_RATIO of its last check has stalled
STALL_TIME, STALL_ERROR, STALL_RATIO = 1.0, 1.0, 0.9
# the switching strategy (scenario parameter ``strategy``)
PAPER, LOOKAHEAD_STRATEGY, NO_SWITCHING = 0, 1, 2
STRATEGY_CODES = {'paper': PAPER, 'lookahead': LOOKAHEAD_STRATEGY, 'cbf': NO_SWITCHING}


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
def _phase_row(ev_i, ev_f, row, n, leaders, phase_f, phase_i):
    """Copy robot n's l-l phase into event row ``row``."""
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
def _stalled(t, n, poses, clearance, ref, phase_f):
    """The lookahead's progress check of robot n in VR, every STALL_TIME: is its |z_e| above
    STALL_ERROR and not below STALL_RATIO of the last checkpoint's (under eq. 10 alone it
    falls to exp(-lambda STALL_TIME) of it)? A safety layer that holds a robot back, or a
    path that grazes another robot without a collision (eq. 5), stalls it."""
    if t - phase_f[n][S_CHECK_T] < STALL_TIME - PHASE_END_TOLERANCE:
        return False
    ex, ey = formation_error(poses[n], poses[ref], clearance[n][0], clearance[n][1])
    err = norm2(ex, ey)
    last = phase_f[n][S_CHECK_E]
    phase_f[n][S_CHECK_T] = t
    phase_f[n][S_CHECK_E] = err
    return last > 0.0 and err > STALL_ERROR and err > STALL_RATIO * last


@jitable(inline=True)
def _nearer_pair(lo, a, b, a0, b0, poses, d):
    """Are leaders a, b nearer robot lo than its leaders a0, b0 by more than d (the
    farther of each pair; d is the hysteresis that keeps two robots at nearly the same
    distance from taking turns)?"""
    if a < 0:
        return False
    return _farther(lo, a, b, poses) < _farther(lo, a0, b0, poses) - d


@jitable(inline=True)
def _farther(lo, i, j, poses):
    """The distance from robot lo of the farther of robots i, j."""
    return max(norm2(poses[i][0] - poses[lo][0], poses[i][1] - poses[lo][1]),
               norm2(poses[j][0] - poses[lo][0], poses[j][1] - poses[lo][1]))


@jitable
def switching_update(t, poses, prio, by_prio, clearance, ref, D, d, R_bar, T_r, design,
                     l_fixed, margin, strategy, look, roll, mode, leaders, phase_f, phase_i,
                     unresolved, ev_i, ev_f, ev_n):
    """Fig. 1 at time t for every robot (``poses[i]`` = (x, y, theta) of robot i): phases
    that reached their T_r end (return_to_vr), then, in priority order, a robot in VR that
    collides with a higher-priority one (eq. 5) switches to l-l (switch_to_ll) or, with
    fewer than two possible leaders, stays in VR (unresolved, said once per episode).
    ``strategy`` PAPER: P_x by ``design`` (sec. 3.4), T_r fixed, a robot in l-l is not
    checked. LOOKAHEAD_STRATEGY: P_x and T_r by lookahead_design (``look``: its numbers,
    ``roll``: its scratch); a robot in l-l that collides with a higher-priority robot
    other than its leaders, so that its leaders would now be a pair nearer by more than d,
    switches again, to a new phase; a phase that carries its robot
    beyond R_bar - D from the reference ends there (range_guard, then return_to_vr),
    and a robot that far stays in VR, which brings it back, before it may switch again; a
    robot in VR whose formation error stalls (_stalled) switches to a designed phase as if
    it collided (stalled, then switch_to_ll). NO_SWITCHING (strategy 'cbf'): nobody
    switches.
    State: ``mode[i]`` (VR / LL), ``leaders[i]``, ``phase_f[i]``, ``phase_i[i]`` (the phase),
    ``unresolved[i]``; events go to the buffers."""
    if strategy == NO_SWITCHING:        # every robot tracks its VR; a safety filter guards
        return
    R = len(by_prio)
    guard = R_bar - D                   # the lookahead's range guard (as its rollouts')
    for j in range(R):
        n = by_prio[j]
        if mode[n] != LL:
            continue
        # the lookahead's range guard (Theorem 1): a phase that carries its robot to within
        # D of R_bar ends early
        early = strategy != PAPER and norm2(poses[n][0] - poses[ref][0],
                                            poses[n][1] - poses[ref][1]) > guard
        if early:
            emit(ev_i, ev_f, ev_n, K_RANGE_GUARD, t, n, ref)
        if early or t - phase_f[n][S_T0] >= phase_f[n][S_TR] - PHASE_END_TOLERANCE:
            a, b = leaders[n][0], leaders[n][1]
            lf = ll_distances(poses[n], (poses[a], poses[b]), D)
            err = max(abs(lf[0] - phase_f[n][S_LD0]), abs(lf[1] - phase_f[n][S_LD1]))
            row = emit(ev_i, ev_f, ev_n, K_RETURN, t, n, -1)
            if row >= 0:
                _phase_row(ev_i, ev_f, row, n, leaders, phase_f, phase_i)
                ev_f[row][EF_LF0] = lf[0]
                ev_f[row][EF_LF1] = lf[1]
                ev_f[row][EF_LERR] = err
            mode[n] = VR
            phase_f[n][S_CHECK_T] = t           # the progress check starts afresh
            phase_f[n][S_CHECK_E] = 0.0
    for j in range(R):
        lo = by_prio[j]
        # (a robot with fewer than two higher-priority robots has no one to yield to)
        stalled = strategy != PAPER and j >= 2 and mode[lo] == VR and _stalled(
            t, lo, poses, clearance, ref, phase_f)
        if stalled:
            emit(ev_i, ev_f, ev_n, K_STALLED, t, lo, -1)
        elif not colliding_with_higher(j, poses, by_prio, D, d):
            unresolved[lo] = 0
            continue
        if mode[lo] == LL and (strategy == PAPER or not colliding_with_new(
                j, poses, by_prio, D, d, leaders[lo][0], leaders[lo][1])):
            continue
        a, b, other = leaders_for(j, poses, prio, by_prio, D, d, R_bar)
        if other < 0:
            other = a                   # stalled, not colliding: its nearer leader
        if mode[lo] == LL and not _nearer_pair(lo, a, b, leaders[lo][0], leaders[lo][1],
                                               poses, d):
            continue                    # its leaders are still the right ones
        if strategy != PAPER and norm2(poses[lo][0] - poses[ref][0],
                                       poses[lo][1] - poses[ref][1]) > guard:
            continue                    # VR first brings it back within range
        found, des, target, l_desired = False, design, (0.0, 0.0), (0.0, 0.0)
        case, theta_a, theta_b, inside = 0, 0.0, 0.0, False
        T_phase = T_r
        if a >= 0 and strategy == PAPER:
            found, des, target, l_desired, case, theta_a, theta_b, inside = assign_target(
                lo, a, b, poses, clearance, ref, D, d, R_bar, design, l_fixed, margin)
        elif a >= 0:
            found, kept, target, l_desired, T_phase = lookahead_design(
                lo, j, a, b, t, poses, prio, by_prio, mode, leaders, phase_f, clearance, ref,
                D, d, R_bar, T_r, margin, look, roll)
            des = LOOKAHEAD if kept else LOOKAHEAD_FALLBACK
            if found:
                case, theta_a, theta_b, inside = target_geometry(lo, a, b, poses, clearance,
                                                                 ref, D, R_bar, target)
        if not found:
            if unresolved[lo] == 0:
                emit(ev_i, ev_f, ev_n, K_UNRESOLVED, t, lo, other)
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
        row = emit(ev_i, ev_f, ev_n, K_SWITCH, t, lo, other)
        if row >= 0:
            _phase_row(ev_i, ev_f, row, lo, leaders, phase_f, phase_i)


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
        elif kind in (UNRESOLVED, RANGE_GUARD):
            out.append(Event(kind, float(ef[EF_T]), robot,
                             other=names[other] if other >= 0 else ''))
        elif kind == STALLED:
            out.append(Event(kind, float(ef[EF_T]), robot))
        elif kind == 'input_lost':
            out.append(Event(kind, float(ef[EF_T]), robot, other=STATUS_NAMES[other]))
        elif kind in ('filtered', 'filter_stop') and other >= 0:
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


def clearances(sc):
    """(r, l) of every robot in the scenario's order, (0, 0) for the reference."""
    return [rb.clearance or (0.0, 0.0) for rb in sc.robots]


class SwitchingLogic:
    """Fig. 1 for N robots, for a caller that speaks in names (the supervisor node).
    ``update(t, poses)`` once per sampling step with {name: (x, y, theta)}; ``modes`` holds
    the current LLAssignment of each robot in l-l, None for VR (by priority)."""

    def __init__(self, scenario):
        sc = self.sc = scenario
        self.names = [rb.name for rb in sc.robots]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.prio = [rb.priority for rb in sc.robots]
        self.by_prio = sorted(range(len(self.names)), key=self.prio.__getitem__)
        self.clearance = clearances(sc)
        self.design = design_code(sc)
        R = len(self.names)
        self.mode = [VR] * R
        self.leaders = [[-1, -1] for _ in range(R)]
        self.phase_f = [[0.0] * SW_FLOATS for _ in range(R)]
        self.phase_i = [[0] * SW_INTS for _ in range(R)]
        self.unresolved = [0] * R
        self.buffers = new_buffers(2 * R)
        self.modes = {self.names[i]: None for i in self.by_prio}
        self.strategy = STRATEGY_CODES[sc.strategy]
        self.look = lookahead_numbers(sc)
        self.roll = [[0.0] * ROLL_FLOATS for _ in range(R)]

    def update(self, t, poses):
        """Advance the logic to time t given every robot's pose; returns this step's events."""
        sc = self.sc
        ev_i, ev_f, ev_n = self.buffers
        ev_n[0] = 0
        seen = [poses[n] for n in self.names]
        switching_update(t, seen, self.prio, self.by_prio, self.clearance, 0, sc.D, sc.d,
                         sc.R_bar, sc.T_r, self.design, sc.l_desired, sc.target_margin,
                         self.strategy, self.look, self.roll,
                         self.mode, self.leaders, self.phase_f, self.phase_i, self.unresolved,
                         ev_i, ev_f, ev_n)
        if ev_n[0] == 0:
            return []
        if ev_n[0] > len(ev_i):
            raise RuntimeError('switching: more events in a step than robots twice')
        events = decode_events(self.names, ev_i, ev_f, ev_n[0])
        for ev in events:
            i = self.index[ev.robot]
            if ev.kind == SWITCH_TO_LL:
                self.modes[ev.robot] = assignment_of(self.names, i, self.leaders, self.phase_f,
                                                     self.phase_i)
            elif ev.kind == RETURN_TO_VR:
                self.modes[ev.robot] = None
        return events


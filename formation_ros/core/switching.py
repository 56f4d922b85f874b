"""The switching logic of Fig. 1, for any number of followers, and its events.

At every sampling step every pair is checked with eq. (5). Of a colliding pair the robot
with the lower priority (the larger number; the reference never yields) switches from VR
tracking to l-l control for T_r, then back to VR. Its two leaders: the higher-priority robots
it collides with, nearest first, then the nearest other higher-priority robots within R_bar,
two in all, ordered by priority (leader 1 is the higher). With three robots this is the
paper's rule: the lowest-priority follower yields to the reference and the other follower.

``switching_update`` is the logic (jitable: the engine compiles it, the supervisor node calls
it as Python); ``SwitchingLogic`` keeps its state for a caller that speaks in robot names.
Robots are indices in the scenario's order (0 is the reference).
"""

import dataclasses
import math

from .accessible_area import (CASES, auto_point, circles_point, in_accessible_area,
                              target_case_code)
from .collision import collision_function
from .events import (EF_LD0, EF_LD1, EF_LERR, EF_LF0, EF_LF1, EF_T, EF_THETA_A, EF_THETA_B,
                     EF_TX, EF_TY, EI_CASE, EI_DESIGN, EI_IN_AREA, EI_KIND, EI_L1, EI_L2,
                     EI_OTHER, EI_ROBOT, K_RETURN, K_SWITCH, K_UNRESOLVED, KINDS,
                     RETURN_TO_VR, STATUS_NAMES, SWITCH_TO_LL, UNRESOLVED, emit,
                     new_buffers)
from .jit import jitable, norm2
from .ll_control import ll_distances, point_ahead
from .virtual_robot import follower_pose_for

__all__ = ['Event', 'LLAssignment', 'RETURN_TO_VR', 'SWITCH_TO_LL', 'UNRESOLVED',
           'SwitchingLogic', 'formation_target', 'switching_update']

# a phase ends at the first step with t - t_start >= T_r (up to float rounding of k * dt)
PHASE_END_TOLERANCE = 1e-9
VR, LL = 0, 1
FIXED, AUTO, AUTO_FALLBACK = 0, 1, 2
DESIGNS = ('fixed', 'auto', 'auto-fallback')
# a robot's l-l phase, floats: t_start, l_desired (2), P_x (2), theta_a, theta_b
S_T0, S_LD0, S_LD1, S_TX, S_TY, S_THETA_A, S_THETA_B = range(7)
SW_FLOATS = 7
# ints: case, design, target in area
S_CASE, S_DESIGN, S_IN_AREA = range(3)
SW_INTS = 3


@dataclasses.dataclass(frozen=True)
class LLAssignment:
    """What the supervisor tells a yielding robot: l-l with these leaders and targets."""

    robot: str
    leaders: tuple          # (leader 1, leader 2), by priority
    l_desired: tuple        # (l_13^d, l_23^d)
    t_start: float
    case: str               # 'outside' / 'inside' (sec. 3.4, theta_a < theta_b)
    design: str             # 'fixed', 'auto' or 'auto-fallback'
    target: tuple           # P_x, the point robot 3's controlled point reaches
    target_in_area: bool    # P_x inside the accessible area (exact geometry)
    theta_a: float
    theta_b: float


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

    def as_dict(self):
        out = dataclasses.asdict(self)
        for key in ('leaders', 'l_desired', 'target', 'l_final'):
            out[key] = list(out[key])
        for key in ('theta_a', 'theta_b', 'l_error'):
            if math.isnan(out[key]):
                out[key] = None
        return out


@jitable
def formation_target(reference_pose, clearance):
    """TG: where a follower stands in formation, its VR on the reference, heading theta_r."""
    return follower_pose_for(reference_pose, reference_pose[2], clearance[0], clearance[1])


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


@jitable
def _nearest_two(first, second, d_first, d_second, n, dn):
    """Keep the two nearest (stable: of equals the earlier stays ahead), -1 for none yet."""
    if first < 0 or dn < d_first:
        return n, first, dn, d_first
    if second < 0 or dn < d_second:
        return first, n, d_first, dn
    return first, second, d_first, d_second


@jitable
def leaders_for(j, poses, prio, by_prio, D, d, R_bar):
    """The two l-l leaders of the robot at place j of the priority order (module docstring),
    by priority, and the first robot it collides with; (-1, -1, other) when it has fewer
    than two possible leaders."""
    lo = by_prio[j]
    me = poses[lo]
    c1, c2, e1, e2 = -1, -1, 0.0, 0.0
    other = -1
    for i in range(j):                          # the ones it collides with, eq. (5)
        hi = by_prio[i]
        if collision_function(poses[hi], me, D, d) <= 0.0:
            if other < 0:
                other = hi
            c1, c2, e1, e2 = _nearest_two(c1, c2, e1, e2, hi,
                                          norm2(poses[hi][0] - me[0], poses[hi][1] - me[1]))
    if c2 < 0:                                  # then the nearest others within R_bar
        o1, o2, f1, f2 = -1, -1, 0.0, 0.0
        for i in range(j):
            hi = by_prio[i]
            if hi == c1:
                continue
            dn = norm2(poses[hi][0] - me[0], poses[hi][1] - me[1])
            if dn <= R_bar:
                o1, o2, f1, f2 = _nearest_two(o1, o2, f1, f2, hi, dn)
        if c1 < 0:
            c1, c2 = o1, o2
        else:
            c2 = o1
    if c1 < 0 or c2 < 0:
        return -1, -1, other
    if prio[c1] > prio[c2]:
        c1, c2 = c2, c1
    return c1, c2, other


@jitable(inline=True)
def colliding_with_higher(j, poses, by_prio, D, d):
    """Does the robot at place j of the priority order collide (eq. 5) with a higher one?"""
    lo = by_prio[j]
    for i in range(j):
        if collision_function(poses[by_prio[i]], poses[lo], D, d) <= 0.0:
            return True
    return False


@jitable
def assign_target(lo, a, b, poses, clearance, ref, D, d, R_bar, design, l_fixed, margin):
    """Sec. 3.4 at a switch of robot ``lo`` with leaders a, b: (found, design, P_x,
    l_desired, case, theta_a, theta_b, P_x in the accessible area)."""
    l1, l2 = poses[a], poses[b]
    rp = poses[ref]
    me = poses[lo]
    p3 = point_ahead(me, D)
    tg = formation_target(rp, clearance[lo])
    if b == ref:
        center, far = l2, l1
    else:
        center, far = l1, l2
    case, theta_a, theta_b = target_case_code(center, me, far, tg)
    found = False
    target = (0.0, 0.0)
    l_desired = (l_fixed[0], l_fixed[1])
    if design == FIXED:
        found, target = circles_point(l1, l2, l_desired, p3)
        if not found:
            design = AUTO_FALLBACK
    if not found:
        found, target = auto_point(rp, l1, l2, p3, point_ahead(tg, D), R_bar,
                                   2.0 * (D + d) + D, margin, 0.5)
        if not found:
            return False, design, target, l_desired, case, theta_a, theta_b, False
        l_desired = (norm2(target[0] - l1[0], target[1] - l1[1]),
                     norm2(target[0] - l2[0], target[1] - l2[1]))
    inside = in_accessible_area(target, rp, l1, l2, p3, R_bar, 0.0)
    return True, design, target, l_desired, case, theta_a, theta_b, inside


@jitable
def switching_update(t, poses, prio, by_prio, clearance, ref, D, d, R_bar, T_r, design,
                     l_fixed, margin, mode, leaders, phase_f, phase_i, unresolved, ev_i, ev_f,
                     ev_n):
    """Fig. 1 at time t for every robot (``poses[i]`` = (x, y, theta) of robot i): phases
    that reached T_r end (return_to_vr), then, in priority order, a robot in VR that
    collides with a higher-priority one (eq. 5) switches to l-l (switch_to_ll) or, with
    fewer than two possible leaders, stays in VR (unresolved, said once per episode).
    State: ``mode[i]`` (VR / LL), ``leaders[i]``, ``phase_f[i]``, ``phase_i[i]`` (the phase),
    ``unresolved[i]``; events go to the buffers."""
    R = len(by_prio)
    for j in range(R):
        n = by_prio[j]
        if mode[n] == LL and t - phase_f[n][S_T0] >= T_r - PHASE_END_TOLERANCE:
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
    for j in range(R):
        lo = by_prio[j]
        if not colliding_with_higher(j, poses, by_prio, D, d):
            unresolved[lo] = 0
            continue
        if mode[lo] == LL:
            continue
        a, b, other = leaders_for(j, poses, prio, by_prio, D, d, R_bar)
        found, des, target, l_desired = False, design, (0.0, 0.0), (0.0, 0.0)
        case, theta_a, theta_b, inside = 0, 0.0, 0.0, False
        if a >= 0:
            found, des, target, l_desired, case, theta_a, theta_b, inside = assign_target(
                lo, a, b, poses, clearance, ref, D, d, R_bar, design, l_fixed, margin)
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
                         theta_a=float(ef[EF_THETA_A]), theta_b=float(ef[EF_THETA_B]))
            if kind == SWITCH_TO_LL:
                out.append(Event(kind, float(ef[EF_T]), robot, other=names[other], **phase))
            else:
                out.append(Event(kind, float(ef[EF_T]), robot,
                                 l_final=(float(ef[EF_LF0]), float(ef[EF_LF1])),
                                 l_error=float(ef[EF_LERR]), **phase))
        elif kind == UNRESOLVED:
            out.append(Event(kind, float(ef[EF_T]), robot, other=names[other]))
        elif kind == 'input_lost':
            out.append(Event(kind, float(ef[EF_T]), robot, other=STATUS_NAMES[other]))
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
        theta_b=float(phase_f[i][S_THETA_B]))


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

    def update(self, t, poses):
        """Advance the logic to time t given every robot's pose; returns this step's events."""
        sc = self.sc
        ev_i, ev_f, ev_n = self.buffers
        ev_n[0] = 0
        seen = [poses[n] for n in self.names]
        switching_update(t, seen, self.prio, self.by_prio, self.clearance, 0, sc.D, sc.d,
                         sc.R_bar, sc.T_r, self.design, sc.l_desired, sc.target_margin,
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


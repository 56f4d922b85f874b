"""The switching logic of Fig. 1, for any number of followers, and its events.

At every sampling step every pair is checked with eq. (5). Of a colliding pair the robot
with the lower priority (the larger number; the reference never yields) switches from VR
tracking to l-l control for T_r, then back to VR. Its two leaders: the higher-priority robots
it collides with, nearest first, then the nearest other higher-priority robots within R_bar,
two in all, ordered by priority (leader 1 is the higher). With three robots this is the
paper's rule: the lowest-priority follower yields to the reference and the other follower.
"""

import dataclasses
import math

from .accessible_area import auto_target, in_accessible_area, target_case, target_point
from .ll_control import ll_distances, point_ahead
from .virtual_robot import follower_pose_for

SWITCH_TO_LL = 'switch_to_ll'
RETURN_TO_VR = 'return_to_vr'
UNRESOLVED = 'unresolved'
# a phase ends at the first step with t - t_start >= T_r (up to float rounding of k * dt)
PHASE_END_TOLERANCE = 1e-9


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


def formation_target(reference_pose, clearance):
    """TG: where a follower stands in formation, its VR on the reference, heading theta_r."""
    return follower_pose_for(reference_pose, reference_pose[2], clearance[0], clearance[1])


class SwitchingLogic:
    """Fig. 1 for N robots. ``update(t, poses)`` once per sampling step; ``modes`` holds the
    current LLAssignment of each robot in l-l, None for VR."""

    def __init__(self, scenario):
        self.sc = scenario
        self.ref = scenario.reference.name
        self.priority = {rb.name: rb.priority for rb in scenario.robots}
        self.clearance = {rb.name: rb.clearance for rb in scenario.robots}
        by_prio = sorted(scenario.robots, key=lambda rb: rb.priority)
        self.by_priority = [rb.name for rb in by_prio]
        # (higher, lower) per pair; checked in a fixed order so runs are deterministic
        self.pairs = [(a.name, b.name) for i, a in enumerate(by_prio) for b in by_prio[i + 1:]]
        self.detect2 = 4.0 * (scenario.D + scenario.d) ** 2
        self.modes = {name: None for name in self.by_priority}
        self._unresolved = set()

    def update(self, t, poses):
        """Advance the logic to time t given every robot's pose; returns this step's events."""
        events = []
        sc = self.sc
        for name, asg in self.modes.items():
            if asg is not None and t - asg.t_start >= sc.T_r - PHASE_END_TOLERANCE:
                lf = ll_distances(poses[name], [poses[n] for n in asg.leaders], sc.D)
                err = max(abs(a - b) for a, b in zip(lf, asg.l_desired))
                events.append(Event(RETURN_TO_VR, t, name, asg.leaders, asg.l_desired,
                                    asg.case, asg.design, asg.target, asg.target_in_area,
                                    asg.theta_a, asg.theta_b, l_final=lf, l_error=err))
                self.modes[name] = None
        colliding = {}
        for hi, lo in self.pairs:
            p, q = poses[hi], poses[lo]
            dx, dy = p[0] - q[0], p[1] - q[1]
            if dx * dx + dy * dy - self.detect2 <= 0.0:       # eq. (5)
                colliding.setdefault(lo, []).append(hi)
        for lo in self.by_priority:
            if lo not in colliding:
                self._unresolved.discard(lo)
                continue
            if self.modes[lo] is not None:
                continue
            asg = self._assign(t, lo, colliding[lo], poses)
            if asg is None:
                if lo not in self._unresolved:
                    events.append(Event(UNRESOLVED, t, lo, other=colliding[lo][0]))
                    self._unresolved.add(lo)
                continue
            self._unresolved.discard(lo)
            self.modes[lo] = asg
            events.append(Event(SWITCH_TO_LL, t, lo, asg.leaders, asg.l_desired, asg.case,
                                asg.design, asg.target, asg.target_in_area, asg.theta_a,
                                asg.theta_b, other=colliding[lo][0]))
        return events

    def leaders_for(self, lo, colliding_with, poses):
        """The two l-l leaders of a yielding robot (see the module docstring), or None."""
        me = poses[lo]

        def dist(n):
            return math.hypot(poses[n][0] - me[0], poses[n][1] - me[1])

        chosen = sorted(colliding_with, key=dist)[:2]
        others = [n for n in self.by_priority
                  if self.priority[n] < self.priority[lo] and n not in chosen
                  and dist(n) <= self.sc.R_bar]
        chosen += sorted(others, key=dist)[:2 - len(chosen)]
        if len(chosen) < 2:
            return None
        return tuple(sorted(chosen, key=self.priority.get))

    def _assign(self, t, lo, colliding_with, poses):
        sc = self.sc
        leaders = self.leaders_for(lo, colliding_with, poses)
        if leaders is None:
            return None
        l1, l2 = poses[leaders[0]], poses[leaders[1]]
        ref = poses[self.ref]
        me = poses[lo]
        p3 = point_ahead(me, sc.D)
        tg = formation_target(ref, self.clearance[lo])
        center, other = (l1, l2) if leaders[0] == self.ref else (
            (l2, l1) if leaders[1] == self.ref else (l1, l2))
        case, theta_a, theta_b = target_case(center, me, other, tg)
        design = sc.target_design
        target = None
        if design == 'fixed':
            target = target_point(l1, l2, sc.l_desired, p3)
            if target is None:
                design = 'auto-fallback'
        if target is None:
            tg_ahead = point_ahead(tg, sc.D)
            target = auto_target(ref, l1, l2, p3, tg_ahead, sc.R_bar,
                                 2.0 * (sc.D + sc.d) + sc.D, sc.target_margin)
            if target is None:
                return None
            l_desired = (math.dist(target, l1[:2]), math.dist(target, l2[:2]))
        else:
            l_desired = tuple(sc.l_desired)
        inside = in_accessible_area(target, ref, l1, l2, p3, sc.R_bar)
        return LLAssignment(lo, leaders, l_desired, t, case, design, target, inside,
                            theta_a, theta_b)

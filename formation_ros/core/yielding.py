"""Who yields to whom, and where to (sec. 3.4): the leaders of a yielding robot and the
paper's design of its l-l target P_x (jitable; used by the switching logic and by the
lookahead's rollouts).

Of a colliding pair (eq. 5) the robot with the lower priority yields. Its two leaders: the
higher-priority robots it collides with, nearest first, then the nearest other
higher-priority robots within R_bar, two in all, ordered by priority (leader 1 is the
higher). With three robots this is the paper's rule: the lowest-priority follower yields to
the reference and the other follower.
"""

import math

from .accessible_area import auto_point, circles_point, in_accessible_area, target_case_code
from .collision import REF, collision_function
from .jit import jitable, norm2
from .ll_control import point_ahead
from .virtual_robot import follower_pose_for

# how P_x was designed (an event's ``design``)
FIXED, AUTO, AUTO_FALLBACK, LOOKAHEAD, LOOKAHEAD_FALLBACK = range(5)
DESIGNS = ('fixed', 'auto', 'auto-fallback', 'lookahead', 'lookahead-fallback')


@jitable
def formation_target(reference_pose, clearance):
    """TG: where a follower stands in formation, its VR on the reference, heading theta_r."""
    return follower_pose_for(reference_pose, reference_pose[2], clearance[0], clearance[1])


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


@jitable(inline=True)
def closing_on_higher(j, poses, twists, by_prio, D, d, speed, body):
    """Does the robot at place j collide (eq. 5) with a higher one that it closes in on
    faster than ``speed`` (the pair's centre distance falling, on the twists as heard), or
    that is nearer than ``body`` (the safety layer's 2 D + margin, which it keeps pairs out
    of and can only keep one inside from closing further: a start can be there)?"""
    lo = by_prio[j]
    p = poses[lo]
    for i in range(j):
        q = poses[by_prio[i]]
        if collision_function(q, p, D, d) > 0.0:
            continue
        dx, dy = p[0] - q[0], p[1] - q[1]
        rho = norm2(dx, dy)
        if rho < body:
            return True
        vl, vh = twists[lo][0], twists[by_prio[i]][0]
        opening = ((vl * math.cos(p[2]) - vh * math.cos(q[2])) * dx +
                   (vl * math.sin(p[2]) - vh * math.sin(q[2])) * dy) / rho
        if -opening > speed:
            return True
    return False


@jitable(inline=True)
def colliding_with_new(j, poses, by_prio, D, d, l1, l2):
    """Does the robot at place j collide (eq. 5) with a higher one other than l1, l2?"""
    lo = by_prio[j]
    for i in range(j):
        hi = by_prio[i]
        if hi != l1 and hi != l2 and collision_function(poses[hi], poses[lo], D, d) <= 0.0:
            return True
    return False


@jitable(inline=True)
def _case(lo, a, b, poses, tg, ref):
    """Sec. 3.4's case of robot lo's formation target tg: (case, theta_a, theta_b)."""
    if b == ref:
        center, far = poses[b], poses[a]
    else:
        center, far = poses[a], poses[b]
    return target_case_code(center, poses[lo], far, tg)


@jitable
def target_geometry(yielder, poses, clearance, rules, target):
    """(case, theta_a, theta_b, P_x in the accessible area) of a designed P_x for
    ``yielder`` = (the yielding robot, its leaders a, b)."""
    lo, a, b = yielder
    ref, D, R_bar = REF, rules.D, rules.R_bar
    tg = formation_target(poses[ref], clearance[lo])
    case, theta_a, theta_b = _case(lo, a, b, poses, tg, ref)
    inside = in_accessible_area(target, poses[ref], poses[a], poses[b],
                                point_ahead(poses[lo], D), R_bar, 0.0)
    return case, theta_a, theta_b, inside


@jitable
def assign_target(yielder, poses, clearance, rules, design):
    """Sec. 3.4 at a switch of ``yielder`` = (robot lo, its leaders a, b), P_x by ``design``
    (FIXED: rules.l_fixed, or AUTO): (found, design, P_x, l_desired, case, theta_a, theta_b,
    P_x in the accessible area)."""
    lo, a, b = yielder
    ref, D, d, R_bar = REF, rules.D, rules.d, rules.R_bar
    l_fixed, margin = rules.l_fixed, rules.margin
    l1, l2 = poses[a], poses[b]
    rp = poses[ref]
    me = poses[lo]
    p3 = point_ahead(me, D)
    tg = formation_target(rp, clearance[lo])
    case, theta_a, theta_b = _case(lo, a, b, poses, tg, ref)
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

"""The accessible area and the design of the l-l target P_x (sec. 3.4, Figs. 5-6).

The singular line passes through the two leaders (B_ll is singular when robot 3 is on it,
eq. 16). The accessible area is the disk of radius R_bar about the reference, cut by that line:
the part on the side where the yielding robot is. P_x is the point robot 3's controlled point
reaches at the end of l-l control; (l_13^d, l_23^d) are its distances to the two leaders.
"""

import math

import numpy as np

from .jit import jitable, norm2
from .kinematics import TWO_PI

OUTSIDE, INSIDE = 0, 1
CASES = ('outside', 'inside')
# the polar grid of the automatic P_x: radius steps of R_bar / 50, angle steps of 2 pi / 180
GRID_RADII, GRID_ANGLES = 50, 180


@jitable
def side_of_line(a, b, p):
    """Twice the signed area of (a, b, p): > 0 left of a->b, < 0 right, 0 on the line."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


@jitable
def clockwise_angle(center, frm, to):
    """Angle in [0, 2 pi) swept clockwise about ``center`` from point ``frm`` to point ``to``."""
    a_from = math.atan2(frm[1] - center[1], frm[0] - center[0])
    a_to = math.atan2(to[1] - center[1], to[0] - center[0])
    return (a_from - a_to) % TWO_PI


@jitable
def target_case_code(center, yielding, other_leader, target):
    """Sec. 3.4: (OUTSIDE if theta_a < theta_b else INSIDE, theta_a, theta_b).

    theta_a: clockwise from the yielding robot to the other leader, about ``center`` (the
    reference in the paper); theta_b: clockwise from the yielding robot to its formation
    target TG. Both in [0, 2 pi).
    """
    theta_a = clockwise_angle(center, yielding, other_leader)
    theta_b = clockwise_angle(center, yielding, target)
    return (OUTSIDE if theta_a < theta_b else INSIDE), theta_a, theta_b


def target_case(center, yielding, other_leader, target):
    """target_case_code with the case named: ('outside' | 'inside', theta_a, theta_b)."""
    case, theta_a, theta_b = target_case_code(center, yielding, other_leader, target)
    return CASES[case], theta_a, theta_b


@jitable
def in_accessible_area(point, reference, leader1, leader2, robot3, R_bar, margin=0.0):
    """True when ``point`` is within R_bar - margin of the reference and strictly on robot 3's
    side of the singular line through the leaders, at least ``margin`` from that line."""
    if norm2(point[0] - reference[0], point[1] - reference[1]) > R_bar - margin:
        return False
    side3 = side_of_line(leader1, leader2, robot3)
    sidep = side_of_line(leader1, leader2, point)
    base = norm2(leader2[0] - leader1[0], leader2[1] - leader1[1])
    if base == 0.0 or side3 == 0.0:
        return False
    return sidep * side3 > 0.0 and abs(sidep) / base >= margin


@jitable
def circles_point(leader1, leader2, l_desired, robot3_point):
    """(found, P_x): P_x from (l_13^d, l_23^d), the intersection of the circles about the
    leaders with those radii on robot 3's side of the singular line; found is False if the
    circles do not meet (eq. 24 and its companion |l_13^d - l_23^d| < rho_12 fail)."""
    x1, y1 = leader1[0], leader1[1]
    dx, dy = leader2[0] - x1, leader2[1] - y1
    rho = norm2(dx, dy)
    r1, r2 = l_desired[0], l_desired[1]
    if rho == 0.0 or rho >= r1 + r2 or rho <= abs(r1 - r2):
        return False, (0.0, 0.0)
    a = (r1 * r1 - r2 * r2 + rho * rho) / (2.0 * rho)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    mx, my = x1 + a * dx / rho, y1 + a * dy / rho
    nx, ny = -dy / rho, dx / rho          # left normal of leader1 -> leader2
    sign = 1.0 if side_of_line(leader1, leader2, robot3_point) >= 0.0 else -1.0
    return True, (mx + sign * h * nx, my + sign * h * ny)


def target_point(leader1, leader2, l_desired, robot3_point):
    """circles_point's P_x, or None if the circles do not meet."""
    found, point = circles_point(leader1, leader2, l_desired, robot3_point)
    return point if found else None


@jitable
def _admissible(px, py, reference, leader1, leader2, robot3_point, R_bar, need, margin,
                min_sine):
    """One candidate of the automatic P_x: the tests of auto_point's docstring."""
    if not in_accessible_area((px, py), reference, leader1, leader2, robot3_point, R_bar,
                              margin):
        return False
    d1 = norm2(px - leader1[0], py - leader1[1])
    d2 = norm2(px - leader2[0], py - leader2[1])
    if not (d1 >= need and d2 >= need):
        return False
    cross = (px - leader1[0]) * (py - leader2[1]) - (py - leader1[1]) * (px - leader2[0])
    return abs(cross) >= min_sine * d1 * d2


@jitable
def auto_point(reference, leader1, leader2, robot3_point, formation_target, R_bar,
               clearance, margin, min_sine=0.5):
    """(found, P_x) of the automatic design (our rule; the paper leaves it to the designer).

    Among the points of a fixed polar grid about the reference (radius step R_bar/50, angle
    step 2 pi/180) and TG itself, keep those that
      * lie in the accessible area with ``margin`` to the disk's rim and to the singular line,
      * are at least ``clearance + margin`` from both leaders (eq. 23 with a margin; the caller
        passes 2 (D + d) + D so that the robot's control point, D behind P_x, clears too),
      * see the two leaders under an angle whose sine is at least ``min_sine`` (well off the
        singular line, where B_ll is well conditioned: |det B_ll| = D |sin(g2 - g1)|),
    and take the one nearest the yielding robot's formation target TG (the first of equals).
    In the 'inside' case this is TG itself or close to it; in the 'outside' case (TG across
    the singular line) it is the nearest admissible point on the robot's own side, from which
    VR tracking may lead into the same collision again (docs/reproduction.md measures how
    often). found is False if no candidate qualifies.
    """
    base = norm2(leader2[0] - leader1[0], leader2[1] - leader1[1])
    side3 = side_of_line(leader1, leader2, robot3_point)
    if base == 0.0 or side3 == 0.0:
        return False, (0.0, 0.0)
    need = clearance + margin
    tx, ty = formation_target[0], formation_target[1]
    r_step = R_bar / GRID_RADII
    a_step = TWO_PI / GRID_ANGLES
    best, bx, by = math.inf, 0.0, 0.0
    found = False
    for i in range(1, GRID_RADII + 2):
        for j in range(GRID_ANGLES if i <= GRID_RADII else 1):
            if i <= GRID_RADII:
                r = R_bar if i == GRID_RADII else i * r_step
                a = j * a_step
                px = reference[0] + r * math.cos(a)
                py = reference[1] + r * math.sin(a)
            else:                   # TG itself: in the 'inside' case the natural choice
                px, py = tx, ty
            if _admissible(px, py, reference, leader1, leader2, robot3_point, R_bar, need,
                           margin, min_sine):
                cost = norm2(px - tx, py - ty)
                if cost < best:
                    best, bx, by, found = cost, px, py, True
    return found, (bx, by)


def auto_target(reference, leader1, leader2, robot3_point, formation_target, R_bar,
                clearance, margin, min_sine=0.5):
    """auto_point's P_x, or None if no candidate qualifies."""
    found, point = auto_point(reference, leader1, leader2, robot3_point, formation_target,
                              R_bar, clearance, margin, min_sine)
    return point if found else None


def accessible_area_polygon(reference, leader1, leader2, robot3_point, R_bar, n=120):
    """Boundary of the accessible area as a closed polygon [(x, y), ...]: the arc of the
    disk of radius R_bar about the reference on robot 3's side of the singular line, closed
    by the line's chord. Empty if the line misses the disk's side robot 3 is on."""
    ang = np.linspace(0.0, TWO_PI, n, endpoint=False)
    rim = np.stack([reference[0] + R_bar * np.cos(ang), reference[1] + R_bar * np.sin(ang)], 1)
    side3 = side_of_line(leader1, leader2, robot3_point)
    if side3 == 0.0:
        return []
    bx, by = leader2[0] - leader1[0], leader2[1] - leader1[1]
    keep = (bx * (rim[:, 1] - leader1[1]) - by * (rim[:, 0] - leader1[0])) * side3 > 0.0
    if not keep.any():
        return []
    # rotate so that the kept arc is contiguous, then close it along the chord
    start = int(np.argmax(~keep & np.roll(keep, -1))) + 1 if not keep.all() else 0
    order = np.roll(np.arange(n), -start)
    pts = [tuple(rim[i]) for i in order if keep[i]]
    return pts + [pts[0]]

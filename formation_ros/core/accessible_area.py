"""The accessible area and the design of the l-l target P_x (sec. 3.4, Figs. 5-6).

The singular line passes through the two leaders (B_ll is singular when robot 3 is on it,
eq. 16). The accessible area is the disk of radius R_bar about the reference, cut by that line:
the part on the side where the yielding robot is. P_x is the point robot 3's controlled point
reaches at the end of l-l control; (l_13^d, l_23^d) are its distances to the two leaders.
"""

import math

import numpy as np

from .kinematics import TWO_PI


def side_of_line(a, b, p):
    """Twice the signed area of (a, b, p): > 0 left of a->b, < 0 right, 0 on the line."""
    return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])


def clockwise_angle(center, frm, to):
    """Angle in [0, 2 pi) swept clockwise about ``center`` from point ``frm`` to point ``to``."""
    a_from = math.atan2(frm[1] - center[1], frm[0] - center[0])
    a_to = math.atan2(to[1] - center[1], to[0] - center[0])
    return (a_from - a_to) % TWO_PI


def target_case(center, yielding, other_leader, target):
    """Sec. 3.4: 'outside' if theta_a < theta_b else 'inside'.

    theta_a: clockwise from the yielding robot to the other leader, about ``center`` (the
    reference in the paper); theta_b: clockwise from the yielding robot to its formation
    target TG. Both in [0, 2 pi).
    """
    theta_a = clockwise_angle(center, yielding, other_leader)
    theta_b = clockwise_angle(center, yielding, target)
    return ('outside' if theta_a < theta_b else 'inside'), theta_a, theta_b


def in_accessible_area(point, reference, leader1, leader2, robot3, R_bar, margin=0.0):
    """True when ``point`` is within R_bar - margin of the reference and strictly on robot 3's
    side of the singular line through the leaders, at least ``margin`` from that line."""
    if math.hypot(point[0] - reference[0], point[1] - reference[1]) > R_bar - margin:
        return False
    side3 = side_of_line(leader1, leader2, robot3)
    sidep = side_of_line(leader1, leader2, point)
    base = math.hypot(leader2[0] - leader1[0], leader2[1] - leader1[1])
    if base == 0.0 or side3 == 0.0:
        return False
    return sidep * side3 > 0.0 and abs(sidep) / base >= margin


def target_point(leader1, leader2, l_desired, robot3_point):
    """P_x from (l_13^d, l_23^d): the intersection of the circles about the leaders with those
    radii, on robot 3's side of the singular line. None if the circles do not meet (eq. 24
    and its companion |l_13^d - l_23^d| < rho_12 fail)."""
    x1, y1 = leader1[0], leader1[1]
    dx, dy = leader2[0] - x1, leader2[1] - y1
    rho = math.hypot(dx, dy)
    r1, r2 = l_desired
    if rho == 0.0 or rho >= r1 + r2 or rho <= abs(r1 - r2):
        return None
    a = (r1 * r1 - r2 * r2 + rho * rho) / (2.0 * rho)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    mx, my = x1 + a * dx / rho, y1 + a * dy / rho
    nx, ny = -dy / rho, dx / rho          # left normal of leader1 -> leader2
    sign = 1.0 if side_of_line(leader1, leader2, robot3_point) >= 0.0 else -1.0
    return (mx + sign * h * nx, my + sign * h * ny)


def auto_target(reference, leader1, leader2, robot3_point, formation_target, R_bar,
                clearance, margin, min_sine=0.5):
    """The automatic design of P_x (our rule; the paper leaves it to the designer).

    Among the points of a fixed polar grid about the reference (radius step R_bar/50, angle
    step 2 pi/180), keep those that
      * lie in the accessible area with ``margin`` to the disk's rim and to the singular line,
      * are at least ``clearance + margin`` from both leaders (eq. 23 with a margin; the caller
        passes 2 (D + d) + D so that the robot's control point, D behind P_x, clears too),
      * see the two leaders under an angle whose sine is at least ``min_sine`` (well off the
        singular line, where B_ll is well conditioned: |det B_ll| = D |sin(g2 - g1)|),
    and return the one nearest the yielding robot's formation target TG. In the 'inside' case
    this is TG itself or close to it; in the 'outside' case (TG across the singular line) it
    is the nearest admissible point on the robot's own side, from which VR tracking may lead
    into the same collision again (docs/reproduction.md measures how often). None if no grid
    point qualifies.
    """
    radii = np.linspace(0.0, R_bar, 51)[1:]
    angles = np.linspace(0.0, TWO_PI, 181)[:-1]
    rr, aa = np.meshgrid(radii, angles, indexing='ij')
    px = reference[0] + rr.ravel() * np.cos(aa.ravel())
    py = reference[1] + rr.ravel() * np.sin(aa.ravel())
    # include TG itself: in the 'inside' case it is the natural choice
    px = np.append(px, formation_target[0])
    py = np.append(py, formation_target[1])
    ok = np.hypot(px - reference[0], py - reference[1]) <= R_bar - margin
    bx, by = leader2[0] - leader1[0], leader2[1] - leader1[1]
    base = math.hypot(bx, by)
    if base == 0.0:
        return None
    side3 = side_of_line(leader1, leader2, robot3_point)
    if side3 == 0.0:
        return None
    sidep = bx * (py - leader1[1]) - by * (px - leader1[0])
    ok &= (sidep * side3 > 0.0) & (np.abs(sidep) / base >= margin)
    need = clearance + margin
    d1 = np.hypot(px - leader1[0], py - leader1[1])
    d2 = np.hypot(px - leader2[0], py - leader2[1])
    ok &= (d1 >= need) & (d2 >= need)
    cross = (px - leader1[0]) * (py - leader2[1]) - (py - leader1[1]) * (px - leader2[0])
    with np.errstate(divide='ignore', invalid='ignore'):
        ok &= np.abs(cross) >= min_sine * d1 * d2
    tx, ty = formation_target[0], formation_target[1]
    if not ok.any():
        return None
    cost = np.hypot(px - tx, py - ty)
    cost[~ok] = np.inf
    k = int(np.argmin(cost))
    return (float(px[k]), float(py[k]))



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

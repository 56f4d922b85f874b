"""Collision detection on double circles (Definition 1, eqs. 4-5).

Every robot is covered by a circle of radius D (its body) and one of radius D + d (the
required clearance), both centred at its control point.
"""

from .jit import jitable, norm2


@jitable(inline=True)
def robot_distance(p_i, p_j):
    """Eq. (4): rho_ij, the distance between two control points."""
    return norm2(p_i[0] - p_j[0], p_i[1] - p_j[1])


@jitable(inline=True)
def collision_function(p_i, p_j, D, d):
    """Eq. (5): f_ij = rho_ij^2 - 4 (D + d)^2; f_ij > 0 is safe, f_ij <= 0 a collision."""
    dx = p_i[0] - p_j[0]
    dy = p_i[1] - p_j[1]
    return dx * dx + dy * dy - 4.0 * (D + d) ** 2


@jitable
def in_collision(p_i, p_j, D, d):
    """True when eq. (5) says robots i and j may collide (f_ij <= 0)."""
    return collision_function(p_i, p_j, D, d) <= 0.0


def in_contact(p_i, p_j, D):
    """True when the bodies (circles of radius D) touch: rho_ij <= 2 D."""
    return robot_distance(p_i, p_j) <= 2.0 * D


def robot_pairs(names):
    """Every pair (a, b) of ``names`` once, a before b in their order."""
    return [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]


def pair_distance_list(poses, pairs):
    """rho_ij (eq. 4) of each (i, j) of ``pairs``, a list in their order."""
    return [norm2(poses[a][0] - poses[b][0], poses[a][1] - poses[b][1]) for a, b in pairs]


def heard_robots(reference, assignment):
    """The robots a follower needs to hear: the reference (VR, eq. 9) and, in l-l, its two
    leaders (eq. 19). Within the communication range R_bar they reach it; beyond, not."""
    if assignment is None:
        return (reference,)
    return (reference,) + tuple(n for n in assignment.leaders if n != reference)

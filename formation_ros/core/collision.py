"""Collision detection on double circles (Definition 1, eqs. 4-5).

Every robot is covered by a circle of radius D (its body) and one of radius D + d (the
required clearance), both centred at its control point.
"""

import math


def robot_distance(p_i, p_j):
    """Eq. (4): rho_ij, the distance between two control points."""
    return math.hypot(p_i[0] - p_j[0], p_i[1] - p_j[1])


def collision_function(p_i, p_j, D, d):
    """Eq. (5): f_ij = rho_ij^2 - 4 (D + d)^2; f_ij > 0 is safe, f_ij <= 0 a collision."""
    dx = p_i[0] - p_j[0]
    dy = p_i[1] - p_j[1]
    return dx * dx + dy * dy - 4.0 * (D + d) ** 2


def in_collision(p_i, p_j, D, d):
    """True when eq. (5) says robots i and j may collide (f_ij <= 0)."""
    return collision_function(p_i, p_j, D, d) <= 0.0


def in_contact(p_i, p_j, D):
    """True when the bodies (circles of radius D) touch: rho_ij <= 2 D."""
    return robot_distance(p_i, p_j) <= 2.0 * D

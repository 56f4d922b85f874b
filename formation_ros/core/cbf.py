"""Control barrier functions for unicycles in the manner of the Robotarium (safety filter
'cbf'; jitable): the baseline of docs/comparison.md.

Each follower's controlled point is a virtual single integrator a projection distance l_p
ahead, p_i = q_i + l_p (cos theta_i, sin theta_i), whose velocity u maps one to one to the
unicycle's command (v = e . u, omega = e_perp . u / l_p). For each robot j it hears, one
pairwise barrier h_ij = |p_i - p_j|^2 - r^2, r = 2 D + margin + 2 l_p (so that the bodies,
l_p behind the points, stay 2 D + margin apart), and dh/dt >= -gamma h. Between two
followers each takes half, reciprocally: 2 (p_i - p_j) . (u_i - u_ij) >= -gamma h / 2 with
u_ij the mean of the two points' heard velocities, the same for both, so the two halves add
up to the pair's condition while a pair moving together is not held back (the plain split
of Wang, Ames and Egerstedt, 2 (p_i - p_j) . u_i >= -gamma h / 2, treats the other as
standing: docs/comparison.md measures what it costs). Against the reference, which never
yields, all of it, with the reference's heard velocity. One more barrier keeps the
point within R_bar - margin of the reference's (Theorem 1). The filtered u is the nearest
to the nominal one (VR or l-l, mapped to u) that meets them: a QP of two variables, solved
exactly by active sets (below); a QP without a solution gets the safe answer, a stop.

The QP is posed in the robot's frame, u = (v, l_p omega), where the unicycle's bounds are a
box: |v| and |omega| within the saturation bounds and the actuator limits (speed, and the
rate from the last command: limits.command_box), so the command it answers is the one the
base applies and the barriers hold for it (clipping after the filter would break them).
The QP: min |u - u_nom|^2 subject to a_k . u >= b_k. Its optimum is u_nom, the projection on
one constraint's line, or the crossing of two lines, whichever is feasible and nearest.
Starting from the constraints u_nom breaks, the constraints the candidate breaks are added
until none is broken (at most one round per robot heard): the optimum of a subset of the
constraints that meets them all is the optimum of all. quadprog (Goldfarb-Idnani), a
well-kept dense QP solver, checks this in the tests; it cannot be called from the compiled
engine, and a two-variable QP needs no iteration.
"""

import math

from .collision import REF
from .hold import heard_fresh
from .jit import jitable, norm2
from .limits import clip_to_box
from .params import Param, ScenarioError
from .robot_model import model_response

NAME = 'cbf'
PARAMETERS = {
    'cbf_projection': Param('double', "safety_filter 'cbf': the projection distance l_p of "
                            'the virtual single integrator ahead of a follower [m]', 0.5,
                            low=0.0),
}


def own_parameters(sc):
    """(l_p,) of a Scenario."""
    return (sc.cbf_projection,)


def check_parameters(val):
    """Under this filter, at most MAX_ROBOTS robots (the constraints' bit mask)."""
    if val['safety_filter'] == NAME and len(val['robots']) > MAX_ROBOTS:
        raise ScenarioError(f"robots: safety_filter 'cbf' takes at most {MAX_ROBOTS} robots "
                            f"(its constraints are bits of one integer), got "
                            f"{len(val['robots'])}")

# the QP's answer: the nominal command, a filtered one, or none (stop)
QP_NOMINAL, QP_FILTERED, QP_INFEASIBLE = 0, 1, 2
FEASIBLE_TOL = 1e-9
BOX_ROWS = 4            # v >= lo, -v >= -hi, l_p omega >= l_p lo, -l_p omega >= -l_p hi
# the constraints of one follower are bits of an int64 mask: every robot, the range, the box
MAX_ROBOTS = 63 - 1 - BOX_ROWS


@jitable(inline=True)
def barrier_radius(D, margin, l_p):
    """r of h = |p_i - p_j|^2 - r^2: the bodies, l_p behind the points, 2 D + margin apart."""
    return 2.0 * D + margin + 2.0 * l_p


@jitable(inline=True)
def projected_point(pose, l_p):
    """The virtual single integrator l_p ahead of a unicycle."""
    return (pose[0] + l_p * math.cos(pose[2]), pose[1] + l_p * math.sin(pose[2]))


@jitable
def _row(k, at, ref, held, gains, box):
    """Constraint k of a follower, (a_1, a_2, b) of a . u >= b with u = (v, l_p omega):
    k < len(held) the barrier of robot k, len(held) the range, then the box's BOX_ROWS.
    ``at`` = (its point, its heard point velocity, cos theta, sin theta, the base's response
    (robot_model.model_response)); ``gains`` = (D, R_bar, margin, gamma, l_p); ``box`` =
    (v_lo, v_hi, omega_lo, omega_hi). A barrier row holds for the velocity the base moves
    with, k_v v + c_v and l_p (k_omega omega + c_omega); the box is on the command."""
    R = len(held)
    if k > R:
        j = k - R - 1
        if j == 0:
            return (1.0, 0.0, box[0])
        if j == 1:
            return (-1.0, 0.0, -box[1])
        if j == 2:
            return (0.0, 1.0, gains[4] * box[2])
        return (0.0, -1.0, -gains[4] * box[3])
    D, R_bar, margin, gamma, l_p = gains
    p, own_u, c, s, resp = at
    m = ref if k == R else k
    th = held[m][2]
    pm = projected_point((held[m][0], held[m][1], th), l_p)
    dx, dy = p[0] - pm[0], p[1] - pm[1]
    vm = held[m][3]
    um = (vm * math.cos(th), vm * math.sin(th))        # its point's velocity, omega unheard
    if k == R:                   # h = (R_bar - margin)^2 - |p - p_r|^2
        h = (R_bar - margin) ** 2 - (dx * dx + dy * dy)
        ax, ay, b = -2.0 * dx, -2.0 * dy, -gamma * h - 2.0 * (dx * um[0] + dy * um[1])
    else:
        r = barrier_radius(D, margin, l_p)
        h = dx * dx + dy * dy - r * r
        ax, ay = 2.0 * dx, 2.0 * dy
        if m == ref:
            b = -gamma * h + 2.0 * (dx * um[0] + dy * um[1])
        else:
            b = -0.5 * gamma * h + dx * (um[0] + own_u[0]) + dy * (um[1] + own_u[1])
    a1, a2 = ax * c + ay * s, -ax * s + ay * c       # a in the robot's frame
    k_v, c_v, k_w, c_w = resp
    return (a1 * k_v, a2 * k_w, b - a1 * c_v - a2 * l_p * c_w)


@jitable(inline=True)
def _broken(u, row):
    return row[0] * u[0] + row[1] * u[1] < row[2] - FEASIBLE_TOL * (1.0 + abs(row[2]))


@jitable
def _meets(u, mask, at, ref, held, gains, box):
    """Does u meet every constraint of ``mask``?"""
    for k in range(len(held) + 1 + BOX_ROWS):
        if (mask >> k) & 1 and _broken(u, _row(k, at, ref, held, gains, box)):
            return False
    return True


@jitable
def _solve(u0, mask, at, ref, held, gains, box):
    """The QP over the constraints of ``mask``: (found, u)."""
    best, bu, found = math.inf, (0.0, 0.0), False
    K = len(held) + 1 + BOX_ROWS
    for k in range(K):
        if not (mask >> k) & 1:
            continue
        a = _row(k, at, ref, held, gains, box)
        aa = a[0] * a[0] + a[1] * a[1]
        if aa == 0.0:
            continue
        s = (a[2] - a[0] * u0[0] - a[1] * u0[1]) / aa
        if s > 0.0:                 # the projection on constraint k's line
            u = (u0[0] + s * a[0], u0[1] + s * a[1])
            cost = norm2(u[0] - u0[0], u[1] - u0[1])
            if cost < best and _meets(u, mask, at, ref, held, gains, box):
                best, bu, found = cost, u, True
        for j in range(k + 1, K):   # the crossing of the lines of k and j
            if not (mask >> j) & 1:
                continue
            c = _row(j, at, ref, held, gains, box)
            det = a[0] * c[1] - a[1] * c[0]
            if abs(det) < 1e-12 * (1.0 + aa):
                continue
            u = ((a[2] * c[1] - a[1] * c[2]) / det, (a[0] * c[2] - a[2] * c[0]) / det)
            cost = norm2(u[0] - u0[0], u[1] - u0[1])
            if cost < best and _meets(u, mask, at, ref, held, gains, box):
                best, bu, found = cost, u, True
    return found, bu


@jitable
def _first_barrier(mask, R, ref):
    """The robot of the first barrier in ``mask`` (the range's: the reference), -1: none."""
    for k in range(R + 1):
        if (mask >> k) & 1:
            return ref if k == R else k
    return -1


@jitable
def cbf_filter(nominal, me, heard, gains, box, resp):
    """(v, omega, by, answer): the ``nominal`` (v, omega) of follower ``me`` = (its index,
    its pose, its speed as the others hear it: its last command) through the barriers of
    the module docstring, from the robots it holds fresh (``heard``: x, y, theta, v), within
    ``box`` (v_lo, v_hi, omega_lo, omega_hi: limits.command_box), on the base's velocity
    ``resp`` (robot_model.model_response); ``gains`` = (D, R_bar, margin, gamma, l_p);
    ``by`` the robot of the first barrier (in robot order) the answer had to meet (-1:
    none, or the box alone),
    ``answer`` QP_NOMINAL, QP_FILTERED or QP_INFEASIBLE (then the command is a stop)."""
    v, w = nominal
    n, own, own_v = me[0], me[1], me[2]     # (its last omega: not read)
    ref, held = REF, heard.held
    c, s = math.cos(own[2]), math.sin(own[2])
    l_p = gains[4]
    at = (projected_point(own, l_p), (own_v * c, own_v * s), c, s, resp)
    u0 = (v, l_p * w)
    R = len(held)
    # the constraints of the robots this follower holds fresh and the box, as a bit mask
    # (<= 58 robots)
    live = 0
    for m in range(R):
        if m != n and heard_fresh(heard, m):
            live |= 1 << m
    if (live >> ref) & 1 and gains[1] > 0.0:
        live |= 1 << R
    for k in range(R + 1, R + 1 + BOX_ROWS):
        live |= 1 << k
    mask = 0
    for k in range(R + 1 + BOX_ROWS):
        if (live >> k) & 1 and _broken(u0, _row(k, at, ref, held, gains, box)):
            mask |= 1 << k
    if mask == 0:
        return v, w, -1, QP_NOMINAL
    for _ in range(R + 2 + BOX_ROWS):
        by = _first_barrier(mask, R, ref)
        found, u = _solve(u0, mask, at, ref, held, gains, box)
        if not found:
            return 0.0, 0.0, by, QP_INFEASIBLE
        more = 0
        for k in range(R + 1 + BOX_ROWS):
            if (live >> k) & 1 and not (mask >> k) & 1 and _broken(
                    u, _row(k, at, ref, held, gains, box)):
                more |= 1 << k
        if more == 0:
            if by < 0:      # the box alone: the clip that saturation and the limits make
                cv, cw = clip_to_box(v, w, box)
                return cv, cw, -1, QP_NOMINAL
            return u[0], u[1] / l_p, by, QP_FILTERED
        mask |= more
    return 0.0, 0.0, _first_barrier(mask, R, ref), QP_INFEASIBLE


@jitable(inline=True)
def filter_command(nominal, me, heard, flight, D, box, dt, base, common, own):
    """The filter stage's entry (safety_filter.py): cbf_filter on the base's response;
    no admissible command is a stop."""
    margin, gamma, R_bar = common
    v, w, by, answer = cbf_filter(nominal, me, heard, (D, R_bar, margin, gamma, own[0]), box,
                                  model_response(base, (me[2], nominal[1]), dt))
    return v, w, by, answer == QP_INFEASIBLE

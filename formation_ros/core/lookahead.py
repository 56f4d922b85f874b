"""The designed strategy's l-l phase ('lookahead'): P_x and T_r chosen at each switch by
rolling the core's own laws forward (jitable; the engine compiles it, and the supervisor's
SwitchingLogic where numba is: as Python a design takes seconds).

The paper (sec. IV) notes that "the number of collision can be decreased by modifying
l_13^d, l_23^d and T_r in each occurrence". Here each occurrence is designed: candidate
points P_x (rings of radius k (D + d), k = 1..RINGS, about the yielding robot's controlled
point, ANGLES each, and TG's own controlled point) that pass the tests of the automatic
design (accessible area with a margin, clear of both leaders, off the singular line:
accessible_area._admissible, with a smaller least sine MIN_SINE: the rollout judges the
conditioning) are tried nearest TG first. For each, the whole group is rolled forward with
step ``dt`` from the current poses and twists: the reference along its path, every other
follower under its current mode (VR, eq. 9, or the rest of its l-l phase, eq. 19), the
yielding robot under l-l to the candidate for T_c, then for ``horizon`` more; every
follower's command through the safety filter in force, every robot moved by the base's
model. (Rolled without the filter, a design under acceleration limits expected the
yielding robot at P_x at T_r where the filter held it short, and the collision came back:
the paper's cycle; docs/real_bases.md.) A candidate is kept when, in the rollout,

  * it stays 2 D + safety margin from every higher-priority robot (no contact; a lower one
    in the way yields, assumption iv) and within R_bar - D of the reference (Theorem 1,
    with room for the rollout's coarser step), and its filter always finds a command that
    meets every barrier (one that cannot answers a stand, which a base under limits
    cannot make at once: the corner a contact comes from);
  * during the designed phase its commands stay within the bounds (v_bound, omega_bound,
    v_max, omega_max) and B_ll is not singular;
  * after it, under Fig. 1 (a new collision gets the paper's automatic P_x, as the rollout
    cannot design recursively), it ends in VR within TOL_CONVERGED of its formation target,
    facing the reference's way (within 90 degrees: VR tracking leaves the heading free, and a
    robot that tracks its VR driving backward is on the unstable branch, a trailer pushed,
    whose body swings round its VR later, across a neighbour's slot).

Each candidate is tried with two phase lengths, T_c = ``lookahead_T_share`` T_r first, then
T_r, each unless the attractor's first rate, |z0| / ((1 - p/q) T_c), would exceed half the
speed cap (then T_c is stretched so that it does not; once both are stretched to the same
length it is tried once). When no candidate passes within
MAX_ROLLOUTS rollouts, the one that stayed clear longest (then: that ended nearest its
formation target) is the fallback, and a phase to it says so
(design 'lookahead-fallback'), so a run never stalls without an event saying why; under a
strategy that ``waits`` (strategy.py) a robot in VR takes it only after its designs have kept
no rollout for a while (switching.py).
"""

import math
import typing

from .accessible_area import _admissible
from .collision import REF
from .jit import jitable, norm2
from .ll_control import LLPhase, ll_control, ll_distances, point_ahead
from .ll_phase import LL, S_LD0, S_LD1, S_T0, S_TR
from .params import Param, ScenarioError
from .reference import Path, path_command, path_of
from .disturbance import InFlight
from .hold import H_COS, H_SIN, Heard
from .robot_model import Base, base_of, model_predict
from .safety_filter import NO_FILTER, Filter, filter_of, filter_stage
from .strategy import STRATEGIES
from .terminal_attractor import Attractor, attractor_gain, attractor_of
from .virtual_robot import follower_pose_for, formation_error, vr_tracking_control
from .yielding import AUTO, assign_target, colliding_with_higher, leaders_for

# candidate P_x: RINGS rings of ANGLES points about robot 3's controlled point, then TG's
RINGS, ANGLES = 6, 16
CANDIDATES = RINGS * ANGLES + 1
MAX_ROLLOUTS = 48
# the sine of the angle under which P_x sees the two leaders, at least (B_ll conditioned)
MIN_SINE = 0.1
TOL_CONVERGED = 0.25        # the rollout's |z_e| at its end [m]
# the rollout's state per robot (``roll``, R rows): pose, the speed applied, the heading's
# cos and sin (its first columns as hold.Heard's ``held``: the filter reads the rollout as
# what it holds), the turn rate applied, the l-l phase (z0 (2), alpha (2), l_desired (2), end
# time from the rollout's start, leaders (2)), command (2)
ROLL_LAYOUT = ('x', 'y', 'theta', 'v', 'cos_theta', 'sin_theta', 'omega', 'z0a', 'z0b',
               'alpha_a', 'alpha_b', 'l_da', 'l_db', 't_end', 'leader_a', 'leader_b', 'cmd_v',
               'cmd_omega')
(R_X, R_Y, R_TH, R_V, R_COS, R_SIN, R_W, R_Z0A, R_Z0B, R_AA, R_AB, R_LDA, R_LDB, R_TEND, R_LA,
 R_LB, R_CV, R_CW) = range(len(ROLL_LAYOUT))
assert (R_COS, R_SIN) == (H_COS, H_SIN)
ROLL_FLOATS = len(ROLL_LAYOUT)

PARAMETERS = {
    'lookahead_horizon': Param('double', 'lookahead: how long the group is rolled forward '
                               'after the l-l phase of a candidate P_x [s]', 6.0, low=0.0),
    'lookahead_dt': Param('double', 'lookahead: step of the rollout [s]', 0.02, low=0.0),
    'lookahead_T_share': Param('double', 'lookahead: each candidate P_x is first tried '
                               'with a phase this share of T_r long, then T_r (1: T_r alone; '
                               'lookahead_T_share_limited on a base with an acceleration '
                               'limit)', 0.5, low=0.0),
    'lookahead_T_share_limited': Param('double', 'lookahead: the same share on a base with '
                                       'an acceleration limit', 1.0, low=0.0),
}


def check_parameters(val):
    """A rollout step no finer than the run's (under a strategy that designs), a phase's
    share of T_r at most 1."""
    for name in ('lookahead_T_share', 'lookahead_T_share_limited'):
        if val[name] > 1.0:
            raise ScenarioError(f"{name}: expected a share of T_r in (0, 1], got "
                                f"{val[name]:g}")
    if STRATEGIES[val['strategy']].designs and val['lookahead_dt'] < val['dt']:
        raise ScenarioError(f"lookahead_dt: must not be below dt = {val['dt']}, got "
                            f"{val['lookahead_dt']}")


class Lookahead(typing.NamedTuple):
    """The design's numbers: the rollout's horizon and step, the safety margin it keeps,
    the caps on |v| and |omega| (saturation and speed limits), the reference's path, the
    VR gain, the singular threshold, the attractor, the base whose model rolls and the
    followers' safety filter stage (safety_filter.Filter) that rolls with it."""

    horizon: float
    dt: float
    margin: float
    v_cap: float
    w_cap: float
    path: Path
    gain: tuple
    singular_threshold: float
    attractor: Attractor
    base: Base
    T_share: float
    filt: Filter


def lookahead_of(sc):
    """The Lookahead of a Scenario."""
    v_cap = min(sc.v_bound, sc.v_max) if sc.v_max > 0.0 else sc.v_bound
    w_cap = min(sc.omega_bound, sc.omega_max) if sc.omega_max > 0.0 else sc.omega_bound
    return Lookahead(sc.lookahead_horizon, sc.lookahead_dt, sc.safety_margin, v_cap, w_cap,
                     path_of(sc), tuple(sc.gain), sc.singular_threshold, attractor_of(sc),
                     base_of(sc), phase_share(sc), filter_of(sc))


def phase_share(sc):
    """The share of T_r a designed phase is first tried with: lookahead_T_share, or
    lookahead_T_share_limited on a base with an acceleration limit (a phase half as long
    asks the attractor for about twice the acceleration; under (d) 0.5 settled paper_outside
    0.6 s sooner but twenty-four followers in 57.5% of 40 starts against 72.5% with 1:
    docs/comparison.md, session 24)."""
    if sc.accel_max > 0.0 or sc.alpha_max > 0.0:
        return sc.lookahead_T_share_limited
    return sc.lookahead_T_share


@jitable
def candidate_point(c, p3, tg3, D, d):
    """Candidate c of the module docstring: a ring point about p3, or TG's point tg3."""
    if c == RINGS * ANGLES:
        return tg3
    r = (c // ANGLES + 1) * (D + d)
    a = (c % ANGLES) * (2.0 * math.pi / ANGLES)
    return (p3[0] + r * math.cos(a), p3[1] + r * math.sin(a))


@jitable
def reaching_time(z_max, T_r, p, q, v_cap):
    """T_c: T_r, or longer so that the attractor's first rate |z0| / ((1 - p/q) T_c) (eq. 17
    with alpha of eq. A5) is at most half of ``v_cap``."""
    s = 1.0 - p / q
    need = z_max / (s * 0.5 * v_cap)
    return need if need > T_r else T_r


@jitable
def _start_phase(roll, m, leaders, l_desired, T, end, att, D):
    """Robot m's l-l phase in the rollout: ``leaders`` (a, b), l_desired, reaching time T,
    ending at ``end`` (from the rollout's start); distances from the poses in ``roll``."""
    a, b = leaders
    l0 = ll_distances(roll[m], (roll[a], roll[b]), D)
    z0a, z0b = l_desired[0] - l0[0], l_desired[1] - l0[1]
    roll[m][R_Z0A] = z0a
    roll[m][R_Z0B] = z0b
    roll[m][R_AA] = attractor_gain(z0a, T, att.p, att.q)
    roll[m][R_AB] = attractor_gain(z0b, T, att.p, att.q)
    roll[m][R_LDA] = l_desired[0]
    roll[m][R_LDB] = l_desired[1]
    roll[m][R_TEND] = end
    roll[m][R_LA] = a
    roll[m][R_LB] = b


@jitable(inline=True)
def _roll_pose(roll, m):
    return (roll[m][R_X], roll[m][R_Y], roll[m][R_TH])


@jitable
def _filtered(m, nominal, roll, heard_t, R_bar, D, look, h):
    """Follower m's command in the rollout through its safety filter, as it runs
    (safety_filter.filter_stage, the follower's own): the filter on every robot within
    R_bar (the rollout's poses and speeds, heard now; its commands act at once): (v, omega,
    whether no command met every barrier, so that it stood)."""
    for o in range(len(roll)):
        near = o != m and norm2(roll[o][R_X] - roll[m][R_X],
                                roll[o][R_Y] - roll[m][R_Y]) <= R_bar
        heard_t[o] = 0.0 if near else -math.inf
    v, w, _, stood = filter_stage(look.filt, look.base, nominal, (m, _roll_pose(roll, m)),
                                  (roll[m][R_V], roll[m][R_W]), Heard(heard_t, roll, 0.0, 0.0),
                                  InFlight(roll[0:0], 0), D, (look.v_cap, look.w_cap), h)
    return v, w, stood


@jitable
def rollout(yielder, target, T_c, t, poses, twists, formation, rules, look, state):
    """Roll the group forward with ``yielder`` = (robot lo, its place j in the priority
    order, its leaders a, b, the stalled robot it yields for or -1) in l-l to ``target``
    for T_c, then under Fig. 1 with the paper's automatic P_x (module docstring); the
    other robots in l-l go on with their phase (``state``: the switching state; its
    ``roll`` the scratch). Every robot moves as the base's model (look.base) moves it,
    from its pose and twist as heard (a base that cannot change its speed at once starts
    the rollout at the speed it has). Returns (kept, how long it stayed clear [s], its
    |z_e| at the end, or the larger of its and the stalled robot's: a robot that yields
    for another is kept out of its way only by a design that lets it reach its slot)."""
    lo, j, a, b, stalled = yielder
    prio, by_prio, clearance = formation
    roll, mode, leaders, phase_f = state.roll, state.mode, state.leaders, state.phase_f
    D, d, R_bar, T_r = rules.D, rules.d, rules.R_bar, rules.T_r
    ref = REF
    R = len(poses)
    h = look.dt
    att = look.attractor
    v_cap, w_cap = look.v_cap, look.w_cap
    contact = 2.0 * D + look.margin
    # Theorem 1 with room for the rollout's coarser step: a body radius D
    reach = R_bar - D
    for m in range(R):
        roll[m][R_X] = poses[m][0]
        roll[m][R_Y] = poses[m][1]
        roll[m][R_TH] = poses[m][2]
        roll[m][R_COS] = math.cos(poses[m][2])
        roll[m][R_SIN] = math.sin(poses[m][2])
        roll[m][R_V] = twists[m][0]
        roll[m][R_W] = twists[m][1]
        roll[m][R_TEND] = -1.0
    for m in range(R):
        rest = phase_f[m][S_T0] + phase_f[m][S_TR] - t
        if m != lo and m != ref and mode[m] == LL and rest > h:
            _start_phase(roll, m, (leaders[m][0], leaders[m][1]),
                         (phase_f[m][S_LD0], phase_f[m][S_LD1]), rest, rest, att, D)
    l_desired = (norm2(target[0] - poses[a][0], target[1] - poses[a][1]),
                 norm2(target[0] - poses[b][0], target[1] - poses[b][1]))
    _start_phase(roll, lo, (a, b), l_desired, T_c, T_c, att, D)
    steps = int((T_c + look.horizon) / h + 0.5)
    for k in range(steps):
        tau = k * h
        ur = path_command(look.path, t + tau)
        rp = _roll_pose(roll, ref)
        for m in range(R):
            own = _roll_pose(roll, m)
            if m == ref:
                cv, cw = ur[0], ur[1]
            elif roll[m][R_TEND] > tau:
                la, lb = int(roll[m][R_LA]), int(roll[m][R_LB])
                res = ll_control(own, ((roll[la], roll[lb]), (roll[la][R_V], roll[lb][R_V])),
                                 LLPhase((roll[m][R_LDA], roll[m][R_LDB]),
                                         (roll[m][R_Z0A], roll[m][R_Z0B]),
                                         (roll[m][R_AA], roll[m][R_AB])),
                                 att, D, look.singular_threshold, (math.inf, math.inf))
                cv, cw = res.v, res.omega
                # a design keeps its robot off the singular line (a margin), not only
                # within the bounds where the law itself is well defined
                if m == lo and k * h < T_c and (res.singular or
                                                res.singularity < look.singular_threshold or
                                                abs(cv) > v_cap or
                                                abs(cw) > w_cap):
                    return False, tau, math.inf
            else:
                cv, cw = vr_tracking_control(own, rp, ur[0], clearance[m][0],
                                             clearance[m][1], look.gain)
            if m != ref and look.filt.code != NO_FILTER:
                cv, cw, stood = _filtered(m, (cv, cw), roll, state.roll_t, R_bar, D, look, h)
                # a yielding robot its filter cannot serve is in a corner: under limits
                # the stand it answers takes room the robot may not have (as a contact)
                if m == lo and stood:
                    return False, tau, math.inf
            roll[m][R_CV] = max(-v_cap, min(v_cap, cv))
            roll[m][R_CW] = max(-w_cap, min(w_cap, cw))
        for m in range(R):
            pose = _roll_pose(roll, m)
            nxt, trig, u, _ = model_predict(look.base, pose, (roll[m][R_COS], roll[m][R_SIN]),
                                         (roll[m][R_CV], roll[m][R_CW]),
                                         (roll[m][R_V], roll[m][R_W]), h)
            roll[m][R_X] = nxt[0]
            roll[m][R_Y] = nxt[1]
            roll[m][R_TH] = nxt[2]
            roll[m][R_COS] = trig[0]
            roll[m][R_SIN] = trig[1]
            roll[m][R_V] = u[0]
            roll[m][R_W] = u[1]
        for m in range(R):
            # (a lower-priority robot in the way yields to this one: assumption iv)
            if prio[m] < prio[lo] and norm2(roll[lo][R_X] - roll[m][R_X],
                                            roll[lo][R_Y] - roll[m][R_Y]) <= contact:
                return False, tau, math.inf
        if norm2(roll[lo][R_X] - roll[ref][R_X], roll[lo][R_Y] - roll[ref][R_Y]) > reach:
            return False, tau, math.inf
        # Fig. 1 for the yielding robot, once its phase is over: the paper's automatic P_x
        if roll[lo][R_TEND] <= tau + h and colliding_with_higher(j, roll, by_prio, D, d):
            a2, b2, _ = leaders_for(j, roll, prio, by_prio, D, d, R_bar)
            if a2 >= 0:
                found, _, _, ld2, _, _, _, _ = assign_target((lo, a2, b2), roll, clearance,
                                                             rules, AUTO)
                if found:
                    _start_phase(roll, lo, (a2, b2), ld2, T_r, tau + h + T_r, att, D)
    ex, ey = formation_error(_roll_pose(roll, lo), _roll_pose(roll, ref), clearance[lo][0],
                             clearance[lo][1])
    err = norm2(ex, ey)
    if stalled >= 0:
        ex, ey = formation_error(_roll_pose(roll, stalled), _roll_pose(roll, ref),
                                 clearance[stalled][0], clearance[stalled][1])
        err = max(err, norm2(ex, ey))
    # ... facing the reference's way: tracking its VR driving backward, a robot is on the
    # unstable branch of the free heading (module docstring), which the horizon may not show
    forward = math.cos(roll[lo][R_TH] - roll[ref][R_TH]) >= 0.0
    return (roll[lo][R_TEND] <= steps * h and err < TOL_CONVERGED and forward, steps * h,
            err)


@jitable
def lookahead_design(yielder, t, poses, twists, formation, rules, look, state):
    """The design of the module docstring for ``yielder`` = (robot lo, its place j in the
    priority order, its leaders a, b, the stalled robot it yields for or -1: rollout):
    (found, kept, P_x, l_desired, T_c); found False when no candidate is admissible, kept
    False for the fallback."""
    lo, j, a, b, _ = yielder
    clearance = formation.clearance
    D, d, R_bar, T_r = rules.D, rules.d, rules.R_bar, rules.T_r
    rp = poses[REF]
    me = poses[lo]
    p3 = point_ahead(me, D)
    tg = follower_pose_for(rp, rp[2], clearance[lo][0], clearance[lo][1])
    tg3 = point_ahead(tg, D)
    p, q = look.attractor.p, look.attractor.q
    need = 2.0 * (D + d) + D
    l0 = ll_distances(me, (poses[a], poses[b]), D)
    last_cost, last_c = -math.inf, -1
    best_c, best_clear, best_err, best_T = -1, -math.inf, math.inf, T_r
    best = (0.0, 0.0)
    tried = 0
    while tried < MAX_ROLLOUTS:
        # the next admissible candidate by (distance to TG's point, index)
        nc, ncost = -1, math.inf
        for c in range(CANDIDATES):
            px, py = candidate_point(c, p3, tg3, D, d)
            cost = norm2(px - tg3[0], py - tg3[1])
            if cost < last_cost or (cost == last_cost and c <= last_c) or cost >= ncost:
                continue
            if _admissible(px, py, rp, poses[a], poses[b], p3, R_bar, need, rules.margin,
                           MIN_SINE):
                nc, ncost = c, cost
        if nc < 0:
            break
        last_cost, last_c = ncost, nc
        target = candidate_point(nc, p3, tg3, D, d)
        la = norm2(target[0] - poses[a][0], target[1] - poses[a][1])
        lb = norm2(target[0] - poses[b][0], target[1] - poses[b][1])
        z_max = max(abs(la - l0[0]), abs(lb - l0[1]))
        # the phase's length per occurrence (the paper's own lever, sec. IV): the short one
        # first, then T_r (a phase of fixed length held most runs the longest)
        T_short = reaching_time(z_max, look.T_share * T_r, p, q, look.v_cap)
        T_long = reaching_time(z_max, T_r, p, q, look.v_cap)
        for i in range(2):
            T_c = T_short if i == 0 else T_long
            if tried >= MAX_ROLLOUTS or (i == 1 and T_long == T_short):
                break
            tried += 1
            kept, clear, err = rollout(yielder, target, T_c, t, poses, twists, formation,
                                       rules, look, state)
            if kept:
                return True, True, target, (la, lb), T_c
            # the fallback: clear longest, then nearest its formation target at the end
            if clear > best_clear or (clear == best_clear and err < best_err):
                best_c, best_clear, best_err, best_T, best = nc, clear, err, T_c, target
    if best_c < 0:
        return False, False, (0.0, 0.0), (0.0, 0.0), T_r
    return True, False, best, (norm2(best[0] - poses[a][0], best[1] - poses[a][1]),
                               norm2(best[0] - poses[b][0], best[1] - poses[b][1])), best_T

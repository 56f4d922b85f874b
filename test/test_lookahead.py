"""The designed strategy's design rule (core/lookahead.py) on hand-built geometries, and the
strategy on the paper's outside scenario."""

import math

import pytest

from formation_ros.core import lookahead as L
from formation_ros.core.accessible_area import in_accessible_area
from formation_ros.core.ll_control import ll_distances, point_ahead
from formation_ros.core.ll_phase import SW_FLOATS, SW_INTS, VR, SwitchState
from formation_ros.core.scenario import load_scenario
from formation_ros.core.switching import clearances, formation_of, rules_of
from formation_ros.runner import run_scenario

from support import config_path

# the paper's outside scenario at its first collision (t = 0.411 s): follower 2, right of
# follower 1, must reach its formation target on the left (sec. IV, Fig. 7)
T0 = 0.411
POSES = [(0.0, 2.055, math.pi / 2), (6.0, -3.946, math.pi / 2), (10.458, 0.786, -2.928)]
REST = [(0.0, 0.0)] * len(POSES)          # the twists the rollouts start from


def scenario(**over):
    return load_scenario(config_path('paper_outside'),
                         [('strategy', 'lookahead')] + list(over.items()))


def all_in_vr(R):
    """The switching state of R robots in VR."""
    return SwitchState([VR] * R, [[-1, -1] for _ in range(R)],
                       [[0.0] * SW_FLOATS for _ in range(R)], [[0] * SW_INTS for _ in range(R)],
                       [0] * R, [[0.0] * L.ROLL_FLOATS for _ in range(R)], [0.0] * R)


def design(sc, poses=POSES, t=T0):
    return L.lookahead_design((2, 2, 0, 1, -1), t, poses, REST[:len(poses)],
                              formation_of(sc), rules_of(sc),
                              L.lookahead_of(sc), all_in_vr(len(poses)))


def z_max(sc, l_desired):
    """The larger of follower 2's two l-l distance errors at POSES, |z0| of eq. 17."""
    l0 = ll_distances(POSES[2], (POSES[0], POSES[1]), sc.D)
    return max(abs(l_desired[0] - l0[0]), abs(l_desired[1] - l0[1]))


def test_the_design_goes_around_follower1_inside_the_accessible_area():
    """With a phase of T_r alone (lookahead_T_share 1) and no safety filter to roll, the
    design goes behind follower 1."""
    sc = scenario(lookahead_T_share=1.0, safety_filter='none')
    found, kept, target, l_desired, T_c = design(sc)
    assert found and kept
    p3 = point_ahead(POSES[2], sc.D)
    # P_x in the accessible area with the design's margin (sec. 3.4): within R_bar of the
    # reference and on follower 2's side of the line through its leaders
    assert in_accessible_area(target, POSES[0], POSES[0], POSES[1], p3, sc.R_bar,
                              sc.target_margin)
    # eq. (23): l^d clear of 2 (D + d), and l^d are P_x's distances to the leaders
    assert min(l_desired) > 2 * (sc.D + sc.d)
    assert l_desired[0] == pytest.approx(math.dist(target, POSES[0][:2]))
    assert l_desired[1] == pytest.approx(math.dist(target, POSES[1][:2]))
    # around follower 1 (behind it), not through the gap between it and the reference
    assert target[1] < POSES[1][1] - 2 * (sc.D + sc.d)
    assert T_c == sc.T_r


def test_a_short_phase_is_tried_first_and_kept_when_its_rollout_passes():
    """The default share (0.5): the same collision gets a phase of T_r / 2 whose rollout
    passes, to a P_x in the accessible area with l^d clear of 2 (D + d); a share of 1 gives
    the phase of T_r. A share of 0.25 reaches the same P_x in 0.50 s, not T_r / 4: the
    phase is stretched where the attractor's first rate would pass half the speed cap."""
    sc = scenario()
    found, kept, target, l_desired, T_c = design(sc)
    assert found and kept and T_c == pytest.approx(0.5 * sc.T_r)
    quarter = scenario(lookahead_T_share=0.25)
    found_q, kept_q, target_q, _, T_q = design(quarter)
    assert found_q and kept_q and target_q == target
    assert T_q == pytest.approx(L.reaching_time(z_max(sc, l_desired), 0.25 * sc.T_r, sc.p,
                                                sc.q, L.lookahead_of(sc).v_cap))
    assert 0.25 * sc.T_r < T_q < 0.5 * sc.T_r
    assert in_accessible_area(target, POSES[0], POSES[0], POSES[1], point_ahead(POSES[2], sc.D),
                              sc.R_bar, sc.target_margin)
    assert min(l_desired) > 2 * (sc.D + sc.d)
    kept_short, _, _ = L.rollout((2, 2, 0, 1, -1), target, T_c, T0, POSES, REST, formation_of(sc),
                                 rules_of(sc), L.lookahead_of(sc), all_in_vr(len(POSES)))
    assert kept_short


def test_a_base_with_an_acceleration_limit_tries_its_own_share_first():
    """lookahead_T_share on a base that changes speed at once, lookahead_T_share_limited
    (1) on one with an acceleration or turn-rate limit."""
    assert L.phase_share(scenario()) == 0.5
    assert L.phase_share(scenario(accel_max=20.0)) == 1.0
    assert L.phase_share(scenario(alpha_max=40.0, lookahead_T_share_limited=0.5)) == 0.5


def test_the_paper_design_of_the_same_collision_is_the_one_that_cycles():
    """The paper's automatic P_x for the same geometry is the admissible point nearest the
    formation target, next to the gap: the lookahead's rollout rejects it."""
    from formation_ros.core.yielding import AUTO, assign_target
    sc = scenario()
    found, _, paper_px, _, case, _, _, _ = assign_target(
        (2, 0, 1), POSES, clearances(sc), rules_of(sc), AUTO)
    assert found and case == 0                      # 'outside' (sec. 3.4)
    kept, _, _ = L.rollout((2, 2, 0, 1, -1), paper_px, sc.T_r, T0, POSES, REST, formation_of(sc),
                           rules_of(sc), L.lookahead_of(sc), all_in_vr(len(POSES)))
    assert not kept


def test_a_speed_cap_stretches_T_c_so_the_attractor_stays_within_it():
    sc = scenario(v_max=4.0)
    found, kept, target, l_desired, T_c = design(sc)
    assert found
    z = z_max(sc, l_desired)
    s = 1.0 - sc.p / sc.q
    assert T_c > sc.T_r
    assert z / (s * T_c) <= 0.5 * 4.0 + 1e-12          # the attractor's first rate (eq. 17)
    assert L.reaching_time(0.1, sc.T_r, sc.p, sc.q, 4.0) == sc.T_r


def test_no_admissible_point_is_said():
    """Leaders on top of each other: no singular line, so no accessible area (sec. 3.4)."""
    sc = scenario()
    poses = [POSES[0], (0.0, 2.055, math.pi / 2), POSES[2]]
    found, kept, _, _, T_c = design(sc, poses)
    assert not found and not kept and T_c == sc.T_r


@pytest.mark.slow           # a 12 s run at dt 1e-4: compiles the engine on a cold cache
def test_lookahead_settles_the_outside_scenario_without_contact():
    """The paper's method cycles here for ever (docs/reproduction.md); the designed one
    switches once, goes around follower 1 and settles, its bodies never closer than the
    safety layer keeps them (2 D + safety_margin), inside R_bar (Theorem 1)."""
    sc = scenario(dt=0.001, duration=20.0)
    res = run_scenario(sc)
    m = res['metrics']
    switches = [e for e in res['events'] if e['kind'] == 'switch_to_ll']
    assert [e['design'] for e in switches] == ['lookahead']
    assert not m['physical_contact'] and m['min_distance']['value'] > 2 * sc.D + sc.safety_margin
    assert m['within_range'] and m['converged']
    assert m['time_to_converge'] < 10.0
    assert max(m['final_formation_error'].values()) < 1e-6
    paper = run_scenario(load_scenario(config_path('paper_outside'),
                                       [('dt', 0.001), ('duration', 20.0)]))
    assert not paper['metrics']['converged']
    assert paper['metrics']['switches'] > 5


def test_a_rollout_starts_each_base_at_the_speed_it_has():
    """Under an acceleration limit the rollout starts every robot at its heard twist: the
    reference, heard at its path's speed, rolls as far as its path takes it, not the
    v^2 / (2 accel_max) short of it a start from rest would give (0.625 m at 5 m/s)."""
    from formation_ros.core.collision import REF
    from formation_ros.core.reference import path_command
    sc = scenario(accel_max=20.0, alpha_max=40.0)
    look = L.lookahead_of(sc)._replace(horizon=0.5)
    v_r, w_r = path_command(look.path, T0)
    assert v_r > 4.0 and abs(w_r) < 1e-9                    # a straight path at speed
    ends = {}
    for name, twists in (('heard', [(v_r, 0.0)] * 3), ('rest', REST)):
        state = all_in_vr(len(POSES))
        L.rollout((2, 2, 0, 1, -1), (POSES[2][0], POSES[2][1] + 30.0), sc.T_r, T0, POSES, twists,
                  formation_of(sc), rules_of(sc), look, state)
        ends[name] = state.roll[REF][L.R_Y]
    travel = int((sc.T_r + 0.5) / look.dt + 0.5) * look.dt * v_r
    assert abs(ends['heard'] - POSES[REF][1] - travel) < 1e-6
    assert travel - (ends['rest'] - POSES[REF][1]) > 0.5


def test_the_rollouts_roll_the_safety_filter_in_force():
    """With the speed barrier (the strategy's filter) the same collision gets a P_x nearer
    follower 2's formation target than the one behind follower 1: its rollout passes with
    the filter rolled, and fails without it (follower 2 would meet a higher robot)."""
    sc = scenario(lookahead_T_share=1.0)
    assert sc.safety_filter == 'speed_barrier'
    found, kept, target, _, T_c = design(sc)
    assert found and kept
    bare = scenario(lookahead_T_share=1.0, safety_filter='none')
    behind = design(bare)[2]
    assert target[1] > behind[1] + 2 * (sc.D + sc.d)        # not behind follower 1
    for case, expect in ((sc, True), (bare, False)):
        kept, _, _ = L.rollout((2, 2, 0, 1, -1), target, T_c, T0, POSES, REST, formation_of(case),
                               rules_of(case), L.lookahead_of(case), all_in_vr(len(POSES)))
        assert kept == expect, case.safety_filter


def test_a_rollout_that_leaves_its_robot_driving_backward_on_its_vr_is_not_kept():
    """VR tracking leaves the heading free: a follower facing away from the reference's
    heading, its VR on its formation target, tracks it driving backward, the unstable branch
    of VR tracking's zero dynamics (a trailer pushed: its body swings round its VR later,
    across its neighbour's slot; development seed 126, paper_outside start 16, at 19 s). The
    same phase (P_x: its own point ahead, the reference and follower 1 its leaders) from the
    robot at its target facing the reference's way is kept, from the mirrored pose on the
    same VR (facing back) it is not, though its |z_e| ends as small."""
    from formation_ros.core.virtual_robot import follower_pose_for, formation_error
    sc = scenario()
    ref = (0.0, 0.0, math.pi / 2)
    r, l = next(rb for rb in sc.robots if rb.name == 'follower2').clearance
    follower1 = follower_pose_for(ref[:2], ref[2], *next(
        rb for rb in sc.robots if rb.name == 'follower1').clearance)
    kept = {}
    for facing in (ref[2], ref[2] - math.pi):
        me = follower_pose_for(ref[:2], facing, r, l)
        assert math.hypot(*formation_error(me, ref, r, l)) < 1e-9   # its VR on its target
        poses = [ref, follower1, me]
        state = all_in_vr(3)
        kept[facing == ref[2]], _, err = L.rollout(
            (2, 2, 0, 1, -1), point_ahead(me, sc.D), 0.5 * sc.T_r, 0.0, poses,
            [(5.0, 0.0), (5.0, 0.0), (5.0 if facing == ref[2] else -5.0, 0.0)],
            formation_of(sc), rules_of(sc), L.lookahead_of(sc), state)
        assert err < L.TOL_CONVERGED
        # still backward at the rollout's end (the branch is left only slowly)
        assert math.cos(state.roll[2][L.R_TH] - state.roll[0][L.R_TH]) * (
            1 if facing == ref[2] else -1) > 0.5
    assert kept == {True: True, False: False}

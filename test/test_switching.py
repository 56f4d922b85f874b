"""Fig. 1: every pair checked, the lower priority yields, l-l lasts T_r, then VR."""

import math

import pytest

from formation_ros.core.scenario import load_scenario
from formation_ros.core.switching import RETURN_TO_VR, SWITCH_TO_LL, UNRESOLVED, SwitchingLogic

from support import config_path

UP = math.pi / 2


@pytest.fixture
def logic():
    """Fig. 1 with designed phases: strategy collision (a robot yields at every collision)."""
    return SwitchingLogic(load_scenario(config_path('four_followers'),
                                        [('strategy', 'collision')]))


def poses(**over):
    base = {'reference': (0, 0, UP), 'follower1': (6, -6, UP), 'follower2': (-6, -6, UP),
            'follower3': (6, -14, UP), 'follower4': (-6, -14, UP)}
    base.update(over)
    return base


def test_no_switch_in_formation(logic):
    assert logic.update(0.0, poses()) == []
    assert all(m is None for m in logic.modes.values())


def test_lower_priority_of_a_colliding_pair_yields(logic):
    ev = logic.update(0.0, poses(follower4=(2.0, -14.0, UP)))     # 4.0 from follower3
    assert [(e.kind, e.robot, e.other) for e in ev] == [(SWITCH_TO_LL, 'follower4',
                                                         'follower3')]
    # leaders: the robot it collides with and the nearest other higher-priority one
    assert ev[0].leaders == ('follower1', 'follower3')
    assert logic.modes['follower4'] is not None and logic.modes['follower3'] is None


def test_reference_never_yields_and_a_lone_leader_is_unresolved(logic):
    # follower1 collides with the reference: only one higher-priority robot exists
    ev = logic.update(0.0, poses(follower1=(3.0, -3.0, UP)))
    assert [(e.kind, e.robot) for e in ev] == [(UNRESOLVED, 'follower1')]
    assert logic.modes['reference'] is None
    assert logic.update(1e-4, poses(follower1=(3.0, -3.0, UP))) == []   # said once


def test_phase_lasts_T_r_then_returns_to_vr(logic):
    """A phase lasts its own T_r (the design's per occurrence, lookahead.py), then VR."""
    dt = 1e-4
    p = poses(follower4=(2.0, -14.0, UP))
    switch = logic.update(0.0, p)[0]
    assert switch.kind == SWITCH_TO_LL
    n = int(round(switch.T_r / dt))
    for k in range(1, n):
        assert logic.update(k * dt, p) == []            # no re-trigger while in l-l
    ev = logic.update(n * dt, poses())
    assert [(e.kind, e.robot) for e in ev] == [(RETURN_TO_VR, 'follower4')]
    assert logic.modes['follower4'] is None


def test_every_pair_is_checked(logic):
    ev = logic.update(0.0, poses(follower2=(1.0, -6.0, UP), follower4=(2.0, -14.0, UP)))
    assert sorted(e.robot for e in ev if e.kind == SWITCH_TO_LL) == ['follower2', 'follower4']


def test_a_stalled_robot_held_back_by_a_lower_one_makes_that_one_yield():
    """follower2 sits 16 m behind its slot with follower4 (lower priority) 7.6 m ahead of
    it, on its way: beyond eq. 5's 2 (D + d) = 6.5 m, so nobody collides, and the barrier
    would hold follower2 there. At the failed progress check follower4 yields for it
    (assumption iv), and follower2 stays in VR; with follower4 at its slot off follower2's
    way, follower2 yields itself."""
    for f2, f4, expect in (
            ((-6.0, -22.0, UP), (-6.0, -14.4, UP),
             [('stalled', 'follower2', 'follower4'), (SWITCH_TO_LL, 'follower4', 'follower2')]),
            ((-16.0, -12.0, UP), (-6.0, -14.0, UP),
             [('stalled', 'follower2', ''), (SWITCH_TO_LL, 'follower2', 'reference')])):
        logic = SwitchingLogic(load_scenario(config_path('four_followers'),
                                             [('strategy', 'collision')]))
        p = poses(follower2=f2, follower4=f4)
        assert [e for t in (0.0, 0.5, 1.0) for e in logic.update(t, p)] == []
        got = [(e.kind, e.robot, e.other) for e in logic.update(2.0, p)]
        assert got == expect, f4
        assert logic.modes[expect[1][1]] is not None


def test_under_odometry_noise_the_progress_check_takes_a_mean_before_its_checkpoint():
    """Heading noise sigma moves the VR of a slot |(r, l)| by sigma |(r, l)| (docs/
    comparison.md, session 25): follower4 in its slot (|(r, l)| = 15.2 m), its heading heard
    0.09 rad off at every other step (|z_e| 1.37 m, then 0), the checkpoints among them. With
    odom_noise declared it does not stall: the mean over STALL_WINDOW before a checkpoint is
    0.75 m, below STALL_ERROR; heard off at every step it stalls at the second checkpoint;
    heard off for the first 0.85 s of each span and in its slot after (a robot the layer
    lets go), it does not (the whole span's mean, 1.17 m, would stall it). On an exact base
    the checkpoint's own |z_e| counts, as before: it stalls."""
    from formation_ros.core.switching import STALL_ERROR, STALL_TIME
    from formation_ros.core.virtual_robot import formation_error
    heard = (-6.0, -14.0, UP + 0.09)
    dt = 0.01
    noisy = [0.02, 0.0087]
    for noise, off, stalls in ((noisy, lambda k: k % 2 == 0, False),
                               (noisy, lambda k: True, True),
                               (noisy, lambda k: 0 < k % 100 <= 85, False),
                               ([0.0, 0.0], lambda k: k % 2 == 0, True)):
        sc = load_scenario(config_path('four_followers'), [('strategy', 'lookahead'),
                                                           ('odom_noise', noise)])
        slot = next(rb.clearance for rb in sc.robots if rb.name == 'follower4')
        assert math.hypot(*formation_error(heard, poses()['reference'], *slot)) > STALL_ERROR
        logic = SwitchingLogic(sc)
        got = [(e.kind, e.robot) for k in range(round(2.0 * STALL_TIME / dt) + 1)
               for e in logic.update(k * dt, poses(follower4=heard) if off(k) else poses())]
        assert got == ([('stalled', 'follower4'), (SWITCH_TO_LL, 'follower4')] if stalls
                       else []), (noise, [k for k in range(101) if off(k)][:3])


def test_under_the_default_a_robot_holding_a_higher_one_back_yields_once_it_has_held_it():
    """strategy lookahead (lower_yields): follower2, 16 m behind its slot, stands with
    follower4 (lower priority) 7.6 m ahead on its way, nobody colliding (eq. 5): follower4
    yields for it once follower2 has been held HOLD_TIME, not at the progress check 2 s in
    (the same start under 'collision', above); and not while follower2 moves as VR asks."""
    from formation_ros.core.switching import HOLD_TIME
    from formation_ros.core.virtual_robot import vr_tracking_control
    sc = load_scenario(config_path('four_followers'), [('strategy', 'lookahead')])
    p = poses(follower2=(-6.0, -22.0, UP), follower4=(-6.0, -14.4, UP))
    standing = {n: (0.0, 0.0) for n in p}
    logic = SwitchingLogic(sc)
    for t in (0.0, 0.5 * HOLD_TIME, HOLD_TIME - 0.01):
        assert logic.update(t, p, standing) == [], t
    got = [(e.kind, e.robot, e.other) for e in logic.update(HOLD_TIME, p, standing)]
    assert got == [('stalled', 'follower2', 'follower4'),
                   (SWITCH_TO_LL, 'follower4', 'follower2')]
    f2 = next(rb for rb in sc.robots if rb.name == 'follower2')
    asked, _ = vr_tracking_control(p['follower2'], p['reference'], 5.0, *f2.clearance, sc.gain)
    moving = dict(standing, reference=(5.0, 0.0), follower2=(asked, 0.0))
    logic = SwitchingLogic(sc)
    assert [e for t in (0.0, HOLD_TIME, 0.5) for e in logic.update(t, p, moving)] == []


def test_under_guarded_a_collision_alone_does_not_make_a_robot_yield():
    """strategy guarded: the pair that collides under Fig. 1 stays in VR (the safety layer
    keeps it apart); the same robot held where it is, its formation error not falling,
    yields after two progress checks (stalled, then switch_to_ll)."""
    logic = SwitchingLogic(load_scenario(config_path('four_followers'),
                                         [('strategy', 'guarded')]))
    p = poses(follower4=(2.0, -14.0, UP))
    assert logic.update(0.0, p) == []
    assert logic.update(0.5, p) == [] and logic.modes['follower4'] is None
    kinds = [(e.kind, e.robot) for t in (1.0, 2.0) for e in logic.update(t, p)]
    assert kinds == [('stalled', 'follower4'), (SWITCH_TO_LL, 'follower4')]


def test_under_held_a_colliding_robot_the_safety_layer_holds_yields_after_the_hold_time():
    """strategy held: follower4 collides (eq. 5) with follower3, 8 m from its slot. Standing
    (speed 0 where VR asks 4.7 m/s) it yields once it has stood HOLD_TIME, not at the first
    step (a robot at rest at the start is not held yet) and without waiting for the progress
    check; at the speed VR asks it is not held and stays in VR as under guarded; at that
    speed the other way it is held (it is not getting to its slot); moving as asked until
    t1 and standing after, its hold counts from t1."""
    from formation_ros.core.switching import HOLD_TIME
    from formation_ros.core.virtual_robot import vr_tracking_control
    sc = load_scenario(config_path('four_followers'), [('strategy', 'held')])
    p = poses(follower4=(2.0, -14.0, UP))
    f4 = next(rb for rb in sc.robots if rb.name == 'follower4')
    asked, _ = vr_tracking_control(p['follower4'], p['reference'], 5.0, *f4.clearance, sc.gain)
    assert asked < -1.0                 # VR asks it to back up
    standing = {n: (0.0, 0.0) for n in p}
    as_asked = dict(standing, reference=(5.0, 0.0), follower4=(asked, 0.0))
    other_way = dict(as_asked, follower4=(-asked, 0.0))
    yields = [(SWITCH_TO_LL, 'follower4')]
    for twists, expect in ((standing, yields), (as_asked, []), (other_way, yields)):
        logic = SwitchingLogic(sc)
        assert logic.update(0.0, p, twists) == []
        assert logic.update(0.5 * HOLD_TIME, p, twists) == []
        got = [(e.kind, e.robot) for e in logic.update(HOLD_TIME, p, twists)]
        assert got == expect
        if expect:
            assert logic.modes['follower4'] is not None
    logic, t1 = SwitchingLogic(sc), 0.5
    for t in (0.0, 0.25, t1):
        assert logic.update(t, p, as_asked) == []
    for t in (t1 + 0.5 * HOLD_TIME, t1 + HOLD_TIME - 0.01):
        assert logic.update(t, p, standing) == [], t
    assert [(e.kind, e.robot) for e in logic.update(t1 + HOLD_TIME, p, standing)] == yields


def test_under_held_a_base_with_an_acceleration_limit_is_held_only_after_reaching_speed():
    """On a base with accel_max the hold starts counting as before but needs HOLD_TIME
    plus the time the base takes to reach the speed VR asks from rest: standing follower4
    does not yield just before that, and does (by the hold, no progress check's 'stalled')
    just after."""
    from formation_ros.core.switching import HOLD_TIME
    from formation_ros.core.virtual_robot import vr_tracking_control
    sc = load_scenario(config_path('four_followers'), [('strategy', 'held'),
                                                       ('accel_max', 20.0)])
    p = poses(follower4=(2.0, -14.0, UP))
    f4 = next(rb for rb in sc.robots if rb.name == 'follower4')
    v, _ = vr_tracking_control(p['follower4'], p['reference'], 0.0, *f4.clearance, sc.gain)
    due = HOLD_TIME + min(abs(v), sc.v_bound) / 20.0      # the standing reference's VR
    assert 0.5 < due < 1.9        # between the progress checks at 1 s and 2 s
    logic = SwitchingLogic(sc)
    standing = {n: (0.0, 0.0) for n in p}
    for t in (0.0, HOLD_TIME, 0.5, due - 0.05):
        assert logic.update(t, p, standing) == [], t
    assert [(e.kind, e.robot) for e in logic.update(due + 0.05, p, standing)] == \
        [(SWITCH_TO_LL, 'follower4')]


BASES = {'exact': [], 'camera': [('pose_rate', 30.0), ('pose_latency', 0.05)],
         'accel limit': [('accel_max', 20.0)],
         'motor lag': [('robot_model', 'diff_drive'), ('wheel_base', 4.0),
                       ('motor_time_constant', 0.1)]}


def design_that(kept, calls):
    """A stand-in for lookahead_design that finds a P_x, kept or not (the fallback), and
    counts its calls."""
    def design(yielder, t, *_):
        calls.append(t)
        return True, kept, (0.0, -20.0), (20.0, 20.0), 1.5
    return design


@pytest.mark.parametrize('base', list(BASES))
def test_the_default_yields_at_a_collision_once_held_on_every_base(base, monkeypatch):
    """strategy lookahead: follower4 collides (eq. 5) with follower3, standing. On every
    base it switches as 'held' does: once it has been held (HOLD_TIME, plus on a base with
    an acceleration limit its time to reach the speed VR asks), designing nothing before
    (on a base that changes speed at once it yielded at the first step until session 21:
    strategy 'collision')."""
    import formation_ros.core.switching as switching
    from formation_ros.core.virtual_robot import vr_tracking_control
    calls = []
    monkeypatch.setattr(switching, 'lookahead_design', design_that(True, calls))
    sc = load_scenario(config_path('four_followers'), [('strategy', 'lookahead')] + BASES[base])
    p = poses(follower4=(1.0, -14.0, UP))      # 5 m from follower3: outside its margin
    standing = {n: (0.0, 0.0) for n in p}
    logic = SwitchingLogic(sc, compile=False)     # Python: the stand-in design is called
    yields = [(SWITCH_TO_LL, 'follower4', 'lookahead')]
    assert logic.update(0.0, p, standing) == [] and logic.modes['follower4'] is None
    f4 = next(rb for rb in sc.robots if rb.name == 'follower4')
    v, _ = vr_tracking_control(p['follower4'], p['reference'], 0.0, *f4.clearance, sc.gain)
    due = switching.HOLD_TIME + (min(abs(v), sc.v_bound) / sc.accel_max if sc.accel_max else 0)
    for t in (0.1, 0.2, due - 0.01):
        assert logic.update(t, p, standing) == []
    assert calls == []
    got = [(e.kind, e.robot, e.design) for e in logic.update(due + 0.01, p, standing)]
    assert got == yields and len(calls) == 1
    collision = SwitchingLogic(load_scenario(config_path('four_followers'),
                                             [('strategy', 'collision')] + BASES[base]),
                               compile=False)
    first = [(e.kind, e.robot, e.design) for e in collision.update(0.0, p, standing)]
    assert first == (yields if base in ('exact', 'camera') else [])


@pytest.mark.parametrize('base', list(BASES))
def test_a_robot_whose_design_kept_no_rollout_stays_in_vr_and_is_designed_for_again_later(
        base, monkeypatch):
    """strategy lookahead: the collision above, where no rollout is kept (the design's
    fallback). follower4 takes no phase: it stays in VR, held by its safety filter, and is
    designed for again FALLBACK_WAIT later, not at every step before; once a rollout is
    kept it yields with that design; with none kept for STALL_TIME it takes the fallback.
    Under 'held' (no wait) it takes the fallback at once."""
    import formation_ros.core.switching as switching
    from formation_ros.core.virtual_robot import vr_tracking_control
    calls = []
    kept = [False]
    monkeypatch.setattr(switching, 'lookahead_design',
                        lambda *a: (calls.append(a[1]), (True, kept[0], (0.0, -20.0),
                                                          (20.0, 20.0), 1.5))[1])
    over = [('strategy', 'lookahead')] + BASES[base]
    sc = load_scenario(config_path('four_followers'), over)
    p = poses(follower4=(1.0, -14.0, UP))
    standing = {n: (0.0, 0.0) for n in p}
    f4 = next(rb for rb in sc.robots if rb.name == 'follower4')
    v, _ = vr_tracking_control(p['follower4'], p['reference'], 0.0, *f4.clearance, sc.gain)
    due = switching.HOLD_TIME + (min(abs(v), sc.v_bound) / sc.accel_max if sc.accel_max else 0)
    logic = SwitchingLogic(sc, compile=False)
    t, dt = 0.0, 0.01
    while not calls:
        assert [e.kind for e in logic.update(t, p, standing)] in ([], ['stalled'])
        t += dt
        assert t < due + 0.1
    first = calls[0]
    assert logic.modes['follower4'] is None                 # no phase: the fallback waits
    while t < first + switching.FALLBACK_WAIT - dt / 2:
        assert SWITCH_TO_LL not in [e.kind for e in logic.update(t, p, standing)]
        t += dt
    assert calls == [first] and logic.modes['follower4'] is None
    kept[0] = True
    got = [(e.kind, e.robot, e.design) for e in logic.update(t + dt, p, standing)
           if e.kind == SWITCH_TO_LL]
    assert got == [(SWITCH_TO_LL, 'follower4', 'lookahead')] and len(calls) == 2
    assert calls[1] >= first + switching.FALLBACK_WAIT - 1e-9
    # no rollout kept for STALL_TIME: then the fallback, so that it still moves
    calls.clear()
    kept[0] = False
    logic = SwitchingLogic(sc, compile=False)
    t, got = 0.0, []
    while not got:
        got = [(e.kind, e.robot, e.design) for e in logic.update(t, p, standing)
               if e.kind == SWITCH_TO_LL]
        t += dt
        assert t < due + switching.STALL_TIME + 0.2
    assert got == [(SWITCH_TO_LL, 'follower4', 'lookahead-fallback')]
    assert calls[-1] - calls[0] >= switching.STALL_TIME - 1e-9
    assert len(calls) <= switching.STALL_TIME / switching.FALLBACK_WAIT + 2
    # without the wait (strategy 'held'): the fallback design, at the first call
    calls.clear()
    kept[0] = False
    held = SwitchingLogic(load_scenario(config_path('four_followers'),
                                        [('strategy', 'held')] + BASES[base]), compile=False)
    t, got = 0.0, []
    while not got and t < due + 0.1:
        got = [(e.kind, e.robot, e.design) for e in held.update(t, p, standing)
               if e.kind == SWITCH_TO_LL]
        t += dt
    assert got == [(SWITCH_TO_LL, 'follower4', 'lookahead-fallback')] and len(calls) == 1


@pytest.mark.parametrize('base', ['accel limit', 'motor lag'])
def test_on_a_base_that_brakes_a_robot_closing_in_on_a_higher_one_yields_at_once(
        base, monkeypatch):
    """The same collision, follower4 5 m from follower3 and driving at it at 3 m/s (their
    paths cross): it yields at the first step, as Fig. 1 asks; backing away from it, it does
    not; standing 4 m from it, inside the safety layer's margin (2 D + 0.25 m), it does."""
    import formation_ros.core.switching as switching
    calls = []
    monkeypatch.setattr(switching, 'lookahead_design', design_that(True, calls))
    sc = load_scenario(config_path('four_followers'), [('strategy', 'lookahead')] + BASES[base])
    yields = [(SWITCH_TO_LL, 'follower4')]
    for x, speed, expect in ((1.0, 3.0, yields), (1.0, -3.0, []), (2.0, 0.0, yields)):
        p = poses(follower4=(x, -14.0, 0.0))
        twists = dict({n: (0.0, 0.0) for n in p}, follower4=(speed, 0.0))
        logic = SwitchingLogic(sc, compile=False)
        got = [(e.kind, e.robot) for e in logic.update(0.0, p, twists)]
        assert got == expect, (x, speed)


@pytest.mark.parametrize('base', list(BASES))
def test_a_braking_row_differs_from_its_strategy_only_in_when_a_robot_yields(base):
    """Every ``braking`` row names a row of STRATEGIES that filters, yields (the reference)
    and designs as its strategy does, so only the switching changes with the base; the
    collision table says when l-l is triggered on that base."""
    from formation_ros.core.strategy import STRATEGIES, capabilities_of
    from formation_ros.report.metrics import switching_words
    for name, row in STRATEGIES.items():
        if row.braking:
            other = STRATEGIES[row.braking]
            for field in ('safety_filter', 'yields', 'designs', 'switches', 'guards'):
                assert getattr(other, field) == getattr(row, field), (name, field)
    sc = load_scenario(config_path('four_followers'), [('strategy', 'lookahead')] + BASES[base])
    caps = capabilities_of(sc)
    brakes = base in ('accel limit', 'motor lag')
    assert caps == STRATEGIES['closing' if brakes else 'lookahead'].capabilities
    assert caps.on_closing is brakes and caps.lower_yields is not brakes
    words = switching_words(sc)
    assert words == ('l-l is triggered there (eq. 5) for a robot closing in or inside 2D + '
                     'safety_margin or held by the safety layer or stalled' if brakes else
                     'l-l is triggered there (eq. 5) for a robot held by the safety layer '
                     'or holding a higher one back or stalled')

"""The speed barrier (core/safety_layer.py): under adversarial nominal commands no two bodies
come within 2D, with and without a command delay; it leaves a harmless command alone."""

import math
import random

import pytest

from formation_ros.core.disturbance import InFlight, delayed_command
from formation_ros.core.hold import Heard, held_rows
from formation_ros.core.kinematics import rk4_step
from formation_ros.core.limits import Limits
from formation_ros.core.robot_model import MODEL_CODES, Base, heading_trig, model_step, speed_lag
from formation_ros.core.safety_layer import (AT_GAMMA, STAND_SPEED, StopPoints,
                                             closing_bound, half_decayed,
                                             speed_barrier, steer_bound, stop_point_gap,
                                             stop_travel, stopping_interval,
                                             turn_while_stopping)

D, MARGIN, GAMMA, R_BAR = 2.25, 0.25, 4.0, 60.0
DT = 1e-3
UNICYCLE = Base(MODEL_CODES['unicycle'], Limits(0.0, 0.0, 0.0, 0.0), ((),))


LIMITED = Base(MODEL_CODES['unicycle'], Limits(0.0, 0.0, 20.0, 40.0), ((),))


def filtered(v, w, n, own, ref, held_t, held, now, timeout, D, R_bar, margin, gamma, dt, sent,
            first, base=UNICYCLE, v_now=0.0):
    """speed_barrier of follower n (a unicycle base without limits unless ``base``), from
    positions."""
    assert ref == 0
    return speed_barrier((v, w), (n, own, v_now, w), Heard(held_t, held_rows(held), timeout, now),
                         InFlight(sent, first), D, (margin, gamma, R_bar), dt, base)


def adversarial(rng, me, others):
    """Full speed at the nearest other robot (or away and back), turning hard at random."""
    tx, ty = min(others, key=lambda o: math.dist(o[:2], me[:2]))[:2]
    bearing = math.atan2(ty - me[1], tx - me[0])
    err = math.atan2(math.sin(bearing - me[2]), math.cos(bearing - me[2]))
    v = rng.choice((30.0, 30.0, -30.0)) * (1.0 if abs(err) < math.pi / 2 else -1.0)
    return v, max(-100.0, min(100.0, 20.0 * err + rng.uniform(-50.0, 50.0)))


def closest_approach(seed, delay_steps, steps=2500, barrier=True, world=UNICYCLE,
                     predicted=None):
    """The closest two bodies came; ``world`` the bases' model and limits, ``predicted``
    the one the barrier is told (default: the world's)."""
    predicted = predicted or world
    rng = random.Random(seed)
    poses = []
    while len(poses) < 4:               # the reference and three followers, bodies apart
        p = (rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-math.pi, math.pi))
        if all(math.dist(p[:2], q[:2]) > 2 * D + 0.05 for q in poses):
            poses.append(p)
    poses[0] = (poses[0][0], max(p[1] for p in poses) + 6.0, math.pi / 2)
    if any(math.dist(poses[0][:2], q[:2]) <= 2 * D + MARGIN + 0.2 for q in poses[1:]):
        poses[0] = (poses[0][0], poses[0][1] + 6.0, math.pi / 2)
    applied = [(5.0, 0.0)] + [(0.0, 0.0)] * 3
    queues = [[[0.0, 0.0] for _ in range(delay_steps)] for _ in poses]
    worst = math.inf
    for k in range(steps):
        held = [[p[0], p[1], p[2], u[0]] for p, u in zip(poses, applied)]
        cmds = [(5.0, 0.0)]
        for n in range(1, 4):
            v, w = adversarial(rng, poses[n], [p for m, p in enumerate(poses) if m != n])
            if barrier:
                v, w, _, _ = filtered(v, w, n, poses[n], 0, [0.0] * 4, held, 0.0, 1.0, D,
                                        R_BAR, MARGIN, GAMMA, DT, queues[n],
                                        k % delay_steps if delay_steps else 0, predicted,
                                        applied[n][0])
            cmds.append((max(-200.0, min(200.0, v)), w))
        sent = [delayed_command(queues[n], k, cmds[n]) for n in range(4)]
        if world is UNICYCLE:
            applied = sent
            poses = [rk4_step(p, u, DT) for p, u in zip(poses, applied)]
        else:
            moved = [model_step(world, p, heading_trig(p), u, a, DT)
                     for p, u, a in zip(poses, sent, applied)]
            poses, applied = [m[0] for m in moved], [m[2] for m in moved]
        worst = min(worst, min(math.dist(poses[a][:2], poses[b][:2])
                               for a in range(4) for b in range(a + 1, 4)))
    return worst


@pytest.mark.parametrize('delay_steps', [0, 20], ids=['no delay', '20 ms late'])
def test_no_two_bodies_within_2D_under_adversarial_commands(delay_steps):
    worst = min(closest_approach(seed, delay_steps) for seed in range(12))
    assert worst > 2 * D


def test_on_a_base_that_cannot_change_speed_at_once_the_barrier_keeps_room_to_stop():
    """A follower beside the reference, 7 m of gap, driving along at 14 m/s, asked for 31:
    without limits nothing is in its way (the gap does not shrink); with accel_max 20 its
    speed stays one it can stop from within the gap (v^2 / 2a <= h: it could turn toward the
    reference faster than it brakes); from 17 m/s (too fast already) it does not speed up."""
    held = [[0.0, 0.0, math.pi / 2, 5.0], [11.8, 0.0, math.pi / 2, 14.0]]
    args = (31.0, 0.0, 1, (11.8, 0.0, math.pi / 2), 0, [0.0] * 2, held, 0.0, 1.0, D, R_BAR,
            MARGIN, GAMMA, DT, [], 0)
    assert filtered(*args, base=UNICYCLE, v_now=14.0)[:3] == (31.0, 0.0, -1)
    v, w, by, stood = filtered(*args, base=LIMITED, v_now=14.0)
    h = 11.8 - 2 * D - MARGIN
    assert by == 0 and not stood and 14.0 <= v < 14.1 and v * v / (2 * 20.0) < h
    assert filtered(*args, base=LIMITED, v_now=17.0)[0] <= 17.0


def test_with_a_camera_pose_that_old_the_speed_is_what_the_gap_covers_in_that_time():
    """Follower 1 beside follower 2, 0.75 m of gap, driving along it: at once-exact poses
    10 m/s passes; with poses up to 0.1 s old (in which it may turn to face follower 2:
    omega -20 does in 0.1 s) its half of the gap allows 0.375 m / 0.1 s = 3.75 m/s."""
    held = [[0.0, 40.0, math.pi / 2, 0.0], [0.0, 0.0, math.pi / 2, 0.0],
            [5.5, 0.0, math.pi / 2, 0.0]]
    rest = ((1, (0.0, 0.0, math.pi / 2), 0.0, 0.0), Heard([0.0] * 3, held_rows(held), 1.0, 0.0),
            InFlight([], 0), D, (MARGIN, GAMMA, R_BAR), DT, UNICYCLE)
    assert speed_barrier((10.0, 0.0), *rest)[:3] == (10.0, 0.0, -1)
    assert speed_barrier((10.0, -20.0), *rest)[0] == 10.0
    v, _, by, stood = speed_barrier((10.0, -20.0), *rest, 0.1)
    assert v == pytest.approx(3.75) and by == 2 and not stood


def test_the_stopping_interval_is_where_the_barrier_holds():
    rng = random.Random(3)
    for _ in range(200):
        A, K, B = rng.uniform(0.01, 1), rng.uniform(0, 0.5), rng.uniform(-0.01, 0.01)
        C = rng.uniform(-2, 5)
        lo, hi = stopping_interval(A, K, B, C)
        f = lambda v: -A * v * v - K * abs(v) + B * v + C           # noqa: E731
        if lo > hi:
            assert all(f(v / 10) < 0 for v in range(-300, 300))
            continue
        assert abs(f(lo)) < 1e-9 and abs(f(hi)) < 1e-9 or lo == hi == 0.0 or f(0) >= 0
        assert all(f(lo + (hi - lo) * i / 10) >= -1e-9 for i in range(11))
        assert f(lo - 1e-3) < 1e-9 and f(hi + 1e-3) < 1e-9


def test_the_closing_bound_without_limits_is_the_rate_barrier():
    """a_e = inf and no lag: c' <= gamma h (the barrier without limits), and a finite
    deceleration allows less where the robot already closes in."""
    assert closing_bound(3.0, 0.0, math.inf, 0.0, GAMMA, DT) == pytest.approx(GAMMA * 3.0)
    assert closing_bound(3.0, 5.0, 20.0, 0.0, GAMMA, DT) < 5.0 + 20.0 * DT * 1.01
    assert closing_bound(0.5, 5.0, 20.0, 0.0, GAMMA, DT) < 5.0       # must brake


def test_without_the_barrier_the_same_commands_collide():
    """The adversary is a real one: unfiltered, it drives bodies into each other."""
    assert sum(closest_approach(seed, 0, barrier=False) <= 2 * D for seed in range(12)) >= 10


def test_a_harmless_command_passes_unchanged():
    held = [[0.0, 40.0, math.pi / 2, 5.0], [0.0, 0.0, math.pi / 2, 0.0], [20.0, 0.0, 0.0, 1.0]]
    out = filtered(3.0, 0.4, 1, (0.0, 0.0, math.pi / 2), 0, [0.0] * 3, held, 0.0, 1.0,
                        D, R_BAR, MARGIN, GAMMA, DT, [], 0)
    assert out == (3.0, 0.4, -1, False)


def test_it_names_the_robot_that_bound_the_command_and_keeps_to_the_range():
    held = [[0.0, 40.0, math.pi / 2, 5.0], [0.0, 0.0, math.pi / 2, 0.0],
            [0.0, 5.0, -math.pi / 2, 0.0]]
    v, w, by, _ = filtered(20.0, 0.0, 1, (0.0, 0.0, math.pi / 2), 0, [0.0] * 3, held, 0.0,
                             1.0, D, R_BAR, MARGIN, GAMMA, DT, [], 0)
    assert by == 2 and v < 20.0 and w == 0.0
    # facing away from the reference at the edge of R_bar: it may not drive farther out
    held = [[0.0, 0.0, math.pi / 2, 0.0], [0.0, -59.9, -math.pi / 2, 0.0]]
    v, _, by, _ = filtered(10.0, 0.0, 1, (0.0, -59.9, -math.pi / 2), 0, [0.0] * 2, held,
                             0.0, 1.0, D, R_BAR, MARGIN, GAMMA, DT, [], 0)
    assert by == 0 and v <= 0.0
    # a robot heard too long ago does not count
    v, _, by, _ = filtered(20.0, 0.0, 1, (0.0, 0.0, math.pi / 2), 0, [0.0, 0.0, -5.0],
                             [[0.0, 40.0, math.pi / 2, 5.0], [0.0, 0.0, math.pi / 2, 0.0],
                              [0.0, 5.0, 0.0, 0.0]], 0.0, 1.0, D, R_BAR, MARGIN, GAMMA, DT, [], 0)
    assert (v, by) == (20.0, -1)


def test_barriers_that_exclude_each_other_make_the_robot_stand():
    """Follower 1 inside the margin of the reference behind it, driving at it, and of
    follower 2 in front: no v meets both; it stands and says so."""
    held = [[0.0, 0.0, 0.0, 5.0], [4.6, 0.0, 0.0, 0.0], [9.2, 0.0, math.pi, 0.0]]
    v, w, by, stood = filtered(3.0, 0.2, 1, (4.6, 0.0, 0.0), 0, [0.0] * 3, held, 0.0,
                                    1.0, D, R_BAR, MARGIN, GAMMA, DT, [], 0)
    assert stood and v == 0.0 and w == 0.2 and by >= 0


def diff_drive_base(tau=0.1):
    """A differential drive of condition (b) of docs/real_bases.md: wheel base 4 m, wheels
    at most 20 m/s, a motor lag tau, accel_max 20, alpha_max 40."""
    own = [()] * len(MODEL_CODES)
    own[MODEL_CODES['diff_drive']] = (4.0, 20.0, tau)
    return Base(MODEL_CODES['diff_drive'], Limits(0.0, 0.0, 20.0, 40.0), tuple(own))


@pytest.mark.parametrize('world', ['accel limits', 'diff drive with a lag'])
def test_no_two_bodies_within_2D_under_adversarial_commands_on_limited_bases(world):
    base = LIMITED if world == 'accel limits' else diff_drive_base()
    worst = min(closest_approach(seed, 0, world=base) for seed in range(8))
    assert worst > 2 * D


@pytest.mark.parametrize('world', ['accel limits', 'diff drive with a lag'])
def test_a_follower_behind_another_in_a_train_is_not_held_off_its_slot(world):
    """Follower 2 8 m behind follower 1 (the slots of twelve_followers), both at 5 m/s along
    the line, the reference far ahead: asked for 5.5 m/s to close 0.5 m, it may speed up.
    The former any-path form (each on half the gap for its own stop) held it to 5.0 m/s
    there, a steady 0.5 m behind its slot (1.5 m with a 0.1 s lag)."""
    base = LIMITED if world == 'accel limits' else diff_drive_base()
    lag = speed_lag(base, DT)
    held = [[4.0, 30.0, math.pi / 2, 5.0], [4.0, 0.0, math.pi / 2, 5.0],
            [4.0, -8.5, math.pi / 2, 5.0]]
    v, _, _, stood = speed_barrier((5.5, 0.0), (2, (4.0, -8.5, math.pi / 2), 5.0, 0.0),
                                   Heard([0.0] * 3, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
                                   (MARGIN, GAMMA, R_BAR), DT, base, 0.0, lag)
    assert not stood and v > 5.0 + (0.005 if world == 'accel limits' else 0.0)


def test_on_an_exact_base_a_follower_close_behind_another_keeps_the_pace():
    """Follower 2 6.5 m behind follower 1, both at 5 m/s along the line (h = 1.75 m): it may
    close in at gamma h / 2 = 3.5 m/s beyond the pair's mean speed along the line (the
    reciprocal split), so asked for 5.5 m/s it gets it, and at most 3.5 + (5 + v_1) / 2
    for a speed v_1 > 0 of follower 1 (the two move the same way). The plain split (the
    other treated as standing, its half of h alone) held it to 3.5 m/s here, and still
    does where follower 1 stands or comes back, and with a command in flight (the two
    may then hear different speeds)."""
    held = [[4.0, 30.0, math.pi / 2, 5.0], [4.0, 0.0, math.pi / 2, 5.0],
            [4.0, -6.5, math.pi / 2, 5.0]]
    half = GAMMA * (6.5 - 2 * D - MARGIN) / 2

    def asked(v, v1, flight=InFlight([], 0)):
        held[1][3] = v1
        return speed_barrier((v, 0.0), (2, (4.0, -6.5, math.pi / 2), 5.0, 0.0),
                             Heard([0.0] * 3, held_rows(held), 1.0, 0.0), flight, D,
                             (MARGIN, GAMMA, R_BAR), DT, UNICYCLE)
    assert asked(5.5, 5.0) == (5.5, 0.0, -1, False)
    for v1 in (2.0, 5.0):
        v, _, by, stood = asked(20.0, v1)
        assert by == 1 and not stood and v == pytest.approx(half + (5.0 + v1) / 2, abs=1e-9)
    for v1 in (0.0, -2.0):
        v, _, by, _ = asked(20.0, v1)
        assert by == 1 and v == pytest.approx(half, abs=1e-9)
    v, _, by, _ = asked(5.5, 5.0, InFlight([[5.0, 0.0]], 0))
    assert by == 1 and v == pytest.approx(half, abs=1e-9)


def test_braking_hardest_always_keeps_a_followers_half_of_the_stop_point_barrier():
    """Random pairs of followers under accel limits, h >= 0: braking hardest (one step of
    accel_max nearer rest) leaves the stop-point barrier at its half of the decay's slack
    or above, less the stop point's own step back under it, accel_max dt^2 / 2 (the module
    docstring's bound: l(v - a dt) + dt (v - a dt) - l(v) = -a dt^2 / 2); and no such pair
    makes the follower stand."""
    rng = random.Random(5)
    A = 0.5 / LIMITED.limits[2]
    step_back = 0.5 * LIMITED.limits[2] * DT * DT
    for _ in range(300):
        th = rng.uniform(-math.pi, math.pi)
        v_now = rng.uniform(-12.0, 12.0)
        ang, dist = rng.uniform(-math.pi, math.pi), rng.uniform(2 * D + MARGIN, 20.0)
        other = [dist * math.cos(ang), dist * math.sin(ang), rng.uniform(-math.pi, math.pi),
                 rng.uniform(-12.0, 12.0)]
        held = [[0.0, 200.0, math.pi / 2, 0.0], [0.0, 0.0, th, v_now], other]
        _, _, by, stood = speed_barrier((0.0, 0.0), (1, (0.0, 0.0, th), v_now, 0.0),
                                        Heard([0.0] * 3, held_rows(held), 1.0, 0.0),
                                        InFlight([], 0), D, (MARGIN, GAMMA, 1000.0), DT, LIMITED)
        assert not (stood and by == 2)
        me = (0.0, 0.0, math.cos(th), math.sin(th), v_now)
        gap, off, B_now = stop_point_gap(me, other, (math.cos(other[2]), math.sin(other[2])),
                                         0.0, (2 * D + MARGIN, 0.0), (A, 0.0))
        brake = math.copysign(max(abs(v_now) - LIMITED.limits[2] * DT, 0.0), v_now)
        travel = stop_travel(brake, A, 0.0, DT)
        B_brake = math.hypot(gap[0] + travel * me[2], gap[1] + travel * me[3]) - off
        assert B_brake >= half_decayed(B_now, GAMMA, DT) - step_back - 1e-12


def test_the_stop_points_barrier_falls_at_its_own_rate():
    """Follower 1 at 5 m/s, 8 m behind follower 2 in a column (both north at 5 m/s, base
    with accel limits), asks 14 m/s: the stop points' barrier admits the speed whose stop
    point takes exactly its half of the slack at ``stop_rate`` (0: gamma), so a faster rate
    admits more, and none lets B fall below its half at that rate."""
    held = [[0.0, 300.0, math.pi / 2, 0.0], [0.0, 0.0, math.pi / 2, 5.0],
            [0.0, 8.0, math.pi / 2, 5.0]]
    me = (0.0, 0.0, 0.0, 1.0, 5.0)
    A = 0.5 / LIMITED.limits[2]
    gap, off, B_now = stop_point_gap(me, held[2], (0.0, 1.0), 0.0, (2 * D + MARGIN, 0.0),
                                     (A, 0.0))
    admitted = []
    for rate in (0.0, 4.0, 8.0, 16.0):
        v, _, by, stood = speed_barrier(
            (14.0, 0.0), (1, (0.0, 0.0, math.pi / 2), 5.0, 0.0),
            Heard([0.0] * 3, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
            (MARGIN, GAMMA, 1000.0), DT, LIMITED, 0.0, 0.0, AT_GAMMA._replace(rate=rate))
        assert (by, stood) == (2, False)
        B_next = abs(gap[1] + stop_travel(v, A, 0.0, DT)) - off
        assert B_next == pytest.approx(half_decayed(B_now, rate or GAMMA, DT), abs=1e-9)
        admitted.append(v)
    assert admitted[0] == admitted[1] < admitted[2] < admitted[3] < 14.0


def test_a_follower_held_by_anothers_stop_point_sidesteps_away_from_it():
    """Follower 1 at 5 m/s, 8 m behind follower 2 and 1 m to its right (both north at
    5 m/s, base with accel limits), asks 14 m/s: the stop points' barrier holds it, and with
    a sidestep it turns that much more to the right (away from follower 2), to the left with
    follower 2 on its right; without one, or where it is held less than the speed gap below
    its nominal, it keeps its nominal's turn; the speed is the barrier's either way."""
    def filtered(nominal, x2, turn, speed_gap=2.0):
        held = [[0.0, 300.0, math.pi / 2, 0.0], [0.0, 0.0, math.pi / 2, 5.0],
                [x2, 8.0, math.pi / 2, 5.0]]
        return speed_barrier(
            nominal, (1, (0.0, 0.0, math.pi / 2), 5.0, 0.0),
            Heard([0.0] * 3, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
            (MARGIN, GAMMA, 1000.0), DT, LIMITED, 0.0, 0.0,
            StopPoints(0.0, turn, speed_gap))
    v0, w0, by, stood = filtered((14.0, 0.1), -1.0, 0.0)
    assert (by, stood) == (2, False) and w0 == pytest.approx(0.1) and v0 < 12.0
    v1, w1, by, _ = filtered((14.0, 0.1), -1.0, 0.5)
    assert by == 2 and v1 == v0 and w1 == pytest.approx(0.1 - 0.5)
    _, w2, _, _ = filtered((14.0, 0.1), 1.0, 0.5)
    assert w2 == pytest.approx(0.1 + 0.5)
    _, w4, _, _ = filtered((14.0, 0.1), -1.0, 0.5, 14.0 - v0 + 0.1)
    assert w4 == pytest.approx(0.1)


def test_a_fast_follower_may_not_steer_its_stop_point_into_anothers():
    """Follower 1 at 12 m/s heading north, follower 2 standing 7 m to its north-west: turning
    left (toward it) at 4 rad/s is cut, turning right passes, and without limits (where the
    body, not a stop point, is what the barrier keeps) the turn is left alone."""
    held = [[0.0, 200.0, math.pi / 2, 0.0], [0.0, 0.0, math.pi / 2, 12.0],
            [-4.0, 9.0, math.pi / 2, 0.0]]
    rest = ((1, (0.0, 0.0, math.pi / 2), 12.0, 0.0), Heard([0.0] * 3, held_rows(held), 1.0, 0.0),
            InFlight([], 0), D, (MARGIN, GAMMA, 1000.0), DT)
    assert speed_barrier((12.0, 4.0), *rest, LIMITED)[1] < 4.0
    assert speed_barrier((12.0, -4.0), *rest, LIMITED)[1] == -4.0
    assert speed_barrier((12.0, 4.0), *rest, UNICYCLE)[1] == 4.0


def test_a_fast_follower_held_at_a_stand_turns_no_faster_than_its_stop_point_allows():
    """Random crowds about follower 1, moving at up to 16 m/s on a base with accel limits:
    where the barriers hold it at a stand, it turns to face along the line to the robot that
    holds it, but never faster than steer_bound lets its stop point swing toward another's
    (before, the stand's turn took no bound: a follower braking from 17 m/s in a crowd of
    twenty-four turned its stop point into a neighbour's and touched, docs/real_bases.md,
    session 18)."""
    rng = random.Random(18)
    A, accel = 0.5 / LIMITED.limits[2], LIMITED.limits[2]
    stands = 0
    for _ in range(2000):
        th, v_now = rng.uniform(-math.pi, math.pi), rng.uniform(-16.0, 16.0)
        held = [[0.0, 300.0, math.pi / 2, 0.0], [0.0, 0.0, th, v_now]]
        while len(held) < 6:
            ang, dist = rng.uniform(-math.pi, math.pi), rng.uniform(2 * D + MARGIN, 10.0)
            held.append([dist * math.cos(ang), dist * math.sin(ang),
                         rng.uniform(-math.pi, math.pi), rng.uniform(-12.0, 12.0)])
        heard = Heard([0.0] * 6, held_rows(held), 1.0, 0.0)
        v, w, _, stood = speed_barrier((v_now, rng.uniform(-3.0, 3.0)),
                                       (1, (0.0, 0.0, th), v_now, 0.0), heard, InFlight([], 0),
                                       D, (MARGIN, GAMMA, 1000.0), DT, LIMITED)
        if not (stood or abs(v) < STAND_SPEED):
            continue
        stands += 1
        v_brake = min(v_now + accel * DT, max(v_now - accel * DT, 0.0))
        lo, hi = steer_bound((0.0, 0.0, math.cos(th), math.sin(th), v_now), heard, 1, 0.0,
                             (2 * D + MARGIN, 0.0), (A, 0.0), v_brake, GAMMA, DT)
        if lo <= hi:
            assert lo - 1e-9 <= w <= hi + 1e-9, (lo, w, hi)
    assert stands >= 50


def test_under_a_camera_a_robot_in_the_margin_may_still_drive_away():
    """Two followers 4.575 m apart (inside 2 D + margin, as a drawn start can be), facing
    away from each other, poses 83 ms old: driving on (away) passes; facing the other, it
    stands. The former cap on |v| on every heading stood both for good."""
    held = [[0.0, 200.0, math.pi / 2, 0.0], [0.0, 0.0, 0.0, 0.0], [-4.575, 0.0, 0.0, 0.0]]
    rest = (Heard([0.0] * 3, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
            (MARGIN, GAMMA, 1000.0), DT, UNICYCLE, 0.083)
    assert speed_barrier((3.0, 0.0), (1, (0.0, 0.0, 0.0), 0.0, 0.0), *rest)[0] == 3.0
    assert speed_barrier((3.0, 0.0), (1, (0.0, 0.0, math.pi), 0.0, 0.0), *rest)[0] <= 0.0


def test_a_follower_facing_across_the_line_to_a_reference_driving_away_opens_slower():
    """Under limits, a follower 20 m behind the reference (R_bar 25) that drives away from it:
    facing along the line it may back off faster than facing across it (it must turn before
    it can follow the reference)."""
    held = [[0.0, 20.0, math.pi / 2, 5.0], [0.0, 0.0, 0.0, 0.0]]
    along = speed_barrier((-10.0, 0.0), (1, (0.0, 0.0, math.pi / 2), 0.0, 0.0),
                          Heard([0.0] * 2, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
                          (MARGIN, GAMMA, 25.0), DT, LIMITED)[0]
    held[1][2] = math.pi / 2 - 1.2
    across = speed_barrier((-10.0, 0.0), (1, (0.0, 0.0, math.pi / 2 - 1.2), 0.0, 0.0),
                           Heard([0.0] * 2, held_rows(held), 1.0, 0.0), InFlight([], 0), D,
                           (MARGIN, GAMMA, 25.0), DT, LIMITED)[0]
    assert -10.0 < along < 0.0 and along < across <= 0.0


def range_runaway(base, lag, v0=13.0, w0=-3.0, seconds=3.0, turn_back=math.inf):
    """The farthest a fast follower gets from a reference at rest (R_bar 25) when it starts
    22 m off across the line at v0, turning outward at w0, and asks to go on (its nominal:
    full speed, the same turn; after ``turn_back`` s the reverse turn), each command through
    the barrier, its base stepped by its model."""
    pose, trig, u = (0.0, -22.0, 0.0), (1.0, 0.0), (v0, w0)
    far = 0.0
    for k in range(int(seconds / DT)):
        held = [[0.0, 0.0, 0.0, 0.0], [pose[0], pose[1], pose[2], u[0]]]
        w_nom = w0 if k * DT < turn_back else -w0
        v, w, _, _ = speed_barrier((v0, w_nom), (1, pose, u[0], u[1]),
                                   Heard([0.0] * 2, held_rows(held),
                                   1.0, 0.0), InFlight([], 0), D, (MARGIN, GAMMA, 25.0), DT,
                                   base, 0.0, lag)
        pose, trig, u, _ = model_step(base, pose, trig, (v, w), u, DT)
        far = max(far, math.hypot(pose[0], pose[1]))
    return far


def lagging_diff_drive():
    """Condition (b)'s base: a diff drive (wheel base 4 m, wheels 20 m/s, motor lag 0.1 s)
    with accel_max 20, alpha_max 40."""
    own = [()] * len(MODEL_CODES)
    own[MODEL_CODES['diff_drive']] = (4.0, 20.0, 0.1)
    return Base(MODEL_CODES['diff_drive'], Limits(0.0, 0.0, 20.0, 40.0), tuple(own))


@pytest.mark.parametrize('turn_back', [0.3, math.inf])
@pytest.mark.parametrize('world', ['diff_drive (b)', 'limits (a)'])
def test_a_fast_follower_turning_outward_stays_within_R_bar_though_its_turn_goes_on(world,
                                                                                   turn_back):
    """Paper_inside (d), seed 112, sample 87 in small: at 13 m/s and 3 rad/s outward, 3 m
    inside R_bar, a base with a motor lag and alpha_max keeps turning outward after its
    command turns back (after 0.3 s, or never): the range's opening is taken over the
    headings it turns through while it stops (turn_while_stopping), and its stop point may
    not be steered outward faster than the range's slack allows (range_steer_bound). With
    neither it reached 25.25 / 25.47 m on (b), 25.43 / 25.78 m on (a) (R_bar 25); with both
    (and the filter given the base's last turn rate) 23.97 / 24.56 m and 23.69 / 24.78 m."""
    base = lagging_diff_drive() if world.startswith('diff') else LIMITED
    assert range_runaway(base, speed_lag(base, DT), turn_back=turn_back) < 25.0


def test_the_chord_to_a_braking_bases_stop_point_lies_within_the_turn_while_it_stops():
    """turn_while_stopping: a base braking hardest from (v, w), its speed and turn going on
    for the lag and then braking at accel_max and alpha_max, comes to rest on a bearing
    between its own heading and that turn (and past half of it where the turn stops
    first: half alone would miss it)."""
    base = Base(MODEL_CODES['unicycle'], Limits(0.0, 0.0, 20.0, 40.0), ((),))
    h = 1e-4
    past_half = 0
    for v in (3.0, 8.0, 13.0):
        for w in (-10.0, -3.0, 1.0, 6.0):
            for lag in (0.0, 0.1):
                x = y = th = 0.0
                t, vt, wt = 0.0, v, w
                while vt > 0.0:
                    x += vt * math.cos(th) * h
                    y += vt * math.sin(th) * h
                    th += wt * h
                    t += h
                    if t > lag:
                        vt = max(0.0, vt - 20.0 * h)
                        wt = math.copysign(max(0.0, abs(wt) - 40.0 * h), w)
                bearing = math.atan2(y, x)
                turn = turn_while_stopping(base, w, v, lag)
                assert abs(turn) < math.pi
                assert min(0.0, turn) - 1e-3 <= bearing <= max(0.0, turn) + 1e-3
                past_half += abs(bearing) > 0.5 * abs(turn) + 1e-3
    assert past_half > 0


@pytest.mark.parametrize('v0', [16.0, 20.0])
def test_a_fast_follower_driving_straight_across_the_line_stays_within_R_bar(v0):
    """Six followers (a), seed 2030, samples 211 and 371 in small: on the (a) base, 22 m off
    across the line with no turn, it reached 25.16 m at 16 m/s and 26.26 m at 20 m/s (R_bar
    25): a straight stop path bends away from the reference by L^2 / (2 rho), which the
    radial barrier does not see. Theorem 1's stop point kept within the range's room
    (range_stop_interval): 24.75 m at both."""
    assert range_runaway(LIMITED, 0.0, v0=v0, w0=0.0) < 25.0


def reference_driving_into(nominal_w, age, seconds=1.5):
    """The closest the reference (5 m/s north, never yielding) comes to a follower standing
    5.1 m ahead of it and to its side, whose nominal keeps it there turning at
    ``nominal_w``, under a camera whose frames are up to ``age`` old (exact poses here:
    the age is in the barrier only)."""
    ref, me, u = (0.0, 0.0, math.pi / 2), (-1.41, 4.89, 0.5), (0.0, 0.0)
    worst = math.inf
    for _ in range(int(seconds / DT)):
        held = [[ref[0], ref[1], ref[2], 5.0], [me[0], me[1], me[2], u[0]]]
        v, w, _, _ = speed_barrier((0.0, nominal_w), (1, me, u[0], u[1]),
                                   Heard([0.0] * 2, held_rows(held), 1.0, 0.0),
                                   InFlight([], 0), D, (MARGIN, GAMMA, 25.0), DT, UNICYCLE,
                                   age, 0.0)
        u = (v, w)
        me = rk4_step(me, u, DT)
        ref = (ref[0], ref[1] + 5.0 * DT, ref[2])
        worst = min(worst, math.dist(ref[:2], me[:2]))
    return worst


@pytest.mark.parametrize('nominal_w', [0.0, 3.0, 8.0, -8.0, -20.0, 50.0, 200.0])
def test_a_follower_the_reference_drives_into_gets_away_under_a_camera(nominal_w):
    """Paper_outside (c), seed 2030, sample 598 in small: a follower in the reference's way,
    its pose up to a frame's age old, is capped toward the reference on every heading it may
    have had since; those headings were taken from its new command's turn rate (the l-l
    law's, bursting near its singular line), so they crossed the perpendicular to the
    reference, no speed was let through, and it stood turning until the reference drove
    into it (2.00 m apart at 7.29 s). Now: the headings of the rate it was sent; held to a
    speed, it turns no faster than keeps them on their side; standing, it turns to face along
    the line. Before: 4.46 / 3.96 m at 8 / -8 rad/s, 1.41 m at -20 and 50."""
    assert reference_driving_into(nominal_w, 1 / 30 + 0.05) > 2 * D


@pytest.mark.slow
def test_twenty_four_followers_on_real_bases_do_not_touch_development_start():
    """Development seed 115's first start of twenty_four_followers under the real-bases
    condition (d) (the diff drive with a motor lag and limits, the camera, noise and delay),
    the default strategy: no two bodies touch (it touched at 6.58 s, 4.125 m, while a stand's
    turn took no steer bound: docs/real_bases.md, session 18)."""
    from formation_ros.batch import iter_draws, sample_noise_seed
    from formation_ros.core import engine
    from formation_ros.core.scenario import read_parameter_file, scenario_from_parameters
    from support import config_path
    flat = read_parameter_file(config_path('twenty_four_followers'))
    flat.update({'robot_model': 'diff_drive', 'wheel_base': 4.0, 'wheel_speed_max': 20.0,
                 'motor_time_constant': 0.1, 'accel_max': 20.0, 'alpha_max': 40.0,
                 'pose_rate': 30.0, 'pose_latency': 0.05, 'pose_dropout': 0.02,
                 'odom_noise': [0.02, 0.008726646259971648], 'command_delay': 0.02,
                 'dt': 0.001, 'duration': 7.0, 'strategy': 'lookahead'})
    start, _ = next(iter_draws(flat, 115, 3.0, 0.5))
    start['noise_seed'] = sample_noise_seed(scenario_from_parameters(start), 0)
    sc = scenario_from_parameters(start)
    run = engine.simulate(sc, [[list(rb.pose) for rb in sc.robots]])[0]
    closest = run['metrics']['min_distance']
    assert closest['value'] > 2.0 * sc.D, closest

"""The CBF baseline (core/cbf.py): its QP against quadprog, no contact under adversarial
nominal commands, the nominal command unchanged without a conflict, a stop when the QP has
no solution."""

import math
import random

import numpy as np
import pytest

from formation_ros.core.cbf import (QP_FILTERED, QP_INFEASIBLE, QP_NOMINAL, _row,
                                    cbf_filter, projected_point)
from formation_ros.core.kinematics import rk4_step

D, MARGIN, GAMMA, R_BAR, L_P = 2.25, 0.25, 4.0, 60.0, 0.5
DT = 1e-3


def filt(v, w, n, poses, speeds, ref=0, fresh=None):
    held = [[p[0], p[1], p[2], s] for p, s in zip(poses, speeds)]
    held_t = [0.0 if fresh is None or fresh[m] else -10.0 for m in range(len(poses))]
    return cbf_filter(v, w, n, poses[n], ref, held_t, held, 0.0, 1.0, D, R_BAR, MARGIN,
                      GAMMA, L_P)


def test_without_a_conflict_the_nominal_command_passes_unchanged():
    poses = [(0.0, 30.0, math.pi / 2), (0.0, 0.0, math.pi / 2), (20.0, 0.0, 0.0)]
    assert filt(3.0, 0.4, 1, poses, [5.0, 0.0, 1.0]) == (3.0, 0.4, -1, QP_NOMINAL)


def test_the_qp_is_quadprogs():
    """On random crowded scenes the filtered single-integrator velocity is quadprog's
    optimum of min |u - u_nom|^2, A u >= b, to 1e-9."""
    quadprog = pytest.importorskip('quadprog')
    rng = random.Random(4)
    checked = 0
    for _ in range(300):
        poses = [(rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-3, 3)) for _ in range(5)]
        speeds = [rng.uniform(0, 6) for _ in poses]
        v, w = rng.uniform(-20, 20), rng.uniform(-10, 10)
        n = 1 + rng.randrange(4)
        v2, w2, _, answer = filt(v, w, n, poses, speeds)
        if answer != QP_FILTERED:
            continue
        th = poses[n][2]
        c, s = math.cos(th), math.sin(th)
        u0 = np.array([v * c - L_P * w * s, v * s + L_P * w * c])
        p = projected_point(poses[n], L_P)
        held = [[q[0], q[1], q[2], sp] for q, sp in zip(poses, speeds)]
        rows = [_row(k, n, p, 0, held, D, R_BAR, MARGIN, GAMMA, L_P)
                for k in list(range(5)) + [5] if k != n]
        A = np.array([r[:2] for r in rows])
        b = np.array([r[2] for r in rows])
        try:
            u = quadprog.solve_qp(np.eye(2), u0, A.T, b)[0]
        except ValueError:          # quadprog: the constraints are inconsistent
            continue
        got = np.array([c * v2 - L_P * w2 * s, s * v2 + L_P * w2 * c])
        assert got == pytest.approx(u, abs=1e-9 * (1 + np.abs(u).max()))
        checked += 1
    assert checked > 50


def test_a_qp_without_a_solution_stops_the_robot():
    """Follower 1 between the reference, driving at it, and follower 2 just ahead: each
    barrier asks for the opposite direction."""
    poses = [(0.0, 0.0, 0.0), (5.0, 0.0, 0.0), (10.0, 0.0, math.pi)]
    v, w, by, answer = filt(3.0, 0.0, 1, poses, [5.0, 0.0, 0.0])
    assert answer == QP_INFEASIBLE and (v, w) == (0.0, 0.0) and by >= 0


def closest_approach(seed, barrier=True, steps=2000):
    rng = random.Random(seed)
    poses = []
    r_s = 2 * D + MARGIN + 2 * L_P
    while len(poses) < 4:
        p = (rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-math.pi, math.pi))
        if all(math.dist(projected_point(p, L_P), projected_point(q, L_P)) > r_s + 0.05
               for q in poses):
            poses.append(p)
    poses[0] = (poses[0][0], max(p[1] for p in poses) + r_s + 2.0, math.pi / 2)
    worst = math.inf
    applied = [5.0, 0.0, 0.0, 0.0]          # each robot's speed as it is heard
    for _ in range(steps):
        cmds = [(5.0, 0.0)]
        for n in range(1, 4):
            tx, ty = min((q for m, q in enumerate(poses) if m != n),
                         key=lambda q: math.dist(q[:2], poses[n][:2]))[:2]
            err = math.atan2(ty - poses[n][1], tx - poses[n][0]) - poses[n][2]
            err = math.atan2(math.sin(err), math.cos(err))
            v, w = 30.0 * math.copysign(1.0, math.cos(err)), 20.0 * err + rng.uniform(-30, 30)
            if barrier:
                v, w, _, _ = filt(v, w, n, poses, applied)
            cmds.append((max(-200.0, min(200.0, v)), max(-100.0, min(100.0, w))))
        poses = [rk4_step(p, u, DT) for p, u in zip(poses, cmds)]
        applied = [u[0] for u in cmds]
        worst = min(worst, min(math.dist(poses[a][:2], poses[b][:2])
                               for a in range(4) for b in range(a + 1, 4)))
    return worst


def test_no_two_bodies_within_2D_under_adversarial_commands():
    assert min(closest_approach(seed) for seed in range(10)) > 2 * D
    assert sum(closest_approach(seed, barrier=False) <= 2 * D for seed in range(10)) >= 8

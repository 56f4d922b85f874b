"""Odometry noise and command delay (core/disturbance.py): reproducible and of the stated
size (the same bits in CPython and in the engine: test_engine.py)."""

import math
import statistics

from formation_ros.core.disturbance import delayed_command, observed_pose, standard_normal


def test_the_noise_is_standard_normal_and_reproducible():
    draws = [standard_normal(7, k, n, a) for k in range(4000) for n in range(2) for a in (0, 2)]
    assert abs(statistics.fmean(draws)) < 0.03
    assert abs(statistics.pstdev(draws) - 1.0) < 0.03
    assert sum(abs(x) > 3.0 for x in draws) / len(draws) < 0.005
    assert draws == [standard_normal(7, k, n, a) for k in range(4000) for n in range(2)
                     for a in (0, 2)]
    assert standard_normal(8, 0, 0, 0) != standard_normal(7, 0, 0, 0)


def test_no_noise_is_the_exact_pose_and_noise_is_per_axis():
    pose = (1.0, -2.0, 0.5)
    assert observed_pose(pose, 0.0, 0.0, 3, 10, 1) == pose
    seen = observed_pose(pose, 0.02, math.radians(0.5), 3, 10, 1)
    assert seen != pose
    assert seen[0] == pose[0] + 0.02 * standard_normal(3, 10, 1, 0)
    assert seen[2] == pose[2] + math.radians(0.5) * standard_normal(3, 10, 1, 2)


def test_a_command_arrives_the_delay_late():
    queue = [[0.0, 0.0] for _ in range(3)]
    out = [delayed_command(queue, k, (float(k), -float(k))) for k in range(8)]
    assert out == [(0.0, 0.0)] * 3 + [(float(k), -float(k)) for k in range(5)]
    assert delayed_command([], 5, (1.0, 2.0)) == (1.0, 2.0)

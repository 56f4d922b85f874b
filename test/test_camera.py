"""The camera (core/camera.py): poses at its rate, late by its latency, a seeded share lost,
predicted forward between frames with the commands sent since; off, it is the odometry of
every step."""

import math

import pytest

from formation_ros.core.camera import (FRAME_FLOATS, FT, VIEW_FLOATS, Camera, Sight, camera_act,
                                       camera_observe, camera_start)
from formation_ros.core.kinematics import rk4_step
from formation_ros.core.robot_model import base_of, heading_trig, model_step
from formation_ros.core.scenario import ScenarioError, load_scenario
from formation_ros.runner import run_scenario

from support import config_path

DT = 1e-3
BASE = base_of(load_scenario(config_path('paper_outside'), [('dt', DT)]))   # the unicycle


def watch(camera, steps, command=lambda k: (2.0, 0.0), seed=0, noise=(0.0, 0.0), twice=()):
    """Robot 0 from (1, -2) heading along x, at rest, under ``command(k)``: (the frame times
    seen at each step, the views, the true poses); the steps in ``twice`` are observed
    twice."""
    ring = camera.latency + 1
    sight = Sight([[[0.0] * FRAME_FLOATS for _ in range(ring)]], [[0.0] * FRAME_FLOATS],
                  [[0.0] * VIEW_FLOATS], [[[0.0, 0.0] for _ in range(ring)]])
    pose, applied = (1.0, -2.0, 0.0), (0.0, 0.0)
    trig = heading_trig(pose)
    camera_start(sight, 0, pose)
    seen, views, true = [], [], []
    for k in range(steps):
        for _ in range(2 if k in twice else 1):
            view = camera_observe(camera, BASE, sight, 0, pose, applied, noise, seed, k)
        seen.append(sight.latest[0][FT])
        views.append(view)
        true.append((pose, applied))
        u = command(k)
        camera_act(sight, 0, k, u)
        pose, trig, applied, _ = model_step(BASE, pose, trig, u, applied, DT)
    return seen, views, true


def test_frames_come_at_the_rate_and_arrive_late():
    """30 Hz at a 1 ms period: a frame every 33 steps, arriving 50 steps after it was
    taken; between frames (and before the first) the view is the last frame moved on with
    the commands sent since: exact without noise."""
    seen, views, true = watch(Camera(True, 33, 50, 0.0, DT), 400)
    assert seen[49] == 0.0 and seen[50] == 0.0 and seen[82] == 0.0
    assert seen[83] == pytest.approx(33 * DT) and seen[116] == pytest.approx(66 * DT)
    for k, ((x, y, th), tw) in enumerate(views):
        assert tw == ((2.0, 0.0) if k >= 1 else (0.0, 0.0))
        assert x == pytest.approx(1.0 + 2.0 * k * DT, abs=1e-12) and y == -2.0 and th == 0.0


def test_the_view_follows_a_burst_of_commands_not_the_frames_twist():
    """A turn-rate burst (+-40 rad/s, 10 ms each way) seen through 83 ms old frames: the
    view is the true pose (no noise) to rounding at every step, where a prediction at the
    frame's twist turns the wrong way for up to the frame's age; observing a step twice
    changes nothing."""
    def burst(k):
        return (3.0, 40.0 if (k // 10) % 2 else -40.0)
    camera = Camera(True, 33, 50, 0.0, DT)
    seen, views, true = watch(camera, 600, burst, twice={120, 133, 150})
    assert watch(camera, 600, burst)[1] == views
    at_twist = 0.0                      # the heading error of the frame's twist held
    for k, ((pose, tw), (p, u)) in enumerate(zip(views, true)):
        assert pose == pytest.approx(p, abs=1e-9) and tw == pytest.approx(u, abs=1e-12)
        c = int(round(seen[k] / DT))
        frame_pose, frame_twist = true[c]
        held = rk4_step(frame_pose, frame_twist, k * DT - seen[k])
        at_twist = max(at_twist, abs(math.remainder(held[2] - p[2], 2.0 * math.pi)))
    assert at_twist > 0.3


def test_a_noisy_frame_is_moved_on_rigidly():
    """With odometry noise the view is the noisy frame moved on by the commands: its error
    is the frame's (position within a few sigma), never the frame's age times a speed."""
    _, views, true = watch(Camera(True, 33, 50, 0.0, DT), 1000, lambda k: (5.0, 2.0),
                           seed=4, noise=(0.02, 0.01))
    err = max(math.hypot(v[0][0] - p[0][0], v[0][1] - p[0][1])
              for v, p in zip(views[50:], true[50:]))
    assert 0.0 < err < 0.2


def test_a_seeded_share_of_frames_is_lost():
    camera = Camera(True, 1, 0, 0.3, DT)
    seen = watch(camera, 4000, seed=5)[0]
    lost = sum(seen[k] != pytest.approx(k * DT) for k in range(1, 4000))
    assert 0.26 < lost / 4000 < 0.34
    assert watch(camera, 4000, seed=5)[0] == seen            # the same seed, the same frames
    assert watch(camera, 4000, seed=6)[0] != seen


def test_off_the_camera_is_the_odometry_bit_for_bit():
    path = config_path('paper_outside')
    base = [('strategy', 'lookahead'), ('dt', 0.002), ('duration', 2.0),
            ('odom_noise', [0.02, 0.01]), ('noise_seed', 3)]
    a = run_scenario(load_scenario(path, base), jit=False)
    b = run_scenario(load_scenario(path, base + [('pose_rate', 0.0), ('pose_latency', 0.0),
                                                 ('pose_dropout', 0.0)]), jit=False)
    assert a['trajectory'] == b['trajectory'] and a['events'] == b['events']
    c = run_scenario(load_scenario(path, base + [('pose_rate', 30.0)]), jit=False)
    assert c['trajectory'] != a['trajectory']


@pytest.mark.parametrize('key, value, words', [
    ('pose_rate', 1000.0, 'faster than the control period'),
    ('pose_latency', 50.0, 'not shorter than the run'),
    ('pose_dropout', 1.0, 'expected a share in [0, 1)'),
    ('pose_dropout', -0.1, 'pose_dropout'),
])
def test_the_cameras_parameters_are_checked(key, value, words):
    with pytest.raises(ScenarioError, match=words.replace('[', r'\[').replace(')', r'\)')):
        load_scenario(config_path('paper_outside'), [('dt', 0.002), (key, value)])

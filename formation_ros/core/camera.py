"""The ceiling camera (jitable): poses at its own rate, each one late, some lost. The same in
the runner, the batch and the sim node (which stands in for the camera and its localization).

Every ``pose_rate`` frame period (whole steps of the control period) the camera takes a
frame of each robot: its pose with the odometry noise of that step (disturbance.py) and the
twist its base moves with. A frame reaches the graph ``pose_latency`` later (whole steps);
a seeded share ``pose_dropout`` of frames is lost (a pure function of (noise_seed, step,
robot), like the noise). Between frames every consumer (the supervisor's collision check,
the relays, each follower's own pose) reads the last frame that arrived predicted forward
to now with the commands the robot has sent since the frame was taken, each stepped by the
robot model in force from the frame's twist (a localization that fuses ``cmd_vel``, as
robot_localization's control input does): under a command burst the view follows the
commands, where a prediction at the frame's twist would carry a burst's speed for a whole
frame age. Before the first frame arrives it is the start pose at rest (every robot starts
at rest), predicted the same way. With the three off, every step's pose is observed at
once: the camera is the odometry, bit for bit.

The camera's state is a ``Sight`` of per-robot arrays: the frames on their way, the last one
arrived, the view predicted from it (with the step it is for), and the ring of the commands
that reached each base (as many steps as a frame is late, and one).
"""

import math
import typing

from .disturbance import observed_pose, uniform
from .jit import jitable
from .kinematics import rk4_step
from .params import Param, ScenarioError
from .robot_model import model_step
from .timebase import period_of, step_time

PARAMETERS = {
    'pose_rate': Param('double', 'The camera takes a pose of every robot at this rate [Hz], '
                       'rounded to whole control periods (0: every period)', 0.0, low=0.0,
                       low_open=False),
    'pose_latency': Param('double', 'Each pose arrives this late [s], rounded to whole '
                          'control periods', 0.0, low=0.0, low_open=False),
    'pose_dropout': Param('double', 'The share of the camera\'s frames lost, seeded by '
                          'noise_seed [0, 1)', 0.0, low=0.0, low_open=False),
}

# the row of a frame: the pose seen (x, y, theta), the twist (v, omega), the time it was taken
FX, FY, FTH, FV, FW, FT = range(6)
FRAME_FLOATS = 6
# the row of a view: the pose predicted (x, y, theta), the base's twist (v, omega), (cos, sin)
# of the heading, the step it is for
VX, VY, VTH, VV, VW, VC, VS, VK = range(8)
VIEW_FLOATS = 8
DROPOUT_AXIS = 3            # the dropout's draws: axis 3 of the noise's (0-2 are the pose's)


def check_parameters(val):
    """A frame at most every control period, a latency shorter than the run, a dropout
    below 1 (a camera that loses every frame sees nothing)."""
    period = period_of(val['mode'], val['dt'], val['rate'])
    if val['pose_rate'] > 0.0 and 1.0 / val['pose_rate'] < period * (1.0 - 1e-9):
        raise ScenarioError(f"pose_rate: {val['pose_rate']:g} Hz is faster than the control "
                            f"period ({period:g} s, {1.0 / period:g} Hz); expected at most "
                            "one pose a period")
    if not val['pose_latency'] < val['duration']:
        raise ScenarioError(f"pose_latency: {val['pose_latency']:g} s is not shorter than the "
                            f"run (duration = {val['duration']:g} s)")
    if not val['pose_dropout'] < 1.0:
        raise ScenarioError(f"pose_dropout: expected a share in [0, 1), got "
                            f"{val['pose_dropout']:g}")


class Camera(typing.NamedTuple):
    """The camera of a run: on (any of the three set), the steps between frames, the
    latency in steps, the dropout share, the period [s]."""

    on: bool
    every: int
    latency: int
    dropout: float
    dt: float


def camera_of(sc):
    """The Camera of a Scenario."""
    dt = sc.period
    every = max(1, int(round(1.0 / (sc.pose_rate * dt)))) if sc.pose_rate > 0.0 else 1
    latency = int(round(sc.pose_latency / dt))
    return Camera(every > 1 or latency > 0 or sc.pose_dropout > 0.0, every, latency,
                  float(sc.pose_dropout), float(dt))


def frames_in_flight(camera):
    """The frames of one robot on their way at once (the ring camera_step keeps), and the
    commands the view is predicted with (the ring camera_act keeps)."""
    return camera.latency + 1


class Sight(typing.NamedTuple):
    """The camera's state, per robot n: ``frames[n]`` (frames_in_flight, FRAME_FLOATS) on
    their way, ``latest[n]`` (FRAME_FLOATS) the last arrived, ``predicted[n]`` (VIEW_FLOATS) its
    prediction to now, ``acted[n]`` (frames_in_flight, 2) the commands that reached the base
    at the last steps."""

    frames: object
    latest: object
    predicted: object
    acted: object


@jitable(inline=True)
def camera_start(sight, n, pose):
    """Robot n's camera state before the run: nothing in flight, the start pose at rest
    as the last frame (taken at t = 0) and as the view of step 0, no command sent."""
    frames, latest = sight.frames, sight.latest
    for q in range(len(frames[n])):
        frames[n][q][FT] = -math.inf
        sight.acted[n][q][0] = 0.0
        sight.acted[n][q][1] = 0.0
    latest[n][FX] = pose[0]
    latest[n][FY] = pose[1]
    latest[n][FTH] = pose[2]
    latest[n][FV] = 0.0
    latest[n][FW] = 0.0
    latest[n][FT] = 0.0
    view = sight.predicted[n]
    view[VX], view[VY], view[VTH] = pose[0], pose[1], pose[2]
    view[VC], view[VS] = math.cos(pose[2]), math.sin(pose[2])
    view[VV], view[VW], view[VK] = 0.0, 0.0, 0.0


@jitable
def camera_step(camera, sight, n, pose, twist, noise, seed, k):
    """Step k of robot n's camera: take a frame (every ``camera.every`` steps, unless the
    dropout loses it) of ``pose`` (true) and ``twist`` (what it moves with), keep it in
    flight ``camera.latency`` steps, and let the one taken that long ago arrive into
    ``latest``. True when one arrived."""
    frames, latest = sight.frames, sight.latest
    t = step_time(k, camera.dt)
    q = len(frames[n])
    if k % camera.every == 0 and not (
            camera.dropout > 0.0 and uniform(seed, k, n, DROPOUT_AXIS) < camera.dropout):
        seen = observed_pose(pose, noise[0], noise[1], seed, k, n)
        f = frames[n][k % q]
        f[FX], f[FY], f[FTH] = seen[0], seen[1], seen[2]
        f[FV], f[FW], f[FT] = twist[0], twist[1], t
    c = k - camera.latency
    if c >= 0:
        f = frames[n][c % q]
        if f[FT] == step_time(c, camera.dt):    # taken at step c, not lost: it arrives
            for i in range(FRAME_FLOATS):
                latest[n][i] = f[i]
            return True
    return False


@jitable(inline=True)
def camera_act(sight, n, k, sent):
    """The command that reached robot n's base at step k (after the command delay): what
    the view is predicted with."""
    ring = sight.acted[n]
    slot = ring[k % len(ring)]
    slot[0] = sent[0]
    slot[1] = sent[1]


def frame_age(camera):
    """The age a frame can reach before the next arrives [s]: the frame period and the
    latency (0 without a camera)."""
    return (camera.every + camera.latency) * camera.dt if camera.on else 0.0


@jitable
def _view_step(base, view, u, dt):
    """The view one step on under the command ``u`` (robot_model.model_step)."""
    pose, cs, w, _ = model_step(base, (view[VX], view[VY], view[VTH]), (view[VC], view[VS]),
                                u, (view[VV], view[VW]), dt)
    view[VX], view[VY], view[VTH] = pose[0], pose[1], pose[2]
    view[VC], view[VS] = cs[0], cs[1]
    view[VV], view[VW] = w[0], w[1]


@jitable
def _view_from_frame(camera, base, sight, n, k):
    """Robot n's view at step k from its last frame: the frame's pose and twist stepped by
    the commands that reached the base since (older than the ring: at the frame's twist,
    which only a caller that skips steps meets)."""
    f, view, ring = sight.latest[n], sight.predicted[n], sight.acted[n]
    q = len(ring)
    c = int(round(f[FT] / camera.dt))
    pose = (f[FX], f[FY], f[FTH])
    if c < k - q:
        pose = rk4_step(pose, (f[FV], f[FW]), (k - q - c) * camera.dt)
        c = k - q
    view[VX], view[VY], view[VTH] = pose[0], pose[1], pose[2]
    view[VC], view[VS] = math.cos(pose[2]), math.sin(pose[2])
    view[VV], view[VW] = f[FV], f[FW]
    for j in range(c, k):
        u = ring[j % q]
        _view_step(base, view, (u[0], u[1]), camera.dt)


@jitable
def camera_observe(camera, base, sight, n, pose, twist, noise, seed, k):
    """Step k of robot n's camera (camera_step) and (pose, twist) as the view predicts the
    robot then (module docstring): from the frame when one arrived, else the last step's
    view one step on. Taking step k twice changes nothing (a re-published step reads the
    same)."""
    arrived = camera_step(camera, sight, n, pose, twist, noise, seed, k)
    view = sight.predicted[n]
    if view[VK] != k:
        if arrived or view[VK] != k - 1:
            _view_from_frame(camera, base, sight, n, k)
        else:
            u = sight.acted[n][(k - 1) % len(sight.acted[n])]
            _view_step(base, view, (u[0], u[1]), camera.dt)
        view[VK] = k
    return (view[VX], view[VY], view[VTH]), (view[VV], view[VW])

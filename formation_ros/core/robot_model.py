"""The robot model: what a base does with a command over one step. The sim node, the
engine, the lookahead's rollouts and the barriers' predictions all step robots with
``model_step`` of the model in force (``robot_model``), never a copy of the unicycle.

A model is one module (``unicycle.py`` is the example): ``NAME``, its block of
``PARAMETERS``, ``own_parameters(sc)`` (its own numbers, a tuple) and a jitable
``step(pose, trig, u, u_prev, dt, limits, own)`` returning (next pose, its heading's (cos,
sin), the command applied, accepted), and ``response(u_prev, dt, own)``: the velocity over
the next step of a command within the limits, as an affine map (what the barriers use);
optionally ``fit(u, own)``: the command made one the base follows as given (the diff
drive's wheel limit), which a follower applies before its safety filter. It joins by one
line, ``MODELS`` below. ``trig`` is (cos, sin) of the pose's heading, which the caller
keeps with the pose (``heading_trig``).
"""

import math
import typing

from . import limits as limits_block
from .jit import jitable
from .limits import Limits, actuator_limits
from .params import Param, joined
from .registry import codes, dispatch, modules

MODELS = modules('unicycle', 'diff_drive')
MODEL_CODES = codes(MODELS)

PARAMETERS = joined(
    {'robot_model': Param('string', 'How a base moves under a command: ' + ', '.join(
        f"'{m.NAME}' ({m.__doc__.split(':')[0].strip().lower()})" for m in MODELS),
        'unicycle', choices=tuple(MODEL_CODES))},
    limits_block.PARAMETERS, *(m.PARAMETERS for m in MODELS))


class Base(typing.NamedTuple):
    """A robot base as the step sees it: its model's code, its limits, and every model's own
    numbers (one tuple per model of MODELS)."""

    model: int
    limits: Limits
    own: tuple


def base_of(sc):
    """The Base of a Scenario."""
    return Base(MODEL_CODES[sc.robot_model], actuator_limits(sc),
                tuple(m.own_parameters(sc) for m in MODELS))


def speed_lag(base, dt):
    """The base's speed lag [s] read off its model's response: a response that relaxes
    toward the command (k_v u + (1 - k_v) u_prev) lags by about dt (1 - k_v) / (2 k_v) (a
    first-order lag tau has k_v = dt / (2 tau)); one that does not (a gain, or the command
    at once) has none."""
    k, c = model_response(base, (1.0, 1.0), dt)[:2]
    if 0.0 < k < 1.0 and abs(k + c - 1.0) < 1e-9:
        return dt * (1.0 - k) / (2.0 * k)
    return 0.0


def brakes(base, dt):
    """Can the base not change its speed at once (an acceleration limit, or a speed lag:
    speed_lag)? Where it cannot, the safety layer keeps room to stop."""
    return base.limits.accel_max > 0.0 or speed_lag(base, dt) > 0.0


def heading_trig(pose):
    """(cos, sin) of a pose's heading: what model_step takes with the pose."""
    return (math.cos(pose[2]), math.sin(pose[2]))


model_step = dispatch(
    'model_step', MODELS, 'step', ('base', 'pose', 'trig', 'u', 'u_prev', 'dt'),
    ('pose', 'trig', 'u', 'u_prev', 'dt', 'base.limits'), 'base.model', 'base.own',
    doc='One step of the model of ``base`` (a Base): (next pose, (cos, sin) of its heading, '
        'the command applied, accepted).')


@jitable
def model_predict(base, pose, trig, u, u_prev, dt):
    """model_step for a prediction (the lookahead's rollouts): the same step, compiled once
    rather than inlined at every caller."""
    return model_step(base, pose, trig, u, u_prev, dt)


@jitable
def model_predict_flight(base, pose, trig, u_prev, flight, dt):
    """(pose, (cos, sin) of its heading, the base's speed) after the commands in flight
    (``flight``: the ring ``sent`` and its oldest entry ``first``), each stepped by
    model_step in the order they act (the barriers' prediction). One function with the
    model's step inlined into its loop: what is the same at every step (the motor lag's
    exponential) is then taken once, not once a command (20 a step under a 20 ms delay)."""
    sent, first = flight
    nd = len(sent)
    for i in range(nd):
        u = sent[(first + i) % nd]
        pose, trig, u_prev, _ = model_step(base, pose, trig, (u[0], u[1]), u_prev, dt)
    return pose, trig, u_prev


model_fit = dispatch(
    'model_fit', MODELS, 'fit', ('base', 'u'), ('u',), 'base.model', 'base.own', inline=False,
    default='(u[0], u[1])',
    doc='The command ``u`` made one the base can follow as given (a model without ``fit``: u '
        'itself): what the follower hands its safety filter.')


model_response = dispatch(
    'model_response', MODELS, 'response', ('base', 'u_prev', 'dt'), ('u_prev', 'dt'),
    'base.model', 'base.own', inline=False,
    doc='(k_v, c_v, k_omega, c_omega): over the next step the base moves with v = k_v u_v + '
        'c_v and omega = k_omega u_omega + c_omega for a command u within its limits.')

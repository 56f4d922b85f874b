"""One run, step by step: what the node graph does, in the same order and on the same floats
(jitable: the engine compiles ``run_samples``; run as Python it is the same text).

Each step (``run_sample``): observe every pose (headings as they arrive through a
quaternion), run the switching logic (Fig. 1), account for the step (metrics and record, of
the true poses), compute the reference's command and each follower's from what reaches it
(the reference and, in l-l, the leaders while within R_bar, held for input_timeout; with a
safety filter every robot within R_bar), then move every robot with its base's model. The
odometry twist a robot reports is the command it applied during the previous step (zero
before the first).

What a run is given is one RunParams (the scenario's bundles, each built by its module);
what it changes is one SampleState of arrays (R robots, index 0 the reference): ``pose``/
``obs`` (R, 3), ``trig`` and ``obs_trig`` (R, 2: cos, sin of each pose's heading and of each
heading as read, kept with them),
``applied`` and ``cmd`` (R, 2), ``queue`` (R, delay steps, 2: the commands on their way),
the switching state (switching.py, ``roll`` and ``roll_t`` the lookahead's scratch), the
controller state ``ctl`` (R, CTL_FLOATS), the monitor's ``active`` (R, MONITOR_FLAGS), the
hold ``held_t`` (R, R) and ``held`` (R, R, HELD_FLOATS), the metrics (``metrics.py``), ``counts``
(len(COUNTS),),
``final`` (R, FINAL_FLOATS), the events (``ev_i``, ``ev_f`` and the counts ``ev_n`` (2,):
events, trajectory rows) and the trajectory ``traj_t`` (K,), ``traj`` (K, R, 3),
``traj_mode`` (K, R), ``yielding`` (1,: the follower the reference yields for, -1 none:
reference_yield.py), the camera's ``frames`` (R, frames in flight, FRAME_FLOATS), ``latest``
(R, FRAME_FLOATS), ``prediction`` (R, VIEW_FLOATS: the view), ``acted`` (R, frames in flight, 2) (a
camera.Sight) and ``seen`` (R, 2: each robot's twist as the camera's view has it;
camera.py). A batch is the same SampleState with a leading sample axis.
"""

import math
import typing

from .camera import Camera, Sight, camera_act, camera_observe
from .collision import REF, heard_by, robot_distance
from .disturbance import InFlight, Noise, delayed_command, observed_pose
from .events import EventBuffers
from .follower import (ST_OK, FollowerInput, FollowerLaw, follower_command,
                       monitor_update)
from .hold import Heard, hold_fresh, hold_put
from .jit import jitable
from .kinematics import wire_heading
from .ll_phase import LL, S_LD0, S_LD1, S_T0, S_TR, Formation, SwitchingRules, SwitchState
from .lookahead import Lookahead
from .metrics import (F_EARLIER, N_FILTER_STOP, N_FILTERED, N_LIMITED, N_NO_LINK, N_REJECTED,
                      N_SATURATED, N_SINGULAR, effort_update, final_formation_errors,
                      metrics_update, settle_update)
from .reference import Path, reference_command
from .reference_yield import YieldRules, reference_yield_update
from .robot_model import Base, model_step
from .safety_filter import Filter
from .switching import switching_update
from .timebase import step_time


class RunParams(typing.NamedTuple):
    """Everything a run is given, as the bundles of the modules that own them."""

    formation: Formation
    rules: SwitchingRules
    look: Lookahead
    law: FollowerLaw
    filt: Filter
    base: Base
    path: Path
    noise: Noise
    timeout: float          # input_timeout [s]
    dt: float               # the period [s]
    steps: int
    record_every: int       # a trajectory row every this many steps, and at the end
    hears_all: bool         # a safety filter: every robot within R_bar is relayed
    yld: YieldRules         # when the reference yields (reference_yield.py)
    camera: Camera          # the poses' rate, latency and dropout (camera.py)
    late: int               # the step of the earlier formation errors (metrics.F_EARLIER)


class SampleState(typing.NamedTuple):
    """A sample's arrays (module docstring)."""

    pose: object
    trig: object
    applied: object
    obs: object
    obs_trig: object
    cmd: object
    queue: object
    roll: object
    roll_t: object
    mode: object
    leaders: object
    phase_f: object
    phase_i: object
    unresolved: object
    ctl: object
    active: object
    held_t: object
    held: object
    min_pair: object
    max_range: object
    counts: object
    final: object
    ev_i: object
    ev_f: object
    ev_n: object
    traj_t: object
    traj: object
    traj_mode: object
    yielding: object
    frames: object
    latest: object
    prediction: object
    acted: object
    seen: object


def _sample_slicer(cls):
    """``sample_of(batch, s)``: sample s of a batch of ``cls`` (each field indexed at s),
    written from the fields, so that a field added to the class is sliced too."""
    body = ', '.join(f'batch.{f}[s]' for f in cls._fields)
    scope = {cls.__name__: cls}
    exec(compile(f'def sample_of(batch, s):\n    return {cls.__name__}({body})\n',
                 f'<sample_of {cls.__name__}>', 'exec'), scope)
    fn = scope['sample_of']
    fn.__doc__ = f'Sample s of a batch of {cls.__name__}.'
    return jitable(inline=True)(fn)


sample_of = _sample_slicer(SampleState)


@jitable
def _pose(a, n):
    return (a[n][0], a[n][1], a[n][2])


@jitable(inline=True)
def _read_heading(obs, obs_trig, n, theta):
    """Robot n's heading as the graph reads it, with its cos and sin: taken once a step for
    every follower that hears n (hold_put keeps them)."""
    obs[n][2] = theta
    obs_trig[n][0] = math.cos(theta)
    obs_trig[n][1] = math.sin(theta)


@jitable(inline=True)
def _observe(obs, obs_trig, pose, noise, seed, k):
    """Every pose as odometry reports it at step k (noise, then the heading through a
    quaternion), into ``obs``."""
    for n in range(len(pose)):
        seen = observed_pose(_pose(pose, n), noise[0], noise[1], seed, k, n)
        obs[n][0] = seen[0]
        obs[n][1] = seen[1]
        _read_heading(obs, obs_trig, n, wire_heading(seen[2]))


@jitable(inline=True)
def _sight(st):
    """The camera's state of a sample (camera.Sight)."""
    return Sight(st.frames, st.latest, st.prediction, st.acted)


@jitable(inline=True)
def _look(prm, st, seed, k):
    """Every pose (and twist) as the graph reads it at step k, into ``st.obs`` (and
    ``st.seen``): the odometry of this step, or with a camera its last frame predicted to
    now with the commands since (camera.py)."""
    if not prm.camera.on:
        _observe(st.obs, st.obs_trig, st.pose, prm.noise, seed, k)
        return
    sight = _sight(st)
    for n in range(len(st.pose)):
        p, tw = camera_observe(prm.camera, prm.base, sight, n, _pose(st.pose, n),
                               (st.applied[n][0], st.applied[n][1]), prm.noise, seed, k)
        st.obs[n][0] = p[0]
        st.obs[n][1] = p[1]
        _read_heading(st.obs, st.obs_trig, n, wire_heading(p[2]))
        st.seen[n][0] = tw[0]
        st.seen[n][1] = tw[1]


@jitable(inline=True)
def _relay(st, applied, n, m, t, R_bar):
    """Robot m's state as ``st`` (a sample's state) reads it reaches follower n's hold while
    the two are within R_bar."""
    obs = st.obs
    if robot_distance(obs[n], obs[m]) <= R_bar:
        hold_put(st.held_t[n], st.held[n], m, t, _pose(obs, m), applied[m][0],
                 (st.obs_trig[m][0], st.obs_trig[m][1]))


@jitable(inline=True)
def _events(st):
    return EventBuffers(st.ev_i, st.ev_f, st.ev_n)


@jitable(inline=True)
def _account(prm, st, k, t):
    """The metrics and the record of step k, of the true poses (the odometry's, without
    noise)."""
    clearance = prm.formation.clearance
    metrics_update(t, st.pose, REF, st.min_pair, st.max_range)
    settle_update(t, st.pose, REF, clearance, prm.noise[0], prm.noise[1], st.final)
    if k % prm.record_every == 0 or k == prm.steps:
        row = st.ev_n[1]
        if row < len(st.traj_t):
            st.traj_t[row] = t
            for n in range(len(st.pose)):
                st.traj[row][n][0] = st.pose[n][0]
                st.traj[row][n][1] = st.pose[n][1]
                st.traj[row][n][2] = wire_heading(st.pose[n][2])
                st.traj_mode[row][n] = st.mode[n]
        st.ev_n[1] = row + 1
    if k == prm.late:
        final_formation_errors(st.pose, REF, clearance, st.final, F_EARLIER)


@jitable(inline=True)
def _relay_to(prm, st, twist, n, ll, a, b, t):
    """What reaches follower n this step: its leaders' and the reference's states (every
    robot's, with a safety filter) while within R_bar; ``twist`` as they are heard."""
    R_bar = prm.rules.R_bar
    if prm.hears_all:               # a safety filter hears every robot within R_bar
        for m in range(len(st.pose)):
            if m != n:
                _relay(st, twist, n, m, t, R_bar)
    else:
        for m in heard_by(REF, ll, a, b):
            if m >= 0:
                _relay(st, twist, n, m, t, R_bar)


@jitable(inline=True)
def _follower_input(prm, st, n, ll, a, b, t):
    """Follower n's FollowerInput from what it holds at t."""
    held_t, heard, ph = st.held_t[n], st.held[n], st.phase_f[n]
    has_ref = hold_fresh(held_t, REF, t, prm.timeout)
    has_leaders = ll and hold_fresh(held_t, a, t, prm.timeout) and \
        hold_fresh(held_t, b, t, prm.timeout)
    T_phase = ph[S_TR] if ll else prm.rules.T_r
    return FollowerInput(_pose(st.obs, n), has_ref, _pose(heard, REF), heard[REF][3], ll,
                         has_leaders, ((_pose(heard, a), _pose(heard, b)),
                                       (heard[a][3], heard[b][3])),
                         ((ph[S_LD0], ph[S_LD1]), ph[S_T0], T_phase))


@jitable(inline=True)
def _count(counts, res):
    """The steps of each kind a command was (metrics.COUNTS)."""
    if res.status != ST_OK:
        counts[N_NO_LINK] += 1
    if res.singular:
        counts[N_SINGULAR] += 1
    if res.saturated:
        counts[N_SATURATED] += 1
    if res.limited:
        counts[N_LIMITED] += 1
    if res.filtered >= 0:
        counts[N_FILTERED] += 1
    if res.stopped:
        counts[N_FILTER_STOP] += 1


@jitable(inline=True)
def _move_robots(prm, st, k):
    """Every robot's command of step k, as late as the delay makes it, through its base's
    model (robot_model.model_step); with a camera, the command the view is predicted with."""
    for n in range(len(st.pose)):
        sent = delayed_command(st.queue[n], k, (st.cmd[n][0], st.cmd[n][1]))
        if prm.camera.on:
            camera_act(_sight(st), n, k, sent)
        nxt, cs, u, ok = model_step(prm.base, _pose(st.pose, n),
                                    (st.trig[n][0], st.trig[n][1]), sent,
                                    (st.applied[n][0], st.applied[n][1]), prm.dt)
        st.trig[n][0] = cs[0]
        st.trig[n][1] = cs[1]
        if not ok:
            st.counts[N_REJECTED] += 1
        st.pose[n][0] = nxt[0]
        st.pose[n][1] = nxt[1]
        st.pose[n][2] = nxt[2]
        st.applied[n][0] = u[0]
        st.applied[n][1] = u[1]
        if n != REF:
            effort_update(n, u, prm.dt, st.final)


@jitable
def run_sample(prm, span, seed, st):
    """Advance one sample ``st`` (SampleState) over steps span[0] <= k < span[1] of the run
    ``prm`` (RunParams); step prm.steps observes, records and ends the run. ``seed``: the
    sample's odometry noise."""
    for k in range(span[0], min(span[1], prm.steps + 1)):
        t = step_time(k, prm.dt)
        _look(prm, st, seed, k)
        twist = st.seen if prm.camera.on else st.applied      # the twists as heard
        switching_update(t, st.obs, twist, prm.formation, prm.rules, prm.look,
                         SwitchState(st.mode, st.leaders, st.phase_f, st.phase_i,
                                     st.unresolved, st.roll, st.roll_t), _events(st))
        reference_yield_update(t, st.obs, twist, prm.yld, st.yielding, _events(st))
        _account(prm, st, k, t)
        if k == prm.steps:
            # the true poses, as read
            _observe(st.obs, st.obs_trig, st.pose, Noise(0.0, 0.0), seed, k)
            final_formation_errors(st.obs, REF, prm.formation.clearance, st.final)
            break
        # within the limits from its own last command (what the reference node knows; the
        # base's speed differs under a command delay or a motor lag)
        u = reference_command(prm.path, t, (st.cmd[REF][0], st.cmd[REF][1]), prm.dt,
                              prm.base.limits, st.yielding[0] >= 0)
        st.cmd[REF][0] = u[0]
        st.cmd[REF][1] = u[1]
        # every follower's command (follower.follower_command), from what reaches it; in
        # this loop, not a function of its own: numba re-types an inlined function at each
        # level it is inlined into, and this one holds the whole pipeline
        for n in range(1, len(st.pose)):
            ll = st.mode[n] == LL
            a, b = (st.leaders[n][0], st.leaders[n][1]) if ll else (REF, REF)
            _relay_to(prm, st, twist, n, ll, a, b, t)
            nd = len(st.queue[n])
            res = follower_command(st.ctl[n], n, _follower_input(prm, st, n, ll, a, b, t),
                                   (prm.formation.clearance[n][0],
                                    prm.formation.clearance[n][1]), prm.law, prm.filt,
                                   Heard(st.held_t[n], st.held[n], prm.timeout, t),
                                   InFlight(st.queue[n], k % nd if nd > 0 else 0), prm.base,
                                   prm.dt)
            _count(st.counts, res)
            monitor_update(st.active[n], t, n, res, _events(st))
            st.cmd[n][0] = res.v
            st.cmd[n][1] = res.omega
        _move_robots(prm, st, k)


def run_samples(prm, span, seeds, batch):
    """run_sample for each sample s of ``batch`` (a SampleState with a leading sample axis),
    its noise seed ``seeds[s]``."""
    for s in range(len(seeds)):
        run_sample(prm, span, seeds[s], sample_of(batch, s))

"""A follower's command as a pipeline (jitable; the engine compiles it, the follower node
calls it as Python through ``FollowerController``):

    nominal law (VR tracking, eq. 9, or l-l control, eq. 19, as the mode says)
      -> safety filter (``safety_filter``: none, or the speed barrier of safety_layer.py)
      -> saturation to (v_bound, omega_bound), never a NaN
      -> actuator limits (v_max, omega_max, accel_max, alpha_max)

and what a follower keeps between steps: the attractor gains of its l-l phase and its last
command (``ctl`` row), the last good state of each robot it hears (``InputHold``), and its
episodes of singular, saturated, limited or lost input (``ControllerMonitor``).
"""

import math
import typing

from .events import (K_FILTER_STOP, K_FILTERED, K_INPUT_LOST, K_LIMITED, K_RESUMED,
                     K_SATURATED, K_SINGULAR, STATUS_NAMES, emit, new_buffers)
from .disturbance import InFlight
from .hold import HELD_FLOATS, Heard, hold_fresh, hold_put
from .jit import jitable
from .limits import apply_limits
from .ll_control import LLPhase, ll_control, ll_distances
from .robot_model import base_of
from .safety_filter import filter_of, filter_stage
from .switching import decode_events
from .terminal_attractor import Attractor, attractor_gain, attractor_of
from .virtual_robot import vr_tracking_control

OK, NO_REFERENCE, NO_LEADERS, NO_SUPERVISION = STATUS_NAMES
ST_OK, ST_NO_REFERENCE, ST_NO_LEADERS, ST_NO_SUPERVISION = range(4)
# a follower's controller state: phase start (nan: none), z0 (2), alpha (2), last command (2)
C_PHASE, C_Z0, C_Z1, C_A0, C_A1, C_V, C_W = range(7)
CTL_FLOATS = 7
# the monitor's state (monitor_update): input_lost under way (> 0), and for each other kind
# the last time its condition held (-inf: never)
A_INPUT_LOST, A_LIMITED, A_SATURATED, A_SINGULAR, A_FILTERED, A_STOPPED = range(6)
MONITOR_FLAGS = 6
# a condition that ends and holds again within this time [s] goes on as one episode: a
# command at its limits under odometry noise or a camera's frames leaves and meets them
# every few steps (3,000 'limited' episodes a run of six followers under condition (d) of
# docs/real_bases.md, above the depth of an events topic; docs/performance.md)
EPISODE_GAP = 0.1


class FollowerLaw(typing.NamedTuple):
    """The nominal laws' numbers, the same for every follower: the VR gain lambda (eq. 9),
    the body radius D, the singular threshold of eq. (19), the terminal attractor, and the
    saturation bounds (v_bound, omega_bound)."""

    gain: tuple
    D: float
    singular_threshold: float
    attractor: Attractor
    bounds: tuple


def law_of(sc):
    """The FollowerLaw of a Scenario."""
    return FollowerLaw(tuple(sc.gain), sc.D, sc.singular_threshold, attractor_of(sc),
                       (sc.v_bound, sc.omega_bound))


class FollowerInput(typing.NamedTuple):
    """What reaches a follower for one step: its own pose; the reference's pose and v_r
    (``has_ref``: fresh); in l-l (``ll``) its leaders' (poses, speeds) (``has_leaders``:
    both fresh) and the phase (l_desired, t_start, T_r: the phase's reaching time)."""

    own: tuple
    has_ref: bool
    ref_pose: tuple
    v_r: float
    ll: bool
    has_leaders: bool
    leaders: tuple
    phase: tuple


class CommandResult(typing.NamedTuple):
    """A follower's command and how it came about (follower_command)."""

    v: float
    omega: float
    status: int             # ST_OK, ST_NO_REFERENCE, ...
    singular: bool          # l-l: B_ll was near singular and the command was damped
    saturated: bool         # clipped to (v_bound, omega_bound)
    limited: bool           # changed by the actuator limits
    filtered: int           # the robot whose barrier changed it, -1: not filtered
    stopped: bool           # the filter found no admissible command and stopped the robot
    distances: tuple        # l-l: (l_13, l_23)


class FollowerCommand(typing.NamedTuple):
    """A follower's command and how it came about, in names (FollowerController)."""

    v: float
    omega: float
    mode: str               # 'vr' or 'll'
    status: str             # OK, NO_REFERENCE, NO_LEADERS, NO_SUPERVISION
    singular: bool = False  # l-l: B_ll was near singular and the command was damped
    distances: tuple = ()   # l-l: (l_13, l_23)
    saturated: bool = False  # clipped to (v_bound, omega_bound)
    limited: bool = False    # changed by the actuator limits (v_max, ..., alpha_max)
    filtered: bool = False   # changed by the safety filter
    filtered_by: str = ''    # the robot whose barrier bound the command
    stopped: bool = False    # the filter found no admissible command and stopped the robot


@jitable(inline=True)
def nominal_command(ctl, inp, clearance, law):
    """The nominal law: (v, omega, status, singular, (l_13, l_23)). VR (eq. 9) on the
    reference; l-l (eq. 19) on the two leaders, alpha set at the first step of a phase so
    that l reaches l^d at the phase's T_r (eq. A5). ``law``: FollowerLaw (the bounds within
    which eq. (19) is taken as printed). Without its inputs the robot stops."""
    if not inp.ll:
        ctl[C_PHASE] = math.nan
        if not inp.has_ref:
            return 0.0, 0.0, ST_NO_REFERENCE, False, (0.0, 0.0)
        v, w = vr_tracking_control(inp.own, inp.ref_pose, inp.v_r, clearance[0], clearance[1],
                                   law.gain)
        return v, w, ST_OK, False, (0.0, 0.0)
    if not inp.has_leaders:
        return 0.0, 0.0, ST_NO_LEADERS, False, (0.0, 0.0)
    l_desired, t_start, T_r = inp.phase
    att = law.attractor
    if ctl[C_PHASE] != t_start:
        ctl[C_PHASE] = t_start
        l0 = ll_distances(inp.own, inp.leaders[0], law.D)
        ctl[C_Z0] = l_desired[0] - l0[0]
        ctl[C_Z1] = l_desired[1] - l0[1]
        ctl[C_A0] = attractor_gain(ctl[C_Z0], T_r, att.p, att.q)
        ctl[C_A1] = attractor_gain(ctl[C_Z1], T_r, att.p, att.q)
    res = ll_control(inp.own, inp.leaders,
                     LLPhase(l_desired, (ctl[C_Z0], ctl[C_Z1]), (ctl[C_A0], ctl[C_A1])), att,
                     law.D, law.singular_threshold, law.bounds)
    return res.v, res.omega, ST_OK, res.singular, res.distances


@jitable(inline=True)
def finish_command(ctl, v, w, singular, bounds, dt, limits):
    """Saturation to ``bounds`` = (v_bound, omega_bound) (never a NaN), then the actuator
    limits from the last command: (v, omega, singular, saturated, limited)."""
    v_bound, omega_bound = bounds
    if not (math.isfinite(v) and math.isfinite(w)):
        v, w, singular = 0.0, 0.0, True
    saturated = not (-v_bound <= v <= v_bound and -omega_bound <= w <= omega_bound)
    if saturated:
        v, w = max(-v_bound, min(v_bound, v)), max(-omega_bound, min(omega_bound, w))
    (v, w), limited = apply_limits((v, w), (ctl[C_V], ctl[C_W]), dt, limits)
    ctl[C_V] = v
    ctl[C_W] = w
    return v, w, singular, saturated, limited


@jitable(inline=True)
def follower_command(ctl, n, inp, clearance, law, filt, heard, flight, base, dt):
    """Follower n's command through the pipeline of the module docstring (a CommandResult):
    the nominal law on ``inp`` (FollowerInput), the safety filter ``filt`` on what it holds
    (``heard``: hold.Heard) and its commands in flight (``flight``), saturation, the limits
    of its ``base``; ``ctl``: its controller state, ``dt`` the period."""
    v, w, status, singular, dist = nominal_command(ctl, inp, clearance, law)
    filtered, stopped = -1, False
    if status == ST_OK:
        v, w, filtered, stopped = filter_stage(filt, base, (v, w), (n, inp.own),
                                               (ctl[C_V], ctl[C_W]), heard, flight, law.D,
                                               law.bounds, dt)
    v, w, singular, saturated, limited = finish_command(ctl, v, w, singular, law.bounds, dt,
                                                        base.limits)
    return CommandResult(v, w, status, singular, saturated, limited, filtered, stopped, dist)


@jitable(inline=True)
def _episode(active, a, on, t):
    """True when an episode of kind ``a`` begins at t: its condition holds (``on``) and did
    not within EPISODE_GAP before; the condition's time kept."""
    if not on:
        return False
    recent = t - active[a] <= EPISODE_GAP
    active[a] = t
    return not recent


@jitable(inline=True)
def monitor_update(active, t, robot, res, events):
    """Episodes of a follower's command (``res``: CommandResult), once each: 'filtered'
    (the safety filter acted; its robot the one that made it act), 'filter_stop' (the filter
    found no admissible command and stopped the robot), 'input_lost' (no reference or
    leaders: stopped), 'limited', 'saturated', 'singular' as they begin (in that order),
    'resumed' when the input is back. An episode other than input_lost goes on through a
    gap of up to EPISODE_GAP. ``active``: the monitor's state (A_*)."""
    lost = res.status != ST_OK
    acted = res.filtered >= 0
    # (written out, not a loop over a tuple: this runs for every follower at every step)
    if active[A_INPUT_LOST] <= 0.0 and not (
            lost or res.limited or res.saturated or res.singular or acted or res.stopped):
        return
    if _episode(active, A_FILTERED, acted, t):
        emit(events, K_FILTERED, t, robot, res.filtered)
    if _episode(active, A_STOPPED, res.stopped, t):
        emit(events, K_FILTER_STOP, t, robot, res.filtered)
    if lost and active[A_INPUT_LOST] <= 0.0:
        emit(events, K_INPUT_LOST, t, robot, res.status)
    if _episode(active, A_LIMITED, res.limited, t):
        emit(events, K_LIMITED, t, robot, -1)
    if _episode(active, A_SATURATED, res.saturated, t):
        emit(events, K_SATURATED, t, robot, -1)
    if _episode(active, A_SINGULAR, res.singular, t):
        emit(events, K_SINGULAR, t, robot, -1)
    if active[A_INPUT_LOST] > 0.0 and not lost:
        emit(events, K_RESUMED, t, robot, -1)
    active[A_INPUT_LOST] = 1.0 if lost else 0.0


class FollowerController:
    """The pipeline for one follower, its state kept between calls; ``dt`` is the control
    period (default the scenario's period)."""

    def __init__(self, scenario, name, dt=None):
        rb = scenario.robot(name)
        if rb.clearance is None:
            raise ValueError(f'{name}: is the reference, not a follower')
        sc = self.sc = scenario
        self.name = name
        self.clearance = rb.clearance
        self.ctl = [math.nan] + [0.0] * (CTL_FLOATS - 1)
        self.dt = sc.period if dt is None else dt
        self.law = law_of(sc)
        self.filter = filter_of(sc)
        self.base = base_of(sc)
        self.names = [r.name for r in sc.robots]
        self.index = self.names.index(name)
        # the commands sent that have not acted yet (the sim holds them command_delay)
        self.sent = [[0.0, 0.0] for _ in range(sc.delay_steps)]
        self.k = 0
        self.nobody = InputHold(0.0, self.names)

    def command(self, own_pose, reference, assignment=None, leaders=None, hold=None, now=0.0):
        """``reference``: (pose, v_r) or None when the link is down; ``assignment``: the
        LLAssignment of an l-l phase, None for VR; ``leaders``: name -> (pose, v);
        ``hold``: the InputHold of every robot this one hears (the safety filter's input,
        in the scenario's robot order) at time ``now``."""
        ref_pose, v_r = reference if reference is not None else ((0.0, 0.0, 0.0), 0.0)
        ll = assignment is not None
        has_leaders = ll and leaders is not None and all(n in leaders for n in
                                                        assignment.leaders)
        if has_leaders:
            a, b = (leaders[n] for n in assignment.leaders)
            heard_leaders = ((a[0], b[0]), (a[1], b[1]))
            phase = (assignment.l_desired, assignment.t_start, assignment.T_r)
        else:
            heard_leaders = (((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), (0.0, 0.0))
            phase = ((0.0, 0.0), 0.0, self.sc.T_r)
        hold = self.nobody if hold is None else hold
        inp = FollowerInput(own_pose, reference is not None, ref_pose, v_r, ll, has_leaders,
                            heard_leaders, phase)
        first = self.k % len(self.sent) if self.sent else 0
        res = follower_command(self.ctl, self.index, inp, self.clearance, self.law,
                               self.filter, Heard(hold.held_t, hold.held, hold.timeout, now),
                               InFlight(self.sent, first), self.base, self.dt)
        if self.sent:
            self.sent[first] = [res.v, res.omega]
        self.k += 1
        by = res.filtered
        return FollowerCommand(res.v, res.omega, 'll' if ll else 'vr', STATUS_NAMES[res.status],
                               res.singular, res.distances if ll and res.status == ST_OK
                               else (), res.saturated, res.limited, by >= 0,
                               self.names[by] if by >= 0 else '', res.stopped)


class ControllerMonitor:
    """monitor_update for one follower, as events."""

    def __init__(self, robot, names=None):
        self.robot = robot
        self.names = names or [robot]
        self.index = self.names.index(robot)
        self.active = [-math.inf] * MONITOR_FLAGS
        self.buffers = new_buffers(5)

    def update(self, t, cmd):
        events = self.buffers
        events.count[0] = 0
        by = self.names.index(cmd.filtered_by) if cmd.filtered_by in self.names else \
            (self.index if cmd.filtered else -1)
        res = CommandResult(cmd.v, cmd.omega, STATUS_NAMES.index(cmd.status), cmd.singular,
                            cmd.saturated, cmd.limited, by, cmd.stopped, cmd.distances)
        monitor_update(self.active, t, self.index, res, events)
        n = events.count[0]
        return decode_events(self.names, events.ints, events.floats, n) if n else []


class InputHold:
    """The last good state of each robot a follower hears of, held for ``timeout`` seconds
    (twist_mux-style): a message lost, rejected or not relayed for a moment does not stop
    the robot; data older than the time-out counts as missing (the follower then stops).
    ``timeout`` 0: only what arrived for this very instant counts."""

    def __init__(self, timeout, names):
        self.timeout = timeout
        self.index = {n: i for i, n in enumerate(names)}
        self.held_t = [-math.inf] * len(names)
        self.held = [[0.0] * HELD_FLOATS for _ in names]

    def knows(self, name):
        """Is ``name`` a robot this hold keeps (one of the scenario's)?"""
        return name in self.index

    def put(self, name, t, state):
        th = state[0][2]
        hold_put(self.held_t, self.held, self.index[name], t, state[0], state[1],
                 (math.cos(th), math.sin(th)))

    def get(self, name, now):
        m = self.index[name]
        if not hold_fresh(self.held_t, m, now, self.timeout):
            return None
        h = self.held[m]
        return ((h[0], h[1], h[2]), h[3])

"""A follower's controller: VR tracking (eq. 9) or l-l control (eq. 19) as its mode says.

The same class drives the offline runner and the follower node, so both compute the same
command from the same inputs.
"""

import typing

import math

from .limits import limit_command, limits_active
from .ll_control import ll_control, ll_distances
from .switching import Event
from .terminal_attractor import attractor_gain
from .virtual_robot import vr_tracking_control

OK = 'ok'
NO_REFERENCE = 'no_reference'
NO_LEADERS = 'no_leaders'


class FollowerCommand(typing.NamedTuple):
    """A follower's command and how it came about."""

    v: float
    omega: float
    mode: str               # 'vr' or 'll'
    status: str             # OK, NO_REFERENCE, NO_LEADERS
    singular: bool = False  # l-l: B_ll was near singular and the command was damped
    distances: tuple = ()   # l-l: (l_13, l_23)
    saturated: bool = False  # clipped to (v_bound, omega_bound)
    limited: bool = False    # changed by the actuator limits (v_max, ..., alpha_max)


class FollowerController:
    """Holds the attractor gains of the current l-l phase and the last command (for the
    acceleration limits); ``dt`` is the control period (default the scenario's dt)."""

    def __init__(self, scenario, name, dt=None):
        rb = scenario.robot(name)
        if rb.clearance is None:
            raise ValueError(f'{name}: is the reference, not a follower')
        self.sc = scenario
        self.name = name
        self.r, self.l = rb.clearance
        self._phase = None
        self._z0 = (0.0, 0.0)
        self._alpha = (0.0, 0.0)
        self.dt = scenario.dt if dt is None else dt
        self.previous = (0.0, 0.0)
        self._limits = limits_active(scenario)

    def _finish(self, v, w, mode, status, singular=False, distances=()):
        """Bound (saturation, never a NaN), then the actuator limits."""
        sc = self.sc
        if not (math.isfinite(v) and math.isfinite(w)):
            v, w, singular = 0.0, 0.0, True
        vb, wb = sc.v_bound, sc.omega_bound
        saturated = not (-vb <= v <= vb and -wb <= w <= wb)
        if saturated:
            v, w = max(-vb, min(vb, v)), max(-wb, min(wb, w))
        limited = False
        if self._limits:
            (v, w), limited = limit_command((v, w), self.previous, self.dt, sc.v_max,
                                            sc.omega_max, sc.accel_max, sc.alpha_max)
        self.previous = (v, w)
        return FollowerCommand(v, w, mode, status, singular, distances, saturated, limited)

    def command(self, own_pose, reference, assignment=None, leaders=None):
        """``reference``: (pose, v_r) or None when the link is down; ``assignment``: the
        LLAssignment of an l-l phase, None for VR; ``leaders``: name -> (pose, v)."""
        sc = self.sc
        if assignment is None:
            self._phase = None
            if reference is None:
                return self._finish(0.0, 0.0, 'vr', NO_REFERENCE)
            ref_pose, v_r = reference
            v, w = vr_tracking_control(own_pose, ref_pose, v_r, self.r, self.l, sc.gain)
            return self._finish(v, w, 'vr', OK)
        names = assignment.leaders
        if leaders is None or any(n not in leaders for n in names):
            return self._finish(0.0, 0.0, 'll', NO_LEADERS)
        poses = [leaders[n][0] for n in names]
        speeds = [leaders[n][1] for n in names]
        if self._phase != assignment.t_start:
            # first step of a phase: alpha from l(0) so that l reaches l^d at T_r (eq. A5)
            self._phase = assignment.t_start
            l0 = ll_distances(own_pose, poses, sc.D)
            self._z0 = tuple(ld - l for ld, l in zip(assignment.l_desired, l0))
            self._alpha = tuple(attractor_gain(z, sc.T_r, sc.p, sc.q) for z in self._z0)
        res = ll_control(own_pose, poses, speeds, assignment.l_desired, self._z0, self._alpha,
                         sc.p, sc.q, sc.D, sc.singular_threshold, math.inf, math.inf)
        return self._finish(res.v, res.omega, 'll', OK, res.singular, res.distances)


class ControllerMonitor:
    """Turns a follower's per-step command flags into events, once per episode: 'singular'
    (B_ll near singular, command damped), 'saturated' (clipped to the bounds), 'limited'
    (actuator limits), 'input_lost' (no reference or leaders: stopped), and 'resumed'."""

    FLAGS = ('singular', 'saturated', 'limited')

    def __init__(self, robot):
        self.robot = robot
        self.active = set()

    def update(self, t, cmd):
        if not self.active and cmd.status == OK and not (cmd.singular or cmd.saturated
                                                         or cmd.limited):
            return ()
        now = {f for f in self.FLAGS if getattr(cmd, f)}
        if cmd.status != OK:
            now.add('input_lost')
        events = [Event(kind, t, self.robot, other=cmd.status if kind == 'input_lost' else '')
                  for kind in sorted(now - self.active)]
        if 'input_lost' in self.active and cmd.status == OK:
            events.append(Event('resumed', t, self.robot))
        self.active = now
        return events


class InputHold:
    """The last good state of each robot a follower hears of, held for ``timeout`` seconds
    (twist_mux-style): a message lost, rejected or not relayed for a moment does not stop
    the robot; data older than the time-out counts as missing (the follower then stops).
    ``timeout`` 0: only what arrived for this very instant counts."""

    def __init__(self, timeout):
        self.timeout = timeout
        self.last = {}

    def put(self, name, t, state):
        self.last[name] = (t, state)

    def get(self, name, now):
        item = self.last.get(name)
        if item is None or now - item[0] > self.timeout + 1e-12:
            return None
        return item[1]

"""A follower robot: VR tracking or l-l control as the supervisor's mode says, computed by the
core's FollowerController from what reaches it: its own odometry and its supervision (its
mode, and the states of the reference and its l-l leaders the supervisor relays while they
are within range). In lockstep a step is computed once both have arrived for its stamp.

Faults: odometry with a NaN, an infinity, a non-unit quaternion or a stamp far off, and a
relayed state with a value that is not finite or a stamp far off, are rejected and counted
(throttled warning naming topic, robot and field). The last good state of the reference and
the leaders is held for input_timeout (core.InputHold); older counts as missing and the
robot stops (zero command) until fresh data returns. In realtime a watchdog
(every input_timeout / 5) stops the robot when no supervision arrived for input_timeout
(the supervisor is gone).
Episodes of singular geometry, saturation, actuator limits, the safety filter acting and
lost input are published as events on ``events`` (and logged, each kind at most once a
second; 'resumed' too).
"""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray

from ..core.follower import (ControllerMonitor, FollowerCommand, FollowerController,
                             InputHold)
from ..core.scenario import ScenarioError
from ..core.timebase import ns_to_time
from ..wire import qos
from ..wire.messages import (decoded, heard_problem, make_event, odometry_problem,
                             odometry_state, parse_mode)
from ..wire.topics import odom_topic, supervision_topic
from . import node_params
from .common import end_process, run_node
from .health import OK, WARN
from .robot import RobotNode

OWN = node_params.FOLLOWER
# the episodes a follower logs (all are published), and how often each kind at most [s]
LOGGED_KINDS = ('input_lost', 'resumed', 'singular', 'saturated', 'filtered', 'filter_stop')
LOG_PERIOD = 1.0


class FollowerNode(RobotNode):
    def __init__(self, **kwargs):
        super().__init__('follower', OWN, **kwargs)
        if self.robot == self.sc.reference.name:
            raise ScenarioError(f'robot: {self.robot!r} is the reference, not a follower')
        sc = self.sc
        self.lockstep = sc.mode == 'lockstep'
        period = sc.period
        self.ctrl = FollowerController(sc, self.robot, dt=period)
        self.monitor = ControllerMonitor(self.robot, [rb.name for rb in sc.robots])
        self.hold = InputHold(sc.input_timeout, [rb.name for rb in sc.robots])
        self.ref = sc.reference.name
        self.last_status = 'ok'      # the last command's input status (health)
        self.logged = {}            # kind -> monotonic time it was last logged
        self.own = {}               # lockstep: stamp -> own state
        self.supervision = {}       # lockstep: stamp -> assignment (None: VR)
        self.latest_own = None
        self.last_supervision = None
        self.done = None            # (ns, (v, w)) of the last step computed
        self.event_pub = self.create_publisher(DiagnosticArray, 'events', qos.EVENTS)
        self.create_subscription(DiagnosticArray, 'supervision', self.on_supervision,
                                 qos.STREAM_READER, raw=True)
        if not self.lockstep:
            # a fifth of input_timeout (not every period: a wake-up each period costs the
            # other robots' latency on a shared computer, docs/performance.md)
            self.create_timer(max(period, sc.input_timeout / 5), self.on_watchdog)

    def now_ns(self):
        return self.get_clock().now().nanoseconds

    def valid(self, msg, topic):
        field = odometry_problem(msg, self.now_ns(), self.cfg['max_stamp_age'],
                                 self.cfg['max_stamp_lead'])
        if field is not None:
            self.rejects.reject(topic, field)
        return field is None

    def on_odom(self, msg):
        if not self.valid(msg, odom_topic(self.robot)):
            return
        ns = msg.ns
        self.latest_own = (ns, odometry_state(msg))
        if self.lockstep:
            self.own[ns] = odometry_state(msg)
            self.try_step(ns)

    def on_supervision(self, data):
        """The step's mode and the states relayed with it (raw CDR DiagnosticArray)."""
        topic = supervision_topic(self.robot)
        parsed = decoded(self.rejects, topic, parse_mode, data)
        if parsed is None:
            return
        ns, assignment, heard = parsed
        now = self.now_ns()
        self.last_supervision = now
        for h in heard:
            field = heard_problem(h, now, self.cfg['max_stamp_age'], self.cfg['max_stamp_lead'])
            if field is None and not self.hold.knows(h.robot):
                field = 'name (not a robot of the scenario)'
            if field is None:
                self.hold.put(h.robot, ns_to_time(h.ns), ((h.x, h.y, h.theta), h.v))
            else:
                self.rejects.reject(f'{topic} ({h.robot})', field)
        if not self.lockstep:
            if self.latest_own is not None:
                # realtime: act on each supervision with the states it brought
                self.compute(now, self.latest_own[1][0], assignment)
            return
        self.supervision[ns] = assignment
        self.try_step(ns)

    def on_watchdog(self):
        """Realtime: no supervision for input_timeout -> stop and say so."""
        last = self.last_supervision
        if last is None or (self.now_ns() - last) * 1e-9 > self.sc.input_timeout:
            cmd = FollowerCommand(0.0, 0.0, 'vr', 'no_supervision')
            self.publish_events(self.now_ns(), self.monitor.update(ns_to_time(self.now_ns()),
                                                                   cmd))
            self.publish_cmd(self.now_ns(), 0.0, 0.0)

    def publish_events(self, ns, events):
        """Every episode on the events topic; in the log each kind at most once a second
        (an episode can flicker at the step rate), each with its own throttle (one shared
        throttle swallowed a kind logged just after another), 'resumed' as well."""
        for ev in events:
            self.event_pub.publish(make_event(ns, ev))
            if ev.kind in LOGGED_KINDS:
                now = time.monotonic()
                if now - self.logged.get(ev.kind, -math.inf) >= LOG_PERIOD:
                    self.logged[ev.kind] = now
                    if ev.kind == 'resumed':
                        self.get_logger().info('resumed: its inputs are fresh again')
                    else:
                        self.get_logger().warn(f'{ev.kind} {ev.other}'.strip())

    def check_health(self):
        if self.last_status != 'ok':
            return WARN, f'stopped: {self.last_status}', {'input': self.last_status}
        return OK, 'commanding', {'input': 'ok'}

    def compute(self, ns, own_pose, assignment):
        """The core's command from what reached this robot; published stamped ``ns``."""
        t = ns_to_time(ns)
        reference = self.hold.get(self.ref, t)
        leaders = None
        if assignment is not None:
            leaders = {}
            for n in assignment.leaders:
                st = self.hold.get(n, t)
                if st is not None:
                    leaders[n] = st
        out = self.ctrl.command(own_pose, reference, assignment, leaders, self.hold, t)
        self.last_status = out.status
        self.publish_events(ns, self.monitor.update(t, out))
        self.publish_cmd(ns, out.v, out.omega)
        return out

    def try_step(self, ns):
        if self.done is not None and ns == self.done[0]:
            if ns in self.own and ns in self.supervision:     # a re-published step: resend
                self.own.pop(ns), self.supervision.pop(ns)
                self.publish_cmd(ns, *self.done[1])
            return
        if ns not in self.own or ns not in self.supervision:
            return
        assignment = self.supervision[ns]
        own_pose, _ = self.own[ns]
        for buf in (self.own, self.supervision):
            for old in [k for k in buf if k <= ns]:
                del buf[old]
        out = self.compute(ns, own_pose, assignment)
        self.done = (ns, (out.v, out.omega))


def main(args=None):
    end_process(run_node(FollowerNode, args, 'follower'))


if __name__ == '__main__':
    main()

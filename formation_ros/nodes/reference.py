"""The reference robot: drives the scenario's path (u_r, a circle or a sine) or forwards a
teleop Twist. One command per odometry message, stamped like it (lockstep-friendly). Where
it may yield (core/reference_yield.py) the supervisor tells it each step on
``<reference>/supervision`` whom it yields for: in lockstep it drives a step once that and
its odometry are in; in realtime it yields while the last word, at most input_timeout old,
says so."""

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist

from ..core.kinematics import finite_command
from ..core.limits import actuator_limits, apply_limits
from ..core.reference import path_of, reference_command
from ..core.reference_yield import yield_rules_of
from ..core.scenario import ScenarioError
from ..wire import qos
from ..wire.messages import decoded, odometry_problem, parse_yield
from ..wire.topics import odom_topic, supervision_topic
from . import node_params
from .common import end_process, run_node
from .health import OK
from .robot import RobotNode

OWN = node_params.REFERENCE


class ReferenceNode(RobotNode):
    def __init__(self, **kwargs):
        super().__init__('reference', OWN, **kwargs)
        self.path = path_of(self.sc)
        if self.robot != self.sc.reference.name:
            raise ScenarioError(f'robot: {self.robot!r} is a follower; the reference is '
                                f'{self.sc.reference.name!r}')
        if self.cfg['source'] not in ('path', 'teleop'):
            raise ScenarioError(f"source: expected 'path' or 'teleop', got {self.cfg['source']!r}")
        self.t0 = None
        self.teleop = None
        self.last_odom = None
        self.previous = (0.0, 0.0)
        self.yields = yield_rules_of(self.sc).on
        self.followers = {rb.name for rb in self.sc.followers}
        self.odom_ns = set()        # lockstep, where it yields: stamps of odometry in
        self.yield_of = {}          # lockstep: stamp -> yields; realtime: the last word
        self.last_yield = None      # realtime: (ns received, yields)
        if self.yields:
            self.create_subscription(DiagnosticArray, 'supervision', self.on_supervision,
                                     qos.STREAM_READER, raw=True)
        if self.sc.mode == 'realtime':
            self.create_timer(self.sc.period, self.on_timer)
        if self.cfg['source'] == 'teleop':
            self.create_subscription(Twist, self.cfg['teleop_topic'], self.on_teleop,
                                     qos.STREAM_READER)

    def on_teleop(self, msg):
        u, ok = finite_command((msg.linear.x, msg.angular.z))
        if not ok:
            self.get_logger().warn(f'{self.cfg["teleop_topic"]}: non-finite Twist rejected',
                                   throttle_duration_sec=1.0)
            return
        self.teleop = (self.get_clock().now().nanoseconds, u)

    def check_health(self):
        return OK, 'driving its path', {}

    def on_odom(self, msg):
        """Lockstep: one command per odometry message, stamped like it."""
        now = self.get_clock().now().nanoseconds
        field = odometry_problem(msg, now, 1.0, 0.5)
        if field is not None:
            self.rejects.reject(odom_topic(self.robot), field)
            return
        self.last_odom = now
        if self.sc.mode == 'lockstep':
            if not self.yields:
                self.drive(msg.ns)
                return
            self.odom_ns.add(msg.ns)
            self.try_step(msg.ns)

    def on_supervision(self, data):
        """Whom the reference yields for this step (raw CDR DiagnosticArray)."""
        parsed = decoded(self.rejects, supervision_topic(self.robot), parse_yield, data)
        if parsed is None:
            return
        ns, who = parsed
        if who is not None and who not in self.followers:
            self.rejects.reject(supervision_topic(self.robot), "'for' (not a robot)")
            return
        if self.sc.mode == 'lockstep':
            self.yield_of[ns] = who is not None
            self.try_step(ns)
        else:
            self.last_yield = (self.get_clock().now().nanoseconds, who is not None)

    def try_step(self, ns):
        """Lockstep where it yields: a step once its odometry and its supervision are in."""
        if ns not in self.odom_ns or ns not in self.yield_of:
            return
        yields = self.yield_of[ns]
        self.odom_ns = {k for k in self.odom_ns if k > ns}
        self.yield_of = {k: v for k, v in self.yield_of.items() if k > ns}
        self.drive(ns, yields)

    def yielding_now(self, now):
        """Realtime: the last word on yielding, if at most input_timeout old."""
        if self.last_yield is None:
            return False
        return (now - self.last_yield[0]) * 1e-9 <= self.sc.input_timeout and self.last_yield[1]

    def on_timer(self):
        """Realtime: a command every period, on the node's clock; zero without odometry."""
        now = self.get_clock().now().nanoseconds
        timeout = self.cfg['odom_timeout']
        if timeout > 0 and (self.last_odom is None or (now - self.last_odom) * 1e-9 > timeout):
            self.get_logger().warn('no odometry: stopping', throttle_duration_sec=1.0)
            self.publish_cmd(now, 0.0, 0.0)
            return
        self.drive(now, self.yields and self.yielding_now(now))

    def drive(self, ns, yields=False):
        if self.t0 is None:
            self.t0 = ns
        sc = self.sc
        dt = sc.period
        limits = actuator_limits(sc)
        if self.cfg['source'] == 'path':
            v, w = reference_command(self.path, (ns - self.t0) * 1e-9, self.previous, dt,
                                     limits, yields)
        else:
            now = self.get_clock().now().nanoseconds
            if self.teleop is None or (now - self.teleop[0]) * 1e-9 > self.cfg['teleop_timeout']:
                u = (0.0, 0.0)
            else:
                u = self.teleop[1]
            if yields:          # a driver's command yields too
                u = (0.0, u[1])
            (v, w), _ = apply_limits(u, self.previous, dt, limits)
        self.previous = (v, w)
        self.publish_cmd(ns, v, w)


def main(args=None):
    end_process(run_node(ReferenceNode, args, 'reference'))


if __name__ == '__main__':
    main()

"""A follower robot: VR tracking or l-l control as the supervisor's mode says, computed by the
core's FollowerController from what reaches it: its own odometry and the odometry the
supervisor relays (the reference and its l-l leaders, while within range)."""

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry

from ..core.follower import FollowerController
from . import qos
from .common import run_node
from .robot import RobotNode
from .wire import odometry_state, parse_mode, robot_of, stamp_to_ns


class FollowerNode(RobotNode):
    def __init__(self, **kwargs):
        super().__init__('follower', {}, **kwargs)
        from ..core.scenario import ScenarioError
        if self.robot == self.sc.reference.name:
            raise ScenarioError(f'robot: {self.robot!r} is the reference, not a follower')
        self.ctrl = FollowerController(self.sc, self.robot)
        self.ref = self.sc.reference.name
        self.own = {}
        self.supervision = {}
        self.neighbors = {}
        self.done = None            # (ns, (v, w)) of the last step computed
        self.create_subscription(Odometry, 'neighbor_odom', self.on_neighbor, qos.STREAM)
        self.create_subscription(DiagnosticArray, 'supervision', self.on_supervision, qos.STREAM)

        self.lockstep = self.sc.mode == 'lockstep'
        self.latest_own = None
        self.latest_neighbors = {}

    def on_odom(self, msg):
        ns = stamp_to_ns(msg.header.stamp)
        if not self.lockstep:
            self.latest_own = odometry_state(msg)
            return
        self.own[ns] = odometry_state(msg)
        self.try_step(ns)

    def on_neighbor(self, msg):
        ns = stamp_to_ns(msg.header.stamp)
        if not self.lockstep:
            self.latest_neighbors[robot_of(msg)] = odometry_state(msg)
            return
        self.neighbors.setdefault(ns, {})[robot_of(msg)] = odometry_state(msg)
        self.try_step(ns)

    def on_supervision(self, msg):
        ns, asg, relayed = parse_mode(msg)
        if not self.lockstep:
            # realtime: act on each supervision with the newest data that was relayed
            if self.latest_own is None:
                return
            got = {n: self.latest_neighbors[n] for n in relayed or []
                   if n in self.latest_neighbors}
            self.compute(self.get_clock().now().nanoseconds, self.latest_own[0], asg, got)
            return
        self.supervision[ns] = (asg, relayed or [])
        self.try_step(ns)

    def compute(self, ns, own_pose, asg, got):
        """The core's command from what reached this robot; published stamped ``ns``."""
        reference = got.get(self.ref)
        leaders = None if asg is None else {n: got[n] for n in asg.leaders if n in got}
        out = self.ctrl.command(own_pose, reference, asg, leaders)
        if out.status != 'ok':
            self.get_logger().warn(f'{out.status}: stopping (zero command)',
                                   throttle_duration_sec=1.0)
        self.publish_cmd(ns, out.v, out.omega)
        return out

    def try_step(self, ns):
        if self.done is not None and ns == self.done[0]:
            if ns in self.own and ns in self.supervision:     # a re-published step: resend
                self.own.pop(ns), self.supervision.pop(ns)
                self.neighbors.pop(ns, None)
                self.publish_cmd(ns, *self.done[1])
            return
        if ns not in self.own or ns not in self.supervision:
            return
        asg, relayed = self.supervision[ns]
        got = self.neighbors.get(ns, {})
        if any(n not in got for n in relayed):
            return
        own_pose, _ = self.own[ns]
        for buf in (self.own, self.supervision, self.neighbors):
            for old in [k for k in buf if k <= ns]:
                del buf[old]
        out = self.compute(ns, own_pose, asg, got)
        self.done = (ns, (out.v, out.omega))


def main(args=None):
    raise SystemExit(run_node(FollowerNode, args, 'follower'))


if __name__ == '__main__':
    main()

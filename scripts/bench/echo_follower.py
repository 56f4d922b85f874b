#!/usr/bin/env python3
"""A stand-in follower for the realtime latency floor: it reads its odometry and supervision
as a follower does (raw, best effort) and answers each supervision at once with a zero
command stamped now; no decoding, no control. Run as a follower process would be:

    echo_follower.py --ros-args -r __ns:=/follower1

The latency it gets (run_all.py --only-realtime) is what the world, the recorder and the
messaging alone cost on this machine: the least the real followers could reach.
"""

import os
import sys

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                '..', '..')))

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.node import Node  # noqa: E402

from formation_ros.nodes.common import end_process, run_node  # noqa: E402
from formation_ros.wire import qos  # noqa: E402
from formation_ros.wire.cdr import TwistStampedWriter  # noqa: E402


class EchoFollower(Node):
    def __init__(self):
        super().__init__('follower')
        self.cmd_pub = self.create_publisher(TwistStamped, 'cmd_vel', qos.STREAM)
        self.writer = TwistStampedWriter(self.get_namespace().strip('/'))
        self.create_subscription(Odometry, 'odom', lambda data: None, qos.STREAM_READER,
                                 raw=True)
        self.create_subscription(DiagnosticArray, 'supervision', self.on_supervision,
                                 qos.STREAM_READER, raw=True)

    def on_supervision(self, data):
        self.cmd_pub.publish(self.writer.encode(self.get_clock().now().nanoseconds, 0.0, 0.0))


if __name__ == '__main__':
    end_process(run_node(EchoFollower, sys.argv, 'follower'))

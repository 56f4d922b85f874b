"""The recorder: raw subscriptions to every topic of the graph, written through rosbags into
a rosbag2 folder (metadata.yaml + one .mcap: ros2 profile, ros2msg schemas, cdr), the layout
`ros2 bag play` and Foxglove open.

Durability: the open MCAP chunk is closed and flushed to the OS every ``chunk_period``
(0.1 s), so a SIGKILL loses at most that much; `formation bag recover` rebuilds the rest.
SIGINT/SIGTERM finalize the bag (summary, footer, metadata.yaml). A write error (a full
disk) is logged once, recording stops, and what was written stays readable.

Discovery: once every subscription has matched its publisher the recorder latches True on
/recorder/ready; a sim started with wait_for_recorder waits for it before step 0.
"""

import os
import time

import yaml
from rclpy.node import Node
from rclpy.serialization import serialize_message
from std_msgs.msg import Bool, String

from ..bag.writer import BagWriter
from ..core.scenario import ScenarioError
from ..wire import qos
from ..wire.topics import READY_TOPIC, SCENARIO_TOPIC, graph_topics
from . import node_params
from .common import NODE_OPTIONS, end_process, run_node, wall_clock
from .health import ERROR, OK, Health
from .params import declare_own, declare_scenario

OWN = node_params.RECORDER


def import_type(name):
    """The rclpy message class for 'pkg/msg/Type'."""
    pkg, _, cls = name.split('/')
    return getattr(__import__(f'{pkg}.msg', fromlist=[cls]), cls)


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__('recorder', **NODE_OPTIONS, **kwargs)
        self.sc = declare_scenario(self)
        self.cfg = declare_own(self, OWN)
        out = self.cfg['output']
        if not out:
            raise ScenarioError('output: the bag folder to write is required')
        if os.path.exists(out):
            raise ScenarioError(f'output: {out} exists already; not overwriting a recording')
        self.bag = BagWriter(out)
        # the scenario first, inside the first chunk, so even a recovered bag has it
        conn = self.bag.connection(SCENARIO_TOPIC, 'std_msgs/msg/String', qos.LATCHED)
        text = yaml.safe_dump({'/**': {'ros__parameters': {
            k: list(v) if isinstance(v, tuple) else v for k, v in self.sc.params.items()}}})
        self.bag.write(conn, time.time_ns(), serialize_message(String(data=text)))
        self.subs = []
        for topic, msgtype, profile in graph_topics(self.sc, self.cfg['enable_stamped_cmd_vel']):
            conn = self.bag.connection(topic, msgtype, profile)
            self.subs.append(self.create_subscription(
                import_type(msgtype), topic,
                lambda data, conn=conn: self.bag.write(conn, time.time_ns(), data),
                profile, raw=True))
        self.ready_pub = self.create_publisher(Bool, READY_TOPIC, qos.LATCHED)
        self.ready = False
        self.reported = False
        self.create_timer(self.cfg['chunk_period'], self.on_flush, clock=wall_clock())
        self.health = Health(self, lambda: (
            (ERROR, f'recording stopped: {self.bag.error}', {}) if self.bag.error else
            (OK, 'recording', {})), lambda: {'messages written': self.bag.count})
        self.get_logger().info(f'recording {len(self.subs)} topics into {out}')

    def on_flush(self):
        if not self.ready and all(s.get_publisher_count() > 0 for s in self.subs):
            self.ready = True
            self.ready_pub.publish(Bool(data=True))
            self.get_logger().info('matched every publisher')
        self.bag.flush()
        if self.bag.error is not None and not self.reported:
            self.reported = True
            self.get_logger().error(
                f'writing {self.bag.path} failed: {self.bag.error}; recording stopped, what '
                f'was written stays readable (formation bag recover {self.bag.path})')

    def on_shutdown(self):
        try:
            self.bag.close()
            self.get_logger().info(f'bag finalized: {self.bag.count} messages in '
                                   f'{self.bag.path}')
        except OSError as exc:
            self.get_logger().error(f'finalizing {self.bag.path} failed: {exc}; run '
                                    f'formation bag recover {self.bag.path}')


def main(args=None):
    end_process(run_node(RecorderNode, args, 'recorder'))


if __name__ == '__main__':
    main()

"""The live view: every topic of the graph served to the Foxglove app over Foxglove's
WebSocket protocol (foxglove-sdk, the maintained server the app connects to), opt-in
(`scripts/run_graph.sh --live`). The messages go out as they arrive, CDR bytes with their
ros2msg schemas, so the app decodes them as it decodes a bag, and the layout in
config/foxglove_layout.json applies. Open the app, "Open connection", Foxglove WebSocket,
ws://localhost:8765 (the port: parameter live_port)."""

import time

from rclpy.node import Node
from rosbags.typesys import Stores, get_typestore

from ..core.scenario import ScenarioError
from ..wire.topics import graph_topics
from . import node_params
from .common import NODE_OPTIONS, end_process, run_node
from .params import declare_own, declare_scenario
from .recorder import import_type

OWN = node_params.LIVE


def foxglove_channel(topic, msgtype, typestore):
    """A Foxglove channel for a ROS topic: CDR messages, the type's ros2msg definition."""
    import foxglove
    text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    return foxglove.Channel(topic, message_encoding='cdr', schema=foxglove.Schema(
        name=msgtype, encoding='ros2msg', data=text.encode()))


class LiveViewNode(Node):
    def __init__(self, **kwargs):
        super().__init__('live', **NODE_OPTIONS, **kwargs)
        try:
            import foxglove
        except ImportError:
            raise ScenarioError('live: the Foxglove SDK is not installed (pip install '
                                'foxglove-sdk, or bash scripts/setup.sh)') from None
        self.sc = declare_scenario(self)
        self.cfg = declare_own(self, OWN)
        try:
            self.server = foxglove.start_server(name=f'formation_ros {self.sc.name}',
                                                host=self.cfg['live_host'],
                                                port=self.cfg['live_port'])
        except RuntimeError as exc:     # the SDK's FoxgloveError: a port taken, a bad host
            taken = 'in use' in str(exc)
            raise ScenarioError(
                f"live_port: cannot serve on {self.cfg['live_host']}:{self.cfg['live_port']} "
                f'({exc})' + ('; another live view (or program) holds that port: give '
                              'another with -p live_port:=N' if taken else '')) from None
        typestore = get_typestore(Stores.ROS2_JAZZY)
        self.channels, self.subs, self.sent = {}, [], 0
        for topic, msgtype, profile in graph_topics(self.sc, self.cfg['enable_stamped_cmd_vel']):
            channel = self.channels[topic] = foxglove_channel(topic, msgtype, typestore)
            self.subs.append(self.create_subscription(
                import_type(msgtype), topic,
                lambda data, channel=channel: self.forward(channel, data), profile, raw=True))
        self.get_logger().info(
            f'serving {len(self.channels)} topics to Foxglove at '
            f'ws://{self.cfg["live_host"]}:{self.server.port}')

    def forward(self, channel, data):
        channel.log(bytes(data), log_time=time.time_ns())
        self.sent += 1

    def on_shutdown(self):
        self.server.stop()


def main(args=None):
    end_process(run_node(LiveViewNode, args, 'live'))


if __name__ == '__main__':
    main()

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

import contextlib
import os
import struct
import time
import zlib

import yaml
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import Bool, String

from ..core.scenario import ScenarioError
from ..nodes import node_params, qos
from ..nodes.common import run_node, wall_clock
from ..nodes.params import declare_own, declare_scenario
from ..nodes.topics import graph_topics

SCENARIO_TOPIC = '/formation/scenario'
READY_TOPIC = '/recorder/ready'
OWN = node_params.RECORDER


def rosbags_qos(profile):
    """A rosbags Qos from an rclpy QoSProfile (the enum values are rmw's in both)."""
    zero = QosTime(0, 0)
    return Qos(QosHistory(profile.history.value), profile.depth,
               QosReliability(profile.reliability.value),
               QosDurability(profile.durability.value), zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


def import_type(name):
    """The rclpy message class for 'pkg/msg/Type'."""
    pkg, _, cls = name.split('/')
    return getattr(__import__(f'{pkg}.msg', fromlist=[cls]), cls)


# a chunk record: opcode (1), length (8), start and end time (8 + 8), uncompressed size (8),
# then the CRC-32 of the uncompressed records (4), which rosbags leaves 0 ("not computed")
CHUNK_CRC_OFFSET = 1 + 8 + 8 + 8 + 8


def with_chunk_crcs(storage):
    """Make rosbags' MCAP storage write each chunk's CRC, so that a reader can tell which
    messages a damaged file lost (bag.reader.damaged_chunks)."""
    close_chunk = storage.close_chunk

    def close_chunk_with_crc():
        data = storage.chunk.bio.getvalue()
        start = storage.bio.tell()
        close_chunk()
        end = storage.bio.tell()
        bio = storage.bio
        try:
            bio.seek(start + CHUNK_CRC_OFFSET)
            bio.write(struct.pack('<I', zlib.crc32(data)))
        except (OSError, ValueError, AttributeError):   # not seekable: the CRC stays 0
            pass
        finally:
            with contextlib.suppress(OSError, ValueError, AttributeError):
                bio.seek(end)
    storage.close_chunk = close_chunk_with_crc


class BagWriter:
    """rosbags' MCAP Writer with periodic chunk flushes, chunk CRCs and one clear error on
    failure."""

    def __init__(self, path):
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        with_chunk_crcs(self.writer.storage)
        self.path = path
        self.count = 0
        self.error = None
        self.dirty = False

    def connection(self, topic, msgtype, profile):
        return self.writer.add_connection(topic, msgtype, typestore=self.typestore,
                                          offered_qos_profiles=[rosbags_qos(profile)])

    def write(self, conn, ns, data):
        if self.error is not None:
            return
        try:
            self.writer.write(conn, ns, bytes(data))
            self.count += 1
            self.dirty = True
        except OSError as exc:
            self.error = exc

    def flush(self):
        """Close the open chunk and hand it to the OS, so a crash keeps it."""
        if self.error is not None or not self.dirty:
            return
        try:
            storage = self.writer.storage
            storage.close_chunk()
            storage.bio.flush()
            self.dirty = False
        except OSError as exc:
            self.error = exc

    def close(self):
        try:
            self.writer.close()
        except OSError as exc:
            self.error = self.error or exc
            # the file stays as far as it got (recoverable); release it all the same
            try:
                self.writer.storage.bio.close()
            except OSError:
                pass
            raise


class RecorderNode(Node):
    OWN_PARAMETERS = OWN

    def __init__(self, **kwargs):
        super().__init__('recorder', **kwargs)
        self.sc = declare_scenario(self)
        self.cfg = declare_own(self, OWN)
        out = self.cfg['output']
        if not out:
            raise ScenarioError('output: the bag folder to write is required')
        if os.path.exists(out):
            raise ScenarioError(f'output: {out} exists already; not overwriting a recording')
        self.finished = False
        self.bag = BagWriter(out)
        # the scenario first, inside the first chunk, so even a recovered bag has it
        conn = self.bag.connection(SCENARIO_TOPIC, 'std_msgs/msg/String', qos.LATCHED)
        text = yaml.safe_dump({'/**': {'ros__parameters': {
            k: list(v) if isinstance(v, tuple) else v for k, v in self.sc.params.items()}}})
        self.bag.write(conn, time.time_ns(), serialize_message(String(data=text)))
        self.subs = []
        for topic, msgtype, profile in graph_topics(self.sc, self.cfg['cmd_vel_stamped']):
            conn = self.bag.connection(topic, msgtype, profile)
            self.subs.append(self.create_subscription(
                import_type(msgtype), topic,
                lambda data, conn=conn: self.bag.write(conn, time.time_ns(), data),
                profile, raw=True))
        self.ready_pub = self.create_publisher(Bool, READY_TOPIC, qos.LATCHED)
        self.ready = False
        self.reported = False
        self.create_timer(self.cfg['chunk_period'], self.on_flush, clock=wall_clock())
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
    raise SystemExit(run_node(RecorderNode, args, 'recorder'))


if __name__ == '__main__':
    main()

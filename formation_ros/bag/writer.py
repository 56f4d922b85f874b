"""Writing a bag: rosbags' MCAP Writer with periodic chunk flushes, a CRC-32 on each chunk
(which rosbags leaves 0) and one clear error on failure. No node: the recorder node
(nodes/recorder.py) subscribes and hands the bytes here."""

import contextlib
import struct
import zlib

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore


def rosbags_qos(profile):
    """A rosbags Qos from an rclpy QoSProfile (the enum values are rmw's in both)."""
    zero = QosTime(0, 0)
    return Qos(QosHistory(profile.history.value), profile.depth,
               QosReliability(profile.reliability.value),
               QosDurability(profile.durability.value), zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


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

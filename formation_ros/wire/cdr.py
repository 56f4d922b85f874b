"""Standard messages as CDR bytes, without building message objects: nav_msgs/Odometry,
geometry_msgs/TwistStamped, diagnostic_msgs/DiagnosticArray and (written only)
visualization_msgs/MarkerArray.

A node of the graph takes and gives about ten Odometry messages per step; rclpy builds ~15
nested Python objects for each one it takes (the cost: docs/performance.md). So the sim
publishes and the nodes read odometry as raw CDR, and the supervisor relays each robot's
state inside the supervision it writes. Writing patches the values into a template
serialized by rclpy itself for that robot's frame names; reading follows the CDR layout
(little endian, alignment relative to the payload after the 4-byte encapsulation header) and
is tested against rclpy's own serialization both ways (test_cdr.py; padding bytes are
unspecified in CDR, so the tests compare messages, not bytes). Commands (TwistStamped)
travel the same way, and so does the supervision each follower gets every step
(DiagnosticArray: building and taking it as objects cost more than everything else the
supervisor did in a step), and the safety markers (rclpy converts a MarkerArray Point by
Point).
"""

import struct
import typing

from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from ..core.kinematics import yaw_to_quaternion

_LE = b'\x00\x01'               # CDR little endian encapsulation
_STAMP = struct.Struct('<iI')
_POSE = struct.Struct('<7d')    # position x y z, orientation x y z w
_TWIST = struct.Struct('<6d')   # linear x y z, angular x y z
_U32 = struct.Struct('<I')


class OdomData(typing.NamedTuple):
    """The fields of an Odometry message the graph uses."""

    robot: str          # from child_frame_id '<robot>/base_link'
    ns: int             # header.stamp in nanoseconds
    x: float
    y: float
    qx: float
    qy: float
    qz: float
    qw: float
    v: float            # twist.linear.x
    omega: float        # twist.angular.z


def _align(offset, n):
    """Offset aligned to n, relative to the payload start at byte 4."""
    rel = offset - 4
    return offset + (-rel) % n


def _layout(data):
    """(stamp offset, child_frame_id, pose offset, twist offset) of serialized Odometry."""
    if data[:2] != _LE:
        raise ValueError('odometry: only little-endian CDR is read')
    off = 4 + _STAMP.size
    flen = _U32.unpack_from(data, off)[0]
    off = _align(off + 4 + flen, 4)
    clen = _U32.unpack_from(data, off)[0]
    child = bytes(data[off + 4:off + 4 + clen - 1]).decode('utf-8', 'replace')
    off = _align(off + 4 + clen, 8)
    pose = off
    twist = pose + _POSE.size + 36 * 8
    return 4, child, pose, twist


def decode(data):
    """OdomData from serialized nav_msgs/Odometry bytes."""
    stamp, child, pose, twist = _layout(data)
    sec, nsec = _STAMP.unpack_from(data, stamp)
    x, y, _, qx, qy, qz, qw = _POSE.unpack_from(data, pose)
    vx, _, _, _, _, wz = _TWIST.unpack_from(data, twist)
    return OdomData(child.split('/', 1)[0], sec * 1_000_000_000 + nsec, x, y, qx, qy, qz, qw,
                    vx, wz)


class OdometryWriter:
    """Serialized Odometry of one robot (frame 'world', child '<robot>/base_link')."""

    def __init__(self, robot, frame='world'):
        msg = Odometry()
        msg.header.frame_id = frame
        msg.child_frame_id = f'{robot}/base_link'
        self.template = bytearray(serialize_message(msg))
        self.stamp, _, self.pose, self.twist = _layout(self.template)

    def encode(self, ns, pose, v, omega):
        buf = bytearray(self.template)
        _STAMP.pack_into(buf, self.stamp, *divmod(int(ns), 1_000_000_000))
        qx, qy, qz, qw = yaw_to_quaternion(float(pose[2]))
        _POSE.pack_into(buf, self.pose, float(pose[0]), float(pose[1]), 0.0, qx, qy, qz, qw)
        _TWIST.pack_into(buf, self.twist, float(v), 0.0, 0.0, 0.0, 0.0, float(omega))
        return bytes(buf)


# ---------------------------------------------------------------- commands

def decode_twist_stamped(data):
    """(stamp ns, v, omega) from serialized geometry_msgs/TwistStamped bytes."""
    if data[:2] != _LE:
        raise ValueError('cmd_vel: only little-endian CDR is read')
    sec, nsec = _STAMP.unpack_from(data, 4)
    flen = _U32.unpack_from(data, 4 + _STAMP.size)[0]
    off = _align(4 + _STAMP.size + 4 + flen, 8)
    vx, _, _, _, _, wz = _TWIST.unpack_from(data, off)
    return sec * 1_000_000_000 + nsec, vx, wz


def decode_twist(data):
    """(None, v, omega) from serialized geometry_msgs/Twist bytes."""
    if data[:2] != _LE:
        raise ValueError('cmd_vel: only little-endian CDR is read')
    vx, _, _, _, _, wz = _TWIST.unpack_from(data, 4)
    return None, vx, wz


class TwistStampedWriter:
    """Serialized TwistStamped of one robot (frame '<robot>/base_link')."""

    def __init__(self, robot):
        from geometry_msgs.msg import TwistStamped
        msg = TwistStamped()
        msg.header.frame_id = f'{robot}/base_link'
        self.template = bytearray(serialize_message(msg))
        flen = _U32.unpack_from(self.template, 4 + _STAMP.size)[0]
        self.twist = _align(4 + _STAMP.size + 4 + flen, 8)

    def encode(self, ns, v, omega):
        buf = bytearray(self.template)
        _STAMP.pack_into(buf, 4, *divmod(int(ns), 1_000_000_000))
        _TWIST.pack_into(buf, self.twist, float(v), 0.0, 0.0, 0.0, 0.0, float(omega))
        return bytes(buf)


# ---------------------------------------------------------------- diagnostics

class Status(typing.NamedTuple):
    """The fields of a diagnostic_msgs/DiagnosticStatus."""

    level: int
    name: str
    message: str
    hardware_id: str = ''
    values: tuple = ()      # ((key, value), ...), strings


_STRINGS = {}           # text -> its CDR bytes (length with the NUL, text, NUL)


def _cdr_string(text, keep=True):
    """CDR bytes of a string; ``keep``: remembered for the next time (the keys, names and mode
    words repeat every step; a state's numbers do not)."""
    out = _STRINGS.get(text)
    if out is None:
        raw = text.encode('utf-8')
        out = _U32.pack(len(raw) + 1) + raw + b'\x00'
        if keep and len(_STRINGS) < 4096:
            _STRINGS[text] = out
    return out


_PAD = (b'', b'\x00\x00\x00', b'\x00\x00', b'\x00')      # by size % 4


# (name, message, start offset % 4) -> (the last Status encoded there, its bytes): the memo
# of encode_diagnostic_array, one entry per robot and kind of status (a real key, not an
# id(), which a later object may take over; the entry holds its Status, compared on use)
_KEPT = {}


def _status_chunks(st):
    chunks = [_cdr_string(st.name), _cdr_string(st.message), _cdr_string(st.hardware_id),
              _U32.pack(len(st.values))]
    for key, value in st.values:
        chunks.append(_cdr_string(key))
        chunks.append(_cdr_string(value, keep=len(value) < 40))
    return chunks


def _aligned(parts, size, chunks):
    """Append ``chunks`` (each starting with a 4-aligned uint32) from payload offset
    ``size``; returns the new size."""
    for chunk in chunks:
        pad = _PAD[size % 4]
        parts.append(pad)
        parts.append(chunk)
        size += len(pad) + len(chunk)
    return size


def encode_diagnostic_array(ns, statuses, frame_id='', memo=0):
    """Serialized diagnostic_msgs/DiagnosticArray of ``statuses`` (Status) stamped ``ns``.
    ``memo``: the first ``memo`` statuses are kept, encoded, for the next calls with the very
    same Status objects (a follower's mode status repeats every step of a phase; a robot's
    relayed state goes to every follower that hears it in a step)."""
    parts = [_LE + b'\x00\x00', _STAMP.pack(*divmod(int(ns), 1_000_000_000))]
    size = _aligned(parts, _STAMP.size, [_cdr_string(frame_id), _U32.pack(len(statuses))])
    for i, st in enumerate(statuses):
        parts.append(bytes((int(st.level) & 0xFF,)))
        size += 1
        if i >= memo:
            size = _aligned(parts, size, _status_chunks(st))
            continue
        key = (st.name, st.message, size % 4)
        kept = _KEPT.get(key)
        # the same object, or an equal one (every field encoded here is a str: equal fields,
        # equal bytes)
        if kept is None or (kept[0] is not st and kept[0] != st):
            own = []
            _aligned(own, size, _status_chunks(st))
            if len(_KEPT) > 4096:
                _KEPT.clear()
            kept = _KEPT[key] = (st, b''.join(own))
        parts.append(kept[1])
        size += len(kept[1])
    return b''.join(parts)


class FixedStatuses:
    """encode_diagnostic_array for a message whose statuses are always the same names in the
    same order, each in one of a few (level, message) ``variants``, with values under the same
    ``keys``: the bytes of each status up to its values are built here once per variant and
    alignment, so a message costs only its value texts (the links of 300 pairs: 4.75 ms of
    the supervisor's first step built status by status; docs/performance.md)."""

    def __init__(self, names, variants, keys, hardware_id=''):
        self.count = len(names)
        self.keys = [_cdr_string(k) for k in keys]
        # [status][variant][offset % 4 of its level byte] -> (its bytes up to its first
        # value, with that value's padding; the offset % 4 there)
        self.heads = [[[self._head(level, name, message, hardware_id, at)
                        for at in range(4)] for level, message in variants] for name in names]

    def _head(self, level, name, message, hardware_id, at):
        parts = [bytes((int(level) & 0xFF,))]
        size = _aligned(parts, at + 1, [_cdr_string(name), _cdr_string(message),
                                        _cdr_string(hardware_id), _U32.pack(len(self.keys))]
                        + self.keys[:1])
        parts.append(_PAD[size % 4])
        return b''.join(parts), (size + len(parts[-1])) % 4

    def encode(self, ns, variant, values, frame_id=''):
        """The CDR bytes, stamped ``ns``: status i in ``variant[i]`` with the value texts
        ``values[i]`` (one per key)."""
        if len(variant) != self.count or len(values) != self.count:
            raise ValueError(f'expected {self.count} statuses, got {len(variant)} and '
                             f'{len(values)}')
        parts = [_LE + b'\x00\x00', _STAMP.pack(*divmod(int(ns), 1_000_000_000))]
        size = _aligned(parts, _STAMP.size, [_cdr_string(frame_id), _U32.pack(self.count)])
        more = self.keys[1:]
        for heads, v, texts in zip(self.heads, variant, values):
            head, size = heads[v][size % 4]
            parts.append(head)
            if texts:
                raw = texts[0].encode('utf-8')
                parts.append(_U32.pack(len(raw) + 1) + raw + b'\x00')
                size += 5 + len(raw)
                for key, text in zip(more, texts[1:]):
                    size = _aligned(parts, size, (key, _cdr_string(text, keep=False)))
        return b''.join(parts)


_SEEN = {}              # status name -> (its bytes after the level, Status): memoized


def decode_diagnostic_array(data, memo=0):
    """(stamp ns, frame_id, [Status]) from serialized DiagnosticArray bytes. ``memo``: the
    first ``memo`` statuses are compared with the last ones of their names, byte for byte,
    and not decoded again when they are the same."""
    if data[:2] != _LE:
        raise ValueError('diagnostics: only little-endian CDR is read')
    data = bytes(data)
    end = len(data)
    u32 = _U32.unpack_from

    def strings(off, count):
        """``count`` CDR strings from ``off``: (list, offset after). Alignment to 4 of the
        absolute offset is alignment relative to the payload (which starts at 4)."""
        out = []
        for _ in range(count):
            off += -off % 4
            n = u32(data, off)[0]
            off += 4
            if n < 1 or off + n > end:
                raise ValueError('diagnostics: a string runs past the end of the message')
            out.append(data[off:off + n - 1].decode('utf-8', 'replace'))
            off += n
        return out, off

    try:
        sec, nsec = _STAMP.unpack_from(data, 4)
        (frame,), off = strings(4 + _STAMP.size, 1)
        off += -off % 4
        count = u32(data, off)[0]
        off += 4
        statuses = []
        for i in range(count):
            level = data[off]
            start = off + 1
            if i < memo:
                (name,), _ = strings(start, 1)
                seen = _SEEN.get(name)
                if seen is not None and seen[1].level == level and \
                        data.startswith(seen[0], start):
                    statuses.append(seen[1])
                    off = start + len(seen[0])
                    continue
            (name, message, hardware_id), off = strings(start, 3)
            off += -off % 4
            nvals = u32(data, off)[0]
            off += 4
            flat, off = strings(off, 2 * nvals)
            statuses.append(Status(level, name, message, hardware_id,
                                   tuple(zip(flat[::2], flat[1::2]))))
            if i < memo:
                if len(_SEEN) > 256:
                    _SEEN.clear()
                _SEEN[name] = (data[start:off], statuses[-1])
    except (struct.error, IndexError) as exc:
        raise ValueError(f'diagnostics: truncated message ({exc})') from None
    return sec * 1_000_000_000 + nsec, frame, statuses


# ---------------------------------------------------------------- markers

class MarkerData(typing.NamedTuple):
    """The fields of a visualization_msgs/Marker the safety geometry sets (the others are
    written as rclpy's defaults: no lifetime, colors, texture, text or mesh)."""

    namespace: str
    id: int
    type: int
    action: int
    position: tuple = (0.0, 0.0, 0.0)
    orientation: tuple = (0.0, 0.0, 0.0, 1.0)
    scale: tuple = (0.0, 0.0, 0.0)
    color: tuple = (0.0, 0.0, 0.0, 0.0)          # r g b a
    points: tuple = ()                           # ((x, y, z), ...)


_I3 = struct.Struct('<3i')
_D3 = struct.Struct('<3d')
_D7 = struct.Struct('<7d')
_F4 = struct.Struct('<4f')


class _Writer:
    """CDR bytes built left to right, aligned relative to the payload (after 4 bytes)."""

    def __init__(self):
        self.parts = [_LE + b'\x00\x00']
        self.size = 4

    def pad(self, n):
        gap = -(self.size - 4) % n
        if gap:
            self.parts.append(b'\x00' * gap)
            self.size += gap

    def raw(self, data, align=1):
        self.pad(align)
        self.parts.append(data)
        self.size += len(data)

    def string(self, text):
        self.raw(_cdr_string(text), 4)

    def bytes(self):
        return b''.join(self.parts)


def encode_marker_array(ns, frame_id, markers):
    """Serialized visualization_msgs/MarkerArray of ``markers`` (MarkerData), each stamped
    ``ns`` in ``frame_id``: what rclpy writes for the same message (test_cdr.py) at a
    fraction of the cost (rclpy converts every Point object one by one)."""
    w = _Writer()
    stamp = _STAMP.pack(*divmod(int(ns), 1_000_000_000))
    frame = _cdr_string(frame_id)
    w.raw(_U32.pack(len(markers)), 4)
    for m in markers:
        w.raw(stamp, 4)
        w.raw(frame, 4)
        w.string(m.namespace)
        w.raw(_I3.pack(m.id, m.type, m.action), 4)
        w.raw(_D7.pack(*m.position, *m.orientation), 8)
        w.raw(_D3.pack(*m.scale), 8)
        w.raw(_F4.pack(*m.color), 4)
        w.raw(_STAMP.pack(0, 0), 4)              # lifetime
        w.raw(b'\x00')                           # frame_locked
        w.raw(_U32.pack(len(m.points)), 4)
        if m.points:
            w.pad(8)
            w.raw(struct.pack(f'<{3 * len(m.points)}d', *(c for p in m.points for c in p)))
        # colors [], texture_resource '', texture (stamp 0, frame '', format '', data []),
        # uv_coordinates [], text '', mesh_resource '', mesh_file ('', []), and
        # mesh_use_embedded_materials false: all 4-aligned after the uint32 above
        w.raw(_U32.pack(0), 4)
        w.string('')
        w.raw(_STAMP.pack(0, 0), 4)
        w.string('')
        w.string('')
        w.raw(_U32.pack(0), 4)
        w.raw(_U32.pack(0), 4)
        w.string('')
        w.string('')
        w.string('')
        w.raw(_U32.pack(0), 4)
        w.raw(b'\x00')
    return w.bytes()

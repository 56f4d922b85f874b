"""Messages <-> core values. Standard message types only, so the pip install needs no
interface package: poses travel in nav_msgs/Odometry, supervision, modes and events in
diagnostic_msgs (one DiagnosticStatus each, typed by key; floats as repr, which reads back to
the same double).

Topic names (relative to a robot's namespace unless absolute) are in docs/architecture.md,
'Topics'.
"""

import dataclasses
import math
import struct
import typing

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..core.kinematics import quaternion_to_yaw
from ..core.switching import Event, LLAssignment
from ..core.timebase import NS_PER_S
from ..core.validation import bad_pose_field, bad_stamp, bad_state_field, bad_twist_field
from .cdr import (FixedStatuses, OdomData, Status, decode_diagnostic_array,
                  encode_diagnostic_array)

WORLD_FRAME = 'world'
OK, WARN, ERROR = (ord(DiagnosticStatus.OK), ord(DiagnosticStatus.WARN),
                   ord(DiagnosticStatus.ERROR))


# ------------------------------------------------------------------ time

def stamp_to_ns(stamp):
    return stamp.sec * NS_PER_S + stamp.nanosec


def set_stamp(stamp, ns):
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)
    return stamp


# ------------------------------------------------------------------ odometry

def odom_fields(msg):
    """OdomData of an Odometry message object, or the OdomData itself (cdr.decode)."""
    if isinstance(msg, OdomData):
        return msg
    p = msg.pose.pose.position
    o = msg.pose.pose.orientation
    return OdomData(msg.child_frame_id.split('/', 1)[0], stamp_to_ns(msg.header.stamp), p.x,
                    p.y, o.x, o.y, o.z, o.w, msg.twist.twist.linear.x, msg.twist.twist.angular.z)


def odometry_state(msg):
    """(pose (x, y, theta), v) from Odometry (a message or OdomData)."""
    d = odom_fields(msg)
    return (d.x, d.y, quaternion_to_yaw(d.qx, d.qy, d.qz, d.qw)), d.v


# ------------------------------------------------------------------ supervision

def _text(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _pairs(**values):
    return tuple((k, _text(v)) for k, v in values.items())


def diagnostic_array(ns, statuses):
    """A DiagnosticArray object stamped ``ns`` of Status tuples (cdr.Status)."""
    msg = DiagnosticArray()
    set_stamp(msg.header.stamp, ns)
    msg.status = [DiagnosticStatus(level=bytes((st.level,)), name=st.name, message=st.message,
                                   hardware_id=st.hardware_id,
                                   values=[KeyValue(key=k, value=v) for k, v in st.values])
                  for st in statuses]
    return msg


def statuses(msg):
    """(stamp ns, [Status]) of a DiagnosticArray: a message object or its CDR bytes."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        ns, _, sts = decode_diagnostic_array(msg, memo=1)   # a mode repeats every step
        return ns, sts
    return stamp_to_ns(msg.header.stamp), [
        Status(ord(st.level) if isinstance(st.level, bytes) else int(st.level), st.name,
               st.message, st.hardware_id, tuple((kv.key, kv.value) for kv in st.values))
        for st in msg.status]


def _phase_values(p):
    """The values of an l-l phase that an LLAssignment and an Event both carry."""
    return _pairs(leader1=p.leaders[0], leader2=p.leaders[1],
                  l13d=float(p.l_desired[0]), l23d=float(p.l_desired[1]), case=p.case,
                  design=p.design, target_x=float(p.target[0]), target_y=float(p.target[1]),
                  target_in_area=p.target_in_area, theta_a=float(p.theta_a),
                  theta_b=float(p.theta_b), T_r=float(p.T_r))


def _phase_fields(v):
    """_phase_values read back: keyword arguments of LLAssignment and Event."""
    return dict(leaders=(v['leader1'], v['leader2']),
                l_desired=(float(v['l13d']), float(v['l23d'])), case=v['case'],
                design=v['design'], target=(float(v['target_x']), float(v['target_y'])),
                target_in_area=v['target_in_area'] == 'true',
                theta_a=float(v['theta_a']), theta_b=float(v['theta_b']),
                T_r=float(v.get('T_r', 'nan')))        # bags before the lookahead: none


def _assignment_values(assignment):
    return _phase_values(assignment) + _pairs(t_start=float(assignment.t_start))


class Heard(typing.NamedTuple):
    """A robot's state as the supervisor lets a follower hear it (one status of the
    follower's supervision): the odometry's stamp, pose with the heading read from its
    quaternion, and twist."""

    robot: str
    ns: int
    x: float
    y: float
    theta: float
    v: float
    omega: float


def heard_from(d):
    """Heard of an OdomData (what the supervisor took from /<robot>/odom)."""
    (x, y, theta), v = odometry_state(d)
    return Heard(d.robot, d.ns, x, y, theta, v, d.omega)


_MODE_STATUS = {}   # (robot, assignment, dropped) -> Status: the same every step of a phase


def _mode_status(robot, assignment, dropped=None):
    key = (robot, assignment, None if dropped is None else tuple(dropped))
    st = _MODE_STATUS.get(key)
    if st is None:
        if len(_MODE_STATUS) > 256:
            _MODE_STATUS.clear()
        st = _MODE_STATUS[key] = _new_mode_status(robot, assignment, dropped)
    return st


def _new_mode_status(robot, assignment, dropped):
    values = () if assignment is None else _assignment_values(assignment)
    if dropped is not None:
        values += _pairs(dropped=','.join(dropped))
    return Status(OK, robot, 'vr' if assignment is None else 'll', '', values)


def make_mode(ns, robot, assignment):
    """A robot's mode at a step: message 'vr' or 'll' (+ the LLAssignment)."""
    return diagnostic_array(ns, [_mode_status(robot, assignment)])


HEARD = 'heard'
HEARD_KEY = 'stamp x y theta v omega'


def make_supervision(ns, robot, assignment, heard, dropped=()):
    """A follower's supervision for a step, as CDR bytes: the first status is its mode (as
    make_mode, plus ``dropped``: the robots it needed and does not hear, out of range or an
    injected loss); then one status (message 'heard') per robot it hears, ``heard`` [Heard],
    with one value: key 'stamp x y theta v omega', those numbers space-separated (one
    string, not six: a string costs more to write and read than its number)."""
    sts = [_mode_status(robot, assignment, dropped)] + [_heard_status(h) for h in heard]
    return encode_diagnostic_array(ns, sts, memo=len(sts))


_HEARD_STATUS = {}      # robot -> (its last Heard, that Heard's Status): one per robot


def _heard_status(h):
    """The 'heard' status of ``h``: built (and then encoded) once for all the followers that
    hear the robot in a step, which pass the very same Heard. The memo is keyed by the
    robot (not by id(h), which a later Heard may take over once ``h`` is gone) and holds
    the Heard it was built from, reused only for that very object (not an equal one: 0.0
    and -0.0 are equal and print differently)."""
    kept = _HEARD_STATUS.get(h.robot)
    if kept is None or kept[0] is not h:
        if len(_HEARD_STATUS) > 4096:
            _HEARD_STATUS.clear()
        kept = _HEARD_STATUS[h.robot] = (h, Status(OK, h.robot, HEARD, '', ((HEARD_KEY, (
            f'{int(h.ns)} {float(h.x)!r} {float(h.y)!r} {float(h.theta)!r} {float(h.v)!r} '
            f'{float(h.omega)!r}')),)))
    return kept[1]


def _heard(st):
    """Heard of a 'heard' status; a value that does not read as a number is NaN (judged and
    named by heard_problem)."""
    fields = dict(st.values).get(HEARD_KEY, '').split()
    fields += [''] * (6 - len(fields))
    try:
        stamp = int(fields[0])
    except ValueError:
        stamp = math.nan
    numbers = []
    for text in fields[1:6]:
        try:
            numbers.append(float(text))
        except ValueError:
            numbers.append(math.nan)
    return Heard(st.name, stamp, *numbers)


_MODES = {}         # a mode status -> its LLAssignment: it repeats every step of a phase


def _assignment(st):
    if st.message != 'll':
        return None
    assignment = _MODES.get(st)
    if assignment is None:
        vals = dict(st.values)
        assignment = LLAssignment(robot=st.name, t_start=float(vals['t_start']),
                                  **_phase_fields(vals))
        if len(_MODES) > 256:
            _MODES.clear()
        _MODES[st] = assignment
    return assignment


def parse_mode(msg):
    """(stamp ns, LLAssignment or None, [Heard]) of a mode or supervision message (an object
    or CDR bytes); a mode message hears nobody."""
    ns, sts = statuses(msg)
    return ns, _assignment(sts[0]), [_heard(st) for st in sts[1:] if st.message == HEARD]


YIELD = 'yield'
YIELD_KEY = 'for'


def make_yield(ns, robot, yield_for):
    """The reference's supervision for a step, as CDR bytes (reference_yield.py): one status
    (message 'yield') whose value 'for' names the follower it yields for, '' for none."""
    return encode_diagnostic_array(ns, [Status(OK, robot, YIELD, '',
                                               ((YIELD_KEY, yield_for or ''),))], memo=1)


def parse_yield(msg):
    """(stamp ns, the follower the reference yields for or None) of a yield message."""
    ns, sts = statuses(msg)
    st = sts[0]
    if st.message != YIELD or not st.values or st.values[0][0] != YIELD_KEY:
        raise ValueError("expected one 'yield' status with the value 'for'")
    return ns, st.values[0][1] or None


def heard_problem(h, now_ns, max_age, max_lead):
    """The first unusable field of a Heard (as odometry_problem), or None."""
    if not isinstance(h.ns, int):
        return 'stamp'
    return (bad_state_field(h.x, h.y, h.theta, h.v, h.omega)
            or (bad_stamp(h.ns, now_ns, max_age, max_lead) if now_ns > 0 else None))


def make_event(ns, event):
    """One switch or other mode change; the rows of Table 1 have message 'switch_to_ll'."""
    level = WARN if event.kind == 'unresolved' else OK
    vals = _pairs(t=float(event.t), other=event.other)
    if event.leaders:
        vals += _phase_values(event)
    if event.l_final:
        vals += _pairs(l13=float(event.l_final[0]), l23=float(event.l_final[1]),
                       l_error=float(event.l_error))
    return diagnostic_array(ns, [Status(level, event.robot, event.kind, '', vals)])


def parse_event(msg):
    """The core Event back from make_event's message (an object or CDR bytes)."""
    st = statuses(msg)[1][0]
    v = dict(st.values)
    kw = _phase_fields(v) if 'leader1' in v else {}
    if 'l13' in v:
        kw.update(l_final=(float(v['l13']), float(v['l23'])), l_error=float(v['l_error']))
    return Event(kind=st.message, t=float(v['t']), robot=st.name, other=v.get('other', ''),
                 **kw)


class LinksMessage:
    """Which links are up, for one scenario's pairs: one status per pair ('a-b'), OK 'up' or
    WARN 'down', with its distance; CDR bytes, every status's bytes but its distance built
    once here (the supervisor's first step publishes all of them: 300 pairs cost it 4.75 ms
    built status by status, as a message object 3.7-5.0 ms and 2.1 ms for rclpy to publish:
    docs/performance.md)."""

    def __init__(self, pairs):
        self.pairs = list(pairs)
        self.fixed = FixedStatuses([f'{a}-{b}' for a, b in self.pairs],
                                   [(WARN, 'down'), (OK, 'up')], ['distance'])

    def encode(self, ns, up, distance):
        """``up``, ``distance``: per pair, in the order of ``pairs``."""
        return self.fixed.encode(ns, [1 if u else 0 for u in up],
                                 [(_text(float(d)),) for d in distance])


def make_links(ns, links):
    """LinksMessage bytes of {(a, b): (up, distance)}."""
    return LinksMessage(links).encode(ns, [u for u, _ in links.values()],
                                      [d for _, d in links.values()])


def parse_links(msg):
    return {st.name: st.message == 'up' for st in statuses(msg)[1]}


def odometry_problem(msg, now_ns, max_age, max_lead):
    """The first unusable field of an Odometry message (see core.validation), or None.
    The stamp is not judged while the node's clock reads 0 (on sim time before the first
    /clock: a node started in the middle of a run)."""
    d = odom_fields(msg)
    return (bad_pose_field(d.x, d.y, d.qx, d.qy, d.qz, d.qw)
            or bad_twist_field(d.v, d.omega)
            or (bad_stamp(d.ns, now_ns, max_age, max_lead) if now_ns > 0 else None))


# what a decoder raises on truncated or malformed CDR bytes
DECODE_ERRORS = (struct.error, ValueError, IndexError, KeyError, UnicodeDecodeError,
                 OverflowError)


def decoded(rejects, topic, decode, data):
    """``decode(data)``, or None after the reject is counted and named: bytes never raise in
    a callback."""
    try:
        return decode(data)
    except DECODE_ERRORS as exc:
        rejects.reject(topic, f'the bytes ({type(exc).__name__}: {exc})')
        return None


class RejectCounter:
    """Counts rejected messages per topic and warns, throttled, naming topic and field."""

    def __init__(self, node):
        self.node = node
        self.counts = {}

    def reject(self, topic, field):
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.node.get_logger().warn(
            f'{topic}: message rejected, {field} unusable ({self.counts[topic]} so far); '
            'the last good value holds', throttle_duration_sec=1.0)

    @property
    def total(self):
        return sum(self.counts.values())


def since_origin(events, origin_ns):
    """Events with their times since the run's origin (realtime runs stamp wall time; a
    lockstep run's origin is 0)."""
    if not origin_ns:
        return list(events)
    return [dataclasses.replace(e, t=e.t - origin_ns * 1e-9) for e in events]

"""Messages <-> core values. Standard message types only, so the pip install needs no
interface package: poses travel in nav_msgs/Odometry, supervision, modes and events in
diagnostic_msgs (one DiagnosticStatus each, typed by key; floats as repr, which reads back to
the same double).

Topic names (relative to a robot's namespace unless absolute) are in README, 'Topics'.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..core.kinematics import quaternion_to_yaw
from ..core.switching import Event, LLAssignment
from ..core.timebase import NS_PER_S, ns_to_time, step_nanoseconds  # noqa: F401 (re-export)
from ..core.validation import bad_pose_field, bad_stamp, bad_twist_field
from .odom_cdr import OdomData

WORLD_FRAME = 'world'


# ------------------------------------------------------------------ time

def stamp_to_ns(stamp):
    return stamp.sec * NS_PER_S + stamp.nanosec


def set_stamp(stamp, ns):
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)
    return stamp


# ------------------------------------------------------------------ odometry

def odom_fields(msg):
    """OdomData of an Odometry message object, or the OdomData itself (odom_cdr.decode)."""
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

def _kv(key, value):
    if isinstance(value, float):
        value = repr(value)
    elif isinstance(value, bool):
        value = 'true' if value else 'false'
    return KeyValue(key=key, value=str(value))


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def _array(ns, status):
    msg = DiagnosticArray()
    set_stamp(msg.header.stamp, ns)
    msg.status = [status]
    return msg


def _assignment_values(asg):
    return [_kv('leader1', asg.leaders[0]), _kv('leader2', asg.leaders[1]),
            _kv('l13d', float(asg.l_desired[0])), _kv('l23d', float(asg.l_desired[1])),
            _kv('t_start', float(asg.t_start)), _kv('case', asg.case),
            _kv('design', asg.design), _kv('target_x', float(asg.target[0])),
            _kv('target_y', float(asg.target[1])), _kv('target_in_area', asg.target_in_area),
            _kv('theta_a', float(asg.theta_a)), _kv('theta_b', float(asg.theta_b))]


def make_mode(ns, robot, assignment, relayed=None, dropped=()):
    """A robot's mode at a step: message 'vr' or 'll' (+ the LLAssignment). Supervision only:
    ``relayed``, [(robot, stamp ns)] of the odometry relayed to it for this step, and
    ``dropped``, the robots it needed whose relay was dropped (out of range or injected)."""
    st = DiagnosticStatus(level=DiagnosticStatus.OK, name=robot,
                          message='vr' if assignment is None else 'll')
    if assignment is not None:
        st.values = _assignment_values(assignment)
    if relayed is not None:
        st.values.append(_kv('relayed', ','.join(f'{n}@{s}' for n, s in relayed)))
        st.values.append(_kv('dropped', ','.join(dropped)))
    return _array(ns, st)


def parse_mode(msg):
    """(stamp ns, LLAssignment or None, [(robot, stamp ns)] relayed or None)."""
    st = msg.status[0]
    vals = _values(st)
    relayed = None
    if 'relayed' in vals:
        relayed = []
        for item in filter(None, vals['relayed'].split(',')):
            name, _, stamp = item.partition('@')
            relayed.append((name, int(stamp)))
    asg = None
    if st.message == 'll':
        asg = LLAssignment(
            robot=st.name, leaders=(vals['leader1'], vals['leader2']),
            l_desired=(float(vals['l13d']), float(vals['l23d'])),
            t_start=float(vals['t_start']), case=vals['case'], design=vals['design'],
            target=(float(vals['target_x']), float(vals['target_y'])),
            target_in_area=vals['target_in_area'] == 'true',
            theta_a=float(vals['theta_a']), theta_b=float(vals['theta_b']))
    return stamp_to_ns(msg.header.stamp), asg, relayed


def make_event(ns, event):
    """One switch or other mode change; the rows of Table 1 have message 'switch_to_ll'."""
    level = DiagnosticStatus.WARN if event.kind == 'unresolved' else DiagnosticStatus.OK
    st = DiagnosticStatus(level=level, name=event.robot, message=event.kind)
    vals = [_kv('t', float(event.t)), _kv('other', event.other)]
    if event.leaders:
        vals += [_kv('leader1', event.leaders[0]), _kv('leader2', event.leaders[1]),
                 _kv('l13d', float(event.l_desired[0])), _kv('l23d', float(event.l_desired[1])),
                 _kv('case', event.case), _kv('design', event.design),
                 _kv('target_x', float(event.target[0])), _kv('target_y', float(event.target[1])),
                 _kv('target_in_area', event.target_in_area),
                 _kv('theta_a', float(event.theta_a)), _kv('theta_b', float(event.theta_b))]
    if event.l_final:
        vals += [_kv('l13', float(event.l_final[0])), _kv('l23', float(event.l_final[1])),
                 _kv('l_error', float(event.l_error))]
    st.values = vals
    return _array(ns, st)


def parse_event(msg):
    """The core Event back from make_event's message."""
    st = msg.status[0]
    v = _values(st)
    kw = {}
    if 'leader1' in v:
        kw = dict(leaders=(v['leader1'], v['leader2']),
                  l_desired=(float(v['l13d']), float(v['l23d'])), case=v['case'],
                  design=v['design'], target=(float(v['target_x']), float(v['target_y'])),
                  target_in_area=v['target_in_area'] == 'true',
                  theta_a=float(v['theta_a']), theta_b=float(v['theta_b']))
    if 'l13' in v:
        kw.update(l_final=(float(v['l13']), float(v['l23'])), l_error=float(v['l_error']))
    return Event(kind=st.message, t=float(v['t']), robot=st.name, other=v.get('other', ''),
                 **kw)


def make_links(ns, links):
    """Which links are up: one status per pair, OK when up, WARN when down, with distance."""
    msg = DiagnosticArray()
    set_stamp(msg.header.stamp, ns)
    for (a, b), (up, dist) in links.items():
        msg.status.append(DiagnosticStatus(
            level=DiagnosticStatus.OK if up else DiagnosticStatus.WARN, name=f'{a}-{b}',
            message='up' if up else 'down', values=[_kv('distance', float(dist))]))
    return msg


def parse_links(msg):
    return {st.name: st.message == 'up' for st in msg.status}


def odometry_problem(msg, now_ns, max_age, max_lead):
    """The first unusable field of an Odometry message (see core.validation), or None.
    The stamp is not judged while the node's clock reads 0 (on sim time before the first
    /clock: a node started in the middle of a run)."""
    d = odom_fields(msg)
    return (bad_pose_field(d.x, d.y, d.qx, d.qy, d.qz, d.qw)
            or bad_twist_field(d.v, d.omega)
            or (bad_stamp(d.ns, now_ns, max_age, max_lead) if now_ns > 0 else None))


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

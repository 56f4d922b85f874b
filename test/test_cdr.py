"""The raw CDR codecs against rclpy's own serialization."""

import math

import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message

from formation_ros.wire.cdr import MarkerData, OdometryWriter, decode, encode_marker_array

from ros_helpers import make_marker_array, make_odometry


@pytest.mark.parametrize('robot', ['r', 'ref', 'reference', 'follower1', 'follower12', 'a' * 37])
@pytest.mark.parametrize('pose,v,w', [((1.5, -2.25, 0.3), 5.0, -0.7),
                                      ((-1e6, 3e-9, -3.1), -0.0, 1e3)])
def test_encode_equals_rclpy_and_decode_reads_it_back(robot, pose, v, w):
    ns = 12_345_678_901
    msg = make_odometry(robot, ns, pose, v, w)
    ours = OdometryWriter(robot).encode(ns, pose, v, w)
    # the same message (CDR padding bytes are unspecified, so not compared byte for byte)
    back = deserialize_message(ours, Odometry)
    assert back == msg
    assert len(ours) == len(serialize_message(msg))
    assert back.child_frame_id == f'{robot}/base_link'
    d = decode(serialize_message(msg))
    assert (d.robot, d.ns, d.x, d.y, d.v, d.omega) == (robot, ns, pose[0], pose[1], v, w)
    o = msg.pose.pose.orientation
    assert (d.qx, d.qy, d.qz, d.qw) == (o.x, o.y, o.z, o.w)


def test_decode_reads_any_frame_and_non_finite_values():
    msg = Odometry()
    msg.header.frame_id = 'odom_frame_of_a_real_base'
    msg.child_frame_id = 'follower3/base_footprint'
    msg.pose.pose.position.x = math.nan
    msg.twist.twist.angular.z = math.inf
    d = decode(serialize_message(msg))
    assert d.robot == 'follower3' and math.isnan(d.x) and d.omega == math.inf


@pytest.mark.parametrize('robot', ['r', 'ref', 'follower1', 'follower12', 'b' * 29])
def test_twist_stamped_codec_equals_rclpy(robot):
    from geometry_msgs.msg import Twist, TwistStamped

    from formation_ros.wire.cdr import (TwistStampedWriter, decode_twist,
                                              decode_twist_stamped)
    from formation_ros.wire.messages import set_stamp
    msg = TwistStamped()
    set_stamp(msg.header.stamp, 98_765_432_100)
    msg.header.frame_id = f'{robot}/base_link'
    msg.twist.linear.x, msg.twist.angular.z = 3.25, -1.5
    ours = TwistStampedWriter(robot).encode(98_765_432_100, 3.25, -1.5)
    assert deserialize_message(ours, TwistStamped) == msg
    assert len(ours) == len(serialize_message(msg))
    assert decode_twist_stamped(serialize_message(msg)) == (98_765_432_100, 3.25, -1.5)
    tw = Twist()
    tw.linear.x, tw.angular.z = math.inf, 2.0
    assert decode_twist(serialize_message(tw)) == (None, math.inf, 2.0)


@pytest.mark.parametrize('statuses', [
    [],
    [('follower2', 'vr', '', [('relayed', 'reference@2000'), ('dropped', '')])],
    [('a', 'll', 'hw-7', [('leader1', 'reference'), ('l13d', repr(2.8284271247461903)),
                          ('k', ''), ('ü', 'ω 3')]),
     ('bb', '', 'x' * 13, []), ('', 'down', '', [('distance', '1e-300')])],
])
@pytest.mark.parametrize('frame', ['', 'w', 'world'])
def test_diagnostic_array_codec_equals_rclpy(statuses, frame):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from formation_ros.wire.cdr import (Status, decode_diagnostic_array,
                                         encode_diagnostic_array)
    from formation_ros.wire.messages import set_stamp
    ns = 7_000_000_123
    msg = DiagnosticArray()
    set_stamp(msg.header.stamp, ns)
    msg.header.frame_id = frame
    ours_in = []
    for i, (name, message, hw, values) in enumerate(statuses):
        level = bytes((i % 4,))
        msg.status.append(DiagnosticStatus(level=level, name=name, message=message,
                                           hardware_id=hw,
                                           values=[KeyValue(key=k, value=v) for k, v in values]))
        ours_in.append(Status(i % 4, name, message, hw, tuple(values)))
    ours = encode_diagnostic_array(ns, ours_in, frame)
    assert deserialize_message(ours, DiagnosticArray) == msg
    assert len(ours) == len(serialize_message(msg))
    assert decode_diagnostic_array(serialize_message(msg)) == (ns, frame, ours_in)


def test_diagnostic_array_decode_refuses_a_truncated_message():
    from formation_ros.wire.cdr import Status, decode_diagnostic_array, encode_diagnostic_array
    data = encode_diagnostic_array(5, [Status(0, 'follower1', 'vr', '', (('relayed', ''),))])
    for cut in (len(data) - 1, len(data) - 9, 12):
        with pytest.raises(ValueError, match='diagnostics'):
            decode_diagnostic_array(data[:cut])


def test_diagnostic_array_memo_reuses_only_the_very_same_status():
    from diagnostic_msgs.msg import DiagnosticArray

    from formation_ros.wire.cdr import Status, encode_diagnostic_array
    a = Status(0, 'follower1', 'll', '', (('leader1', 'reference'), ('case', 'inside')))
    b = Status(0, 'follower1', 'll', '', (('leader1', 'follower2'), ('case', 'outside')))
    heard = Status(0, 'reference', 'heard', '', (('stamp x', '5 1.5'),))
    for st in (a, b, a, b):
        data = encode_diagnostic_array(7, [st, heard], memo=1)
        msg = deserialize_message(data, DiagnosticArray)
        assert [kv.value for kv in msg.status[0].values] == [v for _, v in st.values]
        assert msg.status[1].values[0].value == '5 1.5'


def test_diagnostic_array_decode_memo_notices_any_change():
    from formation_ros.wire.cdr import Status, decode_diagnostic_array, encode_diagnostic_array
    a = Status(0, 'follower1', 'll', '', (('leader1', 'reference'), ('case', 'inside')))
    b = Status(0, 'follower1', 'll', '', (('leader1', 'reference'), ('case', 'insidE')))
    c = Status(1, 'follower1', 'll', '', (('leader1', 'reference'), ('case', 'inside')))
    d = Status(0, 'follower1', 'll', '', (('leader1', 'reference'),))
    heard = Status(0, 'reference', 'heard', '', (('stamp x', '5 1.5'),))
    for st in (a, a, b, a, c, d, a):
        assert decode_diagnostic_array(encode_diagnostic_array(9, [st, heard]), memo=1) == \
            (9, '', [st, heard])


_MARKERS = [
    MarkerData('communication_range', 0, 4, 0, (1.0, -2.0, 0.0), (0.0, 0.0, 0.0, 1.0),
               (0.08, 0.08, 0.08), (0.8, 0.1, 0.1, 0.6),
               ((1.0, 2.0, 0.0), (3.5, -4.25, 1e-9), (-1e6, 0.0, 0.0))),
    MarkerData('target_P_x', 7, 2, 2),                                   # a DELETE, no points
    MarkerData('singular_line', 3, 5, 0, (0.25, 0.5, 0.0), points=((1.5, 2.5, 0.0),)),
]


@pytest.mark.parametrize('frame', ['', 'w', 'world', 'a_longer_frame'])
@pytest.mark.parametrize('count', [0, 1, 2, 3])
@pytest.mark.parametrize('order', [1, -1])
def test_marker_array_equals_rclpy(frame, count, order):
    from visualization_msgs.msg import MarkerArray
    markers = _MARKERS[::order][:count]
    ours = encode_marker_array(12_345_678_901, frame, markers)
    theirs = serialize_message(make_marker_array(12_345_678_901, frame, markers))
    assert len(ours) == len(theirs)
    assert deserialize_message(ours, MarkerArray) == deserialize_message(theirs, MarkerArray)


def test_safety_markers_draw_the_geometry_of_a_switch():
    """paper_inside switches at t = 0: the yielding robot's singular line, P_x and area are
    drawn, the others' deleted; the rings are D and D + d about each robot, R_bar about the
    reference."""
    from visualization_msgs.msg import Marker, MarkerArray

    from formation_ros.core.scenario import load_scenario
    from formation_ros.core.switching import SwitchingLogic
    from formation_ros.nodes.markers import safety_markers

    from support import config_path
    sc = load_scenario(config_path('paper_inside'))
    poses = {rb.name: tuple(rb.pose) for rb in sc.robots}
    logic = SwitchingLogic(sc)
    logic.update(0.0, poses)
    yielding = [n for n, assignment in logic.modes.items() if assignment is not None]
    assert len(yielding) == 1
    msg = deserialize_message(safety_markers(0, sc, poses, logic.modes), MarkerArray)
    by = {(m.ns, m.id): m for m in msg.markers}
    assert len(by) == len(msg.markers) == 1 + 5 * len(sc.robots)

    def radius(m, x, y):
        return {round(math.hypot(p.x - x, p.y - y), 9) for p in m.points}
    ref = poses[sc.reference.name]
    assert radius(by['communication_range', 0], ref[0], ref[1]) == {round(sc.R_bar, 9)}
    for i, rb in enumerate(sc.robots):
        x, y, _ = rb.pose
        assert radius(by['body_D', i], x, y) == {round(sc.D, 9)}
        assert radius(by['clearance_D_plus_d', i], x, y) == {round(sc.D + sc.d, 9)}
        drawn = rb.name in yielding
        for kind in ('singular_line', 'target_P_x', 'accessible_area'):
            m = by[kind, i]
            assert m.header.frame_id == 'world'
            assert m.action == (Marker.ADD if drawn else Marker.DELETE)
        if drawn:
            assignment = logic.modes[rb.name]
            px = by['target_P_x', i].pose.position
            assert (px.x, px.y) == pytest.approx(tuple(assignment.target))
            assert len(by['singular_line', i].points) == 2
            assert len(by['accessible_area', i].points) >= 3


def test_supervisions_sharing_relayed_states_equal_rclpy_messages():
    """One step's relayed states are encoded once and shared by every follower's supervision
    (at whatever offset each lands, after mode statuses of different lengths): each message
    reads in rclpy as the same supervision built from fresh copies."""
    from diagnostic_msgs.msg import DiagnosticArray
    from formation_ros.core.switching import LLAssignment
    from formation_ros.wire.messages import Heard, make_supervision, parse_mode
    ns = 1_797_386_267_495_600_000
    step = [Heard(f'follower{i}', ns - i, 1.0 + i, -2.5 * i, 0.3, 5.0 / (i + 1), -0.1 * i)
            for i in range(1, 8)]
    ll = LLAssignment(robot='follower3', leaders=('reference', 'follower1'),
                      l_desired=(5.0, 5.0), t_start=1.25, case='outside', design='fixed',
                      target=(1.0, 2.0), target_in_area=True, theta_a=0.5, theta_b=2.0,
                      T_r=2.0)
    builds = [('follower1', None, step[1:], ()), ('follower2', None, step[::2], ('reference',)),
              ('follower3', ll, step[:3], ('follower1', 'follower22')), ('follower1', None,
              step[1:], ())]
    for robot, assignment, heard, dropped in builds:
        shared = make_supervision(ns, robot, assignment, heard, dropped)
        fresh = make_supervision(ns, robot, assignment, [Heard(*h) for h in heard], dropped)
        assert deserialize_message(shared, DiagnosticArray) == \
            deserialize_message(fresh, DiagnosticArray)
        assert parse_mode(shared) == parse_mode(fresh)
        assert [h.robot for h in parse_mode(shared)[2]] == [h.robot for h in heard]


def test_supervision_memos_never_serve_an_earlier_objects_bytes():
    """The memos of a Heard's status and of a Status's bytes are keyed by the robot, not by
    id(): Heard and Status objects that die each step and are made again (at the freed
    address, the same id, in CPython) are each encoded from their own numbers; equal
    numbers of another sign of zero are not served from the memo either."""
    from formation_ros.wire.cdr import Status, decode_diagnostic_array, encode_diagnostic_array
    from formation_ros.wire.messages import Heard, _heard, make_supervision
    ids = set()
    for i in range(300):
        for x in ((0.0, -0.0) if i % 3 == 0 else (float(i) * 0.5,)):
            h = Heard('reference', 10 + i, x, -float(i), 0.25, 5.0, 0.0)
            ids.add(id(h))
            for _ in range(2):                                  # as for two followers
                _, _, sts = decode_diagnostic_array(make_supervision(i, 'follower1', None,
                                                                     [h]))
                got = _heard(sts[1])
                assert (got.ns, got.x, got.y) == (10 + i, x, -float(i))
                assert math.copysign(1.0, got.x) == math.copysign(1.0, x), (i, x)
            del h
    assert len(ids) < 400           # ids were reused: a memo keyed by id() would be asked
    for i in range(300):
        st = Status(0, 'follower1', 'll', '', (('leader1', f'robot{i}'),))
        _, _, sts = decode_diagnostic_array(encode_diagnostic_array(i, [st], memo=1))
        assert sts == [st]


def test_the_links_message_reads_in_rclpy_as_the_pairs_it_was_built_from():
    """make_links is CDR bytes (a 300-pair message object cost the supervisor's first step
    most of its time): rclpy reads one status per pair, OK 'up' or WARN 'down', with its
    distance, stamped, and parse_links reads the bytes and the message alike."""
    from diagnostic_msgs.msg import DiagnosticArray
    from formation_ros.wire.cdr import encode_diagnostic_array
    from formation_ros.wire.messages import make_links, parse_links, statuses
    names = ['reference'] + [f'follower{i}' for i in range(1, 25)]
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    links = {p: (k % 7 != 3, 4.5 + 0.37 * k) for k, p in enumerate(pairs)}
    data = make_links(1_797_386_267_495_600_123, links)
    msg = deserialize_message(data, DiagnosticArray)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_797_386_267, 495_600_123)
    assert len(msg.status) == 300
    for st, ((a, b), (up, dist)) in zip(msg.status, links.items()):
        assert st.name == f'{a}-{b}' and st.message == ('up' if up else 'down')
        assert st.level == (b'\x00' if up else b'\x01')
        assert [(kv.key, float(kv.value)) for kv in st.values] == [('distance', dist)]
    want = {f'{a}-{b}': up for (a, b), (up, _) in links.items()}
    assert parse_links(data) == parse_links(msg) == want
    # byte for byte the status-by-status encoding of the statuses rclpy read (every
    # alignment of a status: names and distance texts of every length mod 4; rclpy's own
    # serialization leaves its padding bytes unset, so it is no reference)
    assert data == encode_diagnostic_array(1_797_386_267_495_600_123, list(statuses(msg)[1]))

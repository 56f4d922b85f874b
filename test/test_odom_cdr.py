"""The raw Odometry codec against rclpy's own serialization."""

import math

import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message

from formation_ros.nodes.odom_cdr import OdometryWriter, decode

from ros_helpers import make_odometry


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

    from formation_ros.nodes.odom_cdr import (TwistStampedWriter, decode_twist,
                                              decode_twist_stamped)
    from formation_ros.nodes.wire import set_stamp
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

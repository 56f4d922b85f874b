"""Helpers for node tests: a fresh Context and domain per test, spin_once loops only."""

import itertools
import os
import time

import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor

from formation_ros.core.kinematics import yaw_to_quaternion
from formation_ros.wire.messages import set_stamp

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

_counter = itertools.count()


def fresh_domain():
    """A domain id no other test of this or a parallel run is likely to use: under
    pytest-xdist (scripts/test.sh) each worker counts in a range of its own within 130-229
    (the tests' fixed ids are below 130, run_graph.sh's own 1-101)."""
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    if worker.startswith('gw'):
        span = 100 // max(1, int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1')))
        return 130 + (int(worker[2:]) * span) % 100 + next(_counter) % span
    return 100 + (os.getpid() * 13 + next(_counter)) % 120


class RosTest:
    """A context initialised with ``args`` on its own domain, an executor, and teardown."""

    def __init__(self, args=(), domain=None):
        self.ctx = rclpy.Context()
        self.domain = fresh_domain() if domain is None else domain
        rclpy.init(args=list(args), context=self.ctx, domain_id=self.domain)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout=10.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        for n in reversed(self.nodes):
            n.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def params_args(path, **params):
    args = ['--ros-args', '--params-file', path]
    for k, v in params.items():
        args += ['-p', f'{k}:={v}']
    return args


def make_odometry(robot, ns, pose, v, omega):
    """An Odometry message object as the sim sends it (the nodes use cdr; tests publish
    these, and test_cdr checks the codec against them)."""
    msg = Odometry()
    set_stamp(msg.header.stamp, ns)
    msg.header.frame_id = 'world'
    msg.child_frame_id = f'{robot}/base_link'
    # float() everywhere: an int put in a float64 field is serialized as garbage by this
    # rclpy (6 arrives as 5e-324, -6 as nan)
    msg.pose.pose.position.x = float(pose[0])
    msg.pose.pose.position.y = float(pose[1])
    q = yaw_to_quaternion(float(pose[2]))
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    msg.twist.twist.linear.x = float(v)
    msg.twist.twist.angular.z = float(omega)
    return msg


def make_marker_array(ns, frame, markers):
    """A visualization_msgs/MarkerArray built from cdr.MarkerData with rclpy's message
    objects: the codec test's independent reference."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray
    out = MarkerArray()
    for d in markers:
        m = Marker()
        set_stamp(m.header.stamp, ns)
        m.header.frame_id = frame
        m.ns, m.id, m.type, m.action = d.namespace, d.id, d.type, d.action
        p, o = m.pose.position, m.pose.orientation
        p.x, p.y, p.z = map(float, d.position)
        o.x, o.y, o.z, o.w = map(float, d.orientation)
        m.scale.x, m.scale.y, m.scale.z = map(float, d.scale)
        m.color.r, m.color.g, m.color.b, m.color.a = map(float, d.color)
        m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in d.points]
        out.markers.append(m)
    return out

"""The sim node alone: integrates exactly as the core does; zeroes a stale command."""

import math

import pytest
import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry

from formation_ros.core.kinematics import rk4_step
from formation_ros.core.scenario import load_scenario
from formation_ros.wire import qos
from formation_ros.nodes.sim import SimNode
from formation_ros.wire.messages import odometry_state, set_stamp, stamp_to_ns

from support import config_path
from ros_helpers import RosTest, params_args

ROBOTS = ['reference', 'follower1', 'follower2']


class FakeRobots:
    """Stands in for every robot node: records odometry, sends stamped commands."""

    def __init__(self, node):
        self.node = node
        self.odom = {n: [] for n in ROBOTS}
        self.pub = {n: node.create_publisher(TwistStamped, f'/{n}/cmd_vel', qos.STREAM)
                    for n in ROBOTS}
        for n in ROBOTS:
            node.create_subscription(Odometry, f'/{n}/odom',
                                     lambda m, n=n: self.odom[n].append(m), qos.STREAM)

    def send(self, name, ns, v, w):
        msg = TwistStamped()
        set_stamp(msg.header.stamp, ns)
        msg.twist.linear.x, msg.twist.angular.z = v, w
        self.pub[name].publish(msg)


@pytest.fixture
def lockstep():
    path = config_path('paper_outside')
    rt = RosTest(params_args(path, dt=0.01, duration=0.05, expected_subscribers=1,
                             settle_time=0.1))
    try:
        sim = rt.add(SimNode(context=rt.ctx))
        fake = FakeRobots(rt.add(rclpy.create_node('fake_robots', context=rt.ctx)))
        yield rt, sim, fake, load_scenario(path, [('dt', 0.01), ('duration', 0.05)])
    finally:
        rt.close()


def test_sim_integrates_a_known_twist_exactly_as_the_core(lockstep):
    rt, sim, fake, sc = lockstep
    assert rt.spin_until(lambda: all(fake.odom[n] for n in ROBOTS))
    u = {'reference': (5.0, 0.0), 'follower1': (1.5, 0.7), 'follower2': (-2.0, -1.25)}
    expect = {rb.name: rb.pose for rb in sc.robots}
    for k in range(3):
        for n in ROBOTS:
            assert rt.spin_until(lambda: len(fake.odom[n]) > k)
            ns = stamp_to_ns(fake.odom[n][k].header.stamp)
            assert ns == round(k * 0.01 * 1e9)
            pose, v = odometry_state(fake.odom[n][k])
            assert pose[:2] == pytest.approx(expect[n][:2], abs=1e-12)
            dth = math.remainder(pose[2] - expect[n][2], 2 * math.pi)
            assert dth == pytest.approx(0, abs=1e-12)
            assert v == (0.0 if k == 0 else u[n][0])
        for n in ROBOTS:
            fake.send(n, ns, *u[n])
            expect[n] = rk4_step(expect[n], u[n], 0.01)
    assert rt.spin_until(lambda: all(len(fake.odom[n]) > 3 for n in ROBOTS))
    for n in ROBOTS:
        pose, _ = odometry_state(fake.odom[n][3])
        assert pose[:2] == pytest.approx(expect[n][:2], abs=1e-12)


def test_sim_ignores_a_command_for_another_step(lockstep):
    rt, sim, fake, sc = lockstep
    assert rt.spin_until(lambda: all(fake.odom[n] for n in ROBOTS))
    for n in ROBOTS:
        fake.send(n, 123456789, 1.0, 0.0)         # wrong stamp
    rt.spin_for(0.3)
    assert sim.k == 0 and not sim.pending


def test_realtime_sim_zeroes_a_stale_command():
    path = config_path('paper_outside')
    rt = RosTest(params_args(path, mode='realtime', rate=50.0, cmd_timeout=0.2,
                             duration=30.0, expected_subscribers=1, settle_time=0.1))
    try:
        sim = rt.add(SimNode(context=rt.ctx))
        fake = FakeRobots(rt.add(rclpy.create_node('fake_robots', context=rt.ctx)))
        assert rt.spin_until(lambda: fake.pub['follower1'].get_subscription_count() > 0)
        fake.send('follower1', 0, 2.0, 0.0)
        assert rt.spin_until(lambda: fake.odom['follower1'] and
                             fake.odom['follower1'][-1].twist.twist.linear.x == 2.0, 3.0)
        n_before = len(fake.odom['follower1'])
        rt.spin_for(0.5)                              # no new command: older than 0.2 s
        last = fake.odom['follower1'][-1]
        assert len(fake.odom['follower1']) > n_before
        assert last.twist.twist.linear.x == 0.0
        assert sim.k > 0 and not sim.finished
    finally:
        rt.close()

#!/usr/bin/env python3
"""The messaging floor of the lockstep graph, one process per robot: the same messages per
step as the paper's scenario, with no work at all.

A hub process (the world's place) publishes each step an Odometry to each of three robot
processes and a DiagnosticArray to two of them (the followers' supervision); each robot
answers with a TwistStamped once it has its inputs (the reference: its odometry; a follower:
both); the hub waits for the three answers. Raw CDR, the EventsExecutor, Fast DDS synchronous
publication, as scripts/run_graph.sh runs the graph. The graph can never be faster than
this; run_all.py reports the graph's steps/s against it.

Usage: scripts/bench/bench_floor.py [--steps 5000]
"""

import argparse
import os
import subprocess
import sys
import time

ROBOTS = ('r0', 'r1', 'r2')


def _node(role, steps):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from rclpy.serialization import serialize_message

    from formation_ros.nodes import qos
    rclpy.init()
    node = rclpy.create_node(f'floor_{role}')
    ex = EventsExecutor()
    ex.add_node(node)
    odom = serialize_message(Odometry())
    sup = serialize_message(DiagnosticArray())
    cmd = serialize_message(TwistStamped())
    try:
        if role == 'hub':
            op = [node.create_publisher(Odometry, f'/{n}/odom', qos.STREAM) for n in ROBOTS]
            sp = [node.create_publisher(DiagnosticArray, f'/{n}/supervision', qos.STREAM)
                  for n in ROBOTS[1:]]
            got, done = set(), [0]

            def send():
                for p in op:
                    p.publish(odom)
                for p in sp:
                    p.publish(sup)

            def on_cmd(i):
                got.add(i)
                if len(got) == len(ROBOTS):
                    got.clear()
                    done[0] += 1
                    send()
            subs = [node.create_subscription(TwistStamped, f'/{n}/cmd_vel',
                                             lambda d, i=i: on_cmd(i), qos.STREAM, raw=True)
                    for i, n in enumerate(ROBOTS)]
            deadline = time.monotonic() + 60
            while not (all(p.get_subscription_count() for p in op + sp)
                       and all(s.get_publisher_count() for s in subs)):
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() > deadline:
                    raise SystemExit('floor: the robot processes did not match')
            time.sleep(1.0)
            t0 = time.perf_counter()
            send()
            while done[0] < steps:
                ex.spin_once(timeout_sec=0.1)
            print(f'{steps / (time.perf_counter() - t0):.1f}', flush=True)
        else:
            i = int(role)
            pub = node.create_publisher(TwistStamped, f'/{ROBOTS[i]}/cmd_vel', qos.STREAM)
            need, have = (1 if i == 0 else 2), [0]

            def on_input(_):
                have[0] += 1
                if have[0] == need:
                    have[0] = 0
                    pub.publish(cmd)
            node.create_subscription(Odometry, f'/{ROBOTS[i]}/odom', on_input, qos.STREAM,
                                     raw=True)
            if i:
                node.create_subscription(DiagnosticArray, f'/{ROBOTS[i]}/supervision',
                                         on_input, qos.STREAM, raw=True)
            while rclpy.ok():
                ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def floor_rate(steps=5000, domain=None):
    """Steps/s of the floor, measured in fresh processes."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    me = os.path.abspath(__file__)
    peers = [subprocess.Popen([sys.executable, me, '--role', str(i)], env=env)
             for i in range(len(ROBOTS))]
    try:
        out = subprocess.run([sys.executable, me, '--role', 'hub', '--steps', str(steps)],
                             env=env, capture_output=True, text=True, timeout=600)
        if out.returncode != 0:
            raise RuntimeError(f'floor hub failed: {out.stderr[-2000:]}')
        return float(out.stdout.split()[-1])
    finally:
        for p in peers:
            p.send_signal(2)
        for p in peers:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--steps', type=int, default=5000)
    ap.add_argument('--role', help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.role is not None:
        return _node(args.role, args.steps)
    os.environ.setdefault('ROS_LOG_DIR', os.path.join(
        os.path.dirname(os.path.abspath(__file__)), '..', '..', 'runs', 'bench_ros_log'))
    print(f'messaging floor, 3 robot processes: {floor_rate(args.steps):,.0f} steps/s')


if __name__ == '__main__':
    main()

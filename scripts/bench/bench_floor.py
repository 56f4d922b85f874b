#!/usr/bin/env python3
"""The messaging floor of the lockstep graph, one process per robot: the same messages per
step as a scenario with N followers (the paper's: 2), with no work at all.

A hub process (the world's place) publishes each step an Odometry to each of the N + 1 robot
processes, then a DiagnosticArray to each of the N followers (their supervision; the world
sends a follower's right after its odometry instead); each robot answers
with a TwistStamped once it has its inputs (the reference: its odometry; a follower: both);
the hub waits for the N + 1 answers. Raw CDR, the EventsExecutor spun in slices, Fast DDS
synchronous publication, reliable writers and best-effort readers (qos), as
scripts/run_graph.sh runs the graph. The graph can never be
faster than this; run_all.py reports the graph's steps/s against it.

Usage: scripts/bench/bench_floor.py [--steps 5000] [--followers 2]
"""

import argparse
import os
import subprocess
import sys
import time

def _robots(followers):
    return [f'r{i}' for i in range(followers + 1)]


def _node(role, steps, followers):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from rclpy.serialization import serialize_message
    from rclpy.task import Future

    from formation_ros.wire import qos
    robots = _robots(followers)
    rclpy.init()
    node = rclpy.create_node(f'floor_{role}')
    ex = EventsExecutor()
    ex.add_node(node)
    odom = serialize_message(Odometry())
    sup = serialize_message(DiagnosticArray())
    cmd = serialize_message(TwistStamped())
    try:
        if role == 'hub':
            op = [node.create_publisher(Odometry, f'/{n}/odom', qos.STREAM) for n in robots]
            sp = [node.create_publisher(DiagnosticArray, f'/{n}/supervision', qos.STREAM)
                  for n in robots[1:]]
            got, done, end = set(), [0], Future()

            def send():
                for p in op:
                    p.publish(odom)
                for p in sp:
                    p.publish(sup)

            def on_cmd(i):
                got.add(i)
                if len(got) == len(robots):
                    got.clear()
                    done[0] += 1
                    if done[0] < steps:
                        send()
                    else:
                        end.set_result(time.perf_counter())
            subs = [node.create_subscription(TwistStamped, f'/{n}/cmd_vel',
                                             lambda d, i=i: on_cmd(i), qos.STREAM_READER,
                                             raw=True)
                    for i, n in enumerate(robots)]
            deadline = time.monotonic() + 60
            while not (all(p.get_subscription_count() for p in op + sp)
                       and all(s.get_publisher_count() for s in subs)):
                ex.spin_once(timeout_sec=0.05)
                if time.monotonic() > deadline:
                    raise SystemExit('floor: the robot processes did not match')
            time.sleep(1.0)
            t0 = time.perf_counter()
            send()
            while not end.done():       # spun as common.run_node spins the graph's nodes
                ex.spin_until_future_complete(end, timeout_sec=0.1)
            print(f'{steps / (end.result() - t0):.1f}', flush=True)
        else:
            i = int(role)
            pub = node.create_publisher(TwistStamped, f'/{robots[i]}/cmd_vel', qos.STREAM)
            need, have = (1 if i == 0 else 2), [0]

            def on_input(_):
                have[0] += 1
                if have[0] == need:
                    have[0] = 0
                    pub.publish(cmd)
            node.create_subscription(Odometry, f'/{robots[i]}/odom', on_input, qos.STREAM_READER,
                                     raw=True)
            if i:
                node.create_subscription(DiagnosticArray, f'/{robots[i]}/supervision',
                                         on_input, qos.STREAM_READER, raw=True)
            never = Future()
            while rclpy.ok():
                ex.spin_until_future_complete(never, timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def floor_rate(steps=5000, domain=None, followers=2):
    """Steps/s of the floor for `followers` followers, measured in fresh processes."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               RMW_FASTRTPS_PUBLICATION_MODE='SYNCHRONOUS')
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    me = os.path.abspath(__file__)
    size = ['--followers', str(followers)]
    peers = [subprocess.Popen([sys.executable, me, '--role', str(i)] + size, env=env)
             for i in range(followers + 1)]
    try:
        out = subprocess.run([sys.executable, me, '--role', 'hub', '--steps', str(steps)] + size,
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
    ap.add_argument('--followers', type=int, default=2)
    ap.add_argument('--role', help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.followers < 1:
        ap.error(f'--followers: expected at least 1, got {args.followers}')
    if args.role is not None:
        return _node(args.role, args.steps, args.followers)
    os.environ.setdefault('ROS_LOG_DIR', os.path.join(
        os.path.dirname(os.path.abspath(__file__)), '..', '..', 'runs', 'bench_ros_log'))
    rate = floor_rate(args.steps, followers=args.followers)
    print(f'messaging floor, {args.followers + 1} robot processes: {rate:,.0f} steps/s')


if __name__ == '__main__':
    main()

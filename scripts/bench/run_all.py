#!/usr/bin/env python3
"""All benchmarks in one run, as a table of ratios measured in this run.

For the paper's scenario (2 followers) and 3, 6, 12, 24 followers in ranks:
  runner      the offline runner, steps/s (the limit the graph is compared with)
  inproc      the node graph in lockstep, every node in one process, the sim handing
              odometry to the supervisor as in the world process (EventsExecutor;
              'inproc-dds': the supervisor subscribed; 'inproc-single': that with the
              SingleThreadedExecutor), steps/s
  procs       the node graph in lockstep, one process per robot and the world process (sim
              and supervisor) as scripts/run_graph.sh starts it (EventsExecutor, Fast DDS
              synchronous publication); 'procs-nodes': one process per node
              (--layout nodes); 'procs-single': FORMATION_EXECUTOR=single; 'procs-async':
              Fast DDS's asynchronous default), steps/s; procs is the median of --repeats
              runs (the VM's speed drifts within minutes)
  floor       the same messages per step between a hub and a process per robot with no
              work at all (bench_floor.py): the most procs could reach here; the median of
              --repeats runs, interleaved with procs'
and, for every size, the realtime graph at 100 Hz with the recorder (one process per robot
and the world): latency from a follower's odometry to the command it causes (p50, p99, max)
and the sim's missed periods (a period more than 1.5x late), also with the followers
replaced by echo_follower.py (answer at once, no work): the floor of the rest.

Usage: scripts/bench/run_all.py [--sizes 2,3,6,12,24] [--graph-steps 2000]
                                [--realtime-seconds 60] [--skip-procs] [--repeats 3]
Run it on an otherwise idle machine; it prints the machine it ran on.
"""

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import datetime

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', os.path.join(ROOT, 'runs', 'bench_ros_log'))

from formation_ros.core.engine import warm  # noqa: E402
from formation_ros.core.scenario import load_scenario  # noqa: E402
from formation_ros.graph import Graph  # noqa: E402
from formation_ros.runner import run_scenario  # noqa: E402
from formation_ros.scenarios import formation_scenario, write_scenario  # noqa: E402
from bench_floor import floor_rate  # noqa: E402

DOMAIN = [150]


def next_domain():
    DOMAIN[0] += 1
    return DOMAIN[0]


def scenario_file(n, tmp):
    if n == 2:
        return os.path.join(ROOT, 'config', 'paper_outside.yaml')
    path = os.path.join(tmp, f'bench_{n}.yaml')
    write_scenario(path, formation_scenario(n, seed=1, dt=1e-3))
    return path


def runner_rate(path, dt, wall=2.0):
    """The compiled engine's steps/s (compiled or loaded first: not part of the rate)."""
    warm(load_scenario(path, [('dt', dt)]))
    duration = 0.5
    while True:
        sc = load_scenario(path, [('dt', dt), ('duration', duration)])
        t0 = time.perf_counter()
        run_scenario(sc, record_every=10**9)
        el = time.perf_counter() - t0
        if el > wall / 4 or duration > 1000:
            return sc.steps / el
        duration *= 4


def inproc_rate(path, dt, steps, executor, world=True):
    over = [('dt', dt), ('duration', steps * dt)]
    with Graph(path, over, next_domain(), executor=executor, world=world) as g:
        sim = g.sim
        g.spin_until(lambda: sim.started, 120, 'start')
        t0 = time.perf_counter()
        g.spin_to_end(1200)
        return sim.k / (time.perf_counter() - t0)


def sim_log_rate(out):
    """Steps/s from the sim's log in a run folder (world.log or sim.log)."""
    log = os.path.join(out, 'world.log')
    text = open(log if os.path.exists(log) else os.path.join(out, 'sim.log')).read()
    stamps = [float(x) for x in re.findall(r'\[(\d+\.\d+)\] \[sim\]: (?:graph matched|done)',
                                            text)]
    steps = int(re.search(r'done: (\d+) steps', text).group(1))
    return steps / (stamps[1] - stamps[0])


def procs_rate(path, dt, steps, events=True, mode='lockstep', extra=(), record=False,
               publication='SYNCHRONOUS', layout='robots', domain=None):
    out = tempfile.mkdtemp(prefix='bench_run_')
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain or next_domain()),
               FORMATION_EXECUTOR='events' if events else 'single',
               RMW_FASTRTPS_PUBLICATION_MODE=publication)
    args = ['bash', os.path.join(ROOT, 'scripts', 'run_graph.sh'), path, '--dt', str(dt),
            '--duration', str(steps * dt), '--out', out, '--mode', mode,
            '--layout', layout] + list(extra)
    if not record:
        args.append('--no-record')
    proc = subprocess.run(args, env=env, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f'run_graph failed: {proc.stderr[-2000:]}')
    return out


def realtime_latency(path, seconds, supervision='on_arrival', floor=False):
    """Realtime at 100 Hz with the recorder: latencies from the bag. ``supervision``: the
    supervisor's realtime_supervision. ``floor``: the followers are echo_follower.py
    processes (an answer at once, no work): what the rest of the graph costs."""
    import numpy as np
    from formation_ros.bag.reader import find_bag
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    domain, echoes, extra = next_domain(), [], []
    if floor:
        sc = load_scenario(path)
        extra = ['--only', f'world,recorder,{sc.reference.name}']
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        echoes = [subprocess.Popen(
            [sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                          'echo_follower.py'), '--ros-args', '-r',
             f'__ns:=/{rb.name}'], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL) for rb in sc.followers]
    try:
        out = procs_rate(path, 0.01, int(seconds * 100), mode='realtime', domain=domain,
                         extra=['-p', 'rate:=100.0', '-p',
                                f'realtime_supervision:={supervision}', *extra],
                         record=True)
    finally:
        for p in echoes:
            p.terminate()
        for p in echoes:
            p.wait(timeout=30)
    odom, cmds = {}, {}
    with AnyReader([find_bag(out)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        for c, t, raw in r.messages():
            robot = c.topic.split('/')[1] if c.topic.count('/') == 2 else None
            if c.topic.endswith('/odom') and robot:
                m = r.deserialize(raw, c.msgtype)
                odom.setdefault(robot, []).append(m.header.stamp.sec * 10**9
                                                  + m.header.stamp.nanosec)
            elif c.topic.endswith('/cmd_vel') and robot and robot != 'reference':
                m = r.deserialize(raw, c.msgtype)
                cmds.setdefault(robot, []).append(m.header.stamp.sec * 10**9
                                                  + m.header.stamp.nanosec)
    lat = []
    for robot, cs in cmds.items():
        od = np.array(sorted(odom[robot]))
        # the steady run: from 1 s after the sim's first step to its last (before, the nodes
        # are still starting; after, the watchdogs stop robots that get no odometry)
        lo, hi = od[0] + 10**9, od[-1]
        for c in cs:
            i = np.searchsorted(od, c, side='right') - 1
            if i >= 0 and lo <= c <= hi:
                lat.append((c - od[i]) * 1e-6)
    ref = np.diff(np.array(sorted(odom['reference']))) * 1e-9
    missed = int(np.sum(ref > 1.5 / 100.0))
    lat = np.array(lat)
    return {'p50': float(np.percentile(lat, 50)), 'p99': float(np.percentile(lat, 99)),
            'max': float(lat.max()), 'missed': missed, 'periods': len(ref),
            'seconds': seconds}


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--sizes', default='2,3,6,12,24')
    ap.add_argument('--graph-steps', type=int, default=2000)
    ap.add_argument('--realtime-seconds', type=float, default=60.0)
    ap.add_argument('--skip-procs', action='store_true')
    ap.add_argument('--only-realtime', action='store_true',
                    help='only the realtime latency, for each supervision (on_arrival, timer)')
    ap.add_argument('--repeats', type=int, default=3,
                    help='runs of procs and of the floor per size (their median is reported)')
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(',')]
    tmp = tempfile.mkdtemp(prefix='bench_')
    print(f'formation_ros benchmarks, {datetime.now():%Y-%m-%d %H:%M}, {platform.node()}, '
          f'{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}')
    if args.only_realtime:
        return realtime_table(sizes, tmp, args.realtime_seconds)
    rows = []
    for n in sizes:
        path = scenario_file(n, tmp)
        dt = 1e-3
        row = {'followers': n, 'pairs': (n + 1) * n // 2,
               'runner': runner_rate(path, dt),
               'inproc': inproc_rate(path, dt, args.graph_steps, 'events'),
               'inproc-dds': inproc_rate(path, dt, args.graph_steps, 'events', world=False),
               'inproc-single': inproc_rate(path, dt, max(args.graph_steps // 2, 50), 'single',
                                            world=False)}
        if not args.skip_procs:
            steps = args.graph_steps
            # the VM's speed drifts by tens of percent within minutes: the target's measure
            # and the floor are the median of --repeats runs, interleaved
            procs, floor = [], []
            for _ in range(args.repeats):
                procs.append(sim_log_rate(procs_rate(path, dt, steps)))
                floor.append(floor_rate(5000 if n <= 6 else 2000, next_domain(), followers=n))
            row['procs'], row['floor'] = statistics.median(procs), statistics.median(floor)
            row['procs runs'], row['floor runs'] = procs, floor
            row['procs-nodes'] = sim_log_rate(procs_rate(path, dt, steps, layout='nodes'))
            row['procs-single'] = sim_log_rate(procs_rate(path, dt, steps, events=False))
            row['procs-async'] = sim_log_rate(procs_rate(path, dt, steps,
                                                         publication='ASYNCHRONOUS'))
        rows.append(row)
        print('  measured', n, 'followers:', {
            k: round(v, 1) if isinstance(v, float) else [round(x) for x in v]
            if isinstance(v, list) else v for k, v in row.items()}, flush=True)
    keys = [k for k in ('runner', 'inproc', 'inproc-dds', 'inproc-single', 'procs',
                        'procs-nodes', 'procs-single', 'procs-async') if k in rows[0]]
    print()
    print('| followers | pairs | ' + ' | '.join(f'{k} steps/s' for k in keys)
          + ' | ' + ' | '.join(f'{k} / runner' for k in keys[1:])
          + ' | cost per step vs pairs (inproc) |')
    print('|' + ' --- |' * (2 + 2 * len(keys)))
    base = rows[0]
    for r in rows:
        growth = (base['inproc'] / r['inproc']) / (r['pairs'] / base['pairs'])
        print(f"| {r['followers']} | {r['pairs']} | "
              + ' | '.join(f'{r[k]:,.0f}' for k in keys) + ' | '
              + ' | '.join(f'{r[k] / r["runner"]:.4f}' for k in keys[1:])
              + f' | {growth:.2f} |')
    print('\n(cost per step vs pairs: (cost per step / cost of the first row) divided by '
          '(pairs / pairs of the first row); <= 1 means growing no faster than the pairs)')
    if not args.skip_procs:
        print('\nmessaging floor (a process per robot exchanging the same messages with no '
              'work), and the graph against it\n')
        print(f'(procs and floor: the median of {args.repeats} runs each, interleaved; the runs '
              'in brackets)\n')
        print('| followers | procs steps/s | floor steps/s | procs / floor | '
              'procs-nodes / floor |')
        print('| --- | --- | --- | --- | --- |')
        for r in rows:
            runs = ', '.join(f'{x:,.0f}' for x in r['procs runs'])
            fruns = ', '.join(f'{x:,.0f}' for x in r['floor runs'])
            print(f"| {r['followers']} | {r['procs']:,.0f} ({runs}) | {r['floor']:,.0f} "
                  f"({fruns}) | {r['procs'] / r['floor']:.2f} | "
                  f"{r['procs-nodes'] / r['floor']:.2f} |")
    if args.realtime_seconds > 0:
        realtime_table(sizes, tmp, args.realtime_seconds)


def realtime_table(sizes, tmp, seconds):
    """The realtime latency of each size: the supervision on arrival (the default), on its
    timer (before), and the floor (followers that answer at once), alternating in this one
    run; each row's p99 against the floor's."""
    print(f'\nrealtime, 100 Hz, recorder on, {seconds:g} s each, one process per robot and '
          'the world: latency from a follower\'s odometry to the command it causes, and '
          'missed sim periods (more than 1.5x late); floor: the followers replaced by '
          'echo_follower.py (no work), the same world and recorder\n')
    print('| followers | supervision | p50 ms | p99 ms | max ms | missed periods | '
          'p99 / floor p99 |')
    print('| --- | --- | --- | --- | --- | --- | --- |')
    for n in sizes:
        got = {}
        for kind in ('floor', 'on_arrival', 'timer'):
            rt = got[kind] = realtime_latency(scenario_file(n, tmp), seconds,
                                              'on_arrival' if kind == 'floor' else kind,
                                              floor=kind == 'floor')
            label = 'on_arrival, floor' if kind == 'floor' else kind
            print(f"| {n} | {label} | {rt['p50']:.2f} | {rt['p99']:.2f} | "
                  f"{rt['max']:.2f} | {rt['missed']} of {rt['periods']} "
                  f"({100.0 * rt['missed'] / max(rt['periods'], 1):.1f}%) | "
                  f"{rt['p99'] / got['floor']['p99']:.2f} |", flush=True)

if __name__ == '__main__':
    main()

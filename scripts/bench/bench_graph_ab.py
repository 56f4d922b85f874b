#!/usr/bin/env python3
"""The node graph's steps/s with this checkout's code against the baseline's (commit
BASELINE, the engine before the step pipeline), in alternating runs of one command.

For each size (followers): lockstep steps/s one process per robot and the world
(`run_graph.sh`, no recording, as run_all.py's procs) and in one process (run_all.py's
inproc), old and new alternating --repeats times; prints every run, the medians and
new / old. The baseline runs from a git worktree with PYTHONPATH on it, in this venv.
Usage: scripts/bench/bench_graph_ab.py [--sizes 2,24] [--steps 2000] [--repeats 3]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
BASELINE = 'c453f3a'
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

CHILD = r'''
import os, sys, tempfile
sys.path.insert(0, os.path.join(os.getcwd(), 'scripts', 'bench'))
sys.path.insert(0, os.getcwd())
import run_all
run_all.DOMAIN[0] = int(sys.argv[4])
tmp = tempfile.mkdtemp()
path = run_all.scenario_file(int(sys.argv[1]), tmp)
if sys.argv[3] == 'inproc':
    print(run_all.inproc_rate(path, 1e-3 if int(sys.argv[1]) > 2 else 0.002,
                              int(sys.argv[2]), 'events'), flush=True)
else:
    out = run_all.procs_rate(path, 1e-3 if int(sys.argv[1]) > 2 else 0.002, int(sys.argv[2]))
    print(run_all.sim_log_rate(out), flush=True)
os._exit(0)     # the number is out; rclpy's teardown at exit is not what is measured
'''


def rate(root, size, steps, kind, domain):
    env = dict(os.environ, PYTHONPATH=root, FORMATION_VENV=os.path.join(ROOT, '.venv'))
    out = subprocess.run([sys.executable, '-c', CHILD, str(size), str(steps), kind,
                          str(domain)], cwd=root, env=env, capture_output=True, text=True,
                         timeout=3600)
    if out.returncode != 0:
        raise SystemExit(f'{root}: {kind} {size} failed ({out.returncode}):\n'
                         f'{out.stdout[-2000:]}{out.stderr[-3000:]}')
    return float(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--sizes', default='2,24')
    ap.add_argument('--steps', type=int, default=2000)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = os.path.join(tmp, 'baseline')
        subprocess.run(['git', '-C', ROOT, 'worktree', 'add', '--detach', old, BASELINE],
                       check=True, capture_output=True)
        runs_made = 0
        try:
            print('| followers | graph | old steps/s (runs) | new steps/s (runs) | new / old |')
            print('| --- | --- | --- | --- | --- |')
            for size in [int(x) for x in args.sizes.split(',')]:
                for kind in ('procs', 'inproc'):
                    got = {'old': [], 'new': []}
                    for _ in range(args.repeats):
                        for tag, root in (('old', old), ('new', ROOT)):
                            runs_made += 1         # DDS domain ids stop at 232
                            domain = 100 + 10 * (runs_made % 12)
                            got[tag].append(rate(root, size, args.steps, kind, domain))
                    med = {t: statistics.median(v) for t, v in got.items()}
                    runs = {t: ', '.join(f'{x:,.0f}' for x in v) for t, v in got.items()}
                    print(f'| {size} | {kind} | {med["old"]:,.0f} ({runs["old"]}) | '
                          f'{med["new"]:,.0f} ({runs["new"]}) | {med["new"] / med["old"]:.2f} |',
                          flush=True)
        finally:
            subprocess.run(['git', '-C', ROOT, 'worktree', 'remove', '--force', old],
                           capture_output=True)


if __name__ == '__main__':
    main()

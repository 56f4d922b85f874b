#!/usr/bin/env python3
"""The offline engine against the one it replaced, as ratios measured in this run.

The engine before the step pipeline (the scalar runner, commit BASELINE) is checked out
into a git worktree and run by the same commands as this checkout's:
  batch    `formation batch paper_inside --dt 0.001` (12 s runs): samples/s of each, the old
           on --old-samples starts, the new on --samples (default 10,000: the issue's
           "10,000 starts in under 2 minutes"); each as its own command prints it (the
           draws, the pool or cluster start and the runs), and the process's whole wall
  run      `formation run paper_outside` (dt 1e-4, 12 s): the process's wall, and the run
           alone (the "steps in X s" it prints), median of --repeats alternating pairs
  compile  the new engine's first `formation run paper_outside` with an empty cache (the
           compile counted) against a cached one
Usage: scripts/bench/bench_engine.py [--samples 10000] [--old-samples 200] [--repeats 3]
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
BASELINE = 'c453f3a'
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def worktree(tmp):
    path = os.path.join(tmp, 'baseline')
    subprocess.run(['git', '-C', ROOT, 'worktree', 'add', '--detach', path, BASELINE],
                   check=True, capture_output=True)
    return path


def formation(cwd, *args, env=None):
    """Run `python -m formation_ros.cli ARGS` in ``cwd`` (its formation_ros first on the
    path); returns (wall seconds, stdout)."""
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, '-m', 'formation_ros.cli', *args], cwd=cwd,
                         capture_output=True, text=True, env=env or os.environ)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f'{cwd}: formation {" ".join(args)} failed:\n{out.stderr}')
    return wall, out.stdout


def batch_rate(cwd, samples, tmp, tag):
    wall, text = formation(cwd, 'batch', 'paper_inside', '--samples', str(samples), '--seed',
                           '77', '--dt', '0.001', '--out', os.path.join(tmp, tag))
    inner = float(re.search(r'runs in ([\d.]+) s', text).group(1))
    return samples / inner, samples / wall, inner, wall


def run_times(cwd, env=None):
    wall, text = formation(cwd, 'run', 'paper_outside', env=env)
    return wall, float(re.search(r'steps in ([\d.]+) s of wall time', text).group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--samples', type=int, default=10000)
    ap.add_argument('--old-samples', type=int, default=200)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = worktree(tmp)
        try:
            print(f'baseline {BASELINE} in {old}; this checkout {ROOT}', flush=True)
            # compile first, with an empty cache, so the timed runs below load it
            env = dict(os.environ, FORMATION_CACHE=os.path.join(tmp, 'cache'))
            cold_wall, cold_run = run_times(ROOT, env)
            warm_wall, warm_run = run_times(ROOT, env)
            print(f'compile: first `formation run paper_outside` {cold_wall:.2f} s (run '
                  f'{cold_run:.2f} s), cached {warm_wall:.2f} s (run {warm_run:.2f} s)')
            os.environ['FORMATION_CACHE'] = env['FORMATION_CACHE']
            runs = {'old': [], 'new': []}
            for i in range(args.repeats):
                for tag, cwd in (('old', old), ('new', ROOT)):
                    runs[tag].append(run_times(cwd))
            for tag in runs:
                print(f'run {tag}: process ' + ', '.join(f'{w:.2f}' for w, _ in runs[tag]) +
                      ' s; the run ' + ', '.join(f'{r:.3f}' for _, r in runs[tag]) + ' s')
            med = {t: (statistics.median(w for w, _ in v), statistics.median(r for _, r in v))
                   for t, v in runs.items()}
            b_old = batch_rate(old, args.old_samples, tmp, 'old')
            b_new = batch_rate(ROOT, args.samples, tmp, 'new')
            for tag, b, n in (('old', b_old, args.old_samples), ('new', b_new, args.samples)):
                print(f'batch {tag}: {n} samples in {b[2]:.1f} s ({b[0]:.2f} samples/s), '
                      f'process {b[3]:.1f} s ({b[1]:.2f} samples/s)')
        finally:
            subprocess.run(['git', '-C', ROOT, 'worktree', 'remove', '--force', old],
                           capture_output=True)
    print()
    print('| measure | old | new | new / old |')
    print('| --- | --- | --- | --- |')
    print(f'| batch, samples/s (as the command prints it) | {b_old[0]:.2f} | {b_new[0]:.1f} | '
          f'{b_new[0] / b_old[0]:.1f}x |')
    print(f'| batch, samples/s (the whole process) | {b_old[1]:.2f} | {b_new[1]:.1f} | '
          f'{b_new[1] / b_old[1]:.1f}x |')
    print(f'| formation run paper_outside, the run [s] | {med["old"][1]:.3f} | '
          f'{med["new"][1]:.3f} | {med["old"][1] / med["new"][1]:.1f}x faster |')
    print(f'| formation run paper_outside, the process [s] | {med["old"][0]:.2f} | '
          f'{med["new"][0]:.2f} | {med["old"][0] / med["new"][0]:.1f}x faster |')
    print(f'| {args.samples} starts of paper_inside at dt = 1e-3 [s] | | {b_new[3]:.1f} | '
          f'target < 120 |')
    print(f'| first formation run, compile counted [s] | {med["old"][0]:.2f} | '
          f'{cold_wall:.2f} | |')


if __name__ == '__main__':
    main()

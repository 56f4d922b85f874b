#!/usr/bin/env python3
"""Offline runner speed (the compiled engine, a batch of one): steps per second on a
scenario (default: the paper's outside one).

Usage: scripts/bench/bench_runner.py [SCENARIO] [--repeat N]
Prints steps/s of each repeat and the best; the ratio of the slowest to the fastest repeat
shows how steady the machine was during the run.
"""

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))

from formation_ros.core.engine import warm  # noqa: E402
from formation_ros.core.scenario import load_scenario  # noqa: E402
from formation_ros.paths import resolve_config  # noqa: E402
from formation_ros.runner import run_scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('scenario', nargs='?', default='paper_outside')
    ap.add_argument('--repeat', type=int, default=3)
    args = ap.parse_args()
    sc = load_scenario(resolve_config(args.scenario))
    warm(sc)            # the compile (or the cache load) is not part of the rate
    rates = []
    for i in range(args.repeat):
        t0 = time.perf_counter()
        run_scenario(sc)
        wall = time.perf_counter() - t0
        rates.append(sc.steps / wall)
        print(f'repeat {i + 1}: {sc.steps} steps, {len(sc.robots)} robots: '
              f'{rates[-1]:,.0f} steps/s')
    print(f'best {max(rates):,.0f} steps/s; slowest/fastest {min(rates) / max(rates):.2f}; '
          f'{max(rates) * sc.dt:.1f}x real time at dt = {sc.dt:g} s')


if __name__ == '__main__':
    main()

#!/usr/bin/env python3
"""The supervisor's switching logic per step, Python against compiled: SwitchingLogic.update
fed step by step with a recorded offline run of a scenario (default: twenty_four_followers
under lookahead, 12 s at dt 0.01), once with FORMATION_JIT=0 and once compiled, in one run.

Prints, for each path, the median, 99th percentile and max of a step and the steps that
designed (switch_to_ll events), each against the 100 Hz loop's 10 ms; the compiled path's
ratios to Python's. Both paths give the same events (checked here too).

Usage: scripts/bench/bench_supervisor.py [SCENARIO] [--strategy lookahead] [--dt 0.01]
       [--duration 12] [--budget 0.01] [--profile]
"""

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))

from formation_ros.core.events import SWITCH_TO_LL  # noqa: E402
from formation_ros.core.scenario import load_scenario  # noqa: E402
from formation_ros.core.switching import SwitchingLogic, switching_update  # noqa: E402
from formation_ros.paths import resolve_config  # noqa: E402
from formation_ros.runner import as_heard, run_scenario  # noqa: E402


def feed(logic, steps):
    """Every step's update time [s] and events."""
    times, events = [], []
    for t, poses, twists in steps:
        start = time.perf_counter()
        got = logic.update(t, poses, twists)
        times.append(time.perf_counter() - start)
        events.append([e.as_dict() for e in got])
    return times, events


def python_logic(sc):
    """SwitchingLogic as Python (built with FORMATION_JIT=0)."""
    os.environ['FORMATION_JIT'] = '0'
    try:
        return SwitchingLogic(sc)
    finally:
        del os.environ['FORMATION_JIT']


def percentile(xs, q):
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))]


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('scenario', nargs='?', default='twenty_four_followers')
    ap.add_argument('--strategy', default='lookahead')
    ap.add_argument('--dt', type=float, default=0.01)
    ap.add_argument('--duration', type=float, default=12.0)
    ap.add_argument('--budget', type=float, default=0.01, help='the loop period [s]')
    ap.add_argument('--profile', action='store_true',
                    help="cProfile the Python path's slowest design step (what dominates)")
    args = ap.parse_args()
    sc = load_scenario(resolve_config(args.scenario), [
        ('strategy', args.strategy), ('dt', args.dt), ('duration', args.duration)])
    t0 = time.perf_counter()
    run = run_scenario(sc, record_every=1, jit=True)
    print(f'{sc.name}: {len(sc.robots)} robots, strategy {sc.strategy}, {sc.steps} steps at '
          f'dt {sc.period:g} (offline run {time.perf_counter() - t0:.1f} s)')
    steps = list(as_heard(run['trajectory']))
    t0 = time.perf_counter()
    compiled = SwitchingLogic(sc, compile=True)     # a node only loads it cached
    built = time.perf_counter() - t0
    assert compiled.switching is not switching_update, 'not compiled (numba? FORMATION_JIT?)'
    print(f'compiled logic built (compile or cache load) in {built:.2f} s')
    python = python_logic(sc)
    result = {}
    for name, logic in (('compiled', compiled), ('python', python)):
        times, events = feed(logic, steps)
        result[name] = times, events
    assert result['compiled'][1] == result['python'][1], 'the paths differ'
    designs = [k for k, evs in enumerate(result['python'][1])
               if any(e['kind'] == SWITCH_TO_LL for e in evs)]
    ms = 1e3
    kinds = sorted({e['design'] for k in designs for e in result['python'][1][k]
                    if e['kind'] == SWITCH_TO_LL})
    print(f'{len(steps)} steps, {len(designs)} of them designed (switch_to_ll, {kinds})')
    for name in ('python', 'compiled'):
        times = result[name][0]
        d = [times[k] for k in designs] or [0.0]
        print(f'{name:>8}: median {statistics.median(times) * ms:.3f} ms, 99% '
              f'{percentile(times, 0.99) * ms:.3f} ms, max {max(times) * ms:.2f} ms; design '
              f'steps: median {statistics.median(d) * ms:.2f} ms, max {max(d) * ms:.2f} ms; '
              f'{sum(x > args.budget for x in times)} steps over {args.budget * ms:g} ms')
    tp, tc = result['python'][0], result['compiled'][0]
    ratio = sum(tp[k] for k in designs) / max(sum(tc[k] for k in designs), 1e-12)
    print(f'python / compiled: median step {statistics.median(tp) / statistics.median(tc):.1f}x,'
          f' the design steps together {ratio:.0f}x')
    for k in designs:
        who = [e['robot'] for e in result['python'][1][k] if e['kind'] == SWITCH_TO_LL]
        print(f'  t = {steps[k][0]:.2f} s {", ".join(who)}: python {tp[k] * ms:.1f} ms, compiled '
              f'{tc[k] * ms:.2f} ms ({tc[k] / args.budget:.2f} of the budget)')
    if args.profile and designs:
        k = max(designs, key=lambda k: tp[k])
        replay = SwitchingLogic(sc)             # compiled up to the step,
        for t, poses, twists in steps[:k]:
            replay.update(t, poses, twists)
        python = python_logic(sc)               # then as Python from its state
        for mine, theirs in zip(python.state, replay.state):
            mine[...] = theirs
        prof = cProfile.Profile()
        prof.enable()
        python.update(*steps[k])
        prof.disable()
        print(f'profile of the Python design step at t = {steps[k][0]:.2f} s:')
        pstats.Stats(prof).sort_stats('tottime').print_stats(12)


if __name__ == '__main__':
    main()

#!/usr/bin/env python3
"""The compiled engine under `perf`, its functions by name: a batch's starts of a scenario
run by ``simulate`` after /tmp/perf-<pid>.map is written for the engine's code, so
`perf report` names numba's functions instead of [JIT] addresses.

numba loads the cached engine as one object file; a function's address is its section's
place plus its offset: the place of a section read off a function the engine can look up
(its public ones), else from the sections' layout in order (MCJIT's), anchored where most
of those agree. Usage (condition (d) of docs/performance.md, 20 s runs at dt 1e-3):

  perf record -e cpu-clock -F 4000 -o perf.data \\
      python scripts/bench/perf_map.py config/twelve_followers.yaml --samples 2
  perf report -i perf.data --sort sym
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

from numba.core import codegen

OBJECTS = []
_set_compiled_object = codegen.CPUCodeLibrary._set_compiled_object


def _keep(self, value):
    OBJECTS.append((self, bytes(value)))
    return _set_compiled_object(self, value)


codegen.CPUCodeLibrary._set_compiled_object = _keep       # what the cache loads

REAL_BASE = {'robot_model': 'diff_drive', 'wheel_base': 4.0, 'wheel_speed_max': 20.0,
             'motor_time_constant': 0.1, 'accel_max': 20.0, 'alpha_max': 40.0,
             'pose_rate': 30.0, 'pose_latency': 0.05, 'pose_dropout': 0.02,
             'odom_noise': [0.02, 0.008726646259971648], 'command_delay': 0.02}


def _readelf(flag, path):
    return subprocess.run(['readelf', flag, '-W', path], capture_output=True, text=True,
                          check=True).stdout.splitlines()


def perf_map_lines(library, obj):
    """The map's lines (address size name) of one loaded library's object code."""
    with tempfile.NamedTemporaryFile(suffix='.o') as f:
        f.write(obj)
        f.flush()
        sections = {}
        for line in _readelf('-S', f.name):
            p = line.replace('[ ', '[').split()
            if len(p) > 8 and p[0][:1] == '[' and p[0][1:-1].isdigit() and 'AX' in p[7]:
                sections[int(p[0][1:-1])] = (int(p[5], 16), max(int(p[-1]), 1))
        functions = [(int(p[6]), int(p[1], 16), int(p[2]), p[7]) for p in
                     (line.split() for line in _readelf('-s', f.name))
                     if len(p) >= 8 and p[3] == 'FUNC' and p[6].isdigit()]
    place, at = {}, 0
    for idx in sorted(sections):
        size, align = sections[idx]
        at = (at + align - 1) // align * align
        place[idx] = at
        at += size
    # a section with a function the engine can look up is placed by it; the others by
    # the layout, from the place most anchors agree on
    anchored, votes = {}, {}
    for sec, value, _, name in functions:
        if sec in place:
            addr = library._codegen._engine.get_function_address(name)
            if addr:
                anchored[sec] = addr - value
                votes[addr - value - place[sec]] = votes.get(addr - value - place[sec], 0) + 1
    if not votes:
        return []
    base = max(votes, key=votes.get)
    return [f'{anchored.get(sec, base + place[sec]) + value:x} {size:x} {name}'
            for sec, value, size, name in functions if sec in place]

def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('config')
    ap.add_argument('--samples', type=int, default=2)
    ap.add_argument('--seed', type=int, default=102)
    ap.add_argument('--duration', type=float, default=20.0)
    ap.add_argument('--dt', type=float, default=0.001)
    ap.add_argument('--strategy', default='lookahead')
    args = ap.parse_args()
    from formation_ros.batch import batch_settings, iter_draws
    from formation_ros.core.engine import simulate
    from formation_ros.core.scenario import read_parameter_file, scenario_from_parameters
    flat = read_parameter_file(args.config)
    flat.update(REAL_BASE, duration=args.duration, dt=args.dt, strategy=args.strategy)
    sc = scenario_from_parameters(flat)
    cfg = batch_settings(args.config)
    draws = iter_draws(flat, args.seed, cfg['spread_xy'], cfg['spread_theta'])
    names = [rb.name for rb in sc.robots]
    starts = [[list(cand[f'{n}.pose']) for n in names]
              for cand, _ in (next(draws) for _ in range(args.samples))]
    simulate(sc, starts[:1], progress=False, jit=True, seeds=[sc.noise_seed])   # load it
    lines = [ln for lib, obj in OBJECTS for ln in perf_map_lines(lib, obj)]
    with open(f'/tmp/perf-{os.getpid()}.map', 'w') as f:
        f.write('\n'.join(lines) + '\n')
    print(f'{len(lines)} functions mapped', file=sys.stderr)
    t = time.perf_counter()
    simulate(sc, starts, progress=False, jit=True,
             seeds=[sc.noise_seed + k for k in range(len(starts))])
    print(f'{len(starts)} runs in {time.perf_counter() - t:.3f} s')


if __name__ == '__main__':
    main()

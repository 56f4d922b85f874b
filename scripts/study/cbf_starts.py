"""Which of a CBF batch's contacts began inside the barriers' unsafe set (docs/comparison.md).

The barrier certificates guarantee h = |p_i - p_j|^2 - r^2 >= 0 (p a projected point) only
from a start with h >= 0; the batch's starts need only be out of contact (> 2 D). For each
contact of ``samples.json`` this prints the start's smallest h, its time and the pair.
Usage: python scripts/study/cbf_starts.py RUN_DIR [RUN_DIR ...]
"""

import json
import math
import os
import sys

from formation_ros.core.cbf import barrier_radius, projected_point
from formation_ros.core.collision import robot_pairs
from formation_ros.core.scenario import load_scenario
from formation_ros.paths import resolve_config


def start_h(start, ref_pose, r, l_p):
    """The smallest barrier value over the start's pairs (reference included)."""
    poses = [ref_pose] + list(start.values())
    pts = [projected_point(p, l_p) for p in poses]
    return min(math.dist(a, b) ** 2 - r * r for a, b in robot_pairs(pts))


def main(dirs):
    for d in dirs:
        with open(os.path.join(d, 'samples.json'), encoding='utf-8') as f:
            doc = json.load(f)
        with open(os.path.join(d, 'summary.json'), encoding='utf-8') as f:
            summary = json.load(f)['summary']
        over = list(summary.get('overrides', {}).items()) + [('strategy', 'cbf')]
        sc = load_scenario(resolve_config(summary['scenario']), over)
        l_p = sc.cbf_projection
        r = barrier_radius(sc.D, sc.safety_margin, l_p)
        rows = doc['samples']
        starts = [start_h(s['starts'], sc.robots[0].pose, r, l_p) for s in rows]
        contacts = [(s, h) for s, h in zip(rows, starts) if s['contact']]
        unsafe = sum(h < 0 for h in starts)
        inside = sum(h < 0 for _, h in contacts)
        print(f'{d}: {len(rows)} starts, {unsafe} of them with h(0) < 0; '
              f'{len(contacts)} contacts, {inside} of them from such a start')
        for s, h in contacts:
            print(f"  sample {s['sample']}: h(0) = {h:.2f} m^2, closest "
                  f"{s['min_distance']:.3f} m ({s['closest_pair']}) at t = "
                  f"{s['min_distance_t']:.3f} s")


if __name__ == '__main__':
    main(sys.argv[1:])

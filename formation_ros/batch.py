"""`formation batch CONFIG --samples N --seed S`: many initial conditions, run in parallel
with the offline runner, tabulated and summarized.

Each sample moves every follower's initial pose uniformly within +-spread_xy (m) and
+-spread_theta (rad) of the scenario's; a draw the scenario's checks refuse (a start in
contact, outside R_bar, ...) is drawn again. The spreads come from the file's ``/batch:``
entry (``ros__parameters: {spread_xy: 3.0, spread_theta: 0.5}``) or the command line.
"""

import csv
import json
import os
import random
from concurrent.futures import ProcessPoolExecutor

import yaml

from .core.scenario import ScenarioError, read_parameter_file, scenario_from_parameters
from .runner import run_scenario

FORMATION_TOLERANCE = 0.05


def batch_settings(path):
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f)
    entry = doc.get('/batch', {}).get('ros__parameters', {}) if isinstance(doc, dict) else {}
    return {'spread_xy': float(entry.get('spread_xy', 3.0)),
            'spread_theta': float(entry.get('spread_theta', 0.5))}


def draw_samples(flat, n, seed, spread_xy, spread_theta, max_tries=1000):
    """n flat parameter sets with the followers' start poses drawn; returns (samples,
    refused draws)."""
    rng = random.Random(seed)
    followers = flat['robots'][1:]
    samples, refused = [], 0
    while len(samples) < n:
        for _ in range(max_tries):
            cand = dict(flat)
            for f in followers:
                x, y, th = flat[f'{f}.pose']
                cand[f'{f}.pose'] = [x + rng.uniform(-spread_xy, spread_xy),
                                     y + rng.uniform(-spread_xy, spread_xy),
                                     th + rng.uniform(-spread_theta, spread_theta)]
            try:
                scenario_from_parameters(cand)
                break
            except ScenarioError:
                refused += 1
        else:
            raise ScenarioError(f'spread_xy: no admissible start in {max_tries} draws; '
                                'make the spread smaller')
        samples.append(cand)
    return samples, refused


def run_sample(args):
    i, flat = args
    res = run_scenario(scenario_from_parameters(flat), record_every=10**9)
    m = res['metrics']
    fe = max(m['final_formation_error'].values())
    return {'sample': i, 'switches': m['switches'], 'unresolved': m['unresolved'],
            'min_distance': m['min_distance']['value'], 'closest_pair': m['min_distance']['pair'],
            'contact': m['physical_contact'],
            'max_range': max(m['max_distance_from_reference'].values()),
            'within_range': m['within_range'], 'final_formation_error': fe,
            'converged': fe < FORMATION_TOLERANCE,
            'starts': {f: flat[f'{f}.pose'] for f in flat['robots'][1:]}}


def run_batch(path, samples, seed, spread_xy=None, spread_theta=None, overrides=(), jobs=None):
    flat = read_parameter_file(path)
    for k, v in overrides:
        flat[k] = v
    scenario_from_parameters(flat)                          # the base must be valid
    cfg = batch_settings(path)
    spread_xy = cfg['spread_xy'] if spread_xy is None else spread_xy
    spread_theta = cfg['spread_theta'] if spread_theta is None else spread_theta
    draws, refused = draw_samples(flat, samples, seed, spread_xy, spread_theta)
    jobs = jobs or os.cpu_count() or 1
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        rows = list(pool.map(run_sample, enumerate(draws), chunksize=4))
    n = len(rows)
    summary = {
        'scenario': flat.get('scenario', os.path.basename(path)), 'samples': n, 'seed': seed,
        'spread_xy': spread_xy, 'spread_theta': spread_theta, 'dt': flat.get('dt'),
        'duration': flat.get('duration'), 'refused_draws': refused, 'jobs': jobs,
        'free_of_contact': sum(not r['contact'] for r in rows) / n,
        'inside_R_bar': sum(r['within_range'] for r in rows) / n,
        'converged': sum(r['converged'] for r in rows) / n,
        'mean_switches': sum(r['switches'] for r in rows) / n,
        'min_distance_min': min(r['min_distance'] for r in rows),
        'formation_tolerance': FORMATION_TOLERANCE,
    }
    return rows, summary


def write_batch(rows, summary, out):
    os.makedirs(out, exist_ok=True)
    keys = [k for k in rows[0] if k != 'starts']
    with open(os.path.join(out, 'samples.csv'), 'w', newline='', encoding='utf-8') as f:
        w = csv.DictWriter(f, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    with open(os.path.join(out, 'summary.json'), 'w', encoding='utf-8') as f:
        json.dump({'summary': summary, 'samples': rows}, f, indent=1)
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.hist([r['min_distance'] for r in rows], bins=40, color='C0')
    ax.axvline(2 * 2.25, color='r', label='2D (contact)')
    ax.axvline(2 * 3.25, color='orange', ls='--', label='2(D+d)')
    ax.set_xlabel('closest approach of any pair in a run [m]')
    ax.set_ylabel('runs')
    ax.set_title(f"{summary['scenario']}: {summary['samples']} starts, seed {summary['seed']}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(out, 'min_distance_histogram.png'), dpi=110)
    plt.close(fig)


def format_summary(s):
    return '\n'.join([
        f"{s['scenario']}: {s['samples']} samples (seed {s['seed']}, "
        f"spread +-{s['spread_xy']:g} m,"
        f" +-{s['spread_theta']:g} rad; {s['refused_draws']} draws refused), dt = {s['dt']:g} s, "
        f"{s['duration']:g} s",
        f"  free of physical contact: {100 * s['free_of_contact']:.1f}%",
        f"  inside R_bar (Theorem 1): {100 * s['inside_R_bar']:.1f}%",
        f"  converged (|z_e| < {s['formation_tolerance']:g} m at the end): "
        f"{100 * s['converged']:.1f}%",
        f"  switches per run: {s['mean_switches']:.2f}; closest approach over all runs: "
        f"{s['min_distance_min']:.3f}",
    ])



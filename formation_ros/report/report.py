"""`formation report RUN_OR_BAG`: the collision table, the verdict and the figures."""

import json
import os
from pathlib import Path

from . import plots
from .metrics import (LIMIT_KEYS, command_gap_check, communication_check, compute_metrics,
                      limits_check, verdict)
from .table import format_collision_table


def load_run(path):
    """A run from an offline JSON (formation run --json) or a bag / run folder."""
    p = Path(path)
    if p.is_file() and p.suffix == '.json':
        with open(p, encoding='utf-8') as f:
            run = json.load(f)
        run['source'] = 'offline runner'
        return run
    from ..bag.reader import read_bag
    run = read_bag(p)
    run['metrics'] = compute_metrics(run['parameters'], run['trajectory'], run['events'])
    run['source'] = f"bag {run['bag']}"
    return run


def offline_baseline(params):
    """The offline runner on the same scenario: what the run would be without faults."""
    from ..core.scenario import scenario_from_parameters
    from ..runner import run_scenario
    return run_scenario(scenario_from_parameters(dict(params)))


def default_output(path):
    p = Path(path)
    if p.is_file():
        return p.with_name(p.stem + '_report')
    return p / 'report' if (p / 'bag').exists() else p.with_name(p.name + '_report')


def make_report(path, out=None):
    """Write table.txt, verdict, report.md and the PNG figures; returns (out, text)."""
    run = load_run(path)
    out = Path(out or default_output(path))
    os.makedirs(out, exist_ok=True)
    params, traj, events = run['parameters'], run['trajectory'], run['events']
    name = params.get('scenario', 'run')
    table = format_collision_table(events, f'Collision information ({name}; {run["source"]})')
    checks = verdict(params, run['metrics'], traj)
    gap = command_gap_check(params, run.get('command_gaps', {}))
    if gap is not None:
        checks.append(gap)
    if run.get('relay_gaps'):
        checks.append(communication_check(run, offline_baseline(params)))
    if any(params.get(k, 0) > 0 for k in LIMIT_KEYS):
        checks.append(limits_check(run, offline_baseline(dict(params, **{
            k: 0.0 for k in LIMIT_KEYS}))))
    lines = [table, '', 'Verdict']
    lines += [f'  {status:4}  {check}: {why}' for check, status, why in checks]
    text = '\n'.join(lines)
    figs = {'snapshot.png': 'motion snapshot (Figs. 7/9)',
            'rl_distance.png': 'distance from the reference in the r-l directions (Figs. 8/10)',
            'pair_distances.png': 'every pairwise distance against 2D and 2(D+d)',
            'modes.png': 'mode of each robot over time, safety-layer interventions'}
    plots.snapshot(out / 'snapshot.png', params, traj, events, name)
    plots.rl_distances(out / 'rl_distance.png', params, traj, name)
    plots.pair_distances(out / 'pair_distances.png', params, traj, name)
    plots.modes(out / 'modes.png', traj, name, events)
    (out / 'report.txt').write_text(text + '\n')
    md = [f'# Report: {name}', '', f'Source: {run["source"]}', '', '```', text, '```', '']
    md += [f'![{v}]({k})' for k, v in figs.items()]
    (out / 'report.md').write_text('\n'.join(md) + '\n')
    with open(out / 'metrics.json', 'w', encoding='utf-8') as f:
        json.dump({'metrics': run['metrics'], 'verdict': checks}, f, indent=1)
    return out, text


def verdicts_side_by_side(paths):
    """The verdict of several runs (bags, run folders or run JSON) as one table: a row per
    check, a column per run, headed by its strategy; then each run's numbers."""
    runs = [load_run(p) for p in paths]
    checks = [verdict(r['parameters'], r['metrics'], r['trajectory']) for r in runs]
    heads = [f"{r['parameters'].get('strategy', 'paper')}" for r in runs]
    width = max(len(c) for c, _, _ in checks[0]) + 2
    lines = ['Verdict'.ljust(width + 2) + ''.join(f'{h:<12}' for h in heads)]
    for k, (check, _, _) in enumerate(checks[0]):
        lines.append(f'  {check:<{width}}' + ''.join(f'{c[k][1]:<12}' for c in checks))
    for head, path, cs in zip(heads, paths, checks):
        lines += ['', f'{head}: {path}']
        lines += [f'  {status:4}  {check}: {why}' for check, status, why in cs]
    return '\n'.join(lines)

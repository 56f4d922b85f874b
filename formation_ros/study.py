"""A Monte-Carlo study: batches over scenarios x strategies x conditions, one table.

A study file (``config/safety_study.yaml``) names the scenarios with their sample counts, the
strategies, the conditions (parameter overrides: the exact model, a disturbed one) and one
seed, so every strategy meets the very same starts (a draw does not depend on the strategy).
``formation study FILE`` runs each batch (formation batch), keeps each one's folder, and
writes ``study.json``, ``study.md`` (the table of docs/safety.md) and a figure per scenario
(the closest approach and the time to converge of each strategy, side by side).
"""

import hashlib
import json
import math
import os
import time

from . import atomic
from .batch import batch_settings, format_batch_summary, quantile, run_batch, write_batch
from .core.engine import core_digest
from .core.scenario import (ScenarioError, read_parameter_file, read_yaml_file,
                            scenario_from_parameters)
from .paths import resolve_config

COLUMNS = (
    ('contacts', 'contacts', '{:d}'),
    ('contact_rate_upper_95', 'contact rate < (95%)', '{:.1e}'),
    ('min_distance_min', 'closest approach [m]', '{:.3f}'),
    ('inside_R_bar', 'inside R_bar', '{:.2%}'),
    ('converged', 'converged', '{:.2%}'),
    ('time_to_converge_median', 'in formation from, median [s]', '{:.2f}'),
    ('time_to_converge_p95', '95% [s]', '{:.2f}'),
    ('deadlocked', 'deadlocked', '{:.2%}'),
    ('mean_switches', 'switches', '{:.2f}'),
    ('mean_filtered_s', 'safety layer acting [s]', '{:.2f}'),
    ('mean_fallbacks', 'fallback designs', '{:.2f}'),
    ('mean_control_effort', 'control effort [m^2/s]', '{:.0f}'),
    ('runs_with_reference_yield', 'reference yielded in', '{:.1%}'),
    ('mean_reference_yield_time', 'reference yielding [s/run]', '{:.2f}'),
    ('mean_peak_speed', 'peak speed [m/s]', '{:.1f}'),
    ('us_per_step', 'compute per step [us]', '{:.1f}'),
)


def read_study(path):
    """The study file's settings, checked whole before any batch runs: its keys and their
    types, and every batch it names (each scenario file, with each condition and strategy,
    is a valid scenario). Raises ScenarioError naming the key."""
    doc = read_yaml_file(path, 'a study file (study: seed, dt, scenarios, ...)')
    st = doc.get('study') if isinstance(doc, dict) else None
    if not isinstance(st, dict):
        raise ScenarioError(f'{path}: expected a mapping with a study: entry')
    for key, kind, what in (('seed', int, 'an integer'), ('scenarios', dict, 'a mapping'),
                            ('strategies', list, 'a list'), ('conditions', dict, 'a mapping'),
                            ('dt', float, 'a number [s]'), ('duration', float, 'a number [s]')):
        value = st.get(key)
        ok = isinstance(value, kind) and not isinstance(value, bool)
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            st[key] = value = float(value)      # duration: 4 is 4 s, as ROS 2 reads it
            ok = True
        if not ok:
            raise ScenarioError(f'{path}: study.{key}: expected {what}, got {value!r}')
        if kind is float and not (math.isfinite(value) and value > 0):
            raise ScenarioError(f'{path}: study.{key}: expected a positive number, got '
                                f'{value!r}')
        if kind in (dict, list) and not value:
            raise ScenarioError(f'{path}: study.{key}: empty; a study needs at least one '
                                '(0 batches would run)')
    for name, n in st['scenarios'].items():
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ScenarioError(f'{path}: study.scenarios.{name}: expected a sample count '
                                f'>= 1, got {n!r}')
    # starts per batch where a strategy, or a strategy under a condition, differs:
    # samples: {lookahead: {paper_outside: 2000}, lookahead/d: {paper_outside: 10000}}
    samples = st.setdefault('samples', {})
    if not isinstance(samples, dict):
        raise ScenarioError(f'{path}: study.samples: expected a mapping of <strategy> or '
                            f'<strategy>/<condition> to sample counts, got {samples!r}')
    for key, counts in samples.items():
        strategy, _, condition = str(key).partition('/')
        if strategy not in st['strategies'] or condition and condition not in st['conditions']:
            raise ScenarioError(f'{path}: study.samples.{key}: expected <strategy> or '
                                '<strategy>/<condition> of the study\'s strategies '
                                f'({", ".join(st["strategies"])}) and conditions '
                                f'({", ".join(st["conditions"])})')
        if not isinstance(counts, dict):
            raise ScenarioError(f'{path}: study.samples.{key}: expected a mapping of '
                                f'scenario to sample count, got {counts!r}')
        for name, n in counts.items():
            if name not in st['scenarios']:
                raise ScenarioError(f'{path}: study.samples.{key}.{name}: not a scenario of '
                                    f'the study ({", ".join(st["scenarios"])})')
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ScenarioError(f'{path}: study.samples.{key}.{name}: expected a sample '
                                    f'count >= 1, got {n!r}')
    for k, strategy in enumerate(st['strategies']):
        if not isinstance(strategy, str):
            raise ScenarioError(f'{path}: study.strategies[{k}]: expected a strategy name, '
                                f'got {strategy!r}')
    for name, extra in st['conditions'].items():
        if extra is None:
            st['conditions'][name] = {}
        elif not isinstance(extra, dict):
            raise ScenarioError(f'{path}: study.conditions.{name}: expected a mapping of '
                                f'parameter overrides ({name}: {{}} for none), got {extra!r}')
    # every batch, checked now: a typo in the last strategy found before the first batch runs
    for scenario in st['scenarios']:
        try:
            scenario_path = resolve_config(scenario)
        except OSError as exc:
            raise ScenarioError(f'{path}: study.scenarios.{scenario}: {exc}') from None
        flat = read_parameter_file(scenario_path)
        batch_settings(scenario_path)
        for condition, extra in st['conditions'].items():
            for strategy in st['strategies']:
                over = dict(flat, **batch_overrides(st, strategy, extra))
                try:
                    scenario_from_parameters(over)
                except ScenarioError as exc:
                    raise ScenarioError(
                        f'{path}: the batch {scenario}, {condition}, {strategy}: {exc}') \
                        from None
    return st


def batch_samples(st, scenario, condition, strategy):
    """The starts of one batch: study.samples' <strategy>/<condition>, else <strategy>, else
    study.scenarios' count. The starts are the seed's first ones: every batch of a scenario
    shares its first starts with every other."""
    for key in (f'{strategy}/{condition}', strategy):
        if scenario in st['samples'].get(key, {}):
            return st['samples'][key][scenario]
    return st['scenarios'][scenario]


def batch_overrides(st, strategy, extra):
    """The parameters a batch of the study sets on its scenario."""
    return dict([('dt', st['dt']), ('duration', st['duration']), ('strategy', strategy)],
                **(extra or {}))


def run_study(path, out, jobs=None, scheduler=None, only=None, resume=False):
    """Every batch of the study file ``path``; returns the list of summaries. ``only``: run
    the batches of these strategies and take the others' from their folders in ``out``
    (after a change that leaves those strategies as they were). ``resume``: take a batch
    from its folder where one of the same seed, starts and parameters finished there (a
    study cut short goes on where it stopped)."""
    st = read_study(path)
    results = []
    for scenario in st['scenarios']:
        for condition, extra in st['conditions'].items():
            for strategy in st['strategies']:
                samples = batch_samples(st, scenario, condition, strategy)
                folder = os.path.join(out, f'{scenario}-{condition}-{strategy}')
                if only and strategy not in only:
                    results.append(load_batch(folder))
                    continue
                over = list(batch_overrides(st, strategy, extra).items())
                config = resolve_config(scenario)
                file_hash, code = sha256_of(config), core_digest()
                done = resume and finished_batch(folder, st['seed'], samples, over, file_hash,
                                                 code)
                if done:
                    results.append(done)
                    print(f'[{condition}, {strategy}] {scenario}: reused from {folder}',
                          flush=True)
                    continue
                t0 = time.perf_counter()
                rows, summary = run_batch(config, samples, st['seed'], overrides=over,
                                          jobs=jobs, scheduler=scheduler)
                wall = time.perf_counter() - t0
                steps = samples * round(st['duration'] / st['dt'])
                summary.update(condition=condition, config_sha256=file_hash, core_digest=code,
                               mean_filtered_s=summary['mean_filtered_steps'] * summary['dt'],
                               wall_seconds=wall,
                               # wall time of a step of one run, on every worker together
                               us_per_step=1e6 * wall * summary['workers'] / steps)
                write_batch(rows, summary, folder)
                print(f'[{condition}, {strategy}] ' + format_batch_summary(summary), flush=True)
                results.append(study_result(summary, folder, rows))
        study_figure([r for r in results if r['summary']['scenario'] == scenario], out)
    with atomic.Staged() as staged:
        staged.write_text(os.path.join(out, 'study.md'),
                          study_table([r['summary'] for r in results]) + '\n' +
                          settling_table(results))
        staged.write_json(os.path.join(out, 'study.json'),
                          {'study': st, 'summaries': [r['summary'] for r in results]},
                          indent=1)
    return [r['summary'] for r in results]


def sha256_of(path):
    """The SHA-256 of a file's bytes (a scenario file, so a batch knows what it ran)."""
    with open(path, 'rb') as f:
        return hashlib.sha256(f.read()).hexdigest()


def finished_batch(folder, seed, samples, overrides, file_hash, code):
    """The batch in ``folder`` (load_batch) if it is whole and of this seed, these starts,
    these overrides, this scenario file (its hash: the poses and spreads the starts are
    drawn from) and this core (``code``: engine.core_digest, the code every run is of);
    else None."""
    try:
        done = load_batch(folder)
    except ScenarioError:
        return None
    s = done['summary']
    same = (not s.get('partial') and s.get('seed') == seed
            and s.get('requested_samples') == samples == s.get('samples')
            and s.get('config_sha256') == file_hash and s.get('core_digest') == code
            and s.get('overrides') == json.loads(json.dumps(dict(overrides))))
    return done if same else None


def load_batch(folder):
    """A batch a previous study wrote: its summary and rows."""
    try:
        with open(os.path.join(folder, 'summary.json'), encoding='utf-8') as f:
            summary = json.load(f)['summary']
        with open(os.path.join(folder, 'samples.json'), encoding='utf-8') as f:
            rows = json.load(f)['samples']
    except (OSError, ValueError, KeyError) as exc:
        raise ScenarioError(f'{folder}: no batch to reuse ({exc}); run it (drop --only)') \
            from None
    return study_result(summary, folder, rows)


def study_result(summary, folder, rows):
    """A batch of the study: its summary, folder and what the figures need of its rows."""
    return {'summary': summary, 'folder': folder, 'rows': [
        {k: r[k] for k in ('sample', 'min_distance', 'time_to_converge')} for r in rows]}


def settling_rows(results, baseline='cbf'):
    """Time in formation compared on the same starts, per scenario and condition: for each
    strategy over the starts every strategy ran (a batch's starts are the seed's first), (1)
    over all of them, a run that never settles counted as the run's length, and (2) over
    the starts where both it and the ``baseline`` strategy settle, its times and the
    baseline's there (the issue "as fast as the fastest" compares the default with the CBF
    so; without the baseline in the study, the starts where every strategy settles).
    Returns dicts (scenario, condition, strategy, starts, settled, all_median, all_p95,
    both, both_median, both_p95, base_median, base_p95)."""
    groups = {}
    for r in results:
        s = r['summary']
        groups.setdefault((s['scenario'], s['condition']), []).append(r)
    out = []
    for (scenario, condition), batch in groups.items():
        n = min(len(r['rows']) for r in batch)
        times = []
        for r in batch:
            by = {row['sample']: row['time_to_converge'] for row in r['rows']}
            times.append([by.get(i) for i in range(n)])
        names = [r['summary']['strategy'] for r in batch]
        base = times[names.index(baseline)] if baseline in names else None
        every = [i for i in range(n) if all(t[i] is not None for t in times)]
        for r, t in zip(batch, times):
            length = r['summary']['duration']
            padded = sorted(length if x is None else x for x in t)
            both = every if base is None else [i for i in range(n) if t[i] is not None and
                                               base[i] is not None]
            mine = sorted(t[i] for i in both)
            theirs = sorted((base or t)[i] for i in both)
            out.append({'scenario': scenario, 'condition': condition,
                        'strategy': r['summary']['strategy'], 'starts': n,
                        'settled': sum(x is not None for x in t),
                        'all_median': quantile(padded, 0.5), 'all_p95': quantile(padded, 0.95),
                        'both': len(both), 'both_median': quantile(mine, 0.5),
                        'both_p95': quantile(mine, 0.95),
                        'base_median': quantile(theirs, 0.5) if base else None,
                        'base_p95': quantile(theirs, 0.95) if base else None})
    return out


def settling_table(results, baseline='cbf'):
    """The markdown table of settling_rows."""
    pair = any(r['summary']['strategy'] == baseline for r in results)
    where = f'starts it and {baseline} settle' if pair else 'starts every strategy settles'
    lines = ['| scenario | condition | strategy | starts | settled | in formation from, all '
             f'starts (unsettled = run length): median / 95% [s] | {where} | there: median / '
             '95% [s] |' + (f' {baseline} there [s] |' if pair else ''),
             '|---|---|---|---|---|---|---|---|' + ('---|' if pair else '')]

    def cell(a, b):
        return '-' if a is None else f'{a:.2f} / {b:.2f}'
    for r in settling_rows(results, baseline):
        lines.append(f"| {r['scenario']} | {r['condition']} | {r['strategy']} | {r['starts']} "
                     f"| {r['settled']} | {cell(r['all_median'], r['all_p95'])} | {r['both']} "
                     f"| {cell(r['both_median'], r['both_p95'])} |" +
                     (f" {cell(r['base_median'], r['base_p95'])} |" if pair else ''))
    return '\n'.join(lines) + '\n'


def study_table(summaries):
    """The markdown table of the study, a row per batch."""
    head = ['scenario', 'condition', 'strategy', 'starts'] + [c[1] for c in COLUMNS]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for s in summaries:
        cells = [s['scenario'], s['condition'], s['strategy'], str(s['samples'])]
        for key, _, fmt in COLUMNS:
            v = s.get(key)
            cells.append('-' if v is None else fmt.format(v))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def study_figure(results, out):
    """The closest approach and the time to converge of each batch of one scenario."""
    if not results:
        return
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    s0 = results[0]['summary']
    D, d = s0['D'], s0['d']
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for r in results:
        s = r['summary']
        label = f"{s['strategy']}, {s['condition']} ({len(r['rows'])} starts)"
        a1.hist([x['min_distance'] for x in r['rows']], bins=60, histtype='step', lw=1.4,
                label=label)
        # the share of all starts in formation by t: its rise is how soon, its top how many
        # (a run that never settles never counts), the strategies side by side on one axis
        times = sorted(x['time_to_converge'] for x in r['rows']
                       if x['time_to_converge'] is not None)
        n = max(len(r['rows']), 1)
        a2.step([0.0] + times + [s['duration']],
                [0.0] + [(k + 1) / n for k in range(len(times))] + [len(times) / n],
                where='post', lw=1.4, label=f"{label}: {100 * s['converged']:.1f}% converge")
    a1.axvline(2 * D, color='r', label='2D (contact)')
    a1.axvline(2 * (D + d), color='orange', ls='--', label='2(D+d)')
    a1.set_xlabel('closest approach of any pair in a run [m]')
    a1.set_ylabel('runs')
    a1.set_yscale('log')
    a2.set_xlabel('t [s]')
    a2.set_ylabel('share of the starts in formation from t on')
    a2.set_ylim(0.0, 1.02)
    a1.legend(fontsize=7)
    a2.legend(fontsize=7)
    fig.suptitle(f"{s0['scenario']}: seed {s0['seed']}, dt = {s0['dt']:g} s, "
                 f"{s0['duration']:g} s")
    fig.tight_layout()
    atomic.savefig(fig, os.path.join(out, f"{s0['scenario']}.png"), dpi=110)
    plt.close(fig)

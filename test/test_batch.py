"""The batch: the same rows whatever runs it (a local cluster, or a scheduler and two workers
started as processes of their own, as on other machines), quiet when not on a terminal, and
its confidence bound."""

import json
import math
import os
import socket
import subprocess
import sys
import time

import pytest

from formation_ros.batch import contact_rate_bound, run_batch

from support import ROOT, config_path

BIN = os.path.dirname(sys.executable)
OVER = [('dt', 0.002), ('duration', 6.0)]


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture(scope='module')
def local():
    return run_batch(config_path('paper_inside'), 24, 5, overrides=OVER, jobs=2, chunk=5,
                     progress=False)


@pytest.mark.slow
def test_a_scheduler_and_two_worker_processes_give_the_local_rows(local, tmp_path):
    port = free_port()
    addr = f'tcp://127.0.0.1:{port}'
    env = dict(os.environ, PYTHONPATH=ROOT)
    logs = [open(tmp_path / f'{n}.log', 'w') for n in ('scheduler', 'worker1', 'worker2')]
    procs = [subprocess.Popen([os.path.join(BIN, 'dask'), 'scheduler', '--host', '127.0.0.1',
                               '--port', str(port), '--no-dashboard'], env=env,
                              stdout=logs[0], stderr=subprocess.STDOUT)]
    try:
        for log in logs[1:]:
            procs.append(subprocess.Popen(
                [os.path.join(BIN, 'dask'), 'worker', addr, '--nthreads', '1',
                 '--no-dashboard', '--host', '127.0.0.1'], env=env, stdout=log,
                stderr=subprocess.STDOUT))
        from distributed import Client
        deadline = time.monotonic() + 60
        with Client(addr, timeout='60s') as client:
            while len(client.scheduler_info()['workers']) < 2:
                assert time.monotonic() < deadline, 'the two workers did not join'
                time.sleep(0.2)
        rows, summary = run_batch(config_path('paper_inside'), 24, 5, overrides=OVER,
                                  scheduler=addr, chunk=3, progress=False)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            p.wait(timeout=30)
        for log in logs:
            log.close()
    assert summary['workers'] == 2 and summary['scheduler'] == addr
    assert json.dumps(rows) == json.dumps(local[0])       # every row, to the last bit
    for key in ('free_of_contact', 'converged', 'mean_switches', 'min_distance_min'):
        assert summary[key] == local[1][key]


@pytest.mark.slow
def test_the_batch_prints_no_progress_bar_when_not_on_a_terminal(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'formation_ros.cli', 'batch',
                          config_path('paper_inside'), '--samples', '6', '--dt', '0.005',
                          '--set', 'duration=3.0', '--jobs', '1', '--out', str(tmp_path)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert 'run/s' not in out.stderr and '%|' not in out.stderr
    assert 'free of physical contact' in out.stdout


def test_contact_rate_bound():
    # 0 in n: 1 - 0.05^(1/n) (the 'rule of three' ~ 3/n)
    assert contact_rate_bound(0, 30000) == pytest.approx(1 - 0.05 ** (1 / 30000), rel=1e-9)
    assert contact_rate_bound(0, 30000) < 1e-4
    # 10 in 400: the Clopper-Pearson bound is where seeing <= 10 has probability 5%
    bound = contact_rate_bound(10, 400)

    def cdf(p):
        return sum(math.comb(400, k) * p ** k * (1 - p) ** (400 - k) for k in range(11))
    assert cdf(bound) == pytest.approx(0.05, abs=1e-9)
    assert 0.04 < bound < 0.043


@pytest.mark.slow
def test_a_study_meets_every_strategy_with_the_same_starts(tmp_path):
    """formation study: one batch per (scenario, condition, strategy), the same draws for
    each strategy, one table row per batch; a bad study file is named."""
    from formation_ros.core.scenario import ScenarioError
    from formation_ros.study import read_study, run_study
    path = tmp_path / 'study.yaml'
    path.write_text('study:\n  seed: 11\n  dt: 0.01\n  duration: 1.0\n'
                    '  strategies: [paper, lookahead]\n'
                    '  conditions: {exact: {}, late: {command_delay: 0.02}}\n'
                    '  scenarios: {paper_inside: 3}\n')
    summaries = run_study(str(path), str(tmp_path / 'out'), jobs=1)
    assert [(s['condition'], s['strategy']) for s in summaries] == [
        ('exact', 'paper'), ('exact', 'lookahead'), ('late', 'paper'), ('late', 'lookahead')]
    starts = [json.load(open(tmp_path / 'out' / f'paper_inside-exact-{s}' / 'samples.json'))
              ['samples'] for s in ('paper', 'lookahead')]
    assert [r['starts'] for r in starts[0]] == [r['starts'] for r in starts[1]]
    table, settling = (tmp_path / 'out' / 'study.md').read_text().split('\n\n')
    table, settling = table.splitlines(), settling.splitlines()
    assert len(table) == 2 + 4 and '| paper_inside | late | lookahead | 3 |' in table[-1]
    assert len(settling) == 2 + 4 and settling[-1].startswith(
        '| paper_inside | late | lookahead | 3 |')
    assert (tmp_path / 'out' / 'paper_inside.png').exists()
    path.write_text('study:\n  seed: 1\n  dt: 0.01\n  duration: 1.0\n  strategies: [paper]\n'
                    '  conditions: {exact: {}}\n  scenarios: {paper_inside: 0}\n')
    with pytest.raises(ScenarioError, match='study.scenarios.paper_inside'):
        read_study(str(path))


def test_a_study_cut_short_resumes_with_the_batches_it_finished(tmp_path, monkeypatch):
    """formation study --resume: a batch whose folder holds it whole (same seed, starts,
    parameters, scenario file and core code) is read back, not run; a partial or damaged
    one, or one of another seed, count, condition or code, runs again."""
    from formation_ros import study
    path = tmp_path / 'study.yaml'
    path.write_text('study:\n  seed: 12\n  dt: 0.01\n  duration: 1.0\n'
                    '  strategies: [paper, lookahead]\n'
                    '  conditions: {exact: {}}\n  scenarios: {paper_inside: 2}\n')
    out = tmp_path / 'out'
    first = study.run_study(str(path), str(out), jobs=1)
    whole = out / 'paper_inside-exact-paper' / 'summary.json'
    cut = out / 'paper_inside-exact-lookahead' / 'summary.json'
    doc = json.loads(cut.read_text())
    doc['summary']['partial'] = True
    cut.write_text(json.dumps(doc))
    ran = []
    real = study.run_batch
    monkeypatch.setattr(study, 'run_batch', lambda *a, **k: ran.append(
        dict(k['overrides'])['strategy']) or real(*a, **k))
    again = study.run_study(str(path), str(out), jobs=1, resume=True)
    timing = ('wall_seconds', 'us_per_step')
    assert ran == ['lookahead'] and [{k: v for k, v in s.items() if k not in timing}
                                     for s in again] == [
        {k: v for k, v in s.items() if k not in timing} for s in first]
    for change in (('paper_inside: 2', 'paper_inside: 3'), ('seed: 12', 'seed: 13'),
                   ('{exact: {}}', '{exact: {command_delay: 0.02}}')):
        path.write_text(path.read_text().replace(*change))
        ran.clear()
        study.run_study(str(path), str(out), jobs=1, resume=True)
        assert ran == ['paper', 'lookahead'], change
    assert json.loads(whole.read_text())['summary']['samples'] == 3
    (out / 'paper_inside-exact-paper' / 'samples.json').unlink()      # damaged: run again
    ran.clear()
    study.run_study(str(path), str(out), jobs=1, resume=True)
    assert ran == ['paper']
    monkeypatch.setattr(study, 'core_digest', lambda: 'another core')   # the code changed
    ran.clear()
    study.run_study(str(path), str(out), jobs=1, resume=True)
    assert ran == ['paper', 'lookahead']


def test_a_sample_of_a_batch_runs_alone_as_the_batch_ran_it(local, tmp_path, capsys):
    """`formation run <batch folder> --sample I` runs sample I's start with its noise: the
    same closest approach, settling and final errors as the batch's row I; a folder
    without --sample, a sample out of range, --sample without a batch are one line each."""
    from formation_ros import cli
    from formation_ros.batch import write_batch
    rows, summary = local
    folder = tmp_path / 'batch'
    write_batch(rows, summary, str(folder))
    for i in (0, 7, 23):
        out = tmp_path / f's{i}.json'
        assert cli.main(['run', str(folder), '--sample', str(i), '--json', str(out)]) == 0
        m = json.loads(out.read_text())['metrics']
        row = rows[i]
        assert m['min_distance']['value'] == row['min_distance']
        assert m['time_to_converge'] == row['time_to_converge']
        assert max(m['final_formation_error'].values()) == row['final_formation_error']
        start = json.loads(out.read_text())['parameters']
        assert {n: start[f'{n}.pose'] for n in row['starts']} == row['starts']
    capsys.readouterr()
    for argv, words in ((['run', str(folder)], 'give --sample I'),
                        (['run', str(folder), '--sample', '24'], 'expected a sample of'),
                        (['run', 'paper_inside', '--sample', '1'], 'is not a batch folder')):
        assert cli.main(argv) != 0
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


def test_settling_is_compared_on_the_same_starts_two_ways():
    """A strategy that never settles a start counts it as the run's length over all starts,
    and the starts where it and the CBF settle are compared alone, with the CBF's times
    there: the CBF's hard starts do not drop out of its own median, nor a third strategy's
    unsettled starts out of the pair's."""
    from formation_ros.study import settling_rows, settling_table

    def batch(strategy, times):
        return {'summary': {'scenario': 's', 'condition': 'exact', 'strategy': strategy,
                            'duration': 20.0},
                'rows': [{'sample': i, 'time_to_converge': t} for i, t in enumerate(times)]}
    three = [batch('cbf', [2.0, None, 3.0, None, 4.0]),
             batch('guarded', [3.0, 5.0, 4.0, 6.0, 5.0, 1.0]),
             batch('paper', [None, None, 9.0, None, 9.0])]
    cbf, guarded, paper = settling_rows(three)
    assert (cbf['starts'], cbf['settled'], cbf['both']) == (5, 3, 3)
    assert (cbf['all_median'], cbf['all_p95']) == (4.0, 20.0)      # 2, 3, 4, 20, 20
    assert (cbf['both_median'], cbf['both_p95']) == (3.0, 4.0)
    assert (guarded['starts'], guarded['settled']) == (5, 5)     # its sixth start: not shared
    assert (guarded['all_median'], guarded['all_p95']) == (5.0, 6.0)
    assert (guarded['both_median'], guarded['both_p95']) == (4.0, 5.0)    # 3, 4, 5
    assert (guarded['base_median'], guarded['base_p95']) == (3.0, 4.0)    # cbf's 2, 3, 4
    assert (paper['both'], paper['both_median'], paper['base_median']) == (2, 9.0, 3.0)
    assert '| s | exact | guarded | 5 | 5 | 5.00 / 6.00 | 3 | 4.00 / 5.00 | 3.00 / 4.00 |' in (
        settling_table(three))
    # without the CBF: the starts where every strategy settles (2 and 4)
    guarded, paper = settling_rows(three[1:])
    assert (guarded['both'], guarded['both_median'], guarded['base_median']) == (2, 4.0, None)

"""The report of a run or a bag: read as its validated Scenario, the same checks for
`formation report` and `formation verdict`, no silent compile of the engine, and words that
fit the run's strategy."""

import json
import re

import numpy as np
import pytest
import yaml

from formation_ros import cli, runner
from formation_ros.core import engine
from formation_ros.core.scenario import load_scenario, scenario_from_parameters
from formation_ros.report import report
from formation_ros.report.table import format_collision_table

from support import config_path

CHECK = re.compile(r'^  (PASS|FAIL|INFO)  ([^:]+):')


def offline_json(tmp_path, capsys, name, *sets, dt='1e-3', duration='1'):
    path = tmp_path / f'{name}.json'
    argv = ['run', 'paper_outside', '--dt', dt, '--duration', duration, '--json', str(path)]
    for s in sets:
        argv += ['--set', s]
    assert cli.main(argv) == 0
    return path, capsys.readouterr()


def checks(text):
    return [m.group(2) for m in map(CHECK.match, text.splitlines()) if m]


def test_a_run_json_is_read_as_its_validated_scenario(tmp_path, capsys):
    path, _ = offline_json(tmp_path, capsys, 'paper')
    run = json.loads(path.read_text())
    params = run['parameters']
    assert params['strategy'] == 'paper'
    assert params['safety_filter'] == 'none'        # stored resolved, never 'auto'
    assert report.load_run(path)['sc'] == scenario_from_parameters(params)
    # without a strategy the run is the Scenario's default, not a default of the report's
    del params['strategy'], params['safety_filter']
    path.write_text(json.dumps(run))
    assert report.load_run(path)['sc'].strategy == 'lookahead'
    assert report.verdicts_side_by_side([path]).splitlines()[0].split()[1] == 'lookahead'


def write_bag(folder, params):
    """A bag with nothing but the recorder's scenario message."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from formation_ros.bag.writer import BagWriter
    from formation_ros.wire import qos
    from formation_ros.wire.topics import SCENARIO_TOPIC
    bag = BagWriter(folder)
    conn = bag.connection(SCENARIO_TOPIC, 'std_msgs/msg/String', qos.LATCHED)
    text = yaml.safe_dump({'/**': {'ros__parameters': params}})
    bag.write(conn, 1, serialize_message(String(data=text)))
    bag.close()
    return folder


@pytest.mark.parametrize('D, words', [(-1.0, 'D: must be > 0'),
                                      (2.25, 'no step at which every robot')])
def test_a_bag_whose_parameters_do_not_validate_is_one_line(tmp_path, capsys, D, words):
    sc = load_scenario(config_path('paper_outside'))
    params = {k: list(v) if isinstance(v, tuple) else v for k, v in sc.params.items()}
    bag = write_bag(tmp_path / 'bag', dict(params, D=D))       # and no odometry
    for argv in (['report', str(bag)], ['verdict', str(bag)]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert 'Traceback' not in err and len(err.splitlines()) == 1, err
        assert str(bag) in err and words in err


def test_report_and_verdict_print_the_same_checks(tmp_path, capsys):
    path, _ = offline_json(tmp_path, capsys, 'limited', 'v_max=3.0')
    run = json.loads(path.read_text())
    # what a bag adds: a follower that missed relays, a robot whose commands stopped
    run['relay_gaps'] = {'follower1': {'steps': 1000, 'steps_missing_a_relay': 40},
                         'follower2': {'steps': 1000, 'steps_missing_a_relay': 0}}
    run['command_gaps'] = {'follower2': [0.8, 0.2]}
    path.write_text(json.dumps(run))
    assert cli.main(['report', str(path), '--out', str(tmp_path / 'report')]) == 0
    from_report = checks(capsys.readouterr().out)
    assert cli.main(['verdict', str(path)]) == 0
    out = capsys.readouterr().out
    from_verdict = checks(out.split('\n\n', 1)[1])          # the run's own rows
    assert from_report == from_verdict
    for check in ('run complete', 'actuator limits', 'communication', 'command gaps'):
        assert check in from_report
        assert re.search(rf'^  {check} +INFO|^  {check} +PASS|^  {check} +FAIL', out, re.M)


@pytest.mark.slow           # a report of a recorded run, 5 s
def test_a_report_never_compiles_the_engine_silently(tmp_path, capsys, monkeypatch):
    """A run with actuator limits gets a comparison without them, the scenario re-run
    offline: with nothing compiled and a work above the engine's own Python budget, the
    report runs it as Python (and says it re-runs); it never prints 'compiling' unsaid."""
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path / 'empty-cache'))
    monkeypatch.setattr(engine, '_COMPILED', None)
    steps = engine.PYTHON_FIRST_RUN_MAX // 3 + 1000             # three robots
    monkeypatch.setenv('FORMATION_JIT', '0')
    path, _ = offline_json(tmp_path, capsys, 'long', 'v_max=3.0', dt='1e-4',
                           duration=f'{steps * 1e-4:.4f}')
    monkeypatch.delenv('FORMATION_JIT')
    assert scenario_from_parameters(json.loads(path.read_text())['parameters']).steps * 3 \
        > engine.PYTHON_FIRST_RUN_MAX
    assert cli.main(['report', str(path), '--out', str(tmp_path / 'r')]) == 0
    err = capsys.readouterr().err
    assert 'compiling the engine' not in err, err
    assert 'the comparison without limits re-runs paper_outside offline' in err
    assert 'as Python' in err
    assert engine._COMPILED is None


def test_a_report_that_must_compile_says_so_first(tmp_path, capsys, monkeypatch):
    path, _ = offline_json(tmp_path, capsys, 'limited', 'v_max=3.0')
    done = json.loads(path.read_text())
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path / 'empty-cache'))
    monkeypatch.setattr(report, 'BASELINE_PYTHON_MAX', 0)
    calls = []

    def engine_run(sc, jit=None, **kw):       # what the engine would print, without the wait
        calls.append(jit)
        if jit is not False:
            print('formation: compiling the engine (once, ...)', file=report.sys.stderr)
        return done
    monkeypatch.setattr(runner, 'run_scenario', engine_run)
    assert cli.main(['report', str(path), '--out', str(tmp_path / 'r')]) == 0
    err = capsys.readouterr().err.splitlines()
    assert calls == [None]
    said = [i for i, line in enumerate(err) if 'compiling the engine first' in line]
    compiled = [i for i, line in enumerate(err) if line.startswith('formation: compiling')]
    assert said and compiled and said[0] < compiled[0]


def pairs_inside(sc, trajectory):
    """Recorded steps at which some pair is within 2(D+d), counted here afresh."""
    poses = np.array([trajectory['robots'][n] for n in trajectory['robots']])[:, :, :2]
    close = [np.linalg.norm(poses[i] - poses[j], axis=1) <= 2 * (sc.D + sc.d)
             for i in range(len(poses)) for j in range(i + 1, len(poses))]
    return int(np.any(close, axis=0).sum()), poses.shape[1]


def test_a_cbf_run_says_nobody_switches_and_how_often_pairs_were_close(tmp_path, capsys):
    path, printed = offline_json(tmp_path, capsys, 'cbf', 'strategy=cbf', duration='2')
    run = json.loads(path.read_text())
    sc = scenario_from_parameters(run['parameters'])
    k, n = pairs_inside(sc, run['trajectory'])
    assert k > 0                        # the pairs came within 2(D+d): a switch elsewhere
    for text in (printed.out, report.make_report(path, tmp_path / 'r')[1]):
        assert 'no collision detected' not in text
        assert 'strategy cbf: nobody switches to l-l' in text
        assert f'at {k} of {n} recorded steps' in text
        assert 'l-l is triggered' not in text
    assert 'switches to l-l: none (strategy cbf' in printed.out


@pytest.mark.parametrize('strategy', ['paper', 'lookahead'])
def test_a_switching_run_without_a_switch_detected_no_collision(strategy):
    sc = load_scenario(config_path('paper_outside'), [('strategy', strategy)])
    assert format_collision_table([], 'x', sc, (0, 10)).endswith('(no collision detected)')
    assert format_collision_table([], 'x').endswith('(no collision detected)')


def test_a_run_where_the_reference_yields_says_for_whom_and_how_long(tmp_path, capsys):
    """Acceleration limits, from a start where follower 2 cannot keep clear of the
    reference alone (test_graph.py's 'lookahead-yield'): the report says the reference gave
    way, for whom and for how long; a run where it never did says nothing of it."""
    sets = ('strategy=lookahead', 'accel_max=20.0', 'alpha_max=40.0',
            'follower1.pose=[7.765,-5.408,1.220]',
            'follower2.pose=[8.713,-0.830,2.108]')
    path, _ = offline_json(tmp_path, capsys, 'yield', *sets, dt='0.002', duration='3')
    kinds = [e['kind'] for e in json.loads(path.read_text())['events']]
    assert 'reference_yield' in kinds
    text = report.make_report(path, tmp_path / 'r')[1]
    assert re.search(r'the reference slowed \d+ times for follower2, \d+\.\d\d s in all', text)
    plain, _ = offline_json(tmp_path, capsys, 'plain', dt='0.002', duration='1')
    assert 'the reference slowed' not in report.make_report(plain, tmp_path / 'p')[1]


def test_a_run_that_does_not_converge_says_why_follower_by_follower():
    """Cut short at 1 s, paper_outside has not converged: ``unsettled`` names every follower
    out of its tolerance with its |z_e| and the last event about it (the events of the
    run), the verdict's line carries it, and a converged run's block is empty."""
    sc = load_scenario(config_path('paper_outside'), [('dt', 0.002), ('duration', 1.0)])
    res = runner.run_scenario(sc, jit=False)
    m = res['metrics']
    assert not m['converged'] and m['unsettled']
    tol = max(m['final_formation_error'].values())
    for name, u in m['unsettled'].items():
        assert u['error'] == m['final_formation_error'][name] and u['error'] <= tol
        mine = [e for e in res['events'] if e['robot'] == name]
        assert u['last_event'] == (None if not mine else {
            'kind': mine[-1]['kind'], 't': mine[-1]['t'], 'other': mine[-1]['other'] or ''})
    from formation_ros.report.metrics import verdict
    line = dict((c, w) for c, _, w in verdict(sc, m, res['trajectory']))
    assert 'out of formation at the end: ' + next(iter(m['unsettled'])) in line[
        'formation converged']
    done = runner.run_scenario(load_scenario(config_path('paper_inside'),
                                             [('dt', 0.002), ('duration', 5.0)]), jit=False)
    assert done['metrics']['converged'] and done['metrics']['unsettled'] == {}


def test_the_why_of_a_run_in_a_line():
    from formation_ros.core.metrics import unsettled_words
    assert unsettled_words({}) == ''
    assert unsettled_words({
        'follower4': {'error': 4.2, 'stuck': True,
                      'last_event': {'kind': 'stalled', 't': 14.2, 'other': 'follower6'}},
        'follower5': {'error': 0.31, 'stuck': False, 'last_event': None}}) == (
        'follower4 4.20 m off, stuck: stalled (follower6) at 14.20 s; '
        'follower5 0.31 m off: no event')

"""Misuse gets one line and no wrong result (issue "Hardening"): files, numbers as ROS 2
reads them, Theorem 1 at load, steps and sizes, Ctrl-C, make-scenario, two graphs on one
domain."""

import fcntl
import math
import os
import shutil
import subprocess
import tempfile

import pytest

from formation_ros import cli
from formation_ros.core import engine
from formation_ros.core.scenario import ScenarioError, load_scenario, read_parameter_file
from formation_ros.graph import Graph
from formation_ros.nodes.sim import EXIT_ANOTHER_GRAPH

from support import config_path
from ros_helpers import fresh_domain

OUTSIDE = config_path('paper_outside')


def one_line_error(capsys, argv):
    rc = cli.main(argv)
    err = capsys.readouterr().err.strip()
    assert rc == 2 and 'Traceback' not in err and len(err.splitlines()) == 1, err
    return err


def body(text):
    return '/**:\n  ros__parameters:\n' + text


@pytest.mark.parametrize('name, content, words', [
    ('bad.yaml', body('    robots: [reference\n'), 'line 4'),
    ('tab.yaml', body('\trobots: [reference]\n'), 'tab in the indentation'),
    ('five.yaml', '/**:\n  ros__parameters: 5\n', 'expected a mapping of parameters'),
    ('list.yaml', '- 1\n- 2\n', 'expected a ROS 2 parameter file'),
    ('one.yaml', body('    robots: [reference]\n'), 'at least one follower'),
    ('str.yaml', body('    robots: reference\n'), 'expected a list of names'),
])
def test_a_bad_file_gets_one_line_naming_it(tmp_path, capsys, name, content, words):
    path = tmp_path / name
    path.write_text(content)
    err = one_line_error(capsys, ['run', str(path)])
    assert str(path) in err and words in err


def test_binary_directory_and_missing_files_get_one_line(tmp_path, capsys):
    (tmp_path / 'bin.yaml').write_bytes(bytes(range(256)))
    assert 'not text' in one_line_error(capsys, ['run', str(tmp_path / 'bin.yaml')])
    (tmp_path / 'dir.yaml').mkdir()
    assert 'is a directory' in one_line_error(capsys, ['run', str(tmp_path / 'dir.yaml')])
    assert 'no such file' in one_line_error(capsys, ['run', str(tmp_path / 'nope.yaml')])


def test_numbers_are_read_as_ros2_reads_them(tmp_path):
    text = open(OUTSIDE, encoding='utf-8').read().replace('dt: 0.0001', 'dt: 1e-3')
    path = tmp_path / 'exp.yaml'
    path.write_text(text)
    assert read_parameter_file(str(path))['dt'] == 1e-3
    assert load_scenario(OUTSIDE, [cli.parse_override('dt=1e-3')]).dt == 1e-3
    assert load_scenario(OUTSIDE, [cli.parse_override('T_r=15E-1')]).T_r == 1.5
    assert cli.parse_override('scenario=1e3x')[1] == '1e3x'       # not a number: a string


def test_a_formation_outside_R_bar_is_refused_with_the_bound():
    with pytest.raises(ScenarioError, match=r'follower1.clearance.*28.28.*R_bar = 25'):
        load_scenario(OUTSIDE, [('follower1.clearance', [20.0, 20.0])])
    # P_x within l_13^d + D = 25.25 of the reference, or 8.49 + l_23^d + D = 25.74
    with pytest.raises(ScenarioError, match=r'l_desired.*P_x.*25.25 from the reference'):
        load_scenario(OUTSIDE, [('l_desired', [23.0, 15.0])])
    load_scenario(OUTSIDE, [('l_desired', [22.0, 15.0])])           # 24.25: inside


@pytest.mark.parametrize('dt, words', [(1.0, 'fewer than 10 steps'),
                                       (0.1, "cross the check's margin")])
def test_a_step_at_which_results_mean_nothing_is_refused(dt, words):
    with pytest.raises(ScenarioError, match=words):
        load_scenario(OUTSIDE, [('dt', dt)])


def test_a_run_too_large_for_memory_is_refused_before_it_starts(capsys):
    err = one_line_error(capsys, ['run', OUTSIDE, '--duration', '1e9'])
    assert 'duration' in err and 'GiB' in err


def test_ctrl_c_keeps_what_was_computed(monkeypatch):
    """A KeyboardInterrupt after the third segment of a long run: the result is of the
    steps done, and says where it was cut."""
    sc = load_scenario(OUTSIDE, [('dt', 1e-3), ('duration', 30.0)])
    real = engine.kernel(jit=False)       # the cut is simulate's; as Python: no compile
    calls = []

    def interrupted(*args):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*args)
    monkeypatch.setattr(engine, 'kernel', lambda work, jit: interrupted)
    res = engine.simulate(sc, [[list(rb.pose) for rb in sc.robots]], record_every=10,
                          progress=True)[0]
    cut = res['metrics']['cut_short']
    segment = (sc.steps + 1) // 100
    assert cut == pytest.approx((3 * segment - 1) * sc.dt)
    assert res['trajectory']['t'][-1] <= cut
    assert all(math.isfinite(v) for v in res['metrics']['final_formation_error'].values())


def test_make_scenario_says_when_it_cannot_make_one(capsys, monkeypatch, tmp_path):
    from formation_ros import scenarios
    assert 'at least 1' in one_line_error(capsys, ['make-scenario', '0',
                                                   str(tmp_path / 'x.yaml')])
    seen = []

    def contact(sc, starts, **kw):
        seen.append(sc)
        return [{'metrics': {'physical_contact': len(seen) < 3, 'within_range': True,
                             'min_distance': {'pair': 'a-b', 'value': 0.1, 't': 1.0}}}]
    monkeypatch.setattr(engine, 'simulate', contact)
    doc, seed, _ = scenarios.checked_formation_scenario(3, seed=5, attempts=5)
    assert seed == 7 and len(seen) == 3              # the first two draws touched
    seen.clear()
    with pytest.raises(ScenarioError, match='no admissible scenario.*seed 6: physical'):
        scenarios.checked_formation_scenario(3, seed=5, attempts=2)


@pytest.mark.slow
def test_a_second_graph_on_the_domain_is_refused():
    """Two graphs of one scenario on one ROS domain: their sims see each other (two
    publishers of /clock and of the odometry, two nodes of each name) and both stop
    with EXIT_ANOTHER_GRAPH instead of mixing their messages."""
    domain = fresh_domain()
    over = [('dt', 0.002), ('duration', 4.0)]
    with Graph(OUTSIDE, over, domain, executor='single') as a, \
            Graph(OUTSIDE, over, domain, executor='single') as b:
        for _ in range(200):
            a.spin_for(0.02)
            b.spin_for(0.02)
            if a.sim.finished and b.sim.finished:
                break
        assert a.sim.exit_code == b.sim.exit_code == EXIT_ANOTHER_GRAPH
        assert a.sim.k < a.sim.steps and b.sim.k < b.sim.steps


@pytest.mark.slow
def test_run_graph_takes_a_domain_no_other_run_holds(tmp_path):
    """scripts/free_domain.sh (run_graph.sh sources it): 42 held by another run -> 43; a
    domain the user set is kept, and locked: held by another run, it is said held."""
    script = os.path.join(os.path.dirname(__file__), '..', 'scripts', 'free_domain.sh')
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}
    env['TMPDIR'] = str(tmp_path)
    show = f'source {script}; echo $ROS_DOMAIN_ID'
    with open(tmp_path / 'formation_ros-domain-42.lock', 'w') as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        got = subprocess.run(['bash', '-c', show], env=env, capture_output=True, text=True)
        assert got.stdout.split() == ['43']
    got = subprocess.run(['bash', '-c', show], env=env, capture_output=True, text=True)
    assert got.stdout.split() == ['42']                                 # free again
    show_held = f'source {script}; echo $ROS_DOMAIN_ID $FORMATION_DOMAIN_HELD'
    got = subprocess.run(['bash', '-c', show_held], env={**env, 'ROS_DOMAIN_ID': '7'},
                         capture_output=True, text=True)
    assert got.stdout.split() == ['7', '0']
    # a domain the user set that another run holds: kept, and said held (run_graph.sh refuses)
    with open(tmp_path / 'formation_ros-domain-7.lock', 'w') as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        got = subprocess.run(['bash', '-c', show_held], env={**env, 'ROS_DOMAIN_ID': '7'},
                             capture_output=True, text=True)
        assert got.stdout.split() == ['7', '1']
    # another user's lock file (root's, 0644): usable for the lock (read), not said held
    # unless it is
    if os.geteuid() == 0 and shutil.which('setpriv'):
        shared = tempfile.mkdtemp(prefix='formation-locks-')     # others may enter /tmp/...
        try:
            os.chmod(shared, 0o755)
            lock = os.path.join(shared, 'formation_ros-domain-7.lock')
            open(lock, 'w').close()
            as_nobody = ['setpriv', '--reuid', '65534', '--regid', '65534', '--clear-groups',
                         'bash', '-c', show_held]
            env_n = {**env, 'ROS_DOMAIN_ID': '7', 'TMPDIR': shared}
            got = subprocess.run(as_nobody, env=env_n, capture_output=True, text=True)
            assert got.stdout.split() == ['7', '0'] and not got.stderr, got.stderr
            with open(lock) as held:
                fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
                got = subprocess.run(as_nobody, env=env_n, capture_output=True, text=True)
                assert got.stdout.split() == ['7', '1'], got.stderr
        finally:
            shutil.rmtree(shared)


@pytest.mark.slow           # outside_run compiles the engine on a cold cache
def test_a_run_cut_short_says_so_in_its_verdict(outside_run):
    from formation_ros.core.scenario import scenario_from_parameters
    from formation_ros.report.metrics import verdict
    params = scenario_from_parameters(outside_run['parameters'])
    traj = outside_run['trajectory']
    whole = verdict(params, outside_run['metrics'], traj)
    assert whole[0][:2] == ('run complete', 'PASS')
    k = len(traj['t']) // 3
    cut = {'t': traj['t'][:k], 'robots': {n: p[:k] for n, p in traj['robots'].items()},
           'mode': {n: m[:k] for n, m in traj['mode'].items()}}
    check, state, why = verdict(params, outside_run['metrics'], cut)[0]
    assert (check, state) == ('run complete', 'FAIL') and 'run cut short at t = ' in why
    cut_metrics = dict(outside_run['metrics'], cut_short=2.5)     # Ctrl-C in formation run
    assert 'run cut short at t = 2.5 s' in verdict(params, cut_metrics, traj)[0][2]

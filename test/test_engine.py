"""The compiled engine against the scalar runner it replaced, and against itself as Python.

``data/runner_oracle.json`` holds the events and metrics of 340 runs of the runner of commit
c453f3a (the engine before the step pipeline; ``data/make_runner_oracle.py`` says how it was
made): paper_inside and paper_outside (fixed and automatic P_x), actuator limits, a short
communication range (lost input, unresolved collisions) and six followers.
"""

import json
import math
import os
import pathlib
import sys

import numpy as np
import pytest

from formation_ros.core import engine, step
from formation_ros.core.scenario import (ScenarioError, read_parameter_file,
                                         scenario_from_parameters)

from support import DATA, config_path

TOL = 1e-9


def oracle_cases():
    with open(os.path.join(DATA, 'runner_oracle.json'), encoding='utf-8') as f:
        return json.load(f)['cases']


def close(a, b, path=''):
    """Equal structures: numbers to TOL, everything else exactly; returns the first path
    that differs, or None."""
    if isinstance(a, dict):
        if set(a) != set(b):
            return f'{path} keys {sorted(set(a) ^ set(b))}'
        for k in a:
            bad = close(a[k], b[k], f'{path}.{k}')
            if bad:
                return bad
        return None
    if isinstance(a, (list, tuple)):
        if len(a) != len(b):
            return f'{path} length {len(a)} against {len(b)}'
        for i, (x, y) in enumerate(zip(a, b)):
            bad = close(x, y, f'{path}[{i}]')
            if bad:
                return bad
        return None
    if isinstance(a, float) and not isinstance(b, bool) and isinstance(b, (int, float)):
        if math.isinf(a) or math.isinf(b):
            return None if a == b else f'{path}: {a} against {b}'
        return None if abs(a - b) <= TOL * max(1.0, abs(b)) else f'{path}: {a!r} against {b!r}'
    return None if a == b else f'{path}: {a!r} against {b!r}'


MERGED_KINDS = ('limited', 'saturated', 'singular', 'filtered', 'filter_stop')


def same_events_but_merged(got, want, path):
    """``got`` is ``want`` with some episodes merged into the one before them: the oracle's
    runner began an episode again after a gap of one step, where the engine now keeps it
    through gaps of up to EPISODE_GAP (core/follower.py). So an oracle event may be missing
    only if it is of a kind that merges and its robot had one of that kind before; every
    other event agrees, in order, and the engine has no other. (The oracle does not say when
    an episode ended: the gap's length is tested below, a command that leaves its limits for
    moments.)"""
    j, seen = 0, set()
    for k, w in enumerate(want):
        key = (w['kind'], w.get('robot'))
        if j < len(got) and close(got[j], w) is None:
            j += 1
        elif w['kind'] not in MERGED_KINDS or key not in seen:
            return f'{path}[{k}]: {w!r} not in the engine\'s (next: {got[j:j + 1]!r})'
        seen.add(key)
    if j < len(got):
        return f'{path}: the engine has {len(got) - j} more, first {got[j]!r}'
    return None


@pytest.mark.slow
@pytest.mark.parametrize('case', oracle_cases(), ids=lambda c: c['name'])
def test_engine_equals_the_scalar_runner_per_sample(case):
    flat = read_parameter_file(config_path(case['config']))
    flat.update(case['overrides'])
    flat['strategy'] = 'paper'          # the oracle is the paper's method (before lookahead)
    if case['name'] == 'short_range':
        # R_bar = 14 with Table 2's fixed P_x (17.05 from the reference): Theorem 1 cannot
        # hold, and the scenario checks now refuse it at load (issue "Hardening")
        with pytest.raises(ScenarioError, match='Theorem 1'):
            scenario_from_parameters(flat)
        return
    sc = scenario_from_parameters(flat)
    names = [rb.name for rb in sc.robots]
    starts = [[s['starts'][f'{n}.pose'] if f'{n}.pose' in s['starts'] else list(
        sc.robot(n).pose) for n in names] for s in case['samples']]
    got = engine.simulate(sc, starts)
    bad = []
    # where the oracle's runner left eq. (19) for its fallback (|sin(gamma2 - gamma1)| below
    # singular_threshold) the engine now keeps the paper's law while its command is within
    # the bounds (issue "Hardening"): those runs may differ, and they are few
    # the runs agree up to the oracle's first 'singular' episode (12 of the 340): its events
    # before it are the engine's first ones
    fell_back = [i for i, w in enumerate(case['samples']) if w['metrics']['singular_steps']]
    for i, (res, want) in enumerate(zip(got, case['samples'])):
        # the oracle's events predate the phase's own T_r (the scenario's, in paper mode)
        events = [{k: v for k, v in e.items() if k != 'T_r'} for e in res['event_dicts']]
        assert all(e['T_r'] in (None, sc.T_r) for e in res['event_dicts'])
        if i in fell_back:
            kinds = [e['kind'] for e in want['events']]
            until = want['events'][kinds.index('singular')]['t'] if 'singular' in kinds \
                else -math.inf
            diff = same_events_but_merged([e for e in events if e['t'] < until],
                                          [e for e in want['events'] if e['t'] < until],
                                          'events before the fallback')
        else:
            metrics = {k: v for k, v in res['metrics'].items() if k in want['metrics']}
            diff = same_events_but_merged(events, want['events'], 'events') or close(
                metrics, want['metrics'], 'metrics')
        if diff:
            bad.append(f'sample {i}: {diff}')
    assert not bad, f"{len(bad)} of {len(got)} samples differ; first: {bad[:3]}"


@pytest.mark.slow
@pytest.mark.parametrize('config, over', [
    ('paper_inside', {'dt': 0.01, 'duration': 3.0}),
    # automatic P_x, actuator limits, a short range (lost input): the other branches
    ('paper_outside', {'dt': 0.01, 'duration': 4.0, 'target_design': 'auto', 'v_max': 8.0,
                       'accel_max': 30.0, 'R_bar': 14.0, 'input_timeout': 0.05}),
    # the designed strategy: rollouts, the speed barrier, noise (hashed integers), a delay,
    # the robust attractor
    ('paper_outside', {'dt': 0.002, 'duration': 4.0, 'strategy': 'lookahead',
                       'odom_noise': [0.02, 0.0087], 'command_delay': 0.02,
                       'attractor': 'robust'}),
    ('six_followers', {'dt': 0.005, 'duration': 4.0, 'strategy': 'lookahead'}),
    ('six_followers', {'dt': 0.005, 'duration': 4.0, 'strategy': 'cbf'}),
    # a differential drive with a motor lag, wheel and acceleration limits, both barriers
    ('paper_outside', {'dt': 0.002, 'duration': 3.0, 'strategy': 'lookahead',
                       'robot_model': 'diff_drive', 'wheel_base': 4.0, 'wheel_speed_max': 20.0,
                       'motor_time_constant': 0.1, 'accel_max': 20.0, 'alpha_max': 40.0}),
    ('paper_inside', {'dt': 0.005, 'duration': 3.0, 'strategy': 'cbf',
                      'robot_model': 'diff_drive', 'wheel_base': 4.0, 'motor_time_constant': 0.1}),
])
def test_compiled_equals_the_same_functions_run_as_python(config, over):
    sc = scenario_from_parameters(dict(read_parameter_file(config_path(config)), **over))
    starts = [[list(rb.pose) for rb in sc.robots]]
    compiled = engine.simulate(sc, starts, record_every=1, jit=True)[0]
    assert engine.kernel(jit=True) is not step.run_samples      # it did compile
    python = engine.simulate(sc, starts, record_every=1, jit=False)[0]
    assert compiled['event_dicts'] == python['event_dicts']
    assert compiled['metrics'] == python['metrics']
    for name in compiled['trajectory']['robots']:
        np.testing.assert_array_equal(compiled['trajectory']['robots'][name],
                                      python['trajectory']['robots'][name])


@pytest.mark.slow
def test_the_engine_keeps_its_own_cache_whatever_numba_cache_dir_says(monkeypatch):
    import numba
    monkeypatch.setenv('NUMBA_CACHE_DIR', '/tmp/somewhere_else')
    engine.kernel(jit=True)
    assert numba.config.CACHE_DIR == engine.cache_dir()


def test_every_copy_of_the_core_compiles_into_one_folder_of_its_text(monkeypatch, tmp_path):
    """The checkout and the installed copy (setup.sh compiles with it) load each other's
    compiled functions: numba's own locator would key the folder by the source's path."""
    import shutil
    numba = pytest.importorskip('numba')
    from numba.core import caching
    from formation_ros.core import switching
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path))
    monkeypatch.setattr(numba.config, 'CACHE_DIR', engine.cache_dir())
    locator = engine._core_cache_locator(caching)
    fn = switching.switching_update
    here = locator.from_function(fn, switching.__file__)
    assert here.get_cache_path() == os.path.join(engine.cache_dir(), engine.CORE_CACHE)
    assert engine.compiled_cached(fn) is False
    tag = f'py{sys.version_info[0]}{sys.version_info[1]}'
    (pathlib.Path(here.get_cache_path()) / f'switching.switching_update-1.{tag}.nbi').touch()
    assert engine.compiled_cached(fn) is True
    copy = tmp_path / 'copy' / 'switching.py'              # another copy's file: its own
    copy.parent.mkdir()                                   # engine registers its locator
    shutil.copy(switching.__file__, copy)
    assert locator.from_function(fn, str(copy)) is None
    default = caching.UserProvidedCacheLocator.from_function(fn, str(copy))
    assert default.get_cache_path() != here.get_cache_path()


def test_without_numba_the_engine_runs_as_python_and_says_so(monkeypatch, capsys):
    monkeypatch.setattr(engine, '_COMPILED', None)
    monkeypatch.setattr(engine, '_NO_NUMBA_SAID', False)
    monkeypatch.setitem(sys.modules, 'numba', None)          # import numba fails
    assert engine.kernel(work=10**9) is step.run_samples
    assert 'numba is not installed' in capsys.readouterr().err


def test_a_small_first_run_is_left_to_python_until_the_engine_is_cached(monkeypatch, tmp_path):
    monkeypatch.setattr(engine, '_COMPILED', None)
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path))     # nothing compiled there
    assert engine.kernel(work=engine.PYTHON_FIRST_RUN_MAX) is step.run_samples


def test_old_compiled_engines_are_pruned_but_the_last_used(monkeypatch, tmp_path):
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path))
    for i in range(5):
        old = tmp_path / f'numba-old{i}'
        old.mkdir()
        os.utime(old, (1000 + i, 1000 + i))
    engine.prune_caches(keep=3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['numba-old2', 'numba-old3',
                                                          'numba-old4']


def test_more_events_than_rows_runs_again_with_room_for_all():
    sc = scenario_from_parameters(dict(read_parameter_file(config_path('paper_outside')),
                                       dt=0.005, duration=6.0))
    start = [list(rb.pose) for rb in sc.robots]
    apart = [list(p) for p in start]
    apart[2] = [apart[2][0], apart[2][1] - 20.0, apart[2][2]]    # follower 2 far: no switch
    starts = [start, apart, start]
    roomy = engine.simulate(sc, starts)
    counts = [len(r['event_dicts']) for r in roomy]
    assert counts[0] > 2 and counts[1] < counts[0] - 1
    # the samples with more events than rows run again, the other is kept
    for rows in (1, counts[0] - 1):
        tight = engine.simulate(sc, starts, event_rows=rows)
        assert [r['event_dicts'] for r in tight] == [r['event_dicts'] for r in roomy]
        assert [r['metrics'] for r in tight] == [r['metrics'] for r in roomy]


def test_a_command_that_leaves_its_limits_for_moments_is_one_limited_episode():
    from formation_ros.core.follower import OK, EPISODE_GAP, ControllerMonitor, FollowerCommand
    mon = ControllerMonitor('follower1', ['leader', 'follower1'])
    dt = 0.001
    kinds = []
    for k in range(400):
        t = k * dt
        # at the limits every other step until 0.1 s, then from 0.15 s past the gap, again
        on = (k < 100 and k % 2 == 0) or k >= 100 + int(1.5 * EPISODE_GAP / dt)
        kinds += [(e.kind, round(e.t, 6)) for e in mon.update(
            t, FollowerCommand(1.0, 0.0, 'vr', OK, limited=on))]
    assert kinds == [('limited', 0.0), ('limited', round((100 + int(1.5 * EPISODE_GAP / dt))
                                                         * dt, 6))]


def test_odometry_noise_at_the_limits_gives_episodes_not_one_event_a_step():
    # before EPISODE_GAP: ~13,000 'limited' events a run of six followers on (b) with noise
    sc = scenario_from_parameters(dict(
        read_parameter_file(config_path('six_followers')), dt=0.002, duration=6.0,
        strategy='lookahead', accel_max=20.0, alpha_max=40.0, odom_noise=[0.02, 0.0087]))
    res = engine.simulate(sc, [[list(rb.pose) for rb in sc.robots]])[0]
    limited = [e for e in res['event_dicts'] if e['kind'] == 'limited']
    assert res['metrics']['limited_steps'] > 500
    assert 0 < len(limited) < 60

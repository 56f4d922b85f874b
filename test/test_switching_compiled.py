"""The supervisor's switching logic compiled (SwitchingLogic where numba is) against the same
switching_update as Python: the same events and the same state, bit for bit, over a run's
steps that include lookahead designs."""

import sys

import numpy as np
import pytest

from formation_ros.core import switching
from formation_ros.core.scenario import load_scenario
from formation_ros.core.switching import SwitchingLogic, switching_update
from formation_ros.runner import as_heard, run_scenario

from support import config_path

numba = pytest.importorskip('numba')


@pytest.mark.slow           # designs in Python, 2-5 s; compiles on a cold cache (~40 s)
@pytest.mark.parametrize('over', [
    [],
    [('accel_max', 20.0), ('alpha_max', 40.0)],
], ids=['lookahead', 'limits'])
def test_compiled_switching_equals_the_same_function_run_as_python(over, monkeypatch):
    """paper_outside under lookahead, fed step by step with an offline run's poses."""
    sc = load_scenario(config_path('paper_outside'),
                       [('strategy', 'lookahead'), ('dt', 0.01), ('duration', 4.0)] + over)
    traj = run_scenario(sc, record_every=1)['trajectory']
    monkeypatch.setenv('FORMATION_JIT', '0')
    python = SwitchingLogic(sc)
    monkeypatch.delenv('FORMATION_JIT')
    compiled = SwitchingLogic(sc, compile=True)
    assert python.switching is switching_update
    # the compiled path is taken, and it is switching_update itself, compiled
    assert isinstance(compiled.switching, numba.core.dispatcher.Dispatcher)
    assert compiled.switching.py_func is switching_update and compiled.switching.signatures
    designs = []
    for t, poses, twists in as_heard(traj):
        got, want = compiled.update(t, poses, twists), python.update(t, poses, twists)
        assert [e.as_dict() for e in got] == [e.as_dict() for e in want], t
        for field in python.state._fields:
            np.testing.assert_array_equal(getattr(compiled.state, field),
                                          getattr(python.state, field), err_msg=field)
        assert compiled.modes == python.modes
        designs += [e.design for e in got if e.kind == switching.SWITCH_TO_LL]
    assert designs and set(designs) == {'lookahead'}


def test_the_logic_stays_python_until_it_is_cached(monkeypatch, tmp_path, capsys):
    """No compile at a node's start: with nothing cached the logic runs as Python, silent
    under 'paper' (no design), and under 'lookahead' one line says so and how to compile
    it; so it does without numba, whatever the strategy."""
    monkeypatch.setenv('FORMATION_CACHE', str(tmp_path))
    paper = load_scenario(config_path('paper_outside'))
    assert SwitchingLogic(paper).switching is switching_update
    assert capsys.readouterr().err == ''
    designs = load_scenario(config_path('paper_outside'), [('strategy', 'lookahead')])
    assert SwitchingLogic(designs).switching is switching_update
    err = capsys.readouterr().err
    assert 'runs as Python' in err and 'compile_switching' in err and 'compiling' not in err
    monkeypatch.setattr(switching, '_COMPILED', None)
    monkeypatch.setitem(sys.modules, 'numba', None)          # import numba fails
    assert SwitchingLogic(designs, compile=True).switching is switching_update
    assert 'compiling' not in capsys.readouterr().err

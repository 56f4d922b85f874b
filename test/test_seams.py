"""The seams are real: a new robot model, safety filter or strategy is one module (or one
row) plus one registration line, and nothing else.

Each test copies the package into a temporary folder, writes the new module, changes the
one registration line (checked: the copy differs from the package by that line and the new
file only), and runs it in a fresh Python (the Python engine: ``FORMATION_JIT=0``), where
the runner, the barriers, the lookahead's rollouts and the parameter schema must all pick it
up. The slow test runs the node graph on the new model against the offline runner.
"""

import difflib
import filecmp
import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

from support import ROOT

PACKAGE = os.path.join(ROOT, 'formation_ros')

SLOW_WHEELS = '''
"""A unicycle whose wheels deliver ``wheel_efficiency`` of the commanded speed."""

from .jit import jitable
from .kinematics import rk4_step_trig
from .limits import actuate
from .params import Param

NAME = 'slow_wheels'
PARAMETERS = {'wheel_efficiency': Param('double', 'slow_wheels: the share of the commanded '
                                        'speed the wheels deliver', 0.9, low=0.0, high=1.01)}


def own_parameters(sc):
    return (sc.wheel_efficiency,)


@jitable(inline=True)
def step(pose, trig, u, u_prev, dt, limits, own):
    applied, ok = actuate(u, u_prev, dt, limits)
    moved = (own[0] * applied[0], own[0] * applied[1])
    nxt, c, s = rk4_step_trig(pose, trig[0], trig[1], moved, dt)
    return nxt, (c, s), moved, ok


@jitable(inline=True)
def response(u_prev, dt, own):
    return own[0], 0.0, own[0], 0.0
'''

SPEED_CAP = '''
"""A safety filter that caps |v| at ``speed_cap``."""

from .jit import jitable
from .params import Param

NAME = 'speed_cap'
PARAMETERS = {'speed_cap': Param('double', 'speed_cap: the largest |v| let through [m/s]',
                                 10.0, low=0.0)}


def own_parameters(sc):
    return (sc.speed_cap,)


@jitable(inline=True)
def filter_command(nominal, me, heard, flight, D, box, dt, base, common, own):
    v, w = nominal
    if abs(v) <= own[0]:
        return v, w, -1, False
    return (own[0] if v > 0 else -own[0]), w, me[0], False
'''


def copy_with(tmp, path, old_line, new_line, module=None, source=''):
    """The package copied under tmp with ``old_line`` of ``path`` replaced by ``new_line``
    and, if given, a new core module; checks that nothing else differs."""
    dest = os.path.join(tmp, 'formation_ros')
    shutil.copytree(PACKAGE, dest, ignore=shutil.ignore_patterns('__pycache__'))
    target = os.path.join(dest, path)
    with open(target) as f:
        text = f.read()
    assert text.count(old_line) == 1, f'{path}: the registration line {old_line!r}'
    with open(target, 'w') as f:
        f.write(text.replace(old_line, new_line))
    if module:
        with open(os.path.join(dest, 'core', module + '.py'), 'w') as f:
            f.write(textwrap.dedent(source))
    # the copy differs from the package by exactly that line and that module
    changed = []

    def walk(cmp, rel=''):
        changed.extend(os.path.join(rel, n) for n in cmp.diff_files)
        changed.extend(os.path.join(rel, n) for n in cmp.right_only if n != '__pycache__')
        for name, sub in cmp.subdirs.items():
            if name != '__pycache__':
                walk(sub, os.path.join(rel, name))
    walk(filecmp.dircmp(PACKAGE, dest, ignore=['__pycache__']))
    expected = {path} | ({os.path.join('core', module + '.py')} if module else set())
    assert set(changed) == expected
    with open(os.path.join(PACKAGE, path)) as f, open(target) as g:
        diff = list(difflib.ndiff(f.read().splitlines(), g.read().splitlines()))
    added = [d for d in diff if d.startswith('+ ')]
    removed = [d for d in diff if d.startswith('- ')]
    assert len(added) == 1 and len(removed) <= 1       # one line changed, or one added
    return tmp


def run_in(tmp, script):
    """Run ``script`` in a fresh Python with the copy first on the path; its JSON."""
    env = dict(os.environ, FORMATION_JIT='0', PYTHONPATH=tmp + os.pathsep +
               os.environ.get('PYTHONPATH', ''), CONFIG=os.path.join(ROOT, 'config'))
    out = subprocess.run([sys.executable, '-c', textwrap.dedent(script)], cwd=tmp, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


MODEL_CHECKS = '''
import json, math, os
import formation_ros
from formation_ros.core import lookahead as L
from formation_ros.core.collision import REF
from formation_ros.core.disturbance import InFlight
from formation_ros.core.hold import Heard, held_rows
from formation_ros.core.ll_phase import SW_FLOATS, SW_INTS, VR, SwitchState
from formation_ros.core.robot_model import base_of
from formation_ros.core.safety_layer import speed_barrier
from formation_ros.core.scenario import load_scenario
from formation_ros.core.switching import formation_of, rules_of
from formation_ros.runner import run_scenario
assert os.path.dirname(formation_ros.__file__).startswith(os.getcwd())
cfg = os.path.join(os.environ['CONFIG'], 'paper_outside.yaml')
out = {}
for model in ('unicycle', 'slow_wheels'):
    sc = load_scenario(cfg, [('robot_model', model), ('strategy', 'lookahead'),
                             ('dt', 1e-3), ('duration', 2.0)])
    # the runner: the reference's speed along its straight path
    run = run_scenario(sc, record_every=100)
    ref = run['trajectory']['robots']['reference']
    speed = math.dist(ref[-1][:2], ref[0][:2]) / (run['trajectory']['t'][-1])
    # the lookahead's rollout: how far the reference rolls in one rollout of 1 s
    R = len(sc.robots)
    state = SwitchState([VR] * R, [[-1, -1]] * R, [[0.0] * SW_FLOATS] * R,
                        [[0] * SW_INTS] * R, [0] * R, [[0.0] * L.ROLL_FLOATS for _ in range(R)],
                        [0.0] * R)
    look = L.lookahead_of(sc)._replace(horizon=1.0 - sc.T_r)
    poses = [rb.pose for rb in sc.robots]
    L.rollout((2, 2, 0, 1, -1), (poses[2][0], poses[2][1] + 30.0), sc.T_r, 0.0, poses,
              [(0.0, 0.0)] * R, formation_of(sc), rules_of(sc), look, state)
    rolled = state.roll[REF][L.R_V]         # the reference's speed as the rollout moved it
    # the speed barrier: a follower heading at a standing robot 6 m ahead
    held = [[0.0, 40.0, math.pi / 2, 0.0], [0.0, 0.0, math.pi / 2, 0.0],
            [0.0, 6.0, 0.0, 0.0]]
    v = speed_barrier((30.0, 0.0), (1, (0.0, 0.0, math.pi / 2), 0.0, 0.0),
                      Heard([0.0] * 3, held_rows(held), 1.0, 0.0), InFlight([], 0), sc.D,
                      (sc.safety_margin, sc.safety_rate, 0.0), sc.dt, base_of(sc))[0]
    out[model] = dict(speed=speed, rolled=rolled, barrier_v=v)
print(json.dumps(out))
'''


@pytest.mark.slow           # a fresh Python on a copy of the package, 3-5 s
def test_a_robot_model_is_one_module_and_one_line(tmp_path):
    """A unicycle whose wheels deliver 90% of the command: the runner's reference drives at
    0.9 v_r, the lookahead's rollout moves it at 0.9 v_r, and the speed barrier lets through
    1 / 0.9 of the command it gives a unicycle (the base delivers only 90% of it)."""
    line = "MODELS = modules('unicycle', 'diff_drive')"
    tmp = copy_with(str(tmp_path), 'core/robot_model.py', line,
                    line.replace(')', ", 'slow_wheels')"), 'slow_wheels', SLOW_WHEELS)
    out = run_in(tmp, MODEL_CHECKS)
    uni, slow = out['unicycle'], out['slow_wheels']
    assert uni['speed'] == pytest.approx(5.0, rel=1e-3)
    assert slow['speed'] == pytest.approx(0.9 * uni['speed'], rel=1e-6)
    assert slow['rolled'] == pytest.approx(0.9 * uni['rolled'], rel=1e-6)
    assert 0.0 < uni['barrier_v'] < 30.0
    assert slow['barrier_v'] == pytest.approx(uni['barrier_v'] / 0.9, rel=1e-9)


FILTER_CHECKS = '''
import json, math, os
from formation_ros.core.scenario import ScenarioError, load_scenario
from formation_ros.runner import run_scenario
cfg = os.path.join(os.environ['CONFIG'], 'paper_inside.yaml')
sc = load_scenario(cfg, [('safety_filter', 'speed_cap'), ('speed_cap', 3.0), ('dt', 1e-3),
                         ('duration', 2.0)])
run = run_scenario(sc, record_every=10)
t = run['trajectory']['t']
fastest = max(math.dist(a[:2], b[:2]) / (t[k + 1] - t[k])
              for name, traj in run['trajectory']['robots'].items() if name != 'reference'
              for k, (a, b) in enumerate(zip(traj, traj[1:])))
kinds = sorted({e['kind'] for e in run['events']})
print(json.dumps(dict(fastest=fastest, kinds=kinds,
                      filtered=run['metrics']['filtered_steps'])))
'''


def test_a_safety_filter_with_a_parameter_of_its_own_is_one_module_and_one_line(tmp_path):
    tmp = copy_with(str(tmp_path), 'core/safety_filter.py',
                    "FILTERS = modules('no_filter', 'safety_layer', 'cbf')",
                    "FILTERS = modules('no_filter', 'safety_layer', 'cbf', 'speed_cap')",
                    'speed_cap', SPEED_CAP)
    out = run_in(tmp, FILTER_CHECKS)
    assert out['fastest'] <= 3.0 + 1e-6            # every follower within its cap
    assert 'filtered' in out['kinds'] and out['filtered'] > 0


def test_without_its_registration_a_filter_and_its_parameter_are_unknown():
    from formation_ros.core.scenario import ScenarioError, load_scenario
    from support import config_path
    with pytest.raises(ScenarioError, match='speed_cap: unknown parameter'):
        load_scenario(config_path('paper_inside'), [('speed_cap', 3.0)])
    with pytest.raises(ScenarioError, match="safety_filter: expected one of"):
        load_scenario(config_path('paper_inside'), [('safety_filter', 'speed_cap')])


STRATEGY_CHECKS = '''
import json, os
from formation_ros.core.scenario import load_scenario
from formation_ros.runner import run_scenario
cfg = os.path.join(os.environ['CONFIG'], 'paper_outside.yaml')
out = {}
for strategy in ('paper', 'guarded_paper'):
    sc = load_scenario(cfg, [('strategy', strategy), ('dt', 1e-3), ('duration', 8.0)])
    run = run_scenario(sc, record_every=1000)
    out[strategy] = dict(filter=sc.safety_filter,
                         designs=sorted({e['design'] for e in run['events'] if e['design']}),
                         kinds=sorted({e['kind'] for e in run['events']}))
print(json.dumps(out))
'''


@pytest.mark.slow           # a fresh Python on a copy of the package, 3-5 s
def test_a_strategy_is_one_row_of_the_capability_table(tmp_path):
    """The paper's P_x design with the designed strategy's guards and speed barrier: a row
    of strategy.STRATEGIES; it switches with the paper's designs, keeps l-l robots checked
    and takes the speed barrier for 'auto'."""
    row = "    'cbf': Strategy(switches=False, designs=False, guards=False, safety_filter='cbf'),"
    tmp = copy_with(str(tmp_path), 'core/strategy.py', row, row + "\n    'guarded_paper': "
                    "Strategy(True, False, True, 'speed_barrier'),")
    out = run_in(tmp, STRATEGY_CHECKS)
    paper, guarded = out['paper'], out['guarded_paper']
    assert guarded['filter'] == 'speed_barrier' and paper['filter'] == 'none'
    assert 'switch_to_ll' in guarded['kinds']
    assert set(guarded['designs']) <= {'fixed', 'auto', 'auto-fallback'}
    assert 'filtered' in guarded['kinds'] and 'filtered' not in paper['kinds']

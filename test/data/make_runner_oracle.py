"""Write runner_oracle.json: per-sample events and metrics of the offline runner for a fixed
set of starts, the oracle test_engine.py holds the compiled engine to (1e-9).

Made once with the scalar runner of commit c453f3a (the engine before the step pipeline):
    git worktree add /tmp/old c453f3a
    PYTHONPATH=/tmp/old python test/data/make_runner_oracle.py test/data/runner_oracle.json
The cases cover VR, l-l with fixed and automatic P_x, the fallback, unresolved collisions,
actuator limits (limited and saturated episodes) and N > 3 robots' leader choice.
"""

import json
import sys
from concurrent.futures import ProcessPoolExecutor

from formation_ros.batch import draw_samples
from formation_ros.core.scenario import read_parameter_file, scenario_from_parameters
from formation_ros.runner import run_scenario

# (name, config, overrides, samples, seed, spread_xy, spread_theta)
CASES = [
    ('inside', 'paper_inside', {'dt': 0.001}, 120, 9001, 3.0, 0.5),
    ('outside', 'paper_outside', {'dt': 0.001}, 80, 9002, 3.0, 0.5),
    ('outside_auto', 'paper_outside', {'dt': 0.001, 'target_design': 'auto'}, 40, 9003,
     3.0, 0.5),
    ('inside_limits', 'paper_inside', {'dt': 0.001, 'v_max': 12.0, 'omega_max': 3.0,
                                       'accel_max': 40.0, 'alpha_max': 30.0,
                                       'v_bound': 30.0}, 40, 9004, 3.0, 0.5),
    ('short_range', 'paper_inside', {'dt': 0.001, 'R_bar': 14.0, 'input_timeout': 0.05,
                                     'duration': 8.0}, 40, 9006, 4.0, 0.8),
    ('six', 'six_followers', {'duration': 8.0}, 20, 9005, 2.0, 0.4),
]


def one(args):
    flat = args
    res = run_scenario(scenario_from_parameters(flat), record_every=10**9)
    return {'starts': {k: v for k, v in flat.items() if k.endswith('.pose')},
            'events': res['events'], 'metrics': res['metrics']}


def main(out):
    doc = {'made_with': 'formation_ros runner of commit c453f3a', 'cases': []}
    with ProcessPoolExecutor() as pool:
        for name, cfg, over, n, seed, sxy, sth in CASES:
            flat = read_parameter_file(f'config/{cfg}.yaml')
            flat.update(over)
            draws, _ = draw_samples(flat, n, seed, sxy, sth)
            rows = list(pool.map(one, draws, chunksize=2))
            doc['cases'].append({'name': name, 'config': cfg, 'overrides': over,
                                 'samples': rows})
            print(name, len(rows), sum(len(r['events']) for r in rows), 'events', flush=True)
    with open(out, 'w', encoding='utf-8') as f:
        json.dump(doc, f, separators=(',', ':'))


if __name__ == '__main__':
    main(sys.argv[1])

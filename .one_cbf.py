import json, sys, math
from formation_ros.core.scenario import read_parameter_file, scenario_from_parameters
from formation_ros.core import engine
import yaml
name, idx, d = sys.argv[1], int(sys.argv[2]), sys.argv[3]
over = dict(a.split('=',1) for a in sys.argv[4:])
rows = json.load(open(f'{d}/samples.json'))['samples']
row = [r for r in rows if r['sample']==idx][0]
flat = read_parameter_file(f'config/{name}.yaml')
flat.update(dt=0.001, duration=20.0, strategy='cbf')
for k,v in over.items(): flat[k]=yaml.safe_load(v)
sc = scenario_from_parameters(flat)
start = [list(sc.robots[0].pose)] + [row['starts'][rb.name] for rb in sc.robots[1:]]
print(start, sc.strategy, sc.safety_filter, sc.dt, sc.duration)
res = engine.simulate(sc, [start], record_every=100, jit=True, seeds=[sc.noise_seed+idx])[0]
m = res['metrics']
print(m['min_distance'])
print({k: round(v,2) for k,v in m['final_formation_error'].items()})
from collections import Counter
print(Counter((e['kind'], e['robot']) for e in res['event_dicts']).most_common(30))
json.dump(res['trajectory'], open('/tmp/one_traj.json','w'))

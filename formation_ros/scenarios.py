"""Scenario files made by rule: N followers in ranks behind the reference, started scattered
about their places. Pure Python; `formation make-scenario` writes one."""

import math
import random

import yaml

UP = math.pi / 2


def rank_clearances(n, spacing=8.0):
    """(r, l) for n followers: columns at +-spacing/2*(2i+1) across, ranks every spacing
    behind; filled rank by rank, the nearest places first."""
    places = []
    rank = 0
    while len(places) < n:
        l = 6.0 + rank * spacing
        cols = [s * (spacing * (i + 0.5)) for i in range(rank // 2 + 1) for s in (1, -1)]
        for r in cols:
            places.append((r, l))
        rank += 1
    places.sort(key=lambda rl: (rl[1], abs(rl[0]), -rl[0]))
    return places[:n]


def formation_scenario(n, name=None, scatter=3.0, heading_scatter=0.6, seed=1, dt=1e-3,
                       duration=12.0):
    """A ROS 2 parameter-file document with n followers started scattered about their places
    in formation (uniform in +-scatter m and +-heading_scatter rad), auto P_x design."""
    rng = random.Random(seed)
    places = rank_clearances(n)
    far = max(math.hypot(r, l) for r, l in places)
    R_bar = max(25.0, math.ceil((far + 2 * scatter + 8.0) / 5.0) * 5.0)
    body = {'scenario': name or f'{n}_followers', 'robots': ['reference'] + [
        f'follower{i + 1}' for i in range(n)],
        'reference': {'priority': 0, 'pose': [0.0, 0.0, UP], 'path': 'straight',
                      'u_r': [5.0, 0.0]},
        'D': 2.25, 'd': 1.0, 'R_bar': R_bar, 'T_r': 1.5, 'gain': [2.83, 2.83], 'p': 2, 'q': 3,
        'target_design': 'auto', 'dt': dt, 'duration': duration}
    starts = []
    for i, (r, l) in enumerate(places):
        for _ in range(1000):
            # the place in formation (heading +y): x = r, y = -l; then scattered
            x = r + rng.uniform(-scatter, scatter)
            y = -l + rng.uniform(-scatter, scatter)
            if math.hypot(x, y) > 2 * 3.25 + 0.5 and all(
                    math.hypot(x - a, y - b) > 2 * 2.25 + 0.5 for a, b in starts):
                break
        starts.append((x, y))
        body[f'follower{i + 1}'] = {
            'priority': i + 1, 'clearance': [float(r), float(l)],
            'pose': [round(x, 3), round(y, 3), round(UP + rng.uniform(-heading_scatter,
                                                                        heading_scatter), 4)]}
    return {'/**': {'ros__parameters': body}}


MAKE_ATTEMPTS = 10


def checked_formation_scenario(n, name=None, scatter=3.0, seed=1, dt=1e-3, duration=12.0,
                               attempts=MAKE_ATTEMPTS):
    """A formation_scenario that the scenario checks accept and that its strategy (the
    default) runs for ``duration`` without physical contact and inside R_bar: the first of
    the draws seed, seed + 1, ... (at most ``attempts``). Returns (doc, seed used, metrics);
    raises ScenarioError saying why the last draw failed."""
    from .core.engine import simulate
    from .core.scenario import ScenarioError, flatten, scenario_from_parameters
    if n < 1:
        raise ScenarioError(f'followers: expected at least 1, got {n}')
    why = ''
    for k in range(attempts):
        doc = formation_scenario(n, name=name, scatter=scatter, seed=seed + k, dt=dt,
                                 duration=duration)
        try:
            sc = scenario_from_parameters(flatten(doc['/**']['ros__parameters']))
        except ScenarioError as exc:
            why = f'seed {seed + k}: the scenario checks refuse it: {exc}'
            continue
        m = simulate(sc, [[list(rb.pose) for rb in sc.robots]], progress=False)[0]['metrics']
        if m['physical_contact']:
            md = m['min_distance']
            why = (f'seed {seed + k}: physical contact, {md["pair"]} {md["value"]:.3f} m at '
                   f't = {md["t"]:g} s')
        elif not m['within_range']:
            why = f'seed {seed + k}: a follower leaves R_bar'
        else:
            return doc, seed + k, m
    raise ScenarioError(f'make-scenario: no admissible scenario of {n} followers in '
                        f'{attempts} draws (the last, {why}); try --scatter smaller or '
                        'another --seed')


def write_scenario(path, doc, comment=''):
    with open(path, 'w', encoding='utf-8') as f:
        if comment:
            f.write(''.join(f'# {line}\n' for line in comment.splitlines()))
        yaml.safe_dump(doc, f, sort_keys=False, default_flow_style=None)

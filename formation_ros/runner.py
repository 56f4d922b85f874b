"""The offline runner: one scenario, simulated by the core's engine (a batch of one).

It does what the node graph does, in the same order and on the same floats
(``core/step.py``); the result is the JSON contract of ``formation run --json`` (docs/json.md).
"""

import math

from .core.engine import simulate
from .core.scenario import Scenario


def default_record_every(dt):
    """Record the trajectory at about 100 Hz."""
    return max(1, int(round(0.01 / dt)))


def run_scenario(sc: Scenario, record_every: int | None = None,
                 progress: bool | None = None, jit: bool | None = None) -> dict:
    """Simulate ``sc`` (a core.Scenario) from its start; returns the result as a dict.
    ``progress``: a bar on a terminal (None: when the run is long); ``jit`` as in
    core.engine.simulate (None: the engine decides)."""
    start = [list(rb.pose) for rb in sc.robots]
    res = simulate(sc, [start], record_every or default_record_every(sc.period),
                   progress=progress, jit=jit)[0]
    return dict(scenario=sc.name, parameters=dict(sc.params), dt=sc.period, duration=sc.duration,
                steps=sc.steps, events=res['event_dicts'], metrics=res['metrics'],
                trajectory=res['trajectory'])


def as_heard(trajectory):
    """A run's trajectory as a supervisor would hear it, row by row but the last: (t,
    {robot: pose}, {robot: (v, omega)}), each twist the finite difference toward the next
    row (the record keeps no twists); to feed SwitchingLogic a run's steps."""
    t, robots = trajectory['t'], trajectory['robots']
    for k in range(len(t) - 1):
        dt = t[k + 1] - t[k]
        poses, twists = {}, {}
        for n, rows in robots.items():
            (x, y, th), (x1, y1, th1) = rows[k], rows[k + 1]
            poses[n] = (x, y, th)
            twists[n] = (((x1 - x) * math.cos(th) + (y1 - y) * math.sin(th)) / dt,
                         math.remainder(th1 - th, 2.0 * math.pi) / dt)
        yield t[k], poses, twists

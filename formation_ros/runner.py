"""The offline runner: a scenario simulated step by step with the core, no middleware.

Each step does what the node graph does, in the same order and on the same floats:
observe every pose (headings as they arrive through a quaternion), run the switching logic,
compute each robot's command from what reaches it (a robot farther than R_bar is not heard),
integrate every robot with RK4. The odometry twist a robot reports is the command it applied
during the previous step (zero before the first).
"""

import math

from .core.collision import robot_distance
from .core.follower import FollowerController
from .core.kinematics import finite_command, rk4_step, wire_heading
from .core.switching import RETURN_TO_VR, SWITCH_TO_LL, UNRESOLVED, SwitchingLogic
from .core.timebase import step_time
from .core.virtual_robot import formation_error


class RunResult(dict):
    """The run as a dict: the JSON contract (see README, 'formation run --json')."""


def default_record_every(dt):
    """Record the trajectory at about 100 Hz."""
    return max(1, int(round(0.01 / dt)))


def follower_inputs(sc, name, obs, speed, assignment):
    """What reaches follower ``name``: the reference and its l-l leaders, if within R_bar."""
    me = obs[name]
    ref = sc.reference.name
    reference = None
    if robot_distance(me, obs[ref]) <= sc.R_bar:
        reference = (obs[ref], speed[ref])
    leaders = None
    if assignment is not None:
        leaders = {n: (obs[n], speed[n]) for n in assignment.leaders
                   if robot_distance(me, obs[n]) <= sc.R_bar}
    return reference, leaders


def run_scenario(sc, record_every=None):
    """Simulate ``sc`` (a core.Scenario); returns a RunResult."""
    dt, steps = sc.dt, sc.steps
    record_every = record_every or default_record_every(dt)
    names = [rb.name for rb in sc.robots]
    ref = sc.reference.name
    followers = [rb.name for rb in sc.followers]
    pose = {rb.name: tuple(rb.pose) for rb in sc.robots}
    speed = {n: 0.0 for n in names}
    logic = SwitchingLogic(sc)
    ctrl = {n: FollowerController(sc, n) for n in followers}
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    min_pair = {f'{a}-{b}': (math.inf, 0.0) for a, b in pairs}
    max_range = {n: (0.0, 0.0) for n in followers}
    events = []
    traj_t, traj = [], {n: [] for n in names}
    modes = {n: [] for n in names}
    counts = {'rejected_commands': 0, 'singular_steps': 0, 'no_link_steps': 0}
    path = sc.path
    for k in range(steps + 1):
        t = step_time(k, dt)
        obs = {n: (p[0], p[1], wire_heading(p[2])) for n, p in pose.items()}
        step_events = logic.update(t, obs)
        if step_events:
            events.extend(step_events)
        for (a, b) in pairs:
            rho = robot_distance(obs[a], obs[b])
            key = f'{a}-{b}'
            if rho < min_pair[key][0]:
                min_pair[key] = (rho, t)
        for n in followers:
            rho = robot_distance(obs[n], obs[ref])
            if rho > max_range[n][0]:
                max_range[n] = (rho, t)
        if k % record_every == 0 or k == steps:
            traj_t.append(t)
            for n in names:
                traj[n].append(obs[n])
                modes[n].append('ll' if logic.modes[n] is not None else 'vr')
        if k == steps:
            break
        cmd = {ref: path.command(t)}
        for n in followers:
            asg = logic.modes[n]
            reference, leaders = follower_inputs(sc, n, obs, speed, asg)
            out = ctrl[n].command(obs[n], reference, asg, leaders)
            if out.status != 'ok':
                counts['no_link_steps'] += 1
            if out.singular:
                counts['singular_steps'] += 1
            cmd[n] = (out.v, out.omega)
        for n in names:
            u, ok = finite_command(cmd[n])
            if not ok:
                counts['rejected_commands'] += 1
            pose[n] = rk4_step(pose[n], u, dt)
            speed[n] = u[0]
    final = {n: math.hypot(*formation_error(obs[n], obs[ref], *sc.robot(n).clearance))
             for n in followers}
    return RunResult(
        scenario=sc.name,
        parameters=dict(sc.params),
        dt=dt, duration=sc.duration, steps=steps,
        events=[e.as_dict() for e in events],
        metrics=summarize(sc, events, min_pair, max_range, final, counts),
        trajectory={'t': traj_t, 'robots': {n: [list(p) for p in traj[n]] for n in names},
                    'mode': modes},
    )


def summarize(sc, events, min_pair, max_range, final, counts):
    """The metrics block of the JSON contract, with the verdicts a reader checks first."""
    worst_pair = min(min_pair, key=lambda k: min_pair[k][0])
    ll_errors = [e.l_error for e in events if e.kind == RETURN_TO_VR]
    return {
        'min_distance': {'value': min_pair[worst_pair][0], 'pair': worst_pair,
                         't': min_pair[worst_pair][1]},
        'min_distance_by_pair': {k: v[0] for k, v in min_pair.items()},
        'max_distance_from_reference': {k: v[0] for k, v in max_range.items()},
        'final_formation_error': final,
        'switches': sum(e.kind == SWITCH_TO_LL for e in events),
        'unresolved': sum(e.kind == UNRESOLVED for e in events),
        'll_target_error_max': max(ll_errors) if ll_errors else None,
        'physical_contact': min_pair[worst_pair][0] <= 2.0 * sc.D,
        'within_range': all(v[0] <= sc.R_bar for v in max_range.values()),
        **counts,
    }

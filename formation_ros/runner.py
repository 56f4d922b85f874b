"""The offline runner: a scenario simulated step by step with the core, no middleware.

Each step does what the node graph does, in the same order and on the same floats:
observe every pose (headings as they arrive through a quaternion), run the switching logic,
compute each robot's command from what reaches it (a robot farther than R_bar is not heard),
integrate every robot with RK4. The odometry twist a robot reports is the command it applied
during the previous step (zero before the first).
"""

import math

from .core.collision import heard_robots, pair_distances
from .core.follower import ControllerMonitor, FollowerController, InputHold
from .core.kinematics import actuate, rk4_step, wire_heading
from .core.limits import limit_command, limits_active
from .core.switching import RETURN_TO_VR, SWITCH_TO_LL, UNRESOLVED, SwitchingLogic
from .core.timebase import step_time
from .core.virtual_robot import formation_error


class RunResult(dict):
    """The run as a dict: the JSON contract (see README, 'formation run --json')."""


def default_record_every(dt):
    """Record the trajectory at about 100 Hz."""
    return max(1, int(round(0.01 / dt)))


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
    monitor = {n: ControllerMonitor(n) for n in followers}
    hold = {n: InputHold(sc.input_timeout) for n in followers}
    applied = {n: (0.0, 0.0) for n in names}
    pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
    keys = [f'{a}-{b}' for a, b in pairs]
    min_pair = {key: (math.inf, 0.0) for key in keys}
    max_range = {n: (0.0, 0.0) for n in followers}
    events = []
    traj_t, traj = [], {n: [] for n in names}
    modes = {n: [] for n in names}
    n_rejected = n_singular = n_no_link = n_saturated = n_limited = 0
    path, R_bar = sc.path, sc.R_bar
    limited_ref = limits_active(sc)
    for k in range(steps + 1):
        t = step_time(k, dt)
        obs = {n: (p[0], p[1], wire_heading(p[2])) for n, p in pose.items()}
        step_events = logic.update(t, obs)
        if step_events:
            events.extend(step_events)
        dist = pair_distances(obs, names)
        for pair, key in zip(pairs, keys):
            rho = dist[pair]
            if rho < min_pair[key][0]:
                min_pair[key] = (rho, t)
        for n in followers:
            rho = dist[n, ref]
            if rho > max_range[n][0]:
                max_range[n] = (rho, t)
        if k % record_every == 0 or k == steps:
            traj_t.append(t)
            for n in names:
                traj[n].append(obs[n])
                modes[n].append('ll' if logic.modes[n] is not None else 'vr')
        if k == steps:
            break
        u_ref = path.command(t)
        if limited_ref:
            u_ref = limit_command(u_ref, applied[ref], dt, sc.v_max, sc.omega_max,
                                  sc.accel_max, sc.alpha_max)[0]
        cmd = {ref: u_ref}
        for n in followers:
            asg = logic.modes[n]
            # what reaches follower n: the reference and its leaders while within R_bar,
            # held for input_timeout when it stops arriving
            hn = hold[n]
            for m in heard_robots(ref, asg):
                if dist[n, m] <= R_bar:
                    hn.put(m, t, (obs[m], speed[m]))
            reference = hn.get(ref, t)
            leaders = None
            if asg is not None:
                leaders = {}
                for m in asg.leaders:
                    st = hn.get(m, t)
                    if st is not None:
                        leaders[m] = st
            out = ctrl[n].command(obs[n], reference, asg, leaders)
            if out.status != 'ok':
                n_no_link += 1
            if out.singular or out.saturated or out.limited:
                n_singular += out.singular
                n_saturated += out.saturated
                n_limited += out.limited
            flagged = monitor[n].update(t, out)
            if flagged:
                events.extend(flagged)
            cmd[n] = (out.v, out.omega)
        for n in names:
            u, ok = actuate(cmd[n], applied[n], dt, sc)
            if not ok:
                n_rejected += 1
            pose[n] = rk4_step(pose[n], u, dt)
            applied[n] = u
            speed[n] = u[0]
    counts = {'rejected_commands': n_rejected, 'singular_steps': n_singular,
              'no_link_steps': n_no_link, 'saturated_steps': n_saturated,
              'limited_steps': n_limited}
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

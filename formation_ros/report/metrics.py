"""Metrics and verdicts of a run from its trajectory (numpy), for bags and offline runs."""

import numpy as np

from ..core.collision import robot_pairs
from ..core.metrics import (F_UNSETTLED, FINAL_FLOATS, FORMATION_TOLERANCE,
                            final_formation_errors, formation_tolerance, metrics_update,
                            new_accumulators, settle_update, summarize, unsettled_words,
                            yield_time)
from ..core.strategy import capabilities_of


def as_arrays(trajectory):
    """(t (T,), names, poses (R, T, 3)) from the trajectory block of a run."""
    names = list(trajectory['robots'])
    t = np.asarray(trajectory['t'], dtype=float)
    poses = np.array([trajectory['robots'][n] for n in names], dtype=float).reshape(
        len(names), len(t), 3)
    return t, names, poses


def relative_rl(ref, pose):
    """The follower's offset from the reference in the reference's frame, as (r, l) of
    Definition 2: r along the rear-wheel axis (to the right), l longitudinal (behind)."""
    dx, dy = pose[:, 0] - ref[:, 0], pose[:, 1] - ref[:, 1]
    c, s = np.cos(ref[:, 2]), np.sin(ref[:, 2])
    return dx * s - dy * c, -(dx * c + dy * s)


def compute_metrics(sc, trajectory, events):
    """The metrics block of the JSON contract from every recorded instant of a run of
    Scenario ``sc``, folded by the accumulator the engine uses (core.metrics); a bag has no
    step counters."""
    names = list(trajectory['robots'])
    poses = [trajectory['robots'][n] for n in names]
    min_pair, max_range = new_accumulators(len(names))
    for k, t in enumerate(trajectory['t']):
        metrics_update(t, [p[k] for p in poses], 0, min_pair, max_range)
    clearance = [(0.0, 0.0)] + [tuple(sc.robot(n).clearance) for n in names[1:]]
    noise = sc.odom_noise
    final = [[0.0] * FINAL_FLOATS for _ in names]
    for row in final:
        row[F_UNSETTLED] = -1.0                 # never out of formation (yet)
    for k, t in enumerate(trajectory['t']):
        settle_update(t, [p[k] for p in poses], 0, clearance, noise[0], noise[1], final)
    if trajectory['t']:
        final_formation_errors([p[-1] for p in poses], 0, clearance, final)
    tolerances = [formation_tolerance(r, l, noise[0], noise[1]) for r, l in clearance]
    times = trajectory['t']
    step = times[1] - times[0] if len(times) > 1 else 0.0
    return summarize(names, sc.D, sc.R_bar, events, min_pair, max_range, final,
                     tolerances=tolerances, dt=step)


def inside_detection(sc, trajectory):
    """(recorded steps at which some pair was within 2(D+d), the recorded steps): where the
    switching strategies detect a collision (eq. 5)."""
    t, names, poses = as_arrays(trajectory)
    inside = np.zeros(len(t), dtype=bool)
    for i, j in robot_pairs(range(len(names))):     # in collision by eq. (5): f_ij <= 0
        inside |= np.hypot(*(poses[i, :, :2] - poses[j, :, :2]).T) <= sc.clearance_radius
    return int(inside.sum()), len(t)


def communication_check(run, baseline):
    """What lost or late relays did: the steps in which a follower missed one, against the
    offline runner's numbers for the same scenario (no losses; None when none was lost)."""
    gaps = run.get('relay_gaps') or {}
    worst = max(gaps.items(), key=lambda kv: kv[1]['steps_missing_a_relay'], default=None)
    if baseline is None or worst is None or worst[1]['steps_missing_a_relay'] == 0:
        return ('communication', 'INFO', 'every relay a follower needed arrived')
    m, b = run['metrics'], baseline['metrics']
    share = ', '.join(f"{n} {100.0 * g['steps_missing_a_relay'] / max(g['steps'], 1):.1f}%"
                      for n, g in gaps.items())
    fe = ', '.join(f'{n} {m["final_formation_error"][n]:.3g} (without losses '
                   f'{b["final_formation_error"][n]:.3g})' for n in m['final_formation_error'])
    return ('communication', 'INFO',
            f'steps missing a relay: {share}; closest approach {m["min_distance"]["value"]:.4f} '
            f'(without losses {b["min_distance"]["value"]:.4f}); final |z_e|: {fe}')


def run_complete(sc, metrics, t):
    """Did the run reach its duration? A process that died (or Ctrl-C) cuts it short; the
    other checks are then of what was recorded."""
    duration = sc.duration
    end = metrics.get('cut_short')
    if end is None and len(t) and t[-1] < duration - 2 * sc.period - 1e-9:
        end = float(t[-1])
    if end is None:
        return ('run complete', 'PASS', f'recorded to t = {t[-1] if len(t) else 0:g} s '
                f'of {duration:g} s')
    return ('run complete', 'FAIL', f'run cut short at t = {end:g} s of {duration:g} s (a '
            'process died or the run was stopped): the checks below are of 0 - '
            f'{end:g} s')


def switching_words(sc):
    """What the run's strategy does inside 2(D+d), for the table and the verdict."""
    if sc.strategy == 'cbf':
        return (f'strategy cbf: nobody switches to l-l; the barrier certificates keep the '
                f'bodies 2D + safety_margin = {2 * sc.D + sc.safety_margin:g} apart')
    caps = capabilities_of(sc)
    if caps.on_collision:
        return 'l-l is triggered there, eq. 5'
    when = (['closing in or inside 2D + safety_margin'] if caps.on_closing else []) + \
        (['held by the safety layer'] if caps.on_hold else []) + \
        (['holding a higher one back'] if caps.lower_yields else []) + ['stalled']
    return f'l-l is triggered there (eq. 5) for a robot {" or ".join(when)}'


def verdict(sc, metrics, trajectory, ll_tolerance=1e-3,
            formation_tolerance=FORMATION_TOLERANCE):
    """[(check, 'PASS'|'FAIL'|'INFO', the numbers behind it)] of a run of Scenario ``sc``
    from its metrics and trajectory (verdict_rows in report.py adds the checks of what a
    bag recorded)."""
    D, R_bar = sc.D, sc.R_bar
    md = metrics['min_distance']
    t = trajectory['t']
    inside, steps = inside_detection(sc, trajectory)
    far = max(metrics['max_distance_from_reference'].items(), key=lambda kv: kv[1])
    ll = metrics['ll_target_error_max']
    worst_form = max(metrics['final_formation_error'].items(), key=lambda kv: kv[1])
    if sc.strategy == 'cbf':
        ll_row = ('l-l targets at T_r', 'INFO', 'strategy cbf: nobody switches, no l-l phase')
    else:
        ll_row = ('l-l targets at T_r', 'INFO' if ll is None else (
            'PASS' if ll < ll_tolerance else 'FAIL'),
            'no l-l phase ended' if ll is None else
            f'max |l - l^d| at the end of a phase {ll:.2e} (tolerance {ll_tolerance:g})')
    return [run_complete(sc, metrics, t)] + [
        ('physical contact', 'PASS' if md['value'] > 2 * D else 'FAIL',
         f"closest {md['pair']} {md['value']:.4f} at t = {md['t']:.4f}; bodies touch at "
         f'2D = {2 * D:g}'),
        ('clearance', 'INFO',
         f'inside 2(D+d) = {sc.clearance_radius:g} for {100.0 * inside / max(steps, 1):.2f}% '
         f"of the recorded steps ({switching_words(sc)}); closest {md['value']:.4f}"),
        ('communication range', 'PASS' if far[1] <= R_bar else 'FAIL',
         f'farthest from the reference: {far[0]} at {far[1]:.4f}, R_bar = {R_bar:g} (Theorem 1)'),
        ll_row,
        ('formation converged', 'PASS' if metrics.get(
            'converged', worst_form[1] < formation_tolerance) else 'FAIL',
         'final |z_e|: ' + ', '.join(f'{k} {v:.3g}' for k, v in
                                      metrics['final_formation_error'].items())
         + f' (tolerance {formation_tolerance:g} m' + (
             ', plus 3 sigma of the odometry noise' if any(sc.odom_noise) else '') + ')'
         + ('' if metrics.get('time_to_converge') is None else
            f"; in formation from t = {metrics['time_to_converge']:.3f} s")
         + (f"; out of formation at the end: {unsettled_words(metrics['unsettled'])}"
            if metrics.get('unsettled') else '')),
    ]


def command_gap_check(sc, gaps):
    """What a cut link did: every robot whose commands stopped reaching the recorder for
    longer than input_timeout (a partition, a process that died): INFO with the numbers,
    None when there was none."""
    limit = max(sc.input_timeout, 0.1)
    long = {n: g for n, g in gaps.items() if g[0] > limit}
    if not long:
        return None
    return ('command gaps', 'INFO', '; '.join(
        f'{n}: no command reached the recorder for {g:.2f} s from t = {t:.2f} s (longer '
        f'than input_timeout {limit:g} s: its robot was stopped, not driven blind)'
        for n, (g, t) in sorted(long.items())))


def yield_check(sc, events):
    """When the reference gave way (core/reference_yield.py): INFO with how often, for whom
    and how long, None when it never did (assumption iii held)."""
    count, total = yield_time(events, sc.duration)
    if not count:
        return None
    whom = sorted({e.get('other', '') for e in events if e['kind'] == 'reference_yield'})
    return ('reference yields', 'INFO', f'the reference slowed {count} times for '
            f'{", ".join(whom)}, {total:.2f} s in all: assumption (iii) gave way to safety')


LIMIT_KEYS = ('v_max', 'omega_max', 'accel_max', 'alpha_max')


def limits_check(run, unlimited):
    """What the actuator limits cost: the paper's guarantees with them against without."""
    sc = run['sc']
    on = ', '.join(f'{k} = {getattr(sc, k):g}' for k in LIMIT_KEYS if getattr(sc, k) > 0)
    m, b = run['metrics'], unlimited['metrics']

    def nums(x):
        ll = x['ll_target_error_max']
        return (f"closest {x['min_distance']['value']:.4f}, farthest "
                f"{max(x['max_distance_from_reference'].values()):.4f}, l-l error "
                f"{'n/a' if ll is None else f'{ll:.2e}'}, final |z_e| max "
                f"{max(x['final_formation_error'].values()):.3g}, switches {x['switches']}")
    return ('actuator limits', 'INFO', f'{on}: {nums(m)}; without limits: {nums(b)}')

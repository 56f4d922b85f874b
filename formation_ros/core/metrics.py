"""The metrics of a run, accumulated step by step (jitable; the engine, the batch and the
report of a bag all use ``metrics_update`` and ``summarize``).

``min_pair[p]`` = (rho, t) of the closest approach of pair p (pairs in the scenario's robot
order, a before b), ``max_range[i]`` = (rho, t) of follower i's farthest distance from the
reference (eq. 4 throughout; the first instant of an extreme is kept).
"""

import math

from .collision import robot_pairs
from .events import RETURN_TO_VR, SWITCH_TO_LL, UNRESOLVED
from .jit import jitable, norm2
from .virtual_robot import formation_error

COUNTS = ('rejected_commands', 'singular_steps', 'no_link_steps', 'saturated_steps',
          'limited_steps', 'filtered_steps', 'filter_stop_steps')
N_REJECTED, N_SINGULAR, N_NO_LINK, N_SATURATED, N_LIMITED, N_FILTERED, N_FILTER_STOP = range(
    len(COUNTS))
# per robot, at the end (``final`` rows): |z_e|, the control effort (the integral of
# v^2 + omega^2 of the applied command), the last time |z_e| was at or above its
# tolerance, the peak |v|
F_ERROR, F_EFFORT, F_UNSETTLED, F_PEAK, F_EARLIER = range(5)
FINAL_FLOATS = 5
# |z_e| is also kept DEADLOCK_WINDOW before the end: a run that has not converged and whose
# error has not moved in that time is deadlocked (robots stopped short of their slot)
DEADLOCK_WINDOW = 5.0
# |z_e| below which a follower counts as converged, without odometry noise [m]
FORMATION_TOLERANCE = 0.05


@jitable(inline=True)
def formation_tolerance(r, l, sigma_xy, sigma_theta):
    """A follower has converged when |z_e| < FORMATION_TOLERANCE plus three standard
    deviations of what odometry noise leaves in z_e: the VR point, |(r, l)| from the robot,
    inherits sigma_xy + sigma_theta |(r, l)| (0 without noise)."""
    return FORMATION_TOLERANCE + 3.0 * (sigma_xy + sigma_theta * norm2(r, l))


@jitable(inline=True)
def settle_update(t, poses, ref, clearance, sigma_xy, sigma_theta, final):
    """Note the instants at which a follower is not (yet) in formation."""
    for n in range(len(poses)):
        if n != ref:
            ex, ey = formation_error(poses[n], poses[ref], clearance[n][0], clearance[n][1])
            if norm2(ex, ey) >= formation_tolerance(clearance[n][0], clearance[n][1],
                                                    sigma_xy, sigma_theta):
                final[n][F_UNSETTLED] = t


@jitable(inline=True)
def effort_update(n, u, dt, final):
    """Fold robot n's applied command u = (v, omega) over a step into its effort and peak."""
    final[n][F_EFFORT] += (u[0] * u[0] + u[1] * u[1]) * dt
    if abs(u[0]) > final[n][F_PEAK]:
        final[n][F_PEAK] = abs(u[0])


@jitable(inline=True)
def metrics_update(t, poses, ref, min_pair, max_range):
    """Fold one instant's poses into the closest approaches and farthest ranges."""
    R = len(poses)
    p = 0
    for a in range(R):
        for b in range(a + 1, R):
            rho = norm2(poses[a][0] - poses[b][0], poses[a][1] - poses[b][1])
            if rho < min_pair[p][0]:
                min_pair[p][0] = rho
                min_pair[p][1] = t
            p += 1
    for n in range(R):
        if n != ref:
            rho = norm2(poses[n][0] - poses[ref][0], poses[n][1] - poses[ref][1])
            if rho > max_range[n][0]:
                max_range[n][0] = rho
                max_range[n][1] = t


@jitable
def final_formation_errors(poses, ref, clearance, out, column=F_ERROR):
    """|z_e| (eq. 8) of every follower at the last instant (or DEADLOCK_WINDOW before it:
    ``column`` F_EARLIER), into ``out[n][column]``."""
    for n in range(len(poses)):
        if n != ref:
            ex, ey = formation_error(poses[n], poses[ref], clearance[n][0], clearance[n][1])
            out[n][column] = norm2(ex, ey)


def formation_tolerances(sc):
    """formation_tolerance of each robot of a Scenario, by index (the reference's unused)."""
    return [formation_tolerance(*(rb.clearance or (0.0, 0.0)), *sc.odom_noise)
            for rb in sc.robots]


def new_accumulators(R):
    """(min_pair, max_range) before the first instant, as lists."""
    return ([[math.inf, 0.0] for _ in range(R * (R - 1) // 2)],
            [[0.0, 0.0] for _ in range(R)])


def yield_time(events, duration):
    """(times the reference yielded, seconds it spent yielding) of a run's event dicts
    (reference_yield.py: a yield lasts until its resume, or the run's end)."""
    count, total, since = 0, 0.0, None
    for e in events:
        if e['kind'] == 'reference_yield':
            count, since = count + 1, e['t']
        elif e['kind'] == 'reference_resume' and since is not None:
            total, since = total + e['t'] - since, None
    return count, total + (duration - since if since is not None else 0.0)


def unsettled(names, events, final, tolerances, stuck):
    """Why a run did not converge, follower by follower: each follower out of its tolerance
    at the end, its |z_e| (eq. 8), whether it was stuck (moved by at most 10% over the last
    DEADLOCK_WINDOW) and the last event about it ({kind, t, other}; None: no event said
    anything of it, it was still closing in)."""
    out = {}
    for i in range(1, len(names)):
        if final[i][F_ERROR] < tolerances[i]:
            continue
        last = None
        for e in events:
            if e['robot'] == names[i]:
                last = {'kind': e['kind'], 't': float(e['t']), 'other': e.get('other') or ''}
        out[names[i]] = {'error': float(final[i][F_ERROR]), 'stuck': bool(stuck[i]),
                         'last_event': last}
    return out


def unsettled_words(block):
    """An ``unsettled`` block in a line: 'follower4 4.20 m off, stuck: stalled (follower6)
    at 14.20 s; ...' ('' when every follower converged)."""
    words = []
    for name, u in block.items():
        e = u['last_event']
        said = 'no event' if e is None else (
            f"{e['kind']}" + (f" ({e['other']})" if e['other'] else '') + f" at {e['t']:.2f} s")
        words.append(f"{name} {u['error']:.2f} m off{', stuck' if u['stuck'] else ''}: {said}")
    return '; '.join(words)


def summarize(names, D, R_bar, events, min_pair, max_range, final, counts=None,
              tolerances=None, dt=0.0):
    """The metrics block of the JSON contract (docs/json.md), with the verdicts a reader checks
    first; ``events`` as dicts, ``final`` the rows (FINAL_FLOATS) per robot index,
    ``counts`` the step counters of COUNTS (a run has them, a bag does not; a run's final
    rows also hold effort and peak speed); ``tolerances`` per robot index: whether it
    converged and when (the first instant, on the step ``dt``, from which every follower
    stays within its tolerance)."""
    keys = [f'{a}-{b}' for a, b in robot_pairs(names)]
    worst = min(range(len(keys)), key=lambda p: min_pair[p][0])
    followers = range(1, len(names))
    ll_errors = [e['l_error'] for e in events if e['kind'] == RETURN_TO_VR]
    out = {
        'min_distance': {'value': float(min_pair[worst][0]), 'pair': keys[worst],
                         't': float(min_pair[worst][1])},
        'min_distance_by_pair': {k: float(min_pair[p][0]) for p, k in enumerate(keys)},
        'max_distance_from_reference': {names[i]: float(max_range[i][0]) for i in followers},
        'final_formation_error': {names[i]: float(final[i][F_ERROR]) for i in followers},
        'switches': sum(e['kind'] == SWITCH_TO_LL for e in events),
        'unresolved': sum(e['kind'] == UNRESOLVED for e in events),
        'll_target_error_max': max(ll_errors) if ll_errors else None,
        'physical_contact': bool(min_pair[worst][0] <= 2.0 * D),
        'within_range': all(max_range[i][0] <= R_bar for i in followers),
    }
    if tolerances is not None:
        ok = all(final[i][F_ERROR] < tolerances[i] for i in followers)
        last = max(final[i][F_UNSETTLED] for i in followers)
        out['converged'] = ok
        out['time_to_converge'] = (float(last + dt) if last >= 0.0 else 0.0) if ok else None
        stuck = [final[i][F_ERROR] >= tolerances[i] and abs(
            final[i][F_ERROR] - final[i][F_EARLIER]) <= 0.1 * final[i][F_ERROR]
            for i in range(len(names))]
        out['deadlocked'] = (not ok) and any(stuck[i] for i in followers)
        out['unsettled'] = unsettled(names, events, final, tolerances, stuck)
    if counts is not None:
        out.update({k: int(counts[i]) for i, k in enumerate(COUNTS)})
        out['control_effort'] = float(sum(final[i][F_EFFORT] for i in followers))
        out['peak_speed'] = float(max(final[i][F_PEAK] for i in followers))
    return out

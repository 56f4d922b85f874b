"""One run, step by step: what the node graph does, in the same order and on the same floats
(jitable: the engine compiles ``run_samples``; run as Python it is the same text).

Each step: observe every pose (headings as they arrive through a quaternion), run the
switching logic (Fig. 1), fold the metrics, compute each robot's command from what reaches it
(the reference and, in l-l, the leaders while within R_bar, held for input_timeout), step
every robot with its model. The odometry twist a robot reports is the command it applied
during the previous step (zero before the first).

Arrays of one sample (R robots, index 0 the reference): ``pose``/``obs`` (R, 3), ``trig``
(R, 2: cos, sin of each pose's heading, kept with it, robot_model.py), ``applied``
and ``cmd`` (R, 2), the switching state (``mode``, ``leaders``, the l-l phase ``phase_f``
and ``phase_i``, ``unresolved``: switching.py), the controller state ``ctl`` (R,
CTL_FLOATS), the monitor's ``active`` (R, MONITOR_FLAGS), the hold ``held_t`` (R, R) and
``held`` (R, R, 4), the metrics (``metrics.py``), ``counts`` (len(COUNTS),), ``final``
(R, FINAL_FLOATS),
the events (``ev_i``, ``ev_f`` and the counts ``ev_n`` (2,): events, trajectory rows), the
trajectory ``traj_t`` (K,), ``traj`` (K, R, 3), ``traj_mode`` (K, R).
"""

from .collision import heard_by, robot_distance
from .disturbance import delayed_command, observed_pose
from .follower import NO_FILTER, ST_OK, follower_command, monitor_update
from .hold import hold_fresh, hold_put
from .jit import jitable
from .kinematics import wire_heading
from .lookahead import LOOK_SIZE
from .metrics import (DEADLOCK_WINDOW, F_EARLIER, N_FILTER_STOP, N_FILTERED, N_LIMITED,
                      N_NO_LINK, N_REJECTED, N_SATURATED, N_SINGULAR, effort_update,
                      final_formation_errors, metrics_update, settle_update)
from .reference import reference_command
from .robot_model import model_step
from .switching import LL, S_LD0, S_LD1, S_T0, S_TR, switching_update
from .timebase import step_time

# the scenario's numbers, in the float vector ``param_f`` and the integer vector ``param_i``
(P_D, P_d, P_R_BAR, P_T_R, P_GAIN0, P_GAIN1, P_LD0, P_LD1, P_MARGIN, P_SINGULAR, P_V_BOUND,
 P_OMEGA_BOUND, P_V_MAX, P_OMEGA_MAX, P_ACCEL_MAX, P_ALPHA_MAX, P_INPUT_TIMEOUT, P_DT, P_U_R0,
 P_U_R1, P_SINE_AMPLITUDE, P_SINE_PERIOD, P_SAFETY_MARGIN, P_SAFETY_RATE, P_NOISE_XY,
 P_NOISE_TH, P_ROBUST, P_BAND, P_CBF_PROJECTION, P_LOOK) = range(30)
# param_f[P_LOOK:] is the lookahead's vector (lookahead.py)
PF_SIZE = P_LOOK + LOOK_SIZE
# I_FROM, I_TO: run_sample advances steps I_FROM <= k < I_TO (the run: 0 to I_STEPS + 1)
(I_P, I_Q, I_DESIGN, I_PATH, I_STEPS, I_RECORD_EVERY, I_FILTER, I_MODEL, I_FROM, I_TO,
 I_STRATEGY, I_ATTRACTOR, I_SEED) = range(13)
PI_SIZE = 13


@jitable(inline=True)
def _pose(a, n):
    return (a[n][0], a[n][1], a[n][2])


@jitable(inline=True)
def _observe(obs, pose, sigma_xy, sigma_theta, seed, k):
    """Every pose as odometry reports it at step k (noise, then the heading through a
    quaternion), into ``obs``."""
    for n in range(len(pose)):
        seen = observed_pose(_pose(pose, n), sigma_xy, sigma_theta, seed, k, n)
        obs[n][0] = seen[0]
        obs[n][1] = seen[1]
        obs[n][2] = wire_heading(seen[2])


@jitable(inline=True)
def _relay(held_t, held, obs, applied, n, m, t, R_bar):
    """Robot m's state reaches follower n while the two are within R_bar."""
    if robot_distance(obs[n], obs[m]) <= R_bar:
        hold_put(held_t, held, m, t, _pose(obs, m), applied[m][0])


@jitable
def run_sample(param_f, param_i, order, clearance, pose, trig, applied, obs, cmd, queue, roll,
               mode, leaders, phase_f, phase_i, unresolved, ctl, active, held_t, held, min_pair,
               max_range, counts, final, ev_i, ev_f, ev_n, traj_t, traj, traj_mode):
    """Advance one sample from its state over steps I_FROM <= k < I_TO of param_i (module
    docstring); step I_STEPS observes, records and ends the run. ``order`` = (priorities,
    robots by priority); ``queue`` (R, delay steps, 2): the commands on their way; ``ev_n``
    = (events, trajectory rows); param_i[I_SEED]: the sample's odometry noise."""
    prio, by_prio = order[0], order[1]
    look = param_f[P_LOOK:]
    seed = param_i[I_SEED]
    R = len(by_prio)
    ref = 0
    D, d, R_bar = param_f[P_D], param_f[P_d], param_f[P_R_BAR]
    T_r, dt = param_f[P_T_R], param_f[P_DT]
    gain = (param_f[P_GAIN0], param_f[P_GAIN1])
    l_fixed = (param_f[P_LD0], param_f[P_LD1])
    u_r = (param_f[P_U_R0], param_f[P_U_R1])
    limits = (param_f[P_V_MAX], param_f[P_OMEGA_MAX], param_f[P_ACCEL_MAX], param_f[P_ALPHA_MAX])
    timeout = param_f[P_INPUT_TIMEOUT]
    p, q, steps, every = param_i[I_P], param_i[I_Q], param_i[I_STEPS], param_i[I_RECORD_EVERY]
    attractor = (param_i[I_ATTRACTOR], param_f[P_ROBUST], param_f[P_BAND])
    safety = (param_f[P_SAFETY_MARGIN], param_f[P_SAFETY_RATE], R_bar, dt,
              param_f[P_CBF_PROJECTION])
    nd = len(queue[0])
    late = steps - int(DEADLOCK_WINDOW / dt + 0.5)
    sigma_xy, sigma_th = param_f[P_NOISE_XY], param_f[P_NOISE_TH]
    hears_all = param_i[I_FILTER] != NO_FILTER
    bounds = (param_f[P_V_BOUND], param_f[P_OMEGA_BOUND])
    for k in range(param_i[I_FROM], min(param_i[I_TO], steps + 1)):
        t = step_time(k, dt)
        _observe(obs, pose, sigma_xy, sigma_th, seed, k)
        switching_update(t, obs, prio, by_prio, clearance, ref, D, d, R_bar, T_r,
                         param_i[I_DESIGN], l_fixed, param_f[P_MARGIN], param_i[I_STRATEGY],
                         look, roll, mode, leaders, phase_f, phase_i, unresolved, ev_i, ev_f,
                         ev_n)
        # the metrics and the record are of the true poses (the odometry's, without noise)
        metrics_update(t, pose, ref, min_pair, max_range)
        settle_update(t, pose, ref, clearance, sigma_xy, sigma_th, final)
        if k % every == 0 or k == steps:
            row = ev_n[1]
            if row < len(traj_t):
                traj_t[row] = t
                for n in range(R):
                    traj[row][n][0] = pose[n][0]
                    traj[row][n][1] = pose[n][1]
                    traj[row][n][2] = wire_heading(pose[n][2])
                    traj_mode[row][n] = mode[n]
            ev_n[1] = row + 1
        if k == late:
            final_formation_errors(pose, ref, clearance, final, F_EARLIER)
        if k == steps:
            _observe(obs, pose, 0.0, 0.0, seed, k)      # the true poses, as odometry reads
            final_formation_errors(obs, ref, clearance, final)
            break
        u = reference_command(param_i[I_PATH], u_r, param_f[P_SINE_AMPLITUDE],
                              param_f[P_SINE_PERIOD], t, (applied[ref][0], applied[ref][1]), dt,
                              limits)
        cmd[ref][0] = u[0]
        cmd[ref][1] = u[1]
        for n in range(1, R):
            ll = mode[n] == LL
            a, b = (leaders[n][0], leaders[n][1]) if ll else (ref, ref)
            if hears_all:               # a safety filter hears every robot within R_bar
                for m in range(R):
                    if m != n:
                        _relay(held_t[n], held[n], obs, applied, n, m, t, R_bar)
            else:
                for m in heard_by(ref, ll, a, b):
                    if m >= 0:
                        _relay(held_t[n], held[n], obs, applied, n, m, t, R_bar)
            has_ref = hold_fresh(held_t[n], ref, t, timeout)
            has_leaders = ll and hold_fresh(held_t[n], a, t, timeout) and \
                hold_fresh(held_t[n], b, t, timeout)
            heard = held[n]
            T_phase = phase_f[n][S_TR] if ll else T_r
            v, w, status, singular, saturated, limited, filtered, stopped, _ = follower_command(
                ctl[n], _pose(obs, n), has_ref, _pose(heard, ref), heard[ref][3], ll, has_leaders,
                (_pose(heard, a), _pose(heard, b)), (heard[a][3], heard[b][3]),
                (phase_f[n][S_LD0], phase_f[n][S_LD1]), phase_f[n][S_T0],
                (clearance[n][0], clearance[n][1]), gain, D, p, q,
                T_phase, param_f[P_SINGULAR], attractor,
                param_i[I_FILTER], (n, ref, k % nd if nd > 0 else 0), held_t[n], held[n], t,
                timeout, safety, queue[n], bounds, dt, limits)
            if status != ST_OK:
                counts[N_NO_LINK] += 1
            if singular:
                counts[N_SINGULAR] += 1
            if saturated:
                counts[N_SATURATED] += 1
            if limited:
                counts[N_LIMITED] += 1
            if filtered >= 0:
                counts[N_FILTERED] += 1
            if stopped:
                counts[N_FILTER_STOP] += 1
            monitor_update(active[n], t, n, status, singular, saturated, limited, filtered,
                           stopped, ev_i, ev_f, ev_n)
            cmd[n][0] = v
            cmd[n][1] = w
        for n in range(R):
            sent = delayed_command(queue[n], k, (cmd[n][0], cmd[n][1]))
            nxt, cs, u, ok = model_step(param_i[I_MODEL], _pose(pose, n),
                                        (trig[n][0], trig[n][1]), sent,
                                        (applied[n][0], applied[n][1]), dt, limits)
            trig[n][0] = cs[0]
            trig[n][1] = cs[1]
            if not ok:
                counts[N_REJECTED] += 1
            pose[n][0] = nxt[0]
            pose[n][1] = nxt[1]
            pose[n][2] = nxt[2]
            applied[n][0] = u[0]
            applied[n][1] = u[1]
            if n != ref:
                effort_update(n, u, dt, final)


def run_samples(param_f, param_i, order, clearance, seed, pose, trig, applied, obs, cmd, queue,
                roll, mode, leaders, phase_f, phase_i, unresolved, ctl, active, held_t, held,
                min_pair, max_range, counts, final, ev_i, ev_f, ev_n, traj_t, traj, traj_mode):
    """run_sample for each sample s of arrays with a leading sample axis (``seed``: each
    sample's noise seed). (CPython calls a function of more than 30 arguments through a
    tuple, which numba cannot compile: run_sample keeps to 30.)"""
    for s in range(len(pose)):
        param_i[I_SEED] = seed[s]
        run_sample(param_f, param_i, order, clearance, pose[s], trig[s], applied[s], obs[s],
                   cmd[s], queue[s], roll[s], mode[s], leaders[s], phase_f[s], phase_i[s],
                   unresolved[s], ctl[s], active[s], held_t[s], held[s], min_pair[s],
                   max_range[s], counts[s], final[s], ev_i[s], ev_f[s], ev_n[s], traj_t[s],
                   traj[s], traj_mode[s])

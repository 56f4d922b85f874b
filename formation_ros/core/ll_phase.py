"""The layout of a robot's switching state (switching.py), shared with the lookahead design
that reads the other robots' phases, and the bundles the switching logic is given."""

import typing

VR, LL = 0, 1
# a robot's l-l phase, floats: t_start, l_desired (2), P_x (2), theta_a, theta_b, T_r of
# the phase; then the lookahead's progress check in VR: the time and |z_e| of its last
# checkpoint, the sum and count of |z_e| in the window before the next (under odometry
# noise); the last time it was not held (switching._held); a robot in VR whose design kept
# no rollout (waits): the time before which it is not designed for again, and when its wait
# began
(S_T0, S_LD0, S_LD1, S_TX, S_TY, S_THETA_A, S_THETA_B, S_TR, S_CHECK_T, S_CHECK_E,
 S_CHECK_SUM, S_CHECK_N, S_FREE_T, S_RETRY_T, S_WAIT_T0) = range(15)
SW_FLOATS = 15
# ints: case, design, target in area; then the stalled robot it yields for this step (-1:
# none; itself: its own stall, switching.py)
S_CASE, S_DESIGN, S_IN_AREA, S_YIELD_FOR = range(4)
SW_INTS = 4


class Formation(typing.NamedTuple):
    """Who the robots are to each other: ``prio[i]`` robot i's priority number (smaller is
    higher, assumption iv), ``by_prio`` the robots from the highest priority down,
    ``clearance[i]`` its slot (r, l) (Definition 2; (0, 0) for the reference)."""

    prio: object
    by_prio: object
    clearance: object


class SwitchingRules(typing.NamedTuple):
    """The switching logic's numbers: the strategy's capabilities (strategy.Capabilities),
    the P_x design (FIXED / AUTO, sec. 3.4), D, d (eq. 5), R_bar, T_r, the fixed
    (l_13^d, l_23^d), the automatic P_x's margin and whether the poses heard carry
    odometry noise (``odom_noise`` declared: the progress check takes a mean, _stalled)."""

    caps: tuple
    design: int
    D: float
    d: float
    R_bar: float
    T_r: float
    l_fixed: tuple
    margin: float
    noisy: bool


class SwitchState(typing.NamedTuple):
    """The switching logic's state: ``mode[i]`` (VR / LL), ``leaders[i]`` (2), the phase
    ``phase_f[i]`` (SW_FLOATS) and ``phase_i[i]`` (SW_INTS), ``unresolved[i]`` (said once
    per episode), and the lookahead's scratch: ``roll`` (R, ROLL_FLOATS) and ``roll_t`` (R,:
    when its safety filter heard each robot)."""

    mode: object
    leaders: object
    phase_f: object
    phase_i: object
    unresolved: object
    roll: object
    roll_t: object

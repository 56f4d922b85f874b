"""A follower's controller: VR tracking (eq. 9) or l-l control (eq. 19) as its mode says.

The same class drives the offline runner and the follower node, so both compute the same
command from the same inputs.
"""

import dataclasses

from .ll_control import ll_control, ll_distances
from .terminal_attractor import attractor_gain
from .virtual_robot import vr_tracking_control

OK = 'ok'
NO_REFERENCE = 'no_reference'
NO_LEADERS = 'no_leaders'


@dataclasses.dataclass(frozen=True)
class FollowerCommand:
    v: float
    omega: float
    mode: str               # 'vr' or 'll'
    status: str             # OK, NO_REFERENCE, NO_LEADERS
    singular: bool = False  # l-l: B_ll was near singular and the command was damped
    distances: tuple = ()   # l-l: (l_13, l_23)


class FollowerController:
    """Holds the attractor gains of the current l-l phase; everything else is stateless."""

    def __init__(self, scenario, name):
        rb = scenario.robot(name)
        if rb.clearance is None:
            raise ValueError(f'{name}: is the reference, not a follower')
        self.sc = scenario
        self.name = name
        self.r, self.l = rb.clearance
        self._phase = None
        self._z0 = (0.0, 0.0)
        self._alpha = (0.0, 0.0)

    def command(self, own_pose, reference, assignment=None, leaders=None):
        """``reference``: (pose, v_r) or None when the link is down; ``assignment``: the
        LLAssignment of an l-l phase, None for VR; ``leaders``: name -> (pose, v)."""
        sc = self.sc
        if assignment is None:
            self._phase = None
            if reference is None:
                return FollowerCommand(0.0, 0.0, 'vr', NO_REFERENCE)
            ref_pose, v_r = reference
            v, w = vr_tracking_control(own_pose, ref_pose, v_r, self.r, self.l, sc.gain)
            return FollowerCommand(v, w, 'vr', OK)
        names = assignment.leaders
        if leaders is None or any(n not in leaders for n in names):
            return FollowerCommand(0.0, 0.0, 'll', NO_LEADERS)
        poses = [leaders[n][0] for n in names]
        speeds = [leaders[n][1] for n in names]
        if self._phase != assignment.t_start:
            # first step of a phase: alpha from l(0) so that l reaches l^d at T_r (eq. A5)
            self._phase = assignment.t_start
            l0 = ll_distances(own_pose, poses, sc.D)
            self._z0 = tuple(ld - l for ld, l in zip(assignment.l_desired, l0))
            self._alpha = tuple(attractor_gain(z, sc.T_r, sc.p, sc.q) for z in self._z0)
        res = ll_control(own_pose, poses, speeds, assignment.l_desired, self._z0, self._alpha,
                         sc.p, sc.q, sc.D, sc.singular_threshold, sc.v_bound, sc.omega_bound)
        return FollowerCommand(res.v, res.omega, 'll', OK, res.singular, res.distances)

"""The paper's mathematics and every step's logic, pure Python and numpy (compiled by
``engine`` for the offline runs), with no middleware import."""

from .accessible_area import (auto_target, clockwise_angle, in_accessible_area, target_case,
                              target_point)
from .collision import collision_function, in_collision, in_contact, robot_distance
from .follower import FollowerCommand, FollowerController
from .kinematics import (finite_command, quaternion_to_yaw, rk4_step, unicycle_rates,
                         wire_heading, wrap_angle, yaw_to_quaternion)
from .ll_control import (ll_control, ll_distances, ll_geometry, ll_input_matrix, ll_rates,
                         point_ahead)
from .scenario import Scenario, ScenarioError, load_scenario, scenario_from_parameters
from .switching import (Event, LLAssignment, RETURN_TO_VR, SWITCH_TO_LL, SwitchingLogic,
                        UNRESOLVED, formation_target)
from .terminal_attractor import (attractor_gain, attractor_rate, attractor_solution,
                                 check_exponent, real_power)
from .virtual_robot import (check_clearance, formation_error, virtual_robot_pose,
                            virtual_robot_rates, vr_input_matrix, vr_tracking_control)

__all__ = [name for name in dir() if not name.startswith('_')]

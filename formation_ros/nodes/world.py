"""The world process: the sim and the supervisor, two nodes in one process with one executor
(as a ROS 2 component container would hold them). Neither is a robot; together they stand
for the ceiling camera and the radio. Each step's odometry then reaches the supervisor
inside the process (Fast DDS delivers intra-process), so a lockstep step crosses two
processes instead of three: x1.x the steps/s of one process per node (docs/performance.md).

The sim runs on the wall clock (it is the clock's source), the supervisor on sim time in
lockstep. The process keeps running once the sim is done, so the supervisor's latched events
stay readable, until it is shut down (SIGINT/SIGTERM), like the supervisor alone.
"""

from rclpy.parameter import Parameter

from .common import run_node
from .sim import SimNode
from .supervisor import SupervisorNode


def make_world():
    sim = SimNode(parameter_overrides=[Parameter('use_sim_time', value=False)])
    try:
        supervisor = SupervisorNode(parameter_overrides=[
            Parameter('use_sim_time', value=sim.sc.mode == 'lockstep')])
    except Exception:
        sim.destroy_node()
        raise
    return [sim, supervisor]


def main(args=None):
    raise SystemExit(run_node(make_world, args, 'world'))


if __name__ == '__main__':
    main()

"""The world process: the sim and the supervisor, two nodes in one process with one executor
(as a ROS 2 component container would hold them). Neither is a robot; together they stand
for the ceiling camera and the radio. The sim hands each odometry message it publishes to
the supervisor in the process (the very bytes of /<robot>/odom, as rclcpp's intra-process
communication would), so a lockstep step crosses two processes instead of three
(docs/performance.md has what it gains).

The sim runs on the wall clock (it is the clock's source), the supervisor on sim time in
lockstep. The process keeps running once the sim is done, so the supervisor's latched events
stay readable, until it is shut down (SIGINT/SIGTERM), like the supervisor alone.
"""

import functools

from rclpy.parameter import Parameter

from .common import end_process, run_node
from .sim import SimNode
from .supervisor import SupervisorNode


def hand_odometry(sim, supervisor):
    """The sim hands every odometry message it publishes to the supervisor (built with
    in_process_odometry=True) in this process, and the supervisor sends each follower's
    supervision right after that follower's odometry (the reference's goes out first)."""
    sim.add_in_process_reader(
        lambda: supervisor.ready, supervisor.take_odometry,
        {n: functools.partial(supervisor.release_supervision, n) for n in supervisor.supervised})


def make_world(context=None, sim_overrides=()):
    """The world process's nodes: the sim (on the wall clock, the clock's source) and the
    supervisor (on sim time in lockstep), the sim handing it odometry."""
    ctx = {} if context is None else {'context': context}
    sim = SimNode(parameter_overrides=[Parameter('use_sim_time', value=False),
                                       *sim_overrides], **ctx)
    try:
        supervisor = SupervisorNode(in_process_odometry=True, parameter_overrides=[
            Parameter('use_sim_time', value=sim.sc.mode == 'lockstep')], **ctx)
    except Exception:
        sim.destroy_node()
        raise
    hand_odometry(sim, supervisor)
    return [sim, supervisor]


def main(args=None):
    end_process(run_node(make_world, args, 'world'))


if __name__ == '__main__':
    main()

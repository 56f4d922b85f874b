"""The whole node graph in one process: for tests and benchmarks (the scripts start one
process per robot instead). Same nodes, same parameters, one executor."""

import time

import rclpy
from .nodes.common import make_executor
from rclpy.parameter import Parameter

from .nodes.follower import FollowerNode
from .nodes.reference import ReferenceNode
from .nodes.sim import SimNode
from .nodes.supervisor import SupervisorNode


def ros_args(params_file, overrides=()):
    """rclpy arguments for a parameter file plus `-p name:=value` overrides."""
    args = ['--ros-args', '--params-file', params_file]
    for key, value in overrides:
        args += ['-p', f'{key}:={value}']
    return args


def build_graph(context, robots, reference, sim_time=True, record=None):
    """Nodes of every robot, the supervisor and the sim, bound to ``context``; all but the
    sim (the clock's source) on sim time. ``record``: a bag folder to record into."""
    st = [Parameter('use_sim_time', value=sim_time)]
    nodes = []
    if record is not None:
        from .bag.recorder import RecorderNode
        nodes.append(RecorderNode(context=context,
                                  parameter_overrides=[Parameter('output', value=str(record))]))
    nodes.append(SupervisorNode(context=context, parameter_overrides=st))
    for name in robots:
        cls = ReferenceNode if name == reference else FollowerNode
        nodes.append(cls(context=context, namespace=name, parameter_overrides=st))
    nodes.append(SimNode(context=context, parameter_overrides=[
        Parameter('wait_for_recorder', value=record is not None)]))
    return nodes


def run_in_process(params_file, overrides=(), domain_id=None, timeout=600.0, record=None):
    """Run a scenario through the node graph in this process until the sim is done,
    recording into the bag folder ``record`` if given.

    Returns (sim, supervisor, wall seconds of the stepping). Every node and the context are
    torn down (the bag finalized) before it returns.
    """
    from .core.scenario import load_scenario
    import yaml
    sc = load_scenario(params_file, [(k, yaml.safe_load(str(v))) for k, v in overrides])
    ctx = rclpy.Context()
    kwargs = {} if domain_id is None else {'domain_id': domain_id}
    rclpy.init(args=ros_args(params_file, overrides), context=ctx, **kwargs)
    nodes, executor = [], None
    try:
        nodes = build_graph(ctx, [rb.name for rb in sc.robots], sc.reference.name,
                            sim_time=sc.mode == 'lockstep', record=record)
        # one executor for many nodes: the EventsExecutor is 2.3x faster here
        executor = make_executor(ctx, default='events')
        for n in nodes:
            executor.add_node(n)
        sim = nodes[-1]
        sup = next(n for n in nodes if isinstance(n, SupervisorNode))
        deadline = time.monotonic() + timeout
        t_start = None
        while not sim.finished:
            executor.spin_once(timeout_sec=0.05)
            if t_start is None and sim.started:
                t_start = time.monotonic()
            if time.monotonic() > deadline:
                raise TimeoutError(f'graph did not finish within {timeout} s '
                                   f'(step {sim.k} of {sim.steps})')
        # let the last step's commands and events drain
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.02)
        return sim, sup, time.monotonic() - (t_start or time.monotonic())
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        for n in reversed(nodes):
            n.on_shutdown()
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)

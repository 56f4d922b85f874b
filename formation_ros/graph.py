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
from .nodes.world import hand_odometry


def ros_args(params_file, overrides=()):
    """rclpy arguments for a parameter file plus `-p name:=value` overrides."""
    args = ['--ros-args', '--params-file', params_file]
    for key, value in overrides:
        args += ['-p', f'{key}:={value}']
    return args


def build_graph(context, robots, reference, sim_time=True, record=None, world=False):
    """Nodes of every robot, the supervisor and the sim, bound to ``context``; all but the
    sim (the clock's source) on sim time. ``record``: a bag folder to record into.
    ``world``: the sim hands odometry to the supervisor as in the world process (then the
    supervisor cannot be taken out alone)."""
    st = [Parameter('use_sim_time', value=sim_time)]
    nodes = []
    if record is not None:
        from .nodes.recorder import RecorderNode
        nodes.append(RecorderNode(context=context,
                                  parameter_overrides=[Parameter('output', value=str(record))]))
    supervisor = SupervisorNode(context=context, parameter_overrides=st,
                                in_process_odometry=world)
    nodes.append(supervisor)
    for name in robots:
        cls = ReferenceNode if name == reference else FollowerNode
        nodes.append(cls(context=context, namespace=name, parameter_overrides=st))
    sim = SimNode(context=context, parameter_overrides=[
        Parameter('wait_for_recorder', value=record is not None)])
    nodes.append(sim)
    if world:
        hand_odometry(sim, supervisor)
    return nodes


class Graph:
    """The node graph of a scenario in one process, to drive step by step: spin until a
    condition holds, take a node out (as if its process died), put a new one in.
    A context manager: every node and the context are torn down on exit."""

    def __init__(self, params_file, overrides=(), domain_id=None, record=None,
                 executor='events', world=False):
        from .core.scenario import load_scenario, ros_yaml
        from .nodes.node_params import ALL
        self.sc = load_scenario(params_file, [(k, ros_yaml(str(v))) for k, v in overrides
                                              if k not in ALL])
        self.ctx = rclpy.Context()
        kwargs = {} if domain_id is None else {'domain_id': domain_id}
        rclpy.init(args=ros_args(params_file, overrides), context=self.ctx, **kwargs)
        self.world = world
        self.nodes, self.executor = [], None
        try:
            self.nodes = build_graph(self.ctx, [rb.name for rb in self.sc.robots],
                                     self.sc.reference.name,
                                     sim_time=self.sc.mode == 'lockstep', record=record,
                                     world=world)
            # one executor for many nodes: the EventsExecutor is 2.3x faster here; tests that
            # kill a node use the SingleThreadedExecutor, which drops a removed node at once
            self.executor = make_executor(self.ctx, default=executor)
            for n in self.nodes:
                self.executor.add_node(n)
        except Exception:
            self.close()
            raise

    @property
    def sim(self):
        return next(n for n in self.nodes if isinstance(n, SimNode))

    @property
    def supervisor(self):
        return next((n for n in self.nodes if isinstance(n, SupervisorNode)), None)

    def node(self, robot):
        return next(n for n in self.nodes if getattr(n, 'robot', None) == robot)

    def spin_until(self, predicate, timeout=60.0, what='condition', future=None):
        """Spin until ``predicate()`` holds: an event at a time, or, given the ``future``
        the predicate waits for, in slices the executor spins without coming back to Python
        for every event (as a node process does, common.run_node)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if future is None:
                self.executor.spin_once(timeout_sec=0.05)
            else:
                self.executor.spin_until_future_complete(future, timeout_sec=0.1)
            if not predicate() and time.monotonic() > deadline:
                raise TimeoutError(f'{what} not reached within {timeout} s (sim step '
                                   f'{self.sim.k} of {self.sim.steps})')

    def spin_to_end(self, timeout=600.0):
        """Spin until the sim is done (its ``end`` future), in slices."""
        end = self.sim.end
        self.spin_until(end.done, timeout, 'end of the run', future=end)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def kill(self, node):
        """Take a node out without a goodbye, as a SIGKILL would: no zero command, nothing."""
        if self.world and isinstance(node, (SimNode, SupervisorNode)):
            raise ValueError('a world graph: the sim and the supervisor share one process')
        self.executor.remove_node(node)
        self.nodes.remove(node)
        node.destroy_node()

    def start(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def close(self):
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
        for n in reversed(self.nodes):
            if hasattr(n, 'on_shutdown'):
                n.on_shutdown()
            n.destroy_node()
        self.nodes = []
        rclpy.try_shutdown(context=self.ctx)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def run_in_process(params_file, overrides=(), domain_id=None, timeout=600.0, record=None,
                   world=False):
    """Run a scenario through the node graph in this process until the sim is done,
    recording into the bag folder ``record`` if given (``world``: as Graph).

    Returns (sim, supervisor, wall seconds of the stepping). Every node and the context are
    torn down (the bag finalized) before it returns.
    """
    with Graph(params_file, overrides, domain_id, record, world=world) as g:
        sim = g.sim
        g.spin_until(lambda: sim.started, timeout, 'graph matched')
        t_start = time.monotonic()
        g.spin_to_end(timeout)
        wall = time.monotonic() - t_start
        g.spin_for(0.2)             # let the last step's commands and events drain
        return sim, g.supervisor, wall

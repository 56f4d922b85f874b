"""The whole node graph in one process: for tests and benchmarks (the scripts start one
process per robot instead). Same nodes, same parameters, one executor."""

import time

import rclpy
from rclpy.parameter import Parameter

from .nodes.common import make_executor
from .nodes.follower import FollowerNode
from .nodes.reference import ReferenceNode
from .nodes.sim import SimNode
from .nodes.supervisor import SupervisorNode
from .nodes.world import make_world
from .topology import graph_processes


def ros_args(params_file, overrides=()):
    """rclpy arguments for a parameter file plus `-p name:=value` overrides."""
    args = ['--ros-args', '--params-file', params_file]
    for key, value in overrides:
        args += ['-p', f'{key}:={value}']
    return args


def process_nodes(process, context, record=None):
    """The nodes of one process of the topology (topology.Process), bound to ``context``."""
    st = [Parameter('use_sim_time', value=process.sim_time)]
    own = [Parameter(k, value=v) for k, v in process.params]
    ns = {'namespace': process.namespace} if process.namespace else {}
    if process.exe == 'world':
        return make_world(context=context, sim_overrides=own)
    if process.exe == 'recorder':
        from .nodes.recorder import RecorderNode
        return [RecorderNode(context=context, parameter_overrides=[
            Parameter('output', value=str(record))])]
    if process.exe == 'live':
        from .nodes.live import LiveViewNode
        return [LiveViewNode(context=context)]
    cls = {'sim': SimNode, 'supervisor': SupervisorNode, 'reference': ReferenceNode,
           'follower': FollowerNode}[process.exe]
    return [cls(context=context, parameter_overrides=st + own, **ns)]


def build_graph(context, scenario, record=None, world=False):
    """Every node of the graph of ``scenario`` (topology.graph_processes: the layout
    'robots' with ``world``, the sim handing odometry to the supervisor as in the world
    process; else 'nodes'), bound to ``context``. ``record``: a bag folder to record into."""
    nodes = []
    for process in graph_processes([rb.name for rb in scenario.robots],
                                   scenario.mode == 'lockstep', 'robots' if world else 'nodes',
                                   record is not None):
        nodes += process_nodes(process, context, record)
    return nodes


class Graph:
    """The node graph of a scenario in one process, to drive step by step: spin until a
    condition holds, take a node out (as if its process died), put a new one in.
    A context manager: every node and the context are torn down on exit."""

    def __init__(self, params_file, overrides=(), domain_id=None, record=None,
                 executor='events', world=False):
        from .core.scenario import load_scenario, ros_yaml
        from .nodes.node_params import scenario_overrides
        self.sc = load_scenario(params_file, scenario_overrides(
            (k, ros_yaml(str(v))) for k, v in overrides))
        self.ctx = rclpy.Context()
        kwargs = {} if domain_id is None else {'domain_id': domain_id}
        rclpy.init(args=ros_args(params_file, overrides), context=self.ctx, **kwargs)
        self.world = world
        self.nodes, self.executor = [], None
        try:
            self.nodes = build_graph(self.ctx, self.sc, record=record, world=world)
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

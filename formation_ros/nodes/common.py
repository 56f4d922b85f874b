"""What every node's main() does: init, spin in bounded slices, stop cleanly."""

import ctypes
import faulthandler
import gc
import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.task import Future

from ..core.scenario import ScenarioError


# every node of the graph: the parameters the file and the command line give are declared
# as given (params.declare_scenario reads them back, the core checks them)
NODE_OPTIONS = {'automatically_declare_parameters_from_overrides': True}


def wall_clock():
    """A steady clock for timers that must run while sim time stands still."""
    return Clock(clock_type=ClockType.STEADY_TIME)


def make_executor(context=None, default='single'):
    """The executor to spin: FORMATION_EXECUTOR=events|single, else ``default``; both are
    driven with a timeout only (the EventsExecutor hangs otherwise). Their costs:
    docs/performance.md."""
    kind = os.environ.get('FORMATION_EXECUTOR', default)
    kw = {} if context is None else {'context': context}
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(**kw)
    if kind != 'single':
        raise ValueError(f"FORMATION_EXECUTOR: expected 'single' or 'events', got {kind!r}")
    return SingleThreadedExecutor(**kw)


PR_SET_PDEATHSIG = 1       # linux/prctl.h
PARENT_ENV = 'FORMATION_PARENT_PID'     # the run script's pid (scripts/run_graph.sh)


def process_start(pid):
    """The start time of process ``pid`` (clock ticks since boot), None when it is gone or
    a zombie: a pid and its start time name one process, even once the pid is reused."""
    try:
        with open(f'/proc/{pid}/stat', encoding='utf-8') as f:
            fields = f.read().rsplit(')', 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] in 'ZX' else fields[19]


def die_with_parent(sig=signal.SIGTERM, period=0.25):
    """End this process cleanly (``sig``, which rclpy turns into a shutdown: every node's
    on_shutdown runs, the recorder finalizes its bag) when the process that started the
    graph dies, even by SIGKILL:

    - PR_SET_PDEATHSIG: the kernel sends ``sig`` when the direct parent (the thread that
      forked this) dies; run_graph.sh starts each node itself, so that is the script;
    - a thread watching the process named by FORMATION_PARENT_PID (run_graph.sh exports
      its pid): it covers a wrapper between them (``ros2 run``, a subshell), whose death
      PDEATHSIG would not see past.

    Returns the pid watched, or None."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    except (OSError, AttributeError):       # not Linux: the watch thread alone
        pass
    try:
        pid = int(os.environ.get(PARENT_ENV, ''))
    except ValueError:
        return None
    start = process_start(pid)
    if start is None:
        # the parent died before this could watch it
        os.kill(os.getpid(), sig)
        return pid

    def watch():
        while process_start(pid) == start:
            time.sleep(period)
        print(f'formation_ros: the run script (pid {pid}) is gone; stopping', file=sys.stderr,
              flush=True)
        os.kill(os.getpid(), sig)
    threading.Thread(target=watch, name='parent-watch', daemon=True).start()
    return pid


def end_process(code):
    """Leave a node's process with ``code`` once run_node has destroyed its nodes and shut
    rclpy down: its output flushed, then os._exit, past the interpreter's finalization. A
    node whose run script was killed (die_with_parent) was seen there still running 10 s
    later, in the cyclic collector inside rclpy's EventHandler.__exit__ (its SIGUSR1 stack,
    test_hardening2's sigkill test on CI); nothing of a node is left to finalize (the
    recorder closes its bag in on_shutdown)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def run_node(factory, args=None, name='node'):
    """Create the node(s) with ``factory()`` (a node or a list of nodes sharing this process
    and one executor), spin until every one is ``finished``, one has a nonzero
    ``exit_code``, or the process is shut down (SIGINT/SIGTERM, or the run script's death:
    die_with_parent).
    ``finished`` belongs to a node that ends by itself: the sim, at the end of its run (a
    property of its step count). A node without it (a robot, the supervisor, the recorder)
    runs until it is stopped, so a process holding one never ends by itself (the world
    process keeps the supervisor's latched events readable after the sim is done).

    Returns the process exit code: 0, the nodes' largest ``exit_code``, or 2 for a bad
    parameter (the message names it).
    """
    rclpy.init(args=args)
    die_with_parent()
    # a node that hangs: `kill -USR1 PID` writes every thread's Python stack to its log
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    nodes = []
    code = 0
    try:
        made = factory()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        # the EventsExecutor, the cheaper here (docs/performance.md); FORMATION_EXECUTOR=single
        executor = make_executor(default='events')
        for node in nodes:
            executor.add_node(node)
        # what exists now lives as long as the process: out of the cyclic collector's way
        # (its full collections would walk it all, a pause of milliseconds in a step)
        gc.freeze()
        # spin in slices of 0.1 s on a future that never completes: the executor handles
        # every event of a slice without coming back to Python; a finished node ends the
        # process within a slice
        never = Future()
        # ... or until a node has failed the process (a nonzero ``exit_code``: the sim that
        # saw another graph on its domain): the world process must not outlive a refusal
        while rclpy.ok() and not all(getattr(n, 'finished', False) for n in nodes) and \
                not any(getattr(n, 'exit_code', 0) for n in nodes):
            try:
                executor.spin_until_future_complete(never, timeout_sec=0.1)
            except Exception:
                if rclpy.ok():
                    raise
                break       # a callback raced the SIGINT/SIGTERM shutdown: we are stopping
        code = max(getattr(n, 'exit_code', 0) for n in nodes)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ScenarioError as exc:
        print(f'{name}: bad parameter: {exc}', file=sys.stderr)
        code = 2
    finally:
        for node in reversed(nodes):
            try:
                getattr(node, 'on_shutdown', lambda: None)()
            except Exception as exc:     # shutting down: report, never mask the exit
                print(f'{name}: on shutdown: {exc}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return code

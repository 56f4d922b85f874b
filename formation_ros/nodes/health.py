"""Each node's health on /diagnostics at 1 Hz (diagnostic_msgs/DiagnosticArray, as
rqt_robot_monitor and Foxglove's diagnostics panel read it): one DiagnosticStatus named
'formation_ros: <node>', OK / WARN / ERROR by the thresholds below, with the numbers behind
it as key-values. The counters are the node's own (its rejects, its stale inputs, the sim's
waits and re-published steps); a report says what changed over its last period."""

import array

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray

from ..wire import qos
from ..wire.cdr import Status
from ..wire.messages import ERROR, OK, WARN, diagnostic_array  # noqa: F401 (the levels)
from ..wire.topics import DIAGNOSTICS_TOPIC
from .common import wall_clock

PERIOD = 1.0                # wall seconds between reports
LOOP_PERIOD = 0.01          # a 100 Hz control loop's period [s]: what a step's compute is held to
REJECTS_ERROR = 10          # rejected messages in a period from which the node is in ERROR


class Health:
    """A node's health reporter: ``check()`` returns (level, message, {key: value}) of the
    node's state now; ``counters()`` the node's cumulative counts, whose increase over the
    period the report also gives (and judges: rejects)."""

    def __init__(self, node, check, counters=lambda: {}):
        self.node = node
        self.name = f'formation_ros: {node.get_fully_qualified_name().lstrip("/")}'
        self.check = check
        self.counters = counters
        self.last = dict(counters())
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, qos.LATCHED)
        self.timer = node.create_timer(PERIOD, self.report, clock=wall_clock())

    def status(self):
        level, message, values = self.check()
        now = dict(self.counters())
        delta = {k: now[k] - self.last.get(k, 0) for k in now}
        self.last = now
        rejected = delta.get('rejected', 0)
        if rejected >= REJECTS_ERROR:
            level, message = max(level, ERROR), f'{rejected} messages rejected in {PERIOD:g} s'
        elif rejected > 0 and level == OK:
            level, message = WARN, f'{rejected} messages rejected in {PERIOD:g} s'
        values = {**values, **now, **{f'{k} (last {PERIOD:g} s)': v for k, v in delta.items()}}
        return Status(level, self.name, message, self.node.get_name(),
                      tuple((k, str(v)) for k, v in values.items()))

    def report(self):
        self.pub.publish(diagnostic_array(self.node.get_clock().now().nanoseconds,
                                          [self.status()]))


class StepClock:
    """The compute time of each of a node's steps: wall (perf_counter) and the thread's CPU
    (thread_time: the same step without the time the OS ran other processes meanwhile, which
    on a machine with fewer cores than the graph's processes is most of a slow step's).
    ``summary()`` gives the median, 99th percentile (nearest rank) and max of each in ms and
    which step (from 0) was the slowest, and how many took longer than a 100 Hz loop's
    period (LOOP_PERIOD), the figures the issue
    "as fast as the fastest" holds the supervisor to. 16 bytes a step (about 6 MB an hour
    at 100 Hz)."""

    def __init__(self):
        self.seconds = array.array('d')
        self.cpu = array.array('d')

    def add(self, seconds, cpu):
        self.seconds.append(seconds)
        self.cpu.append(cpu)

    def summary(self):
        n = len(self.seconds)
        if n == 0:
            return {}
        out = {'steps timed': n}
        for what, times in (('compute', self.seconds), ('CPU', self.cpu)):
            raw = np.frombuffer(times, dtype=float)
            s = np.sort(raw)
            out.update({f'{what} per step, median [ms]': round(1e3 * s[(n - 1) // 2], 3),
                        f'{what} per step, 99% [ms]': round(1e3 * s[(99 * n - 1) // 100], 3),
                        f'{what} per step, max [ms]': round(1e3 * s[-1], 3),
                        f'{what}: the slowest step': int(np.argmax(raw)),
                        f'{what}: steps over {1e3 * LOOP_PERIOD:g} ms':
                            int(np.count_nonzero(raw > LOOP_PERIOD))})
        return out

    def line(self):
        """The summary as one line for a log."""
        return ', '.join(f'{k} {v}' for k, v in self.summary().items())

"""Faults the project injects on a link of the graph (there is no tc netem here): a share of
its messages lost, drawn from a seeded source so that a run repeats exactly, and a delay (a
delay line). The supervisor's relay (relay_drop_rate, relay_delay) and the sim's command path
(cmd_drop_rate, cmd_delay) use them, both seeded by fault_seed (node_params)."""

import collections
import random

from ..core.scenario import ScenarioError


class InjectedLoss:
    """Parameter ``key`` = ``rate``: the share in [0, 1) of a link's messages lost."""

    def __init__(self, key, rate, seed):
        if not 0.0 <= rate < 1.0:
            raise ScenarioError(f'{key}: must be in [0, 1), got {rate}')
        self.rate = rate
        self.rng = random.Random(seed)

    def drops(self):
        """Is the next message lost?"""
        return self.rate > 0 and self.rng.random() < self.rate


def injected_delay(key, value):
    """Parameter ``key`` = ``value``: a link's delay [s], checked."""
    if value < 0.0:
        raise ScenarioError(f'{key}: must be >= 0, got {value}')
    return value


class DelayLine:
    """A link's delay: what is put in at t [ns] reaches the far end at t + delay."""

    def __init__(self, delay):
        self.delay = int(delay * 1e9)
        self.items = collections.deque()        # (t put in, value), oldest first

    def put(self, t_ns, value):
        self.items.append((t_ns, value))

    def arrived(self, now_ns):
        """(t put in, value) of the newest that has reached the far end by ``now_ns``, or
        None while nothing has."""
        items, due = self.items, now_ns - self.delay
        while len(items) > 1 and items[1][0] <= due:
            items.popleft()
        return items[0] if items and items[0][0] <= due else None

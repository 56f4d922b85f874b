"""Faults the project injects on a link of the graph (there is no tc netem here): a share of
its messages lost, drawn from a seeded source so that a run repeats exactly, and a delay. The
supervisor's relay (relay_drop_rate, relay_delay) and the sim's command path (cmd_drop_rate,
cmd_delay) use them, both seeded by fault_seed (node_params)."""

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

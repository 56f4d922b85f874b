"""Shared fixtures: the scenarios shipped in config/ and their offline runs (run once)."""

import os

import pytest

from formation_ros.core.scenario import load_scenario
from formation_ros.runner import run_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, 'config')
# also when pytest is run by hand: discovery stays on this machine, logs in runs/
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_LOG_DIR', os.path.join(ROOT, 'runs', 'test_ros_log'))


def config_path(name):
    return os.path.join(CONFIG, name + '.yaml')


@pytest.fixture(scope='session')
def outside_run():
    return run_scenario(load_scenario(config_path('paper_outside')))


@pytest.fixture(scope='session')
def inside_run():
    return run_scenario(load_scenario(config_path('paper_inside')))

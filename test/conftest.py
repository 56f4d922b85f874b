"""Shared fixtures: the scenarios shipped in config/ and their offline runs (run once)."""

import os

import pytest

from formation_ros.core.scenario import load_scenario
from formation_ros.runner import run_scenario

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')


def config_path(name):
    return os.path.join(CONFIG, name + '.yaml')


@pytest.fixture(scope='session')
def outside_run():
    return run_scenario(load_scenario(config_path('paper_outside')))


@pytest.fixture(scope='session')
def inside_run():
    return run_scenario(load_scenario(config_path('paper_inside')))

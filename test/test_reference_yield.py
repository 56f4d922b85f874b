"""The reference yields (core/reference_yield.py): for a follower ahead of it with no room to
stop, and for a follower behind it about to fall beyond R_bar; it resumes with room to
spare, not at the threshold."""

from formation_ros.core.reference_yield import YieldRules, yield_for

import math

RULES = YieldRules(True, 2.25, 0.125, 20.0, 0.1, 25.0, 1e-3, 5.0)
UP = math.pi / 2


def test_it_yields_for_a_follower_ahead_without_room_to_stop():
    obs = [(0.0, 0.0, UP), (0.0, 6.0, UP)]
    assert yield_for(obs, [(5.0, 0.0), (0.0, 0.0)], RULES, -1) == 1
    obs[1] = (0.0, 12.0, UP)
    assert yield_for(obs, [(5.0, 0.0), (0.0, 0.0)], RULES, -1) == -1


def test_it_yields_for_a_follower_behind_about_to_fall_beyond_R_bar():
    """The reference drives north at 5 m/s; a follower 23.5 m behind it (R_bar 25) standing
    leaves no room for the reference to brake (1.125 m) and the next steps' travel: yield;
    one 15 m behind does not make it yield; at 21.5 m one driving away at 6 m/s does, one
    driving toward it does not."""
    speeds = [(5.0, 0.0), (0.0, 0.0)]
    assert yield_for([(0.0, 0.0, UP), (0.0, -23.5, UP)], speeds, RULES, -1) == 1
    assert yield_for([(0.0, 0.0, UP), (0.0, -15.0, UP)], speeds, RULES, -1) == -1
    assert yield_for([(0.0, 0.0, UP), (0.0, -21.5, UP)], [(5.0, 0.0), (-6.0, 0.0)],
                     RULES, -1) == 1
    assert yield_for([(0.0, 0.0, UP), (0.0, -21.5, UP)], [(5.0, 0.0), (6.0, 0.0)],
                     RULES, -1) == -1


def test_yielding_it_resumes_only_with_room_to_spare():
    """Yielding for the follower behind, it goes on while the room with the reference back at
    its path's speed is below the margin, though it would not start yielding there."""
    obs = [(0.0, 0.0, UP), (0.0, -23.2, UP)]
    speeds = [(0.0, 0.0), (0.0, 0.0)]
    assert yield_for(obs, [(5.0, 0.0), (0.0, 0.0)], RULES, -1) == -1
    assert yield_for(obs, speeds, RULES, 1) == 1
    obs[1] = (0.0, -18.0, UP)
    assert yield_for(obs, speeds, RULES, 1) == -1

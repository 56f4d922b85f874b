"""Definition 1 and the collision function (eqs. 4-5)."""

import pytest

from formation_ros.core.collision import (collision_function, in_collision, in_contact,
                                          robot_distance)


def test_distance_and_collision_function():
    D, d = 2.25, 1.0
    assert robot_distance((0, 0), (3, 4)) == 5.0
    assert collision_function((0, 0), (3, 4), D, d) == pytest.approx(25 - 4 * 3.25 ** 2)
    assert in_collision((0, 0), (6.5, 0), D, d)           # f = 0 counts as collision
    assert not in_collision((0, 0), (6.5 + 1e-9, 0), D, d)
    assert in_contact((0, 0), (4.5, 0), D) and not in_contact((0, 0), (4.6, 0), D)

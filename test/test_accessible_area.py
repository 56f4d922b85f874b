"""Sec. 3.4: accessible area, case classification, P_x design."""

import math

import pytest

from formation_ros.core.accessible_area import (auto_target, clockwise_angle,
                                                in_accessible_area, target_case, target_point)

REF = (0.0, 0.0)


def test_clockwise_angle():
    assert clockwise_angle(REF, (0, 1), (1, 0)) == pytest.approx(math.pi / 2)
    assert clockwise_angle(REF, (1, 0), (0, 1)) == pytest.approx(3 * math.pi / 2)
    assert clockwise_angle(REF, (1, 0), (1, 0)) == 0.0


def test_case_outside_when_the_other_follower_comes_first_clockwise():
    # Fig. 5: reference heading +y, follower 2 ahead-right, follower 1 behind-right,
    # follower 2's target behind-left: clockwise from f2 we meet f1 first -> outside
    case, ta, tb = target_case(REF, (10, 2), (6, -6), (-6, -6))
    assert case == 'outside' and ta < tb


def test_case_inside_when_the_target_comes_first_clockwise():
    # Fig. 6: follower 2 right behind the reference, between its target and follower 1
    case, ta, tb = target_case(REF, (0, -10), (6, -6), (-6, -6))
    assert case == 'inside' and ta > tb


def test_target_point_has_the_desired_distances_on_robot3s_side():
    l1, l2 = (0.0, 0.0), (6.0, -6.0)
    for robot3 in [(10.0, 2.0), (-8.0, -9.0)]:
        p = target_point(l1, l2, (18.1325, 10.0), robot3)
        assert math.dist(p, l1) == pytest.approx(18.1325)
        assert math.dist(p, l2) == pytest.approx(10.0)
        assert in_accessible_area(p, REF, l1, l2, robot3, 25.0)
    assert target_point(l1, l2, (1.0, 2.0), (10, 2)) is None          # eq. (24) fails


def test_accessible_area_is_the_disk_cut_by_the_singular_line():
    l1, l2, robot3 = (0.0, 0.0), (6.0, -6.0), (10.0, 2.0)
    assert in_accessible_area((5.0, 5.0), REF, l1, l2, robot3, 25.0)
    assert not in_accessible_area((-5.0, -5.0), REF, l1, l2, robot3, 25.0)   # other side
    assert not in_accessible_area((30.0, 0.0), REF, l1, l2, robot3, 25.0)    # beyond R_bar
    assert not in_accessible_area((3.0, -3.0), REF, l1, l2, robot3, 25.0)    # on the line


def test_auto_target_keeps_clear_of_leaders_and_inside_the_area():
    l1, l2, robot3, tg = (0.0, 0.0), (6.0, -6.0), (-2.0, 9.0), (-6.0, -3.75)
    p = auto_target(REF, l1, l2, robot3, tg, 25.0, 8.75, 0.5)
    assert in_accessible_area(p, REF, l1, l2, robot3, 25.0, margin=0.5)
    assert math.dist(p, l1) >= 9.25 and math.dist(p, l2) >= 9.25

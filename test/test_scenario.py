"""Scenario files: the paper's values load; every bad one is refused, naming the cause."""

import pytest

from formation_ros.core.scenario import ScenarioError, load_scenario, read_parameter_file

from support import config_path


def test_paper_scenarios_load_with_the_paper_values():
    sc = load_scenario(config_path('paper_outside'))
    assert (sc.D, sc.d, sc.R_bar, sc.T_r) == (2.25, 1.0, 25.0, 1.5)
    assert sc.path.u_r == (5.0, 0.0)
    assert [rb.name for rb in sc.robots] == ['reference', 'follower1', 'follower2']
    assert sc.robot('follower2').clearance == (-6.0, 6.0)
    assert sc.steps == 120000


BAD = [
    ('follower1.clearance', [2.0, 2.0], r'eq\. \(22\)'),
    ('l_desired', [6.0, 10.0], r'eq\. \(23\)'),
    ('l_desired', [7.0, 1.0], r'eq\. \(23\)'),
    ('follower1.clearance', [6.0, 0.0], r'l = 0'),
    ('p', 3, r'Proposition 1'),
    ('q', 4, r'q odd'),
    ('reference.u_r', [-5.0, 0.0], r'reference\.u_r.*positive'),
    ('follower3.pose', [1, 2, 3], r'follower3\.pose: unknown parameter'),
    ('speed', 3.0, r'speed: unknown parameter'),
    ('follower2.priority', 1, r'follower2\.priority.*also the priority of follower1'),
    ('follower2.pose', [30.0, 0.0, 0.0], r'follower2\.pose.*outside R_bar'),
    ('follower2.pose', [3.0, 0.0, 0.0], r'follower2\.pose.*eq\. \(15\)'),
    ('D', -1.0, r'D: must be > 0'),
    ('gain', [2.83], r'gain: expected a list of 2'),
    ('T_r', 'soon', r'T_r: expected a number'),
    ('target_design', 'magic', r'target_design'),
    ('reference.path', 'zigzag', r'reference\.path'),
    ('lookahead_T_share_limited', 1.5, r'lookahead_T_share_limited: expected a share of T_r'),
]


@pytest.mark.parametrize('key,value,message', BAD)
def test_bad_scenarios_are_refused_naming_the_cause(key, value, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(config_path('paper_outside'), [(key, value)])


def test_eq24_is_checked_for_the_leaders_in_formation():
    # with (23) met (both > 6.5) eq. (24) fails only if the leaders are farther apart in
    # formation than l_13^d + l_23^d: move follower 1 out to 28.3 from the reference (and
    # R_bar out to 40, so that Theorem 1 holds for its slot)
    with pytest.raises(ScenarioError, match=r'eq\. \(24\)'):
        load_scenario(config_path('paper_outside'), [('follower1.clearance', [20.0, 20.0]),
                                                     ('l_desired', [7.0, 7.0]),
                                                     ('R_bar', 40.0)])


def test_missing_robot_entry_is_named():
    flat = read_parameter_file(config_path('paper_outside'))
    flat['robots'] = ['reference', 'follower1', 'follower2', 'follower3']
    from formation_ros.core.scenario import scenario_from_parameters
    with pytest.raises(ScenarioError, match=r'follower3\.priority: missing'):
        scenario_from_parameters(flat)


def test_not_a_parameter_file(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('D: 2.25\n')
    with pytest.raises(ScenarioError, match='ros__parameters'):
        load_scenario(str(bad))


def test_one_period_realtime_counts_the_command_delay_in_steps_of_one_over_rate():
    """command_delay is counted in the run's period: dt in lockstep, 1 / rate in realtime
    (a realtime robot at 50 Hz with 20 ms got 10 steps of 20 ms before)."""
    over = [('mode', 'realtime'), ('rate', 50.0), ('command_delay', 0.02), ('dt', 0.002),
            ('duration', 4.0)]
    sc = load_scenario(config_path('paper_inside'), over)
    assert sc.period == pytest.approx(0.02)
    assert sc.delay_steps == 1
    assert sc.steps == 200
    lock = load_scenario(config_path('paper_inside'), over[2:])
    assert (lock.period, lock.delay_steps, lock.steps) == (0.002, 10, 2000)

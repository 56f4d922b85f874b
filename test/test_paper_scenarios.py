"""The paper's two scenarios end to end, and one beyond three robots (offline runner)."""

import pytest

from formation_ros.core.scenario import load_scenario
from formation_ros.runner import run_scenario

from support import config_path

# the shipped scenarios at their own dt: runs large enough to compile the engine on a cold
# cache (engine.kernel)
pytestmark = pytest.mark.slow

D, R_BAR = 2.25, 25.0


def switches(run):
    return [e for e in run['events'] if e['kind'] == 'switch_to_ll']


@pytest.mark.parametrize('name', ['outside_run', 'inside_run'])
def test_no_contact_and_theorem1(name, request):
    m = request.getfixturevalue(name)['metrics']
    assert m['min_distance']['value'] > 2 * D                  # no physical contact
    assert not m['physical_contact']
    assert max(m['max_distance_from_reference'].values()) <= R_BAR   # Theorem 1, eq. (25)
    assert m['rejected_commands'] == 0 and m['singular_steps'] == 0
    assert m['unresolved'] == 0


@pytest.mark.parametrize('name', ['outside_run', 'inside_run'])
def test_every_ll_phase_ends_on_its_targets(name, request):
    run = request.getfixturevalue(name)
    start = {}
    ended = 0
    for e in run['events']:
        if e['kind'] == 'switch_to_ll':
            start[e['robot']] = e['t']
        elif e['kind'] == 'return_to_vr':
            assert e['t'] - start.pop(e['robot']) == pytest.approx(1.5, abs=1e-9)   # T_r
            assert e['l_error'] < 1e-4
            ended += 1
    assert ended >= 1


def test_table1_first_collision_and_pinned_switches(outside_run):
    rows = switches(outside_run)
    assert rows[0]['t'] == pytest.approx(0.3925, abs=1e-3)
    # pinned from this runner (lambda = 2.83 I, dt = 1e-4, 12 s); see docs/reproduction.md
    assert len(rows) == 6
    assert [round(r['t'], 4) for r in rows[:4]] == [0.3925, 2.2667, 4.1548, 6.0511]
    assert [r['case'] for r in rows[:4]] == ['outside', 'outside', 'inside', 'inside']
    assert all(r['robot'] == 'follower2' for r in rows)
    assert all(r['leaders'] == ['reference', 'follower1'] for r in rows)
    assert all(r['l_desired'] == [18.1325, 10.0] for r in rows)


def test_table2_single_collision_inside(inside_run):
    rows = switches(inside_run)
    # the followers start 6.0 apart, inside 2 (D + d) = 6.5: Fig. 1 fires at t = 0
    assert [(r['t'], r['case'], r['l_desired']) for r in rows] == [
        (0.0, 'inside', [17.0515, 13.8432])]
    assert max(inside_run['metrics']['final_formation_error'].values()) < 1e-6


def test_more_than_three_robots_stay_collision_free():
    run = run_scenario(load_scenario(config_path('four_followers')))
    m = run['metrics']
    assert len(run['parameters']['robots']) == 5
    assert m['switches'] >= 2
    assert {e['robot'] for e in switches(run)} >= {'follower2', 'follower4'}
    assert m['min_distance']['value'] > 2 * D and m['within_range']
    for e in switches(run):
        prio = {n: run['parameters'][f'{n}.priority'] for n in run['parameters']['robots']}
        assert all(prio[ld] < prio[e['robot']] for ld in e['leaders'])


@pytest.mark.parametrize('name', ['six_followers', 'twelve_followers', 'twenty_four_followers'])
def test_shipped_n_robot_scenarios_run_collision_free_and_converge(name):
    run = run_scenario(load_scenario(config_path(name)))
    m = run['metrics']
    assert m['switches'] >= 1 or m['filtered_steps'] > 0        # they interact
    assert m['min_distance']['value'] > 2 * D and m['within_range']
    assert max(m['final_formation_error'].values()) < 0.05
    prio = {n: run['parameters'][f'{n}.priority'] for n in run['parameters']['robots']}
    for e in switches(run):
        assert all(prio[ld] < prio[e['robot']] for ld in e['leaders'])


def test_the_papers_law_acts_near_the_singular_line_within_the_bounds():
    """A circular path (u_r = [5, 0.25], gain [2.74, 2.62], 20 s): three collisions, as the
    paper's eq. (19) gives them; the fallback's damping (singular_threshold) changes nothing
    where the paper's command is within the bounds (0.05 used to give two)."""
    over = [('reference.path', 'circle'), ('reference.u_r', [5.0, 0.25]),
            ('gain', [2.74, 2.62]), ('duration', 20.0)]
    runs = [run_scenario(load_scenario(config_path('paper_outside'),
                                       over + [('singular_threshold', th)]))
            for th in (0.05, 0.01)]
    assert [round(r['t'], 4) for r in switches(runs[0])] == \
        [round(r['t'], 4) for r in switches(runs[1])] == [0.3872, 2.0977, 3.9669]

"""The whole node graph: in one process it equals the offline runner; as separate processes
started by the shell script it runs and ends cleanly."""

import math
import os
import re
import subprocess

import pytest
import rclpy

from formation_ros.core.scenario import load_scenario
from formation_ros.core.switching import compile_switching
from formation_ros.graph import Graph, run_in_process
from formation_ros.runner import run_scenario

from support import ROOT, config_path
from ros_helpers import fresh_domain


@pytest.mark.slow
@pytest.mark.parametrize('world', [False, True], ids=['subscribed', 'world'])
def test_lockstep_graph_in_one_process_equals_the_offline_runner(world):
    path = config_path('paper_outside')
    dt = 0.002
    sim, sup, _ = run_in_process(path, [('dt', dt), ('duration', 12.0)],
                                 domain_id=fresh_domain(), timeout=300, world=world)
    assert sim.finished and sim.missing == 0 and sim.rejected == 0
    offline = run_scenario(load_scenario(path, [('dt', dt), ('duration', 12.0)]))
    graph = [e.as_dict() for e in sup.events]
    assert len(graph) == len(offline['events']) >= 8
    for g, o in zip(graph, offline['events']):
        assert (g['kind'], g['robot'], g['leaders'], g['case']) == \
            (o['kind'], o['robot'], o['leaders'], o['case'])
        assert g['t'] == pytest.approx(o['t'], abs=1e-9)
        assert g['l_desired'] == pytest.approx(o['l_desired'], abs=1e-9)
        if o['l_error'] is not None:
            assert g['l_error'] == pytest.approx(o['l_error'], abs=1e-9)
    for name, pose in sim.pose.items():
        assert pose[:2] == pytest.approx(offline['trajectory']['robots'][name][-1][:2],
                                         abs=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize('layout,processes', [
    ('robots', ('world', 'reference', 'follower1', 'follower2')),
    ('nodes', ('sim', 'supervisor', 'reference', 'follower1', 'follower2'))])
def test_shell_script_runs_separate_processes_and_ends_cleanly(tmp_path, layout, processes):
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    out = tmp_path / 'run'
    proc = subprocess.run(
        ['bash', os.path.join(ROOT, 'scripts', 'run_graph.sh'), 'paper_outside',
         '--dt', '0.002', '--duration', '1.0', '--out', str(out), '--layout', layout],
        capture_output=True, text=True, timeout=180, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rows = re.findall(r'^\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\w+)$', proc.stdout,
                      re.M)
    assert rows and rows[0][1] == '0.3920' and rows[0][4] == 'outside'
    pids = dict(line.split() for line in (out / 'pids').read_text().splitlines())
    assert set(pids) == set(processes) | {'recorder'}        # one process each
    assert len(set(pids.values())) == len(pids)
    for name in pids:
        assert (out / f'{name}.log').exists()
    assert 'done: 500 steps' in (out / f'{processes[0]}.log').read_text()
    assert 'sim: done: 500 steps' in proc.stdout
    assert 'Traceback' not in proc.stderr


@pytest.mark.slow
def test_shell_script_realtime_world_process_ends_cleanly(tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    out = tmp_path / 'run'
    proc = subprocess.run(
        ['bash', os.path.join(ROOT, 'scripts', 'run_graph.sh'), 'paper_outside', '--mode',
         'realtime', '-p', 'rate:=50.0', '--duration', '1.0', '--out', str(out),
         '--no-record'], capture_output=True, text=True, timeout=180, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'done: 50 steps' in (out / 'world.log').read_text()
    assert 'realtime at 50 Hz (a step of 0.02 s)' in proc.stdout     # what runs, not dt
    rows = [line.split() for line in proc.stdout.splitlines()
            if line.split() and line.split()[0].isdigit()]
    assert rows and all(0.0 <= float(r[1]) < 1.5 for r in rows)      # since the origin
    for name in ('world', 'reference', 'follower1', 'follower2'):
        assert 'Traceback' not in (out / f'{name}.log').read_text()


@pytest.mark.slow
def test_shell_script_refuses_a_folder_that_holds_a_run(tmp_path):
    """A second run into the same --out would read the first run's logs as its own."""
    out = tmp_path / 'run'
    out.mkdir()
    (out / 'pids').write_text('world 1\n')
    (out / 'world.log').write_text('[INFO] [1.0] [sim]: done: 50 steps\n')
    proc = subprocess.run(['bash', os.path.join(ROOT, 'scripts', 'run_graph.sh'),
                           'paper_outside', '--out', str(out)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert f'--out: {out} holds a run already' in proc.stderr
    assert (out / 'pids').read_text() == 'world 1\n'


@pytest.mark.slow
@pytest.mark.parametrize('world', [False, True], ids=['subscribed', 'world'])
def test_realtime_graph_runs_on_wall_clock_timers(world):
    path = config_path('paper_outside')
    sim, sup, wall = run_in_process(path, [('mode', 'realtime'), ('rate', 50.0),
                                           ('duration', 2.0)], domain_id=fresh_domain(),
                                    timeout=60, world=world)
    assert sim.finished and sim.k == 100
    assert 1.5 < wall < 4.0                      # paced by the wall clock, not as fast as it can
    kinds = [e.kind for e in sup.events]
    assert 'switch_to_ll' in kinds               # Table 1's first collision, at ~0.39 s
    first = next(e for e in sup.events if e.kind == 'switch_to_ll')
    assert first.robot == 'follower2' and first.leaders == ('reference', 'follower1')
    # the reference drove at 5 m/s along +y
    assert sim.pose['reference'][1] == pytest.approx(5.0 * 2.0, rel=0.05)


@pytest.mark.slow
def test_six_followers_graph_in_one_process_equals_the_offline_runner():
    path = config_path('six_followers')
    over = [('duration', 3.0)]
    sim, sup, _ = run_in_process(path, over, domain_id=fresh_domain(), timeout=300)
    sc = load_scenario(path, over)
    offline = run_scenario(sc)
    # every step's compute is timed (the supervisor's 100 Hz budget, docs/performance.md)
    timed = sup.step_clock.summary()
    assert timed['steps timed'] == round(sc.duration / sc.dt) + 1
    assert 0 < timed['compute per step, median [ms]'] <= timed['compute per step, max [ms]']
    assert 0 < timed['CPU per step, median [ms]'] <= timed['CPU per step, max [ms]']
    assert timed['CPU: steps over 10 ms'] <= timed['compute: steps over 10 ms']
    switch = [e for e in offline['events']
              if e['kind'] in ('switch_to_ll', 'return_to_vr', 'unresolved')]
    assert [(e.kind, e.robot, e.t) for e in sup.events] == \
        [(e['kind'], e['robot'], pytest.approx(e['t'], abs=1e-9)) for e in switch]
    for name, pose in sim.pose.items():
        assert pose[:2] == pytest.approx(offline['trajectory']['robots'][name][-1][:2],
                                         abs=1e-9)


@pytest.mark.slow
def test_twenty_four_followers_graph_runs_to_the_end_and_equals_the_offline_runner():
    """The issue "as fast as the fastest": 24 followers with the default strategy through the
    node graph in lockstep, its whole 12 s (dt 5 ms), converged and without contact in the
    runner, every switch (if any: the default yields where a robot is held) and every pose
    the runner's to 1e-9."""
    path = config_path('twenty_four_followers')
    over = [('dt', 0.005)]
    pytest.importorskip('numba')
    sc = load_scenario(path, over)
    # the supervisor's logic compiled, as setup.sh has it (loaded from its cache; compiled
    # here only without it): nine designs at the start as Python take longer than the
    # lockstep's time-out
    assert compile_switching(sc)
    sim, sup, _ = run_in_process(path, over, domain_id=fresh_domain(), timeout=900)
    assert sim.finished and sim.missing == 0 and sim.rejected == 0
    offline = run_scenario(sc)
    kinds = ('switch_to_ll', 'return_to_vr', 'unresolved', 'range_guard', 'stalled')
    switch = [e for e in offline['events'] if e['kind'] in kinds]
    m = offline['metrics']
    assert m['converged'] and not m['physical_contact'] and m['filtered_steps'] > 0
    got = [e.as_dict() for e in sup.events]
    assert [(e['kind'], e['robot'], e['t']) for e in got] == \
        [(e['kind'], e['robot'], pytest.approx(e['t'], abs=1e-9)) for e in switch]
    for g, w in zip(got, switch):
        assert g['target'] == pytest.approx(w['target'], abs=1e-9)
    for name, pose in sim.pose.items():
        assert pose[:2] == pytest.approx(offline['trajectory']['robots'][name][-1][:2],
                                         abs=1e-9)
    assert sup.step_clock.summary()['steps timed'] == round(sc.duration / sc.dt) + 1


@pytest.mark.slow
def test_world_sends_each_follower_its_supervision_right_after_its_odometry():
    """The world (sim and supervisor in one process) publishes a step as the reference's
    odometry (on its way while the supervisor steps), then, robot by robot, a follower's
    odometry and its supervision: both reach a follower together."""
    path = config_path('paper_outside')
    with Graph(path, [('dt', 0.01), ('duration', 0.2)], fresh_domain(), world=True) as g:
        order = []

        def logged(obj, attr, what):
            call = getattr(obj, attr)
            setattr(obj, attr, lambda *a, **k: (order.append(what), call(*a, **k)))
        for n, pub in g.sim.odom_pub.items():
            logged(pub, 'publish', f'/{n}/odom')
        for n, pub in g.supervisor.supervision_pub.items():
            logged(pub, 'publish', f'/{n}/supervision')
        logged(g.supervisor, 'step', 'supervisor step')
        g.spin_until(lambda: g.sim.finished, 60, 'end of the run')
    ref = g.sc.reference.name
    step = [f'/{ref}/odom', 'supervisor step']
    for n in (rb.name for rb in g.sc.robots if rb.name != ref):
        step += [f'/{n}/odom', f'/{n}/supervision']
    # step 0 goes out before the supervisor listens (odometry only); every later step whole
    steps = [order[i:i + len(step)] for i in range(order.index(step[1]) - 1, len(order),
                                                   len(step))]
    assert len(steps) >= 15
    assert all(s == step for s in steps)


@pytest.mark.slow
def test_safety_markers_are_built_only_while_someone_subscribes(monkeypatch):
    from visualization_msgs.msg import MarkerArray

    from formation_ros.nodes import supervisor
    from formation_ros.wire import qos
    from formation_ros.wire.topics import MARKERS_TOPIC
    built = []
    real = supervisor.safety_markers
    monkeypatch.setattr(supervisor, 'safety_markers', lambda *a: built.append(a) or real(*a))
    path = config_path('paper_outside')
    with Graph(path, [('dt', 0.01), ('duration', 2.0)], fresh_domain(), world=True) as g:
        g.spin_until(lambda: g.sim.k >= 50, 60, 'step 50')
        assert built == []              # 0.5 s of sim time, marker_period 0.1 s: nobody asked
        got = []
        viewer = g.start(rclpy.create_node('viewer', context=g.ctx))
        viewer.create_subscription(MarkerArray, MARKERS_TOPIC, got.append, qos.LATCHED)
        g.spin_to_end(60)
        g.spin_for(0.2)
    assert len(built) >= 5 and got


@pytest.mark.slow
def test_lockstep_recovers_lost_messages_by_republishing_the_step():
    """The graph reads its streams best effort (qos.STREAM_READER): a message lost on the way
    (odometry, a supervision, a command; dropped here on purpose) holds its step until the sim
    re-publishes it, and the run still equals the offline runner."""
    path = config_path('paper_outside')
    over = [('dt', 0.01), ('duration', 0.3)]
    with Graph(path, over + [('resend_period', 0.05)], fresh_domain(), world=True) as g:
        lost = []

        def lose(pub, what, nth):
            publish, calls = pub.publish, [0]

            def once_lost(data):
                calls[0] += 1
                if calls[0] == nth:
                    lost.append(what)
                    return
                publish(data)
            pub.publish = once_lost
        lose(g.sim.odom_pub['follower1'], 'odometry', 5)
        lose(g.supervisor.supervision_pub['follower2'], 'supervision', 10)
        lose(g.node('follower1').cmd_pub, 'command', 15)
        lose(g.node('reference').cmd_pub, 'reference command', 20)
        sim = g.sim
        g.spin_to_end(60)
    assert lost == ['odometry', 'supervision', 'command', 'reference command']
    assert sim.resent >= 4 and sim.missing == 0
    offline = run_scenario(load_scenario(path, over))
    for name, pose in sim.pose.items():
        assert pose[:2] == pytest.approx(offline['trajectory']['robots'][name][-1][:2],
                                         abs=1e-9)


def test_graph_reads_best_effort_and_reliable_streams_alike():
    """A robot base may publish odometry best effort (sensor data QoS) or reliable, a teleop
    or a test either way: the graph's readers match both, and read both (a NaN message from
    each publisher is rejected, so counted, by the follower, the supervisor and the sim)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from formation_ros.nodes.follower import FollowerNode
    from formation_ros.nodes.sim import SimNode
    from formation_ros.nodes.supervisor import SupervisorNode
    from ros_helpers import RosTest, make_odometry, params_args

    rels = (ReliabilityPolicy.BEST_EFFORT, ReliabilityPolicy.RELIABLE)
    path = config_path('paper_outside')
    rt = RosTest(params_args(path, max_stamp_age=1e6))
    try:
        sup = rt.add(SupervisorNode(context=rt.ctx))
        fol = {n: rt.add(FollowerNode(context=rt.ctx, namespace=n))
               for n in ('follower1', 'follower2')}
        base = rt.add(rclpy.create_node('base', context=rt.ctx))
        pubs = [base.create_publisher(Odometry, '/follower1/odom',
                                      QoSProfile(depth=10, reliability=rel)) for rel in rels]
        assert rt.spin_until(lambda: sup.ready and all(
            p.get_subscription_count() == 2 for p in pubs), 20)  # the follower, the supervisor
        for p in pubs:
            bad = make_odometry('follower1', 10**9, (0.0, 0.0, 0.0), 1.0, 0.0)
            bad.pose.pose.position.x = math.nan
            p.publish(bad)
        assert rt.spin_until(lambda: fol['follower1'].rejects.counts.get(
            '/follower1/odom') == 2 and sup.rejects.counts.get('/follower1/odom') == 2, 10)
    finally:
        rt.close()
    rt = RosTest(params_args(path))
    try:
        sim = rt.add(SimNode(context=rt.ctx))
        base = rt.add(rclpy.create_node('base', context=rt.ctx))
        pubs = [base.create_publisher(TwistStamped, '/follower1/cmd_vel',
                                      QoSProfile(depth=10, reliability=rel)) for rel in rels]
        assert rt.spin_until(lambda: all(p.get_subscription_count() == 1 for p in pubs), 20)
        for p in pubs:
            msg = TwistStamped()
            msg.twist.linear.x = math.nan
            p.publish(msg)
        assert rt.spin_until(lambda: sim.rejects.counts.get('/follower1/cmd_vel') == 2, 10)
    finally:
        rt.close()


@pytest.mark.slow
@pytest.mark.parametrize('over', [
    [('strategy', 'lookahead')],
    [('strategy', 'lookahead'), ('odom_noise', [0.02, 0.008726646259971648]),
     ('command_delay', 0.02)],
    [('strategy', 'cbf')],
    # a differential drive with a motor lag and limits (the sim, the rollouts and the
    # barriers all step its model)
    [('strategy', 'lookahead'), ('robot_model', 'diff_drive'), ('wheel_base', 4.0),
     ('wheel_speed_max', 20.0), ('motor_time_constant', 0.1), ('accel_max', 20.0),
     ('alpha_max', 40.0)],
    # acceleration limits, from a start where the reference must yield (at t = 2.52 s;
    # development seed 119's start 274 at dt 2 ms, 3 s: since session 23 start 705 no longer
    # needs it): the supervisor tells the reference node, which
    # brakes as the engine's reference does
    [('strategy', 'lookahead'), ('accel_max', 20.0), ('alpha_max', 40.0),
     ('follower1.pose', [7.765, -5.408, 1.220]),
     ('follower2.pose', [8.713, -0.830, 2.108])],
    # condition (d) of the real bases: the diff drive with its lag and limits, and a camera
    # at 30 Hz, 50 ms late, 2% of frames lost, noisy, commands 20 ms late
    [('strategy', 'lookahead'), ('robot_model', 'diff_drive'), ('wheel_base', 4.0),
     ('wheel_speed_max', 20.0), ('motor_time_constant', 0.1), ('accel_max', 20.0),
     ('alpha_max', 40.0), ('pose_rate', 30.0), ('pose_latency', 0.05), ('pose_dropout', 0.02),
     ('odom_noise', [0.02, 0.0087]), ('command_delay', 0.02), ('noise_seed', 7)],
    # strategy held: its hold reads every robot's heard speed each step (the engine's view,
    # the odometry's in the graph), exact and under (d)
    [('strategy', 'held')],
    [('strategy', 'held'), ('robot_model', 'diff_drive'), ('wheel_base', 4.0),
     ('wheel_speed_max', 20.0), ('motor_time_constant', 0.1), ('accel_max', 20.0),
     ('alpha_max', 40.0), ('pose_rate', 30.0), ('pose_latency', 0.05), ('pose_dropout', 0.02),
     ('odom_noise', [0.02, 0.0087]), ('command_delay', 0.02), ('noise_seed', 7)],
], ids=['lookahead', 'lookahead-disturbed', 'cbf', 'lookahead-diff-drive', 'lookahead-yield',
        'real-bases-d', 'held', 'held-real-bases-d'])
def test_lookahead_graph_equals_the_offline_runner(over):
    """The designed strategy (and the CBF baseline) in the node graph (the supervisor
    designs P_x and T_r by its rollouts in Python, each follower filters its command with
    what reaches it, the sim adds the odometry noise and holds the commands back) against
    the runner, in lockstep."""
    path = config_path('paper_outside')
    over = over + [('dt', 0.002), ('duration', 3.0)]
    sim, sup, _ = run_in_process(path, over, domain_id=fresh_domain(), timeout=300)
    offline = run_scenario(load_scenario(path, over))
    kinds = ('switch_to_ll', 'return_to_vr', 'unresolved', 'range_guard', 'stalled',
             'reference_yield', 'reference_resume')
    switch = [e for e in offline['events'] if e['kind'] in kinds]
    if 'follower2.pose' in dict(over):
        assert any(e['kind'] == 'reference_yield' for e in switch)
    if over[0][1] == 'lookahead':
        designs = {e['design'] for e in switch if e['kind'] == 'switch_to_ll'}
        # (a design kept by its rollouts, or on a base that brakes and at the yield start,
        # whose one phase is a fallback after its wait, some design)
        assert 'lookahead' in designs or ('robot_model' in dict(over) or
                                          'follower2.pose' in dict(over)) and designs
    elif over[0][1] == 'held':                          # follower 2 held by follower 1
        assert any(e['kind'] == 'switch_to_ll' for e in switch)
    else:                                               # cbf: nobody switches, it filters
        assert not switch and any(e['kind'] == 'filtered' for e in offline['events'])
    got = [e.as_dict() for e in sup.events]
    assert [(e['kind'], e['robot'], e['t'], e['design']) for e in got] == \
        [(e['kind'], e['robot'], pytest.approx(e['t'], abs=1e-9), e['design']) for e in switch]
    for g, w in zip(got, switch):
        assert g['target'] == pytest.approx(w['target'], abs=1e-9)
        assert g['T_r'] == pytest.approx(w['T_r'], abs=1e-9)
    for name, pose in sim.pose.items():
        assert pose[:2] == pytest.approx(offline['trajectory']['robots'][name][-1][:2],
                                         abs=1e-9)

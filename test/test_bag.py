"""Recording: a run read back by two independent readers, the report against the offline
runner, and a recorder killed with SIGKILL recovered."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import rclpy
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from formation_ros.bag.recover import recover
from formation_ros.core.scenario import load_scenario
from formation_ros.graph import run_in_process
from formation_ros.wire import qos
from formation_ros.report.report import load_run, make_report
from formation_ros.report.table import collision_rows
from formation_ros.runner import run_scenario

from support import ROOT, config_path, mcap_counts, rosbags_counts
from ros_helpers import RosTest, fresh_domain, make_odometry, params_args

# every test runs the graph (the recorded fixture) or a recorder process
pytestmark = pytest.mark.slow
PATH = config_path('paper_outside')
DT, DURATION = 0.002, 2.5


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp('run') / 'bag'
    sim, sup, _ = run_in_process(PATH, [('dt', DT), ('duration', DURATION)],
                                 domain_id=fresh_domain(), timeout=300, record=bag)
    return bag, sim, sup


def test_two_readers_agree_and_every_topic_is_there(recorded):
    bag, sim, sup = recorded
    assert (bag / 'metadata.yaml').exists()
    a, b = rosbags_counts(bag), mcap_counts(bag)
    assert a == b
    steps = int(round(DURATION / DT)) + 1
    for robot in ('reference', 'follower1', 'follower2'):
        assert a[f'/{robot}/odom'] == steps               # from step 0: nothing lost at start
        assert a[f'/{robot}/cmd_vel'] >= steps - 1
    # /clock every clock_period = 10 ms of sim time, i.e. every 5th step here
    assert a['/clock'] == len(range(0, steps, 5))
    assert a['/supervisor/events'] == len(sup.events)
    assert a['/supervisor/markers'] >= 1 and a['/formation/scenario'] == 1


def test_report_table_equals_the_published_events(recorded, tmp_path):
    bag, sim, sup = recorded
    run = load_run(bag)
    assert run['events'] == [e.as_dict() for e in sup.events]
    out, text = make_report(bag, tmp_path / 'report')
    for i, e in enumerate(collision_rows(run['events']), 1):
        assert f"{i:>4}  {e['t']:>9.4f}" in text
    for png in ('snapshot.png', 'rl_distance.png', 'pair_distances.png', 'modes.png'):
        assert (out / png).stat().st_size > 10_000


def test_report_numbers_equal_the_offline_runner(recorded):
    bag, _, _ = recorded
    from_bag = load_run(bag)['metrics']
    offline = run_scenario(load_scenario(PATH, [('dt', DT), ('duration', DURATION)]))['metrics']
    for key in ('min_distance_by_pair', 'max_distance_from_reference', 'final_formation_error'):
        assert from_bag[key] == pytest.approx(offline[key], abs=1e-9), key
    assert from_bag['min_distance']['pair'] == offline['min_distance']['pair']
    assert from_bag['min_distance']['t'] == pytest.approx(offline['min_distance']['t'], abs=1e-9)
    for key in ('switches', 'physical_contact', 'within_range'):
        assert from_bag[key] == offline[key]


def test_sigkilled_recorder_is_recovered_losing_at_most_0_2_s(tmp_path):
    bag = tmp_path / 'bag'
    domain = fresh_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'formation_ros.nodes.recorder'] +
        params_args(PATH, output=str(bag)), cwd=ROOT, env=env,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    rt = RosTest(domain=domain)
    try:
        node = rt.add(rclpy.create_node('publisher', context=rt.ctx))
        pub = node.create_publisher(Odometry, '/reference/odom', qos.STREAM)
        assert rt.spin_until(lambda: pub.get_subscription_count() > 0, 20.0)
        sent = 0
        t_end = time.monotonic() + 1.5
        while time.monotonic() < t_end:
            pub.publish(make_odometry('reference', sent, (0.0, sent * 0.01, 0.0), 1.0, 0.0))
            sent += 1
            rt.spin_for(0.005)
        killed_at = time.time_ns()
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        for _ in range(20):                      # published after the kill: not recorded
            pub.publish(make_odometry('reference', sent, (0.0, 0.0, 0.0), 1.0, 0.0))
            sent += 1
    finally:
        rt.close()
    assert not (bag / 'metadata.yaml').exists()   # the crash left no metadata
    counts = recover(bag)
    assert counts['/reference/odom'] > 100
    a, b = rosbags_counts(bag), mcap_counts(bag)
    assert a == b == {k: v for k, v in counts.items() if v}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        last = max(t for c, t, _ in r.messages() if c.topic == '/reference/odom')
    assert killed_at - last <= 0.2e9, f'lost {(killed_at - last) * 1e-9:.3f} s'
    assert list(bag.glob('*.mcap.damaged'))


def test_a_file_cut_anywhere_is_salvaged_up_to_the_cut(recorded, tmp_path):
    """A crash may cut the file inside any record, its length field included (read as a
    short struct): the salvage keeps every whole chunk before the cut and never raises."""
    from formation_ros.bag.recover import salvage
    bag, _, _ = recorded
    data = next(bag.glob('*.mcap')).read_bytes()
    cut = tmp_path / 'cut.mcap'
    kept = []
    for end in range(8, len(data), max(1, len(data) // 60)):   # 60 cuts, each salvaged whole
        for extra in range(0, 9, 3):            # and a few bytes into a length field
            if end + extra >= len(data) - 8:    # at most the trailing magic gone: every
                continue                        # record, the footer's too, is whole (seen in CI)
            cut.write_bytes(data[:end + extra])
            topics, clean = salvage(cut)
            kept.append(sum(len(m) for _, _, _, m in topics))
            assert not clean
    assert kept == sorted(kept) and kept[-1] > 0


def copy_bag(recorded, tmp_path):
    bag, _, _ = recorded
    dst = tmp_path / 'bag'
    shutil.copytree(bag, dst)
    return dst, next(dst.glob('*.mcap'))


def test_the_recorder_writes_chunk_crcs_and_a_clean_bag_has_no_damage(recorded):
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    from formation_ros.bag.reader import damaged_chunks
    bag, _, _ = recorded
    mcap = next(bag.glob('*.mcap'))
    with open(mcap, 'rb') as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks and all(c.uncompressed_crc != 0 for c in chunks)
    assert damaged_chunks(mcap) == []


def test_bytes_corrupted_inside_a_chunk_name_the_chunk(recorded, tmp_path, capsys):
    from formation_ros import cli
    bag, mcap = copy_bag(recorded, tmp_path)
    with open(mcap, 'rb') as f:
        index = make_reader(f).get_summary().chunk_indexes[3]
    assert index.compression == ''
    # the chunk record: opcode, length, 3 x u64, crc u32, compression '' (u32), size u64
    records = index.chunk_start_offset + 1 + 8 + 24 + 4 + 4 + 8
    data = bytearray(mcap.read_bytes())
    data[records + 40] ^= 0xFF                      # a byte inside chunk 3's messages
    mcap.write_bytes(bytes(data))
    for argv in (['bag', 'info', str(bag)], ['report', str(bag)]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert 'chunk 3' in err and 'CRC' in err and len(err.splitlines()) == 1


@pytest.mark.parametrize('damage', ['no metadata', 'truncated'])
def test_a_bag_the_recorder_did_not_finish_says_recover(recorded, tmp_path, capsys, damage):
    from formation_ros import cli
    bag, mcap = copy_bag(recorded, tmp_path)
    if damage == 'no metadata':
        (bag / 'metadata.yaml').unlink()
    else:
        mcap.write_bytes(mcap.read_bytes()[:len(mcap.read_bytes()) // 2])
    for argv in (['bag', 'info', str(bag)], ['report', str(bag)]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert 'Traceback' not in err and len(err.splitlines()) == 1, err
        assert 'formation bag recover' in err

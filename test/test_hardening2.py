"""Hardening, second round (issue 23): a recovery that checks chunk CRCs and keeps every
original, a graph that ends with its parent, two graphs on one domain kept apart, result
files written whole, a batch that refuses the absurd and keeps what it finished, and no
flag that never changes."""

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from formation_ros import cli

from support import ROOT, config_path, interrupting_encoder, mcap_counts, rosbags_counts

OUTSIDE = config_path('paper_outside')
INSIDE = config_path('paper_inside')
# this worker's ROS domains (86-99): never another test's
DOMAINS = iter(range(86, 100))


# ---- 1. recover checks chunk CRCs, keeps every original ------------------------------------

@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    from formation_ros.graph import run_in_process
    bag = tmp_path_factory.mktemp('run') / 'bag'
    run_in_process(OUTSIDE, [('dt', 0.002), ('duration', 2.5)], domain_id=next(DOMAINS),
                   timeout=300, record=bag)
    return bag


def overwrite(mcap, at, n=64):
    """n bytes in the middle of the chunk at ``at`` of the file's chunks: inside its
    compressed records (a place picked by the file's length alone could land in an index
    or a chunk's header, which the bag's layout moves from run to run: seen in CI)."""
    with open(mcap, 'rb') as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    c = chunks[min(len(chunks) - 1, int(len(chunks) * at))]
    k = c.chunk_start_offset + c.chunk_length // 2
    data = bytearray(mcap.read_bytes())
    data[k:k + n] = b'\xa5' * n       # not zeros: a message's zeros stay zeros
    mcap.write_bytes(bytes(data))


@pytest.mark.slow           # bags recovered or a Dask batch, 2-7 s
@pytest.mark.parametrize('at', [0.6, 0.35])
def test_recover_skips_a_chunk_failing_its_crc_and_never_overwrites_an_original(
        recorded, tmp_path, capsys, at):
    bag = tmp_path / 'bag'
    shutil.copytree(recorded, bag)
    mcap = bag / 'bag.mcap'
    total = sum(rosbags_counts(bag).values())
    overwrite(mcap, at)
    damaged = mcap.read_bytes()
    assert cli.main(['bag', 'recover', str(bag)]) == 0
    out, err = capsys.readouterr()
    got = int(out.split()[1])
    assert 'CRC' in err and 'skipped' in err, err     # it says what it left out
    assert 0 < got < total                              # the damaged chunk is not in it
    # the result passes formation bag info and both independent readers
    assert cli.main(['bag', 'info', str(bag)]) == 0, capsys.readouterr().err
    capsys.readouterr()
    assert mcap_counts(bag) == rosbags_counts(bag)
    assert sum(mcap_counts(bag).values()) == got
    assert (bag / 'bag.mcap.damaged').read_bytes() == damaged
    # a second recover keeps the first original and the first result
    first = mcap.read_bytes()
    assert cli.main(['bag', 'recover', str(bag)]) == 0
    capsys.readouterr()
    assert (bag / 'bag.mcap.damaged').read_bytes() == damaged
    assert (bag / 'bag.mcap.damaged.1').read_bytes() == first
    assert sum(rosbags_counts(bag).values()) == got
    assert cli.main(['bag', 'info', str(bag)]) == 0


@pytest.mark.slow           # bags recovered or a Dask batch, 2-7 s
def test_recover_goes_on_after_a_damaged_record_header(recorded, tmp_path, capsys):
    """Bytes overwritten across a chunk's header (its length unreadable): the scan finds
    the next chunk that passes its CRC and goes on from there."""
    from formation_ros.bag.recover import scan
    bag = tmp_path / 'bag'
    shutil.copytree(recorded, bag)
    mcap = bag / 'bag.mcap'
    with open(mcap, 'rb') as f:
        idx = make_reader(f).get_summary().chunk_indexes
    data = bytearray(mcap.read_bytes())
    k = idx[2].chunk_start_offset
    data[k:k + 32] = b'\xff' * 32
    mcap.write_bytes(bytes(data))
    found = scan(mcap)
    assert found.gaps and found.gaps[0][0] == k
    # the chunks after the damaged one are kept
    last = max(t for _, _, _, msgs in found.topics for t, _ in msgs)
    assert last >= idx[-1].message_start_time
    assert cli.main(['bag', 'recover', str(bag)]) == 0
    capsys.readouterr()
    assert cli.main(['bag', 'info', str(bag)]) == 0
    assert mcap_counts(bag) == rosbags_counts(bag)


# ---- 4. result files written whole or not at all -------------------------------------------

def fake_row(i):
    return {'sample': i, 'switches': 1, 'unresolved': 0, 'min_distance': 6.0 + i,
            'closest_pair': ['a', 'b'], 'min_distance_t': 0.0, 'contact': False,
            'max_range': 20.0, 'within_range': True, 'final_formation_error': 0.01,
            'converged': True, 'time_to_converge': 3.0, 'deadlocked': False,
            'filtered_steps': 0, 'interventions': 0, 'control_effort': 1.0, 'peak_speed': 5.0,
            'range_guards': 0, 'stalls': 0, 'fallbacks': 0, 'reference_yields': 0,
            'reference_yield_time': 0.0, 'starts': {'f1': [0.0, 0.0, 0.0]}}


def test_a_result_file_interrupted_while_written_keeps_the_earlier_one(tmp_path, monkeypatch):
    from formation_ros import atomic
    f = tmp_path / 'run.json'
    atomic.write_json(f, {'old': list(range(100))})
    interrupting_encoder(monkeypatch, KeyboardInterrupt, 3)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_json(f, {'new': list(range(10 ** 5))}, indent=1)
    assert json.loads(f.read_text()) == {'old': list(range(100))}
    assert os.listdir(tmp_path) == ['run.json']          # no temporary file left


def test_batch_files_interrupted_while_written_keep_the_earlier_ones(tmp_path, monkeypatch):
    from formation_ros.batch import write_batch
    summary = {'D': 2.25, 'd': 1.0, 'scenario': 's', 'samples': 3, 'seed': 1}
    write_batch([fake_row(i) for i in range(3)], summary, tmp_path)
    before = {p: (tmp_path / p).read_bytes() for p in os.listdir(tmp_path)}
    interrupting_encoder(monkeypatch, KeyboardInterrupt, 3)
    with pytest.raises(KeyboardInterrupt):
        write_batch([fake_row(i) for i in range(300)], dict(summary, samples=300), tmp_path)
    assert {p: (tmp_path / p).read_bytes() for p in os.listdir(tmp_path)} == before


# ---- 5. an absurd batch refused, an interrupted one keeps what it finished -----------------

def test_an_absurd_batch_is_refused_with_its_estimate():
    t0 = time.monotonic()
    try:
        p = subprocess.run([sys.executable, '-m', 'formation_ros.cli', 'batch', INSIDE,
                            '--samples', '1000000000', '--out', os.devnull],
                           capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail('formation batch --samples 1e9 ran on without a refusal')
    err = p.stderr.strip()
    assert p.returncode == 2 and len(err.splitlines()) == 1, err
    assert 'estimated' in err and 'memory' in err and 'refused' in err, err
    assert time.monotonic() - t0 < 30


def test_a_batch_of_a_sensible_size_is_not_refused():
    from formation_ros.batch import refuse_absurd
    from formation_ros.core.scenario import load_scenario
    refuse_absurd(load_scenario(INSIDE), 100_000, 2)


INTERRUPTED = threading.Event()


def interrupting_chunk(flat, first, starts):
    """A batch's chunk (batch.run_chunk) that sends this process a SIGINT (Ctrl-C) from the
    fifth chunk on, once."""
    if first >= 20:
        if not INTERRUPTED.is_set():
            INTERRUPTED.set()
            os.kill(os.getpid(), signal.SIGINT)
        time.sleep(2)
    return [fake_row(first + k) for k in range(len(starts))]


@pytest.mark.slow           # bags recovered or a Dask batch, 2-7 s
def test_an_interrupted_batch_keeps_its_finished_rows_and_says_partial(tmp_path, monkeypatch):
    """Ctrl-C (a real SIGINT) while the chunks run: the rows of the chunks that came back
    are kept, the summary says partial, and they are written."""
    from formation_ros import batch
    from formation_ros.core import engine
    monkeypatch.setattr(engine, 'warm', lambda sc: None)
    monkeypatch.setattr(batch, 'run_chunk', interrupting_chunk)
    INTERRUPTED.clear()
    rows, summary = batch.run_batch(INSIDE, 200, 3, jobs=1, chunk=5, progress=False)
    assert INTERRUPTED.is_set()
    assert summary['partial'] and summary['requested_samples'] == 200
    assert 15 <= len(rows) <= 20 and summary['samples'] == len(rows)
    assert [r['sample'] for r in rows] == list(range(len(rows)))
    batch.write_batch(rows, summary, tmp_path)
    saved = json.loads((tmp_path / 'summary.json').read_text())['summary']
    assert saved['partial'] and saved['samples'] == len(rows)
    assert 'PARTIAL' in batch.format_batch_summary(summary)


# ---- 6. no flag that never changes ---------------------------------------------------------

def test_only_a_node_that_ends_carries_finished():
    """run_node ends the process when every node is ``finished``; only the sim ever is (at
    the end of its run). A robot node or the recorder never finishes by itself: it must not
    carry a flag that is always False for run_node and the tests to read."""
    import rclpy
    from formation_ros.nodes.recorder import RecorderNode
    from formation_ros.nodes.follower import FollowerNode
    from formation_ros.nodes.sim import SimNode
    from rclpy.parameter import Parameter
    assert isinstance(SimNode.__dict__.get('finished'), property)
    ctx = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', OUTSIDE], context=ctx,
               domain_id=next(DOMAINS))
    out = Path(os.environ.get('TMPDIR', '/tmp')) / f'rec-{os.getpid()}-{time.time_ns()}'
    try:
        for make in (lambda: FollowerNode(namespace='follower1', context=ctx),
                     lambda: RecorderNode(context=ctx, parameter_overrides=[
                         Parameter('output', value=str(out))])):
            node = make()
            try:
                assert not hasattr(node, 'finished'), type(node).__name__
            finally:
                if hasattr(node, 'bag'):
                    node.bag.close()
                node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        shutil.rmtree(out, ignore_errors=True)


# ---- 2. a graph ends with its run script, and its bag is finalized -------------------------

SCRIPT = os.path.join(ROOT, 'scripts', 'run_graph.sh')


def run_graph(args, domain, log):
    """scripts/run_graph.sh in a session of its own, on ``domain`` (forced)."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    return subprocess.Popen(['bash', SCRIPT] + args, stdout=log, stderr=subprocess.STDOUT,
                            env=env, start_new_session=True)


def graph_pids(out):
    """{label: pid} of the processes run_graph.sh started, from its run folder."""
    try:
        lines = (out / 'pids').read_text().split('\n')
    except OSError:
        return {}
    return {ln.split()[0]: int(ln.split()[1]) for ln in lines if ln.strip()}


def alive(pid):
    """Is ``pid`` running (not gone, not a zombie)?"""
    try:
        with open(f'/proc/{pid}/stat', encoding='utf-8') as f:
            return f.read().rsplit(')', 1)[1].split()[0] not in 'ZX'
    except (OSError, IndexError):
        return False


def wait_for(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.2)
    pytest.fail(f'no {what} within {timeout} s')


def stepping(out):
    logs = [out / 'world.log', out / 'sim.log']
    return any(p.exists() and 'progress: step' in p.read_text(errors='replace') for p in logs)


def lingering(out, left):
    """What each process of ``left`` ({label: pid}) is doing: its state, its kernel wait
    and its threads' Python stacks (run_node's SIGUSR1 dump, into its log)."""
    said = []
    for label, pid in left.items():
        try:
            with open(f'/proc/{pid}/stat', encoding='utf-8') as f:
                state = f.read().rsplit(')', 1)[1].split()[0]
            with open(f'/proc/{pid}/wchan', encoding='utf-8') as f:
                wchan = f.read()
            os.kill(pid, signal.SIGUSR1)
        except OSError as exc:
            said.append(f'{label} (pid {pid}): {exc}')
            continue
        time.sleep(1.0)
        log = out / f'{label}.log'
        tail = log.read_text(errors='replace')[-3000:] if log.exists() else '(no log)'
        said.append(f'{label} (pid {pid}, state {state}, wchan {wchan}):\n{tail}')
    return '\n'.join(said)


def kill_left(out, proc):
    """Whatever of the run is left: SIGKILL by pid (only these processes)."""
    for pid in graph_pids(out).values():
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
    if proc.poll() is None:
        proc.kill()
    proc.wait()


@pytest.mark.slow
@pytest.mark.parametrize('layout', ['robots', 'nodes'])
def test_sigkilled_run_script_takes_its_graph_with_it_and_the_bag_is_finalized(
        tmp_path, capsys, layout):
    out = tmp_path / 'run'
    with open(tmp_path / 'console.log', 'w') as log:
        proc = run_graph(['paper_outside', '--duration', '600', '--layout', layout,
                          '--out', str(out)], next(DOMAINS), log)
    try:
        wait_for(lambda: stepping(out), 120, 'step of the graph')
        pids = graph_pids(out)
        assert len(pids) >= 5 and all(alive(p) for p in pids.values())
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        t0 = time.monotonic()
        end = t0 + 10
        while any(alive(p) for p in pids.values()) and time.monotonic() < end:
            time.sleep(0.2)
        left = {label: pid for label, pid in pids.items() if alive(pid)}
        if left:
            pytest.fail(f'{layout}: not ended 10 s after the kill: {lingering(out, left)}')
        print(f'{layout}: every process ended {time.monotonic() - t0:.1f} s after the kill')
        assert (out / 'bag' / 'metadata.yaml').exists()
        assert cli.main(['bag', 'info', str(out)]) == 0
        assert 'finalized' in (out / 'recorder.log').read_text()
    finally:
        kill_left(out, proc)


# ---- 3. two graphs on one domain: both say it, neither keeps the other's data --------------

@pytest.mark.slow
def test_two_run_scripts_forced_on_one_domain_say_it_and_keep_nothing_mixed(tmp_path):
    domain = next(DOMAINS)
    outs = [tmp_path / 'a', tmp_path / 'b']
    logs = [tmp_path / 'a.log', tmp_path / 'b.log']
    procs = []
    try:            # 25 s of lockstep (about 40 s of wall): the first steps while the second looks
        with open(logs[0], 'w') as log:
            procs.append(run_graph(['paper_outside', '--duration', '25', '--out',
                                    str(outs[0])], domain, log))
        wait_for(lambda: stepping(outs[0]), 120, 'step of the first graph')
        with open(logs[1], 'w') as log:
            procs.append(run_graph(['paper_outside', '--duration', '25', '--out',
                                    str(outs[1])], domain, log))
        for p in procs:
            p.wait(timeout=150)
        a, b = [log.read_text() for log in logs]
        # the second: refused, said on its console, nothing of the first's in its folder
        assert procs[1].returncode != 0, b
        assert 'another graph runs on ROS_DOMAIN_ID' in b, b
        assert 'Collision information' not in b, b
        assert not (outs[1] / 'events.json').exists() and not (outs[1] / 'bag').exists()
        assert cli.main(['report', str(outs[1])]) == 2          # nothing there to report
        # the first: its own result (untouched by a second that started nothing), or, had
        # both started, refused in the same way
        if procs[0].returncode == 0:
            assert 'another graph' not in a and 'Collision information' in a, a
            events = json.loads((outs[0] / 'events.json').read_text())['events']
            assert events and all(e['t'] <= 25.0 for e in events)
            assert cli.main(['bag', 'info', str(outs[0])]) == 0
        else:
            assert 'another graph runs on ROS_DOMAIN_ID' in a, a
            assert not (outs[0] / 'events.json').exists() and not (outs[0] / 'bag').exists()
    finally:
        for p, out in zip(procs, outs):
            kill_left(out, p)

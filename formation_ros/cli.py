"""The ``formation`` command: offline runs and batches, reports, bags, scenarios and the
node graph's helpers."""

import argparse
import json
import math
import os
import sys
import time
import traceback

from . import atomic
from .core.events import RANGE_GUARD, RETURN_TO_VR, STALLED, SWITCH_TO_LL, UNRESOLVED
from .core.scenario import load_scenario, parse_override
from .errors import MISUSE, UsageError
from .paths import resolve_config
from .report.metrics import inside_detection
from .report.table import format_collision_table, format_run_summary
from .runner import run_scenario


def _overrides(args):
    """(key, value) from --set, --dt and --duration (where the subcommand has them)."""
    overrides = [parse_override(s) for s in args.set]
    for key in ('dt', 'duration'):
        if getattr(args, key, None) is not None:
            overrides.append((key, getattr(args, key)))
    return overrides


def _scenario(args):
    return load_scenario(resolve_config(args.config), _overrides(args))


def _graph_scenario(args):
    """The scenario of a node graph's command line: the nodes' own parameters among the
    overrides are theirs (node_params.scenario_overrides)."""
    from .nodes.node_params import scenario_overrides
    return load_scenario(resolve_config(args.config), scenario_overrides(_overrides(args)))


# what /supervisor/events carries: the switching logic's events (nodes/supervisor.py); each
# follower publishes its own episodes (filtered, saturated, input_lost, ...) on
# /<follower>/events, which `formation events` does not read and the bag records
SUPERVISOR_KINDS = (SWITCH_TO_LL, RETURN_TO_VR, UNRESOLVED, RANGE_GUARD, STALLED)
SUPERVISOR_TOPIC = '/supervisor/events'


def write_result(path, obj, what):
    """``obj`` as JSON into ``path``, whole or not at all (atomic.py): an interruption or a
    full disk leaves the earlier file (or none). A write that fails is one UsageError naming
    the file and saying what is there now."""
    existed = os.path.exists(path)
    try:
        atomic.write_json(path, obj, indent=1)
    except OSError as exc:
        left = 'the earlier file is as it was' if existed else 'no file was left'
        raise UsageError(f'{what} {path}: not written ({exc.strerror or exc}); {left}') \
            from None
    except KeyboardInterrupt:
        left = 'the earlier file is as it was' if existed else 'no file was left'
        print(f'formation: interrupted while writing {path}: {left}', file=sys.stderr)
        raise _Interrupted() from None


class _Interrupted(Exception):
    """Ctrl-C while a result was written, already said (write_result): exit 130."""


def _run_scenario(args):
    """The Scenario of ``formation run``: the file's, or with a batch folder and --sample
    the start and noise that sample drew (batch.batch_sample), the --set, --dt and
    --duration on top."""
    batch = os.path.isfile(os.path.join(args.config, 'summary.json'))
    if args.sample is None:
        if batch:
            raise UsageError(f'{args.config}: a batch folder; give --sample I to run one of '
                             'its starts')
        return _scenario(args)
    if not batch:
        raise UsageError(f'--sample: {args.config} is not a batch folder (no summary.json)')
    from .batch import batch_sample
    return batch_sample(args.config, args.sample, _overrides(args))


def cmd_run(args):
    sc = _run_scenario(args)
    t0 = time.perf_counter()
    result = run_scenario(sc)
    wall = time.perf_counter() - t0
    gain = ', '.join(f'{g:g}' for g in sc.gain)
    print(format_collision_table(
        result['events'], f'Collision information ({sc.name}; offline runner, dt = {sc.dt:g} s, '
        f'{sc.duration:g} s, lambda = diag({gain}))', sc,
        inside_detection(sc, result['trajectory'])))
    print()
    print(format_run_summary(sc, result))
    cut = result['metrics'].get('cut_short')
    if cut is not None:
        print(f'run cut short at t = {cut:g} s of {sc.duration:g} s (Ctrl-C): the table and '
              f'the summary are of 0 - {cut:g} s', file=sys.stderr)
    else:
        print(f'{sc.steps} steps in {wall:.2f} s of wall time')
    if args.json:
        write_result(args.json, result, '--json')
        print(f'wrote {args.json}')
    if cut is not None:
        return 130
    rc = 0
    for path in args.compare or ():
        rc = max(rc, compare_events(result['events'], path))
    return rc


def _event_key(e):
    """Events of one time in one order, whichever stream or node wrote them first."""
    return (round(e['t'], 9), e['kind'], e['robot'], e.get('other') or '')


def graph_events(path):
    """(events, what they are, the kinds they hold or None for every kind) of ``path``: a
    run folder or bag (every stream the recorder took: the supervisor's and each
    follower's), or the JSON of `formation events --json` (its 'topics', by default the
    supervisor's only: the switching logic's kinds)."""
    from pathlib import Path
    p = Path(path)
    if p.is_dir() or p.suffix == '.mcap':
        from .bag.reader import read_bag
        run = read_bag(p / 'bag' if (p / 'bag').is_dir() else p)
        return run['events'], f"the bag {run['bag']} (every robot's events)", None
    with open(path, encoding='utf-8') as f:
        try:
            doc = json.load(f)
            other = doc['events']
            topics = doc.get('topics', [SUPERVISOR_TOPIC])
        except (ValueError, KeyError, TypeError, AttributeError):  # not JSON, no events
            raise UsageError(f"--compare {path}: expected the JSON of `formation events "
                             "--json` (an 'events' list) or a run folder / bag") from None
    if list(topics) == [SUPERVISOR_TOPIC]:
        return other, f'{path} ({SUPERVISOR_TOPIC}: the switching events)', SUPERVISOR_KINDS
    return other, str(path), None


def compare_events(offline, path, tol=1e-9):
    """Do the events in ``path`` equal the offline ones? Like with like: the JSON of
    `formation events` holds what the supervisor published (the switching logic's events),
    so it is compared with the offline events of those kinds; a bag holds every robot's
    (the followers' episodes too) and is compared with all of them."""
    other, what, kinds = graph_events(path)
    if kinds is not None:
        offline = [e for e in offline if e['kind'] in kinds]
    other, offline = sorted(other, key=_event_key), sorted(offline, key=_event_key)
    problems = []
    if len(other) != len(offline):
        problems.append(f'{len(other)} events against {len(offline)} offline')
    for i, (a, b) in enumerate(zip(other, offline), 1):
        if (a['kind'], a['robot'], a['leaders'], a['case']) != \
                (b['kind'], b['robot'], b['leaders'], b['case']) or abs(a['t'] - b['t']) > tol \
                or any(abs(x - y) > tol for x, y in zip(a['l_desired'], b['l_desired'])):
            problems.append(f'event {i} differs: {a["kind"]} t={a["t"]} against t={b["t"]}')
    if problems:
        print(f'the events of {what} differ from the offline runner: ' + '; '.join(problems))
        return 1
    print(f'the node graph\'s {len(other)} events equal the offline runner\'s to {tol:g}: '
          f'{what}')
    return 0


def cmd_robots(args):
    """Robot names of a scenario (with its overrides, checked), the reference first; with
    --describe a second line saying what runs: for the shell scripts. The nodes' own
    parameters among the overrides (node_params) are theirs, not the scenario's."""
    sc = _graph_scenario(args)
    print(' '.join(rb.name for rb in sc.robots))
    if args.describe:
        step = (f'lockstep, dt = {sc.dt:g} s' if sc.mode == 'lockstep' else
                f'realtime at {sc.rate:g} Hz (a step of {1.0 / sc.rate:g} s)')
        print(f'{step}, {sc.duration:g} s, strategy {sc.strategy}')
    return 0


def cmd_processes(args):
    """The graph's processes (topology.py), a line each: label, executable, namespace ('-'
    for none), use_sim_time, then the process's own -p arguments: for the shell scripts."""
    from .topology import graph_processes, ros_argument, select
    sc = _graph_scenario(args)
    procs = graph_processes([rb.name for rb in sc.robots], sc.mode == 'lockstep', args.layout,
                            args.record, args.live)
    try:
        procs = select(procs, args.only)
    except ValueError as exc:       # --only names a process this graph has not
        raise UsageError(str(exc)) from None
    for p in procs:
        print(' '.join([p.label, p.exe, p.namespace or '-', str(p.sim_time).lower(),
                        *(ros_argument(k, v) for k, v in p.params)]))
    return 0


def cmd_events(args):
    """The supervisor's events (its switching logic's: the collision table); the
    followers' own episodes are on /<follower>/events, in the bag."""
    from .nodes.events import collect_events
    from .wire.qos import events_missed_warning
    events, matched = collect_events(wait=args.wait, settle=args.settle)
    if not matched:     # run_graph.sh reads only that it failed (its status is then 1)
        raise UsageError(f'no {SUPERVISOR_TOPIC} publisher within --wait {args.wait:g} s (is '
                         f"the supervisor running, in this ROS_DOMAIN_ID "
                         f"({os.environ.get('ROS_DOMAIN_ID', '0')})?)")
    warning = events_missed_warning(len(events), SUPERVISOR_TOPIC)
    if warning:
        print(f'formation: warning: {warning}', file=sys.stderr)
    rows = [e.as_dict() for e in events]
    print(format_collision_table(rows, args.title))
    if args.json:
        write_result(args.json, {'events': rows, 'topics': [SUPERVISOR_TOPIC]}, '--json')
    return 0


def cmd_report(args):
    from .report.report import make_report
    out, text = make_report(args.run, args.out)
    print(text)
    print(f'report and figures in {out}')
    return 0


def cmd_verdict(args):
    from .report.report import verdicts_side_by_side
    print(verdicts_side_by_side(args.runs))
    return 0


def cmd_bag_recover(args):
    from .bag.recover import recover
    counts = recover(args.path)
    total = sum(counts.values())
    left_out = (f'; left out {counts.skipped_messages} messages in {len(counts.skipped)} '
                'damaged chunk(s) (named above)' if counts.skipped else '')
    print(f'recovered {total} messages on {len(counts)} topics into {args.path}{left_out}; '
          f'the original is kept as {counts.kept}')
    return 0


def cmd_bag_info(args):
    from .bag.reader import read_bag
    run = read_bag(args.path)
    for topic, n in sorted(run['counts'].items()):
        print(f'{n:>8}  {topic}')
    t = run['trajectory']['t']
    if t:
        print(f'steps with every robot: {len(t)}, t = {t[0]:g} .. {t[-1]:g} s')
    return 0


def cmd_study(args):
    from .study import read_study, run_study
    path = resolve_config(args.study)
    t0 = time.perf_counter()
    out = args.out or os.path.join('runs', 'study-' + os.path.splitext(
        os.path.basename(path))[0])
    read_study(path)        # the whole study checked before a folder or a batch is made
    os.makedirs(out, exist_ok=True)
    summaries = run_study(path, out, args.jobs, args.scheduler, args.only, args.resume)
    print(f'{len(summaries)} batches in {time.perf_counter() - t0:.0f} s; the table in '
          f'{out}/study.md, the figures and every batch in {out}')
    return 0


def cmd_batch(args):
    from .batch import format_batch_summary, run_batch, write_batch
    path = resolve_config(args.config)
    t0 = time.perf_counter()
    if args.samples < 1:
        raise UsageError(f'--samples: expected at least 1, got {args.samples}')
    for opt, val in (('--chunk', args.chunk), ('--jobs', args.jobs)):
        if val is not None and val < 1:
            raise UsageError(f'{opt}: expected at least 1, got {val}')
    for opt, val in (('--spread-xy', args.spread_xy), ('--spread-theta', args.spread_theta)):
        if val is not None and not (math.isfinite(val) and val >= 0):
            raise UsageError(f'{opt}: expected a finite number >= 0, got {val!r}')
    out = args.out or os.path.join('runs', f"batch-{_scenario_name(path, args)}-{args.seed}")
    if os.path.exists(os.path.join(out, 'summary.json')) and not args.force:
        raise UsageError(f'--out {out}: holds a batch already (summary.json); give another '
                         '--out, or --force to replace it')
    rows, summary = run_batch(path, args.samples, args.seed, args.spread_xy, args.spread_theta,
                              _overrides(args), args.jobs, args.scheduler, args.chunk)
    summary['wall_seconds'] = time.perf_counter() - t0
    write_batch(rows, summary, out)
    print(format_batch_summary(summary))
    where = (f"the cluster at {summary['scheduler']}" if summary['scheduler'] != 'local'
             else 'a local cluster')
    print(f"{len(rows)} runs in {summary['wall_seconds']:.1f} s on {summary['workers']} worker "
          f'threads of {where}; table, summary and histogram in {out}')
    if summary.get('partial'):      # Ctrl-C: what finished is written, and it is not all
        print(f"formation batch: interrupted: {len(rows)} of {summary['requested_samples']} "
              'samples run; the summary says partial', file=sys.stderr)
        return 130
    return 0


def _scenario_name(path, args):
    """The name a batch's summary gives its scenario (run_batch): its 'scenario' parameter
    (with the overrides), else the file's name."""
    from .core.scenario import read_parameter_file
    flat = dict(read_parameter_file(path), **dict(_overrides(args)))
    return flat.get('scenario', os.path.basename(path))


def process_alive(pid):
    """Is process ``pid`` running (not gone, not a zombie waiting to be reaped)?"""
    try:
        with open(f'/proc/{pid}/stat', encoding='utf-8') as f:
            return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except (OSError, IndexError):
        return False


def cmd_progress(args):
    """A progress bar of a lockstep graph from the sim's log (its 'progress: step k of N'
    lines), until the sim is done or its process ``--pid`` is gone."""
    import re
    from tqdm import tqdm
    pattern = re.compile(r'progress: step (\d+) of (\d+)')
    bar, seen = None, 0
    try:
        while True:
            try:
                with open(args.log, encoding='utf-8', errors='replace') as f:
                    f.seek(seen)
                    text = f.read()
                    seen = f.tell()
            except FileNotFoundError:
                text = ''
            for k, n in pattern.findall(text):
                if bar is None:
                    bar = tqdm(total=int(n), unit='step', desc='graph', disable=None)
                bar.update(int(k) - bar.n)
            if '[sim]: done:' in text:
                if bar is not None:
                    bar.update(bar.total - bar.n)
                return 0
            if args.pid and not process_alive(args.pid):
                return 0
            time.sleep(0.5)
    except KeyboardInterrupt:
        return 0
    finally:
        if bar is not None:
            bar.close()


def cmd_make_scenario(args):
    from .scenarios import checked_formation_scenario, what_was_checked, write_scenario
    doc, seed, m = checked_formation_scenario(
        args.followers, name=args.name, scatter=args.scatter, seed=args.seed, dt=args.dt,
        duration=args.duration, say=lambda line: print(line, file=sys.stderr, flush=True))
    checked = what_was_checked(doc, m, args.duration)
    write_scenario(args.output, doc, f'made by: formation make-scenario {args.followers} '
                   f'--seed {seed} --scatter {args.scatter:g}\nchecked: {checked}')
    print(f'wrote {args.output} (seed {seed}; checked: {checked})')
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog='formation', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    run = sub.add_parser('run', help='simulate a scenario offline and print its collision table')
    run.add_argument('config', help="scenario file, or a name from config/ ('paper_outside'), "
                     'or a batch folder with --sample')
    run.add_argument('--sample', type=int, metavar='I',
                     help="run sample I of the batch folder given as config (its start and "
                          "noise, as the batch drew them: samples.csv's row I)")
    run.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                     help="override a parameter, e.g. --set gain=[3,3] --set "
                          "follower2.pose=[8,-9,1.96]")
    run.add_argument('--dt', type=float, help='sampling and integration step [s]')
    run.add_argument('--duration', type=float, help='length of the run [s]')
    run.add_argument('--json', metavar='FILE', help='write the result as JSON (docs/json.md)')
    run.add_argument('--compare', metavar='EVENTS', action='append',
                     help="check that these events equal this run's: the JSON of `formation "
                          "events --json` (the supervisor's, compared with the switching "
                          'events), or a run folder / bag (every robot\'s, compared with all); '
                          'repeatable')
    run.set_defaults(func=cmd_run)
    ev = sub.add_parser('events', help='print the collision table the running supervisor '
                        'published (/supervisor/events)')
    ev.add_argument('--wait', type=float, default=5.0, help='seconds to wait for the supervisor')
    ev.add_argument('--settle', type=float, default=1.0,
                    help='seconds to collect its latched events')
    ev.add_argument('--title', default='Collision information (published by the supervisor)')
    ev.add_argument('--json', metavar='FILE', help='also write the events as JSON')
    ev.set_defaults(func=cmd_events)
    rp = sub.add_parser('report', help='table, verdict and figures from a bag, a run folder or '
                        'an offline JSON')
    rp.add_argument('run', help='run folder (with bag/), bag folder, .mcap or formation run JSON')
    rp.add_argument('--out', help='output folder (default: <run>/report)')
    rp.set_defaults(func=cmd_report)
    bag = sub.add_parser('bag', help='bag tools')
    bsub = bag.add_subparsers(dest='bag_command', required=True)
    rc = bsub.add_parser('recover', help='rebuild a bag a crash left without metadata.yaml')
    rc.add_argument('path', help='bag folder or .mcap')
    rc.set_defaults(func=cmd_bag_recover)
    bi = bsub.add_parser('info', help='message counts of a bag')
    bi.add_argument('path')
    bi.set_defaults(func=cmd_bag_info)
    bt = sub.add_parser('batch', help='many initial conditions, offline, in parallel')
    bt.add_argument('config')
    bt.add_argument('--samples', type=int, default=100)
    bt.add_argument('--seed', type=int, default=1)
    bt.add_argument('--spread-xy', type=float, help='m; default from the /batch entry or 3')
    bt.add_argument('--spread-theta', type=float, help='rad; default /batch entry or 0.5')
    bt.add_argument('--dt', type=float, help='step of every run [s]')
    bt.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    bt.add_argument('--jobs', type=int, help='threads of the local cluster (default: the '
                    'cores)')
    bt.add_argument('--scheduler', metavar='ADDRESS',
                    help='run on the Dask cluster of this scheduler (tcp://host:8786) instead '
                         'of a local one; its workers need formation_ros installed')
    bt.add_argument('--chunk', type=int, help='samples per task (default: about 8 tasks '
                    'per worker thread, at most 100)')
    bt.add_argument('--out', help='output folder (default runs/batch-<scenario>-<seed>); one '
                    'that holds a batch is refused unless --force')
    bt.add_argument('--force', action='store_true',
                    help='replace the batch --out holds (else refused)')
    bt.set_defaults(func=cmd_batch)

    vd = sub.add_parser('verdict', help='the verdicts of several runs side by side')
    vd.add_argument('runs', nargs='+', help='run folders, bags or formation run JSON')
    vd.set_defaults(func=cmd_verdict)

    sd = sub.add_parser('study', help='batches over scenarios, strategies and conditions '
                        '(docs/safety.md)')
    sd.add_argument('study', help="study file, or a name from config/ ('safety_study')")
    sd.add_argument('--jobs', type=int, help='threads of the local cluster')
    sd.add_argument('--scheduler', metavar='ADDRESS', help='a Dask scheduler to run on')
    sd.add_argument('--out', help='output folder (default runs/study-<name>)')
    sd.add_argument('--only', action='append', metavar='STRATEGY',
                    help="run only this strategy's batches, reuse the others' from --out")
    sd.add_argument('--resume', action='store_true',
                    help='reuse every batch --out holds whole with the same seed, starts, '
                         'parameters and core code (a study cut short)')
    sd.set_defaults(func=cmd_study)
    ms = sub.add_parser('make-scenario', help='N followers in ranks, started scattered')
    ms.add_argument('followers', type=int)
    ms.add_argument('output')
    ms.add_argument('--name')
    ms.add_argument('--seed', type=int, default=1)
    ms.add_argument('--scatter', type=float, default=3.0)
    ms.add_argument('--dt', type=float, default=1e-3)
    ms.add_argument('--duration', type=float, default=12.0)
    ms.set_defaults(func=cmd_make_scenario)
    pg = sub.add_parser('progress', help="a lockstep graph's progress from its sim's log "
                        '(run_graph.sh starts it on a terminal)')
    pg.add_argument('log', help="the log of the sim's process (world.log or sim.log)")
    pg.add_argument('--pid', type=int, help="stop when this process (the sim's) is gone")
    pg.set_defaults(func=cmd_progress)
    pr = sub.add_parser('processes', help="the node graph's processes, a line each (for "
                        'run_graph.sh)')
    pr.add_argument('config')
    pr.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    pr.add_argument('--layout', default='robots', choices=('robots', 'nodes'))
    pr.add_argument('--record', action='store_true')
    pr.add_argument('--live', action='store_true')
    pr.add_argument('--only', default='', help='comma-separated process labels')
    pr.set_defaults(func=cmd_processes)
    rb = sub.add_parser('robots', help='print the robot names of a scenario, reference first')
    rb.add_argument('config')
    rb.add_argument('--set', action='append', default=[], metavar='KEY=VALUE')
    rb.add_argument('--describe', action='store_true',
                    help='a second line: the mode and its step, the duration, the strategy')
    rb.set_defaults(func=cmd_robots)
    return parser


BUG_LINE = ('formation: this is a bug; please report it with the command and the traceback '
            'above')


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except MISUSE as exc:           # the user's to fix: one line (errors.py)
        print(f'formation: error: {exc}', file=sys.stderr)
        return 2
    except _Interrupted:            # while writing a result: write_result said what is left
        return 130
    except KeyboardInterrupt:       # before anything was computed (a run cut later reports)
        print('formation: interrupted; nothing was written', file=sys.stderr)
        return 130
    except Exception:               # anything else is ours: the traceback, and say so
        traceback.print_exc()
        print(BUG_LINE, file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())

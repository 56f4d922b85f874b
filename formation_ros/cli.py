"""The ``formation`` command: run a scenario offline (more subcommands follow)."""

import argparse
import json
import sys
import time

from .core.scenario import ScenarioError, load_scenario, parse_override
from .paths import resolve_config
from .report.table import format_collision_table, format_summary
from .runner import run_scenario


def _scenario(args):
    overrides = [parse_override(s) for s in args.set]
    if args.dt is not None:
        overrides.append(('dt', args.dt))
    if args.duration is not None:
        overrides.append(('duration', args.duration))
    return load_scenario(resolve_config(args.config), overrides)


def cmd_run(args):
    sc = _scenario(args)
    t0 = time.perf_counter()
    result = run_scenario(sc)
    wall = time.perf_counter() - t0
    gain = ', '.join(f'{g:g}' for g in sc.gain)
    print(format_collision_table(
        result['events'], f'Collision information ({sc.name}; offline runner, dt = {sc.dt:g} s, '
        f'{sc.duration:g} s, lambda = diag({gain}))'))
    print()
    print(format_summary(result))
    print(f'{sc.steps} steps in {wall:.2f} s of wall time')
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as f:
            json.dump(result, f, indent=1)
        print(f'wrote {args.json}')
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog='formation', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    run = sub.add_parser('run', help='simulate a scenario offline and print its collision table')
    run.add_argument('config', help="scenario file, or a name from config/ ('paper_outside')")
    run.add_argument('--set', action='append', default=[], metavar='KEY=VALUE',
                     help="override a parameter, e.g. --set gain=[3,3] --set "
                          "follower2.pose=[8,-9,1.96]")
    run.add_argument('--dt', type=float, help='sampling and integration step [s]')
    run.add_argument('--duration', type=float, help='length of the run [s]')
    run.add_argument('--json', metavar='FILE', help='write the result as JSON (see README)')
    run.set_defaults(func=cmd_run)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, FileNotFoundError, ValueError) as exc:
        print(f'formation: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())

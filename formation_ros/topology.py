"""The graph's topology, described once: which processes, which executable each runs, its
namespace and clock, for each layout. `scripts/run_graph.sh` asks it what to start (`formation
processes`), `graph.Graph` builds the same nodes in one process, and a deployment over several
machines starts a subset of it on each (`run_graph.sh --only`, docs/deployment.md).

Layouts: 'robots' (one process per robot, and the world: the sim and the supervisor in one
process, the sim handing odometry to the supervisor in it) and 'nodes' (one process per node).
Order: the recorder first (the sim waits for it), the sim or the world last (it is the clock's
source and starts stepping once everything else is up).
"""

import dataclasses

LAYOUTS = ('robots', 'nodes')


@dataclasses.dataclass(frozen=True)
class Process:
    """One process of the graph. ``label``: its log's name and its name for --only;
    ``exe``: what `ros2 run formation_ros <exe>` starts (formation-<exe> from pip);
    ``namespace``: '' or '/<robot>'; ``sim_time``: its nodes run on the sim's clock (lockstep,
    all but the sim); ``params``: its own parameters, ((name, value), ...)."""

    label: str
    exe: str
    namespace: str = ''
    sim_time: bool = False
    params: tuple = ()


def graph_processes(robots: list[str], lockstep: bool = True, layout: str = 'robots',
                    record: bool = False, live: bool = False) -> list[Process]:
    """The processes of a graph of ``robots`` (the reference first), in start order."""
    if layout not in LAYOUTS:
        raise ValueError(f'layout: expected one of {LAYOUTS}, got {layout!r}')
    out = []
    if record:
        out.append(Process('recorder', 'recorder'))
    if layout == 'nodes':
        out.append(Process('supervisor', 'supervisor', sim_time=lockstep))
    if live:
        out.append(Process('live', 'live'))
    for i, name in enumerate(robots):
        out.append(Process(name, 'reference' if i == 0 else 'follower', f'/{name}',
                           sim_time=lockstep))
    wait = (('wait_for_recorder', True),) if record else ()
    out.append(Process('sim', 'sim', params=wait) if layout == 'nodes' else
               Process('world', 'world', params=wait))
    return out


def ros_argument(name, value):
    """``name:=value`` as `-p` takes it (booleans in YAML's spelling)."""
    return f'{name}:={str(value).lower() if isinstance(value, bool) else value}'


def select(processes: list[Process], only: str | None) -> list[Process]:
    """The processes named in ``only`` (labels, comma-separated; '' or None: all); an
    unknown name is refused naming the ones there are."""
    if not only:
        return list(processes)
    names = [n.strip() for n in only.split(',') if n.strip()]
    labels = [p.label for p in processes]
    unknown = [n for n in names if n not in labels]
    if unknown:
        raise ValueError(f'--only: {unknown[0]!r} is not a process of this graph '
                         f'(its processes: {", ".join(labels)})')
    return [p for p in processes if p.label in names]

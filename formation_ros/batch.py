"""`formation batch CONFIG --samples N --seed S`: many initial conditions of one scenario,
run by the compiled engine in chunks on a Dask cluster (a local one by default,
``--scheduler ADDRESS`` for one on other machines), tabulated and summarized.

Each sample moves every follower's initial pose uniformly within +-spread_xy (m) and
+-spread_theta (rad) of the scenario's; a draw the scenario's checks refuse (a start in
contact, outside R_bar, ...) is drawn again. The spreads come from the file's ``/batch:``
entry (``ros__parameters: {spread_xy: 3.0, spread_theta: 0.5}``) or the command line.
A sample's result depends only on its start: any chunking, any cluster gives the same rows.
"""

import contextlib
import csv
import math
import os
import random
import signal
import threading

from . import atomic
from .core.metrics import formation_tolerances, unsettled_words, yield_time
from .core.scenario import (ScenarioError, read_parameter_file, read_yaml_file,
                            scenario_from_parameters)

CONFIDENCE = 0.95


def batch_settings(path):
    """The spreads of the file's ``/batch:`` entry (defaults 3 m, 0.5 rad)."""
    doc = read_yaml_file(path)
    entry = doc.get('/batch', {}) if isinstance(doc, dict) else {}
    entry = entry.get('ros__parameters', {}) if isinstance(entry, dict) else {}
    out = {}
    for key, default in (('spread_xy', 3.0), ('spread_theta', 0.5)):
        value = entry.get(key, default) if isinstance(entry, dict) else default
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value < 0:
            raise ScenarioError(f'{path}: /batch.{key}: expected a number >= 0, got {value!r}')
        out[key] = float(value)
    return out


def iter_draws(flat, seed, spread_xy, spread_theta, max_tries=1000):
    """Flat parameter sets with the followers' start poses drawn, without end, as
    (sample, draws refused before it); the same seed gives the same sequence."""
    rng = random.Random(seed)
    followers = flat['robots'][1:]
    while True:
        refused = 0
        for _ in range(max_tries):
            cand = dict(flat)
            for f in followers:
                x, y, th = flat[f'{f}.pose']
                cand[f'{f}.pose'] = [x + rng.uniform(-spread_xy, spread_xy),
                                     y + rng.uniform(-spread_xy, spread_xy),
                                     th + rng.uniform(-spread_theta, spread_theta)]
            try:
                scenario_from_parameters(cand)
                break
            except ScenarioError:
                refused += 1
        else:
            raise ScenarioError(f'spread_xy, spread_theta: no admissible start in '
                                f'{max_tries} draws of +-{spread_xy:g} m, +-{spread_theta:g} '
                                'rad; make the spreads smaller')
        yield cand, refused


def draw_samples(flat, n, seed, spread_xy, spread_theta, max_tries=1000):
    """n flat parameter sets with the followers' start poses drawn; returns (samples,
    refused draws)."""
    draws = iter_draws(flat, seed, spread_xy, spread_theta, max_tries)
    samples, refused = [], 0
    for _ in range(n):
        cand, r = next(draws)
        samples.append(cand)
        refused += r
    return samples, refused


def batch_sample(folder, i, overrides=()):
    """The Scenario of sample i of the batch written in ``folder``: the start the batch drew
    (its file, overrides, seed and spreads, as summary.json has them) and the sample's
    noise (sample_noise_seed, as run_chunk gives it), to run it alone and look at it;
    ``overrides`` (key, value) on top."""
    import json
    from .paths import resolve_config
    where = os.path.join(folder, 'summary.json')
    try:
        with open(where, encoding='utf-8') as f:
            summary = json.load(f)['summary']
    except (OSError, ValueError, KeyError) as exc:
        raise ScenarioError(f'{where}: not a batch\'s summary ({exc})') from None
    if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < summary['samples']:
        raise ScenarioError(f"--sample: expected a sample of {folder}, 0 to "
                            f"{summary['samples'] - 1}, got {i!r}")
    flat = read_parameter_file(summary.get('config') or resolve_config(summary['scenario']))
    flat.update(summary['overrides'])
    draws = iter_draws(flat, summary['seed'], summary['spread_xy'], summary['spread_theta'])
    for _ in range(i + 1):
        cand, _ = next(draws)
    cand['noise_seed'] = sample_noise_seed(scenario_from_parameters(cand), i)
    cand.update(overrides)
    return scenario_from_parameters(cand)


def sample_row(i, names, start, res, duration):
    """The row of samples.csv of sample i (its start and its engine result; ``duration``
    the run's)."""
    m = res['metrics']
    yields, yielding = yield_time(res['event_dicts'], duration)
    fe = max(m['final_formation_error'].values())
    filtered = [e for e in res['event_dicts'] if e['kind'] == 'filtered']
    return {'sample': i, 'switches': m['switches'], 'unresolved': m['unresolved'],
            'min_distance': m['min_distance']['value'], 'closest_pair': m['min_distance']['pair'],
            'min_distance_t': m['min_distance']['t'],
            'contact': m['physical_contact'],
            'max_range': max(m['max_distance_from_reference'].values()),
            'within_range': m['within_range'], 'final_formation_error': fe,
            'converged': m['converged'], 'time_to_converge': m['time_to_converge'],
            'deadlocked': m['deadlocked'], 'why': unsettled_words(m['unsettled']),
            'filtered_steps': m['filtered_steps'], 'interventions': len(filtered),
            'control_effort': m['control_effort'], 'peak_speed': m['peak_speed'],
            'range_guards': sum(e['kind'] == 'range_guard' for e in res['event_dicts']),
            'stalls': sum(e['kind'] == 'stalled' for e in res['event_dicts']),
            'fallbacks': sum(e['kind'] == 'switch_to_ll' and e['design'].endswith('fallback')
                             for e in res['event_dicts']),
            'reference_yields': yields, 'reference_yield_time': yielding,
            'starts': {n: list(start[k]) for k, n in enumerate(names) if k > 0}}


def run_chunk(flat, first, starts):
    """Samples first, first + 1, ... of scenario ``flat`` from ``starts``: their rows (a task
    of the cluster; runs wherever formation_ros is installed)."""
    from .core.engine import simulate
    sc = scenario_from_parameters(flat)
    names = [rb.name for rb in sc.robots]
    return [sample_row(first + k, names, start, res, sc.duration)
            for k, (start, res) in enumerate(zip(starts, simulate(
                sc, starts, progress=False,
                seeds=[sample_noise_seed(sc, first + k) for k in range(len(starts))])))]


def sample_noise_seed(sc, i):
    """The odometry noise's seed of a batch's sample i: the scenario's noise_seed + i."""
    return sc.noise_seed + i


@contextlib.contextmanager
def dask_client(scheduler=None, jobs=None):
    """A Dask client: on the cluster at ``scheduler``, or on a local one: one worker of
    ``jobs`` threads in this process (the compiled engine releases the GIL, and the threads
    share the engine this process loaded; worker processes would each load it again)."""
    from distributed import Client, LocalCluster
    if scheduler:
        with Client(scheduler, timeout='30s') as client:
            yield client
        return
    with LocalCluster(n_workers=1, threads_per_worker=jobs, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client


def contact_rate_bound(contacts, n, confidence=CONFIDENCE):
    """One-sided upper confidence bound on the contact rate after ``contacts`` in ``n``
    independent runs (Clopper-Pearson: the p at which seeing so few has probability
    1 - confidence); for 0 contacts 1 - (1 - confidence)^(1/n), about 3/n."""
    if contacts >= n:
        return 1.0
    alpha = 1.0 - confidence

    def cdf(p):                 # P(X <= contacts) for X ~ Binomial(n, p)
        logs = [math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)
                + k * math.log(p) + (n - k) * math.log1p(-p) for k in range(contacts + 1)]
        top = max(logs)
        return math.exp(top) * sum(math.exp(x - top) for x in logs)
    lo, hi = contacts / n, 1.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if cdf(mid) > alpha:
            lo = mid
        else:
            hi = mid
    return hi


class ctrl_c_flag(threading.Event):
    """Set by the first Ctrl-C (SIGINT) while a batch waits for its chunks; the second one
    raises KeyboardInterrupt as usual. The batch polls the flag between chunks, because a
    KeyboardInterrupt raised inside distributed's waits can be swallowed there (seen on a
    clean clone: the batch ran on and its summary was not partial)."""

    def __init__(self):
        super().__init__()
        self._before = None
        if threading.current_thread() is threading.main_thread():
            self._before = signal.signal(signal.SIGINT, self._first)

    def _first(self, signum, frame):
        self.set()
        signal.signal(signal.SIGINT, signal.default_int_handler)

    def restore(self):
        if self._before is not None:
            signal.signal(signal.SIGINT, self._before)
            self._before = None


def run_batch(path, samples, seed, spread_xy=None, spread_theta=None, overrides=(), jobs=None,
              scheduler=None, chunk=None, progress=None):
    """Draw and run the samples; returns (rows by sample, summary). ``progress``: show a
    bar (None: only on a terminal)."""
    from tqdm import tqdm
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ScenarioError('formation batch runs on Dask: its packages are not installed '
                            '(requirements-engine.txt); run bash scripts/setup.sh') from None

    from .core.engine import warm
    flat = read_parameter_file(path)
    for k, v in overrides:
        flat[k] = v
    sc = scenario_from_parameters(flat)                     # the base must be valid
    cfg = batch_settings(path)
    spread_xy = cfg['spread_xy'] if spread_xy is None else spread_xy
    spread_theta = cfg['spread_theta'] if spread_theta is None else spread_theta
    for key, val in (('spread_xy', spread_xy), ('spread_theta', spread_theta)):
        if isinstance(val, bool) or not isinstance(val, (int, float)) or \
                not math.isfinite(val) or val < 0:
            raise ScenarioError(f'{key}: expected a finite number >= 0, got {val!r}')
    names = [rb.name for rb in sc.robots]
    jobs = jobs or os.cpu_count() or 1
    refuse_absurd(sc, samples, jobs, scheduler)
    chunk = chunk or max(1, min(100, math.ceil(samples / (8 * jobs))))
    warm(sc)        # compiled here first: the workers then load it from the cache
    rows, refused = [], 0
    draws = iter_draws(flat, seed, spread_xy, spread_theta)
    workers, interrupted = jobs, False
    with dask_client(scheduler, jobs) as client:
        from distributed import as_completed
        workers = sum(w.get('nthreads', 1) for w in
                      client.scheduler_info().get('workers', {}).values()) or jobs
        futures, out = as_completed(), set()
        # at most a few chunks per worker thread in flight, each drawn as one comes back:
        # the memory holds the finished rows, not every start
        firsts = iter(range(0, samples, chunk))

        def submit():
            nonlocal refused
            first = next(firsts, None)
            if first is None:
                return
            starts = []
            for _ in range(min(chunk, samples - first)):
                cand, r = next(draws)
                refused += r
                starts.append([list(cand[f'{n}.pose']) for n in names])
            fut = client.submit(run_chunk, flat, first, starts, pure=False)
            out.add(fut)
            futures.add(fut)
        stop = ctrl_c_flag()
        try:
            for _ in range(IN_FLIGHT * workers):
                submit()
            with tqdm(total=samples, unit='run', desc=sc.name,
                      disable=None if progress is None else not progress) as bar:
                while not futures.is_empty() and not stop.is_set():
                    if not futures.has_ready():
                        stop.wait(0.05)
                        continue
                    fut = next(futures)
                    part = fut.result()
                    out.discard(fut)
                    rows.extend(part)
                    bar.update(len(part))
                    submit()
        except KeyboardInterrupt:       # a second Ctrl-C, or no handler of ours (not main thread)
            stop.set()
        finally:
            stop.restore()
        if stop.is_set():
            # Ctrl-C: keep every chunk that has come back; the summary says it is partial
            for fut in list(out):
                if fut.status == 'finished':
                    try:
                        rows.extend(fut.result(timeout=5))
                    except Exception:   # noqa: BLE001 (a chunk's own error: dropped, the
                        pass            # summary is of the rows that came back)
            for fut in out:
                fut.cancel()
            if not rows:
                raise KeyboardInterrupt
            interrupted = True
    rows.sort(key=lambda r: r['sample'])
    n = len(rows)
    contacts = sum(r['contact'] for r in rows)
    summary = {
        'scenario': flat.get('scenario', os.path.basename(path)), 'samples': n, 'seed': seed,
        'config': os.path.abspath(path),
        'spread_xy': spread_xy, 'spread_theta': spread_theta, 'dt': sc.dt,
        'duration': sc.duration, 'refused_draws': refused, 'jobs': jobs, 'workers': workers,
        'scheduler': scheduler or 'local', 'D': sc.D, 'd': sc.d,
        'contacts': contacts, 'free_of_contact': (n - contacts) / n,
        'contact_rate_upper_95': contact_rate_bound(contacts, n),
        'inside_R_bar': sum(r['within_range'] for r in rows) / n,
        'converged': sum(r['converged'] for r in rows) / n,
        'deadlocked': sum(r['deadlocked'] for r in rows) / n,
        'mean_switches': sum(r['switches'] for r in rows) / n,
        'min_distance_min': min(r['min_distance'] for r in rows),
        'formation_tolerance': max(formation_tolerances(sc)[1:]),
        'strategy': sc.strategy, 'safety_filter': sc.safety_filter,
        'odom_noise': list(sc.odom_noise), 'command_delay': sc.command_delay,
        'overrides': {k: v for k, v in overrides},
        'requested_samples': samples, 'partial': interrupted,
    }
    settle = sorted(r['time_to_converge'] for r in rows if r['time_to_converge'] is not None)
    summary['time_to_converge_median'] = quantile(settle, 0.5)
    summary['time_to_converge_p95'] = quantile(settle, 0.95)
    summary['min_distance_p01'] = quantile(sorted(r['min_distance'] for r in rows), 0.01)
    for key in ('filtered_steps', 'interventions', 'control_effort', 'peak_speed',
                'fallbacks', 'stalls', 'range_guards', 'unresolved', 'reference_yields',
                'reference_yield_time'):
        summary[f'mean_{key}'] = sum(r[key] for r in rows) / n
    summary['runs_with_reference_yield'] = sum(r['reference_yields'] > 0 for r in rows) / n
    return rows, summary


# chunks in flight per worker thread
IN_FLIGHT = 3
# what a batch costs, for refusing an absurd one before it starts: robot-steps a second of one
# worker thread (the engine runs 6-9 million here, docs/performance.md: a low estimate makes
# the time estimate high) and the bytes a finished row takes in memory (the rows are held,
# sorted and written at the end: ~1.0 kB a row with three robots held, measured with
# tracemalloc, and its JSON besides)
ROBOT_STEPS_PER_SECOND = 5e6
ROW_BYTES = 1500
ROW_BYTES_PER_ROBOT = 120
# refused beyond these: more than half this machine's memory, more than 30 days
MEMORY_SHARE = 0.5
MAX_SECONDS = 30 * 86400


def batch_estimate(sc, samples, workers):
    """(seconds, bytes) a batch of ``samples`` runs of ``sc`` will take on ``workers``
    threads: its time and the memory of its rows."""
    steps = max(1, round(sc.duration / sc.period))
    seconds = samples * steps * len(sc.robots) / (ROBOT_STEPS_PER_SECOND * max(1, workers))
    return seconds, samples * (ROW_BYTES + ROW_BYTES_PER_ROBOT * len(sc.robots))


def physical_memory():
    try:
        return os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES')
    except (ValueError, OSError, AttributeError):
        return None


def _human(seconds):
    for unit, size in (('years', 365 * 86400), ('days', 86400), ('h', 3600), ('min', 60)):
        if seconds >= size:
            return f'{seconds / size:.3g} {unit}'
    return f'{seconds:.3g} s'


def _bytes(n):
    for unit, size in (('TB', 1e12), ('GB', 1e9), ('MB', 1e6)):
        if n >= size:
            return f'{n / size:.3g} {unit}'
    return f'{n / 1e3:.3g} kB'


def refuse_absurd(sc, samples, workers, scheduler=None):
    """Raise ScenarioError (one line: the estimated time and memory) for a batch whose rows
    cannot fit in half this machine's memory or that would run longer than 30 days."""
    seconds, need = batch_estimate(sc, samples, workers)
    memory = physical_memory()
    why = []
    if memory and need > MEMORY_SHARE * memory:
        why.append(f'more than half of the {_bytes(memory)} of memory here')
    if seconds > MAX_SECONDS and not scheduler:
        why.append(f'longer than {MAX_SECONDS // 86400} days')
    if why:
        fit = int(min(MEMORY_SHARE * memory / (need / samples) if memory else samples,
                      MAX_SECONDS / (seconds / samples)))
        raise ScenarioError(
            f'--samples {samples}: estimated {_human(seconds)} on {workers} worker threads '
            f'and {_bytes(need)} of rows in memory: {" and ".join(why)}; refused (at most '
            f'about {fit} samples a batch here)')


def quantile(ordered, q):
    """The q-quantile of sorted values (the nearest rank), None of none."""
    if not ordered:
        return None
    return ordered[min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))]


def write_batch(rows, summary, out):
    """samples.csv (a row per start), summary.json, samples.json (the rows with their
    starts) and the histogram of the closest approach, into ``out``."""
    os.makedirs(out, exist_ok=True)
    keys = [k for k in rows[0] if k != 'starts']
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    # every file to a temporary one, all renamed at the end (the summary last): an
    # interrupted write leaves the folder's earlier batch whole
    with atomic.Staged() as staged:
        with staged.open(os.path.join(out, 'samples.csv'), newline='') as f:
            w = csv.DictWriter(f, keys)
            w.writeheader()
            for r in rows:
                w.writerow({k: r[k] for k in keys})
        staged.write_json(os.path.join(out, 'samples.json'), {'samples': rows})
        D, d = summary['D'], summary['d']
        fig, ax = plt.subplots(figsize=(7, 3.5))
        try:
            ax.hist([r['min_distance'] for r in rows], bins=40, color='C0')
            ax.axvline(2 * D, color='r', label='2D (contact)')
            ax.axvline(2 * (D + d), color='orange', ls='--', label='2(D+d)')
            ax.set_xlabel('closest approach of any pair in a run [m]')
            ax.set_ylabel('runs')
            partial = ' (partial)' if summary.get('partial') else ''
            ax.set_title(f"{summary['scenario']}: {summary['samples']} starts{partial}, "
                         f"seed {summary['seed']}")
            ax.legend()
            fig.tight_layout()
            staged.savefig(fig, os.path.join(out, 'min_distance_histogram.png'), dpi=110)
        finally:
            plt.close(fig)
        staged.write_json(os.path.join(out, 'summary.json'), {'summary': summary}, indent=1)


def format_batch_summary(s):
    """The lines `formation batch` prints of a batch's summary."""
    partial = ([f"  PARTIAL: interrupted after {s['samples']} of {s['requested_samples']} "
                "samples; the summary is of those"] if s.get('partial') else [])
    return '\n'.join(partial + [
        f"{s['scenario']}: {s['samples']} samples (seed {s['seed']}, "
        f"spread +-{s['spread_xy']:g} m,"
        f" +-{s['spread_theta']:g} rad; {s['refused_draws']} draws refused), dt = {s['dt']:g} s, "
        f"{s['duration']:g} s",
        f"  free of physical contact: {100 * s['free_of_contact']:.2f}% ({s['contacts']} "
        f"contacts; rate below {s['contact_rate_upper_95']:.2e} with 95% confidence)",
        f"  inside R_bar (Theorem 1): {100 * s['inside_R_bar']:.1f}%",
        f"  converged (|z_e| < {s['formation_tolerance']:.3g} m at the end): "
        f"{100 * s['converged']:.1f}%",
        f"  switches per run: {s['mean_switches']:.2f}; closest approach over all runs: "
        f"{s['min_distance_min']:.3f}",
        f"  in formation from (median, 95%): {_seconds(s['time_to_converge_median'])}, "
        f"{_seconds(s['time_to_converge_p95'])}; safety filter acting "
        f"{s['mean_filtered_steps'] * s['dt']:.3g} s a run in {s['mean_interventions']:.2f} "
        f"episodes; control effort {s['mean_control_effort']:.4g} m^2/s",
    ] + ([f"  the reference yielded (reference_yield) in "
          f"{100 * s['runs_with_reference_yield']:.1f}% of runs: "
          f"{s['mean_reference_yields']:.2f} times and {s['mean_reference_yield_time']:.3g} s "
          "a run"] if s.get('runs_with_reference_yield') else []))


def _seconds(t):
    return 'none' if t is None else f'{t:.2f} s'

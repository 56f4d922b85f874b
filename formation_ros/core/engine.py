"""The offline engine: many starts of one scenario advanced by ``step.run_samples``, compiled
with numba (the nodes run the same functions as Python). A single run is a batch of one.

Compiled code is cached on disk (``cache_dir()``: one folder per text of the core, so an
edited core never runs stale code); ``FORMATION_JIT=0`` runs the very same functions as
Python instead (slow; for checking that both agree).
"""

import dataclasses
import functools
import hashlib
import math
import os
import pathlib
import sys

import numpy as np

from . import step
from .camera import FRAME_FLOATS, VIEW_FLOATS, Sight, camera_of, camera_start, frames_in_flight
from .disturbance import noise_of
from .events import EV_FLOATS, EV_INTS
from .follower import C_PHASE, CTL_FLOATS, MONITOR_FLAGS, law_of
from .hold import HELD_FLOATS
from .jit import INLINED, JITABLE
from .lookahead import lookahead_of
from .metrics import (COUNTS, DEADLOCK_WINDOW, F_UNSETTLED, FINAL_FLOATS,
                      final_formation_errors, formation_tolerances, summarize)
from .reference import path_of
from .reference_yield import yield_rules_of
from .robot_model import base_of, heading_trig
from .safety_filter import NO_FILTER, filter_of
from .scenario import Scenario, ScenarioError  # noqa: F401 (Scenario: a type hint)
from .step import RunParams, SampleState
from .switching import decode_events, formation_of, new_switch_state, rules_of
from .timebase import step_time

CORE = pathlib.Path(__file__).resolve().parent
_COMPILED = None
_NO_NUMBA_SAID = False
_REGISTERED = False          # every @jitable function registered with numba (compiled)


@functools.lru_cache(maxsize=None)
def core_digest():
    """A hash of every core source file (read once per process)."""
    digest = hashlib.sha256()
    for path in sorted(CORE.glob('*.py')):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_dir():
    """Where numba keeps the compiled engine: keyed by core_digest() (numba itself checks
    only the file of the function it compiles, not what it calls)."""
    root = os.environ.get('FORMATION_CACHE') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'formation_ros')
    return os.path.join(root, 'numba-' + core_digest())


# robot-steps up to which a run is left to Python while the compiled engine is not cached
# (about a second of Python, ~17 us a robot-step); anything longer compiles it once (~25 s,
# then cached), which later runs amortize (docs/performance.md)
PYTHON_FIRST_RUN_MAX = 50_000


def prune_caches(keep=3):
    """Remove the compiled engines of older core texts but the ``keep`` used last."""
    import shutil
    mine = pathlib.Path(cache_dir())
    others = sorted((p for p in mine.parent.glob('numba-*') if p != mine),
                    key=lambda p: p.stat().st_mtime, reverse=True)
    for old in others[keep:]:
        shutil.rmtree(old, ignore_errors=True)


def jit_enabled():
    return os.environ.get('FORMATION_JIT', '1') != '0'


# the folder of cache_dir() that holds the core's compiled functions, whichever copy of the
# package compiled them
CORE_CACHE = 'core'


def compiled_cached(fn=step.run_samples):
    """Is core function ``fn`` (the engine's run_samples unless said) compiled for this
    core's text and this Python, on disk (``compiled``)?"""
    tag = f'py{sys.version_info[0]}{sys.version_info[1]}'
    return any((pathlib.Path(cache_dir()) / CORE_CACHE).glob(f'*.{fn.__name__}-*.{tag}.nbi'))


def _core_cache_locator(numba_caching):
    """numba's cache locator for this copy's core functions: cache_dir()/CORE_CACHE. numba's
    own keys the folder by the source file's path, so the checkout and the installed copy
    (setup.sh; the nodes run it) each compiled the same text again. One folder is as safe:
    cache_dir() is keyed by the text of every core file, and numba checks each file's hash
    and each function's bytecode before it loads."""
    class CoreCacheLocator(numba_caching.UserProvidedCacheLocator):
        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = os.path.join(cache_dir(), CORE_CACHE)

        @classmethod
        def from_function(cls, py_func, py_file):
            if pathlib.Path(py_file).resolve().parent != CORE:
                return None
            return super().from_function(py_func, py_file)
    return CoreCacheLocator


def compiled(fn, what, about):
    """Core function ``fn`` for numba, cached in cache_dir(), with every @jitable function
    it calls registered (once per process): it compiles at its first call (or its
    ``compile``), and when it is not cached yet this says so on stderr first (``what``,
    about ``about`` long). None without numba."""
    global _REGISTERED
    try:
        import numba
    except ImportError:
        return None
    # always this cache (not a NUMBA_CACHE_DIR of the environment): numba keys its own by
    # the compiled function's file alone, and would load stale code after an edit of
    # another core file
    numba.config.CACHE_DIR = cache_dir()
    if not compiled_cached(fn):
        prune_caches()
        print(f'formation: compiling {what} (once, about {about}; cached in {cache_dir()})',
              file=sys.stderr, flush=True)
    if not _REGISTERED:
        from numba.core import caching
        from numba.extending import register_jitable
        impl = getattr(caching, 'CacheImpl', None) or caching._CacheImpl   # (older numba)
        impl._locator_classes.insert(0, _core_cache_locator(caching))
        for f in JITABLE:
            # no reference counting: the core's functions never allocate, and the atomic
            # increments of every array view passed on cost half the step (docs/performance.md)
            register_jitable(_nrt=False, inline='always' if f in INLINED else 'never')(f)
        _REGISTERED = True
    return numba.njit(cache=True, nogil=True)(fn)


def kernel(work=None, jit=None):
    """``run_samples``, compiled (loaded from the cache when it is there), or the same
    function as Python: when ``jit`` is False or FORMATION_JIT=0, or (``jit`` None) when
    ``work`` (robot-steps) is at most PYTHON_FIRST_RUN_MAX and nothing is compiled yet.
    Both give the same floats (tested)."""
    global _COMPILED, _NO_NUMBA_SAID
    if jit is False or not jit_enabled():
        return step.run_samples
    if _COMPILED is None and jit is None and work is not None and \
            work <= PYTHON_FIRST_RUN_MAX and not compiled_cached():
        return step.run_samples
    if _COMPILED is None:
        _COMPILED = compiled(step.run_samples, 'the engine', '25 s')
    if _COMPILED is None:
        if not _NO_NUMBA_SAID:
            print('formation: numba is not installed, so the engine runs as Python (the '
                  'same results, slowly); bash scripts/setup.sh installs it',
                  file=sys.stderr, flush=True)
            _NO_NUMBA_SAID = True
        return step.run_samples
    return _COMPILED


def run_parameters(sc, record_every):
    """The RunParams of a Scenario, each bundle built by the module that owns it."""
    filt = filter_of(sc)
    return RunParams(
        formation=formation_of(sc), rules=rules_of(sc), look=lookahead_of(sc), law=law_of(sc),
        filt=filt, base=base_of(sc), path=path_of(sc), noise=noise_of(sc),
        timeout=float(sc.input_timeout), dt=float(sc.period), steps=int(sc.steps),
        record_every=int(record_every), hears_all=filt.code != NO_FILTER,
        yld=yield_rules_of(sc), camera=camera_of(sc),
        late=int(sc.steps - int(DEADLOCK_WINDOW / sc.period + 0.5)))


def new_state(R, starts, event_rows, traj_rows, delay_steps, in_flight=1):
    """The SampleState (a batch: a leading sample axis) for the start poses ``starts``
    (S, R, 3), commands ``delay_steps`` late and ``in_flight`` camera frames on their way."""
    S = len(starts)
    i8 = np.int64
    ctl = np.zeros((S, R, CTL_FLOATS))
    ctl[:, :, C_PHASE] = math.nan
    final = np.zeros((S, R, FINAL_FLOATS))
    final[:, :, F_UNSETTLED] = -1.0             # never out of formation (yet)
    min_pair = np.zeros((S, R * (R - 1) // 2, 2))
    min_pair[:, :, 0] = math.inf                # (closest distance, its time) per pair
    pose = np.array(starts, dtype=float).reshape(S, R, 3)
    trig = np.array([[heading_trig(p) for p in sample] for sample in pose.tolist()],
                    dtype=float).reshape(S, R, 2)
    state = SampleState(
        pose=pose, trig=trig, applied=np.zeros((S, R, 2)), obs=np.zeros((S, R, 3)),
        obs_trig=np.zeros((S, R, 2)),
        cmd=np.zeros((S, R, 2)), queue=np.zeros((S, R, delay_steps, 2)),
        **new_switch_state(R, (S,))._asdict(), ctl=ctl,
        active=np.full((S, R, MONITOR_FLAGS), -math.inf), held_t=np.full((S, R, R), -math.inf),
        held=np.zeros((S, R, R, HELD_FLOATS)), min_pair=min_pair, max_range=np.zeros((S, R, 2)),
        counts=np.zeros((S, len(COUNTS)), i8), final=final,
        ev_i=np.full((S, event_rows, EV_INTS), -1, i8), ev_f=np.zeros((S, event_rows, EV_FLOATS)),
        ev_n=np.zeros((S, 2), i8), traj_t=np.zeros((S, traj_rows)),
        traj=np.zeros((S, traj_rows, R, 3)), traj_mode=np.zeros((S, traj_rows, R), i8),
        yielding=np.full((S, 1), -1, i8), frames=np.zeros((S, R, in_flight, FRAME_FLOATS)),
        latest=np.zeros((S, R, FRAME_FLOATS)), prediction=np.zeros((S, R, VIEW_FLOATS)),
        acted=np.zeros((S, R, in_flight, 2)), seen=np.zeros((S, R, 2)))
    for s in range(S):
        sight = Sight(state.frames[s], state.latest[s], state.prediction[s], state.acted[s])
        for n in range(R):
            camera_start(sight, n, pose[s][n])
    return state


def warm(sc):
    """Compile the engine for scenario ``sc`` (or load it from the cache) by one step of it:
    numba compiles at the first call, and workers that start after this load it."""
    one = dataclasses.replace(sc, duration=sc.period)
    simulate(one, [[list(rb.pose) for rb in sc.robots]], progress=False, jit=True)


# robot-steps of a run above which it goes in segments, with a progress bar on a terminal
PROGRESS_WORK = 3_000_000


def advance(run, prm, seeds, state, progress):
    """Run every sample to the end; with ``progress`` in about 100 segments and a bar (shown
    only on a terminal). Returns the step the run reached: prm.steps + 1 when it ended, the
    end of the last whole segment when Ctrl-C stopped it (a segment is never cut)."""
    steps = prm.steps
    if not progress:
        run(prm, (0, steps + 1), seeds, state)
        return steps + 1
    from tqdm import tqdm
    segment = max(1, (steps + 1) // 100)
    reached = 0
    try:
        with tqdm(total=steps + 1, unit='step', unit_scale=True, disable=None,
                  desc='run') as bar:
            for first in range(0, steps + 1, segment):
                last = min(first + segment, steps + 1)
                run(prm, (first, last), seeds, state)
                reached = last
                bar.update(reached - first)
    except KeyboardInterrupt:
        if reached == 0:
            raise
    return reached


# trajectory memory a run may take, as a share of this machine's memory
MAX_MEMORY_SHARE = 0.25


def check_size(sc, samples, traj_rows):
    """Refuse a run whose record cannot fit in memory (one line naming duration and dt)."""
    need = samples * traj_rows * len(sc.robots) * 4 * 8
    try:
        have = os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES')
    except (ValueError, OSError):
        return
    if need > MAX_MEMORY_SHARE * have:
        raise ScenarioError(
            f'duration: {sc.duration:g} s at a step of {sc.period:g} s is {sc.steps:.3g} steps, '
            'whose '
            f'record would take {need / 2**30:.3g} GiB of the {have / 2**30:.3g} GiB here; '
            'expected a run that fits (a shorter duration, or a coarser record)')


def simulate(sc: 'Scenario', starts, record_every: int | None = None, event_rows: int = 512,
             progress: bool | None = None, jit: bool | None = None,
             seeds: list[int] | None = None) -> list[dict]:
    """Run scenario ``sc`` from each start (S, R, 3); returns one dict per sample with
    'events' (Event objects), 'metrics' (the JSON contract's block) and 'trajectory'
    (recorded every ``record_every`` steps and at the end; None: only start and end).
    ``progress``: a bar on a terminal (None: when the run is long); ``jit``: True compiled,
    False as Python, None as kernel() decides; ``seeds``: the odometry noise's seed of each
    start (default: the scenario's noise_seed plus the start's index)."""
    names = [rb.name for rb in sc.robots]
    R = len(names)
    every = record_every or max(sc.steps, 1)
    starts = np.asarray(starts, dtype=float).reshape(-1, R, 3)
    traj_rows = sc.steps // every + 2
    check_size(sc, len(starts), traj_rows)
    prm = run_parameters(sc, every)
    work = len(starts) * sc.steps * R
    run = kernel(work, jit)
    if seeds is None:
        seeds = [sc.noise_seed + s for s in range(len(starts))]
    seeds = np.asarray(seeds, dtype=np.int64).reshape(len(starts))
    state = new_state(R, starts, event_rows, traj_rows, sc.delay_steps,
                      frames_in_flight(prm.camera))
    if progress is None:
        progress = work > PROGRESS_WORK
    reached = advance(run, prm, seeds, state, progress)
    # where a sample had more events than rows, it alone runs again with room for all (a
    # sample's run depends on nothing else: the others keep theirs)
    where = [(state, s) for s in range(len(starts))]
    over = np.flatnonzero(state.ev_n[:, 0] > event_rows)
    if len(over) and reached > sc.steps:
        again = new_state(R, starts[over], int(state.ev_n[over, 0].max()), traj_rows,
                          sc.delay_steps, frames_in_flight(prm.camera))
        advance(run, prm, seeds[over], again, False)
        for i, s in enumerate(over):
            where[s] = (again, i)
    cut = None
    if reached <= sc.steps:     # stopped by Ctrl-C: what was computed, up to its last step
        cut = step_time(reached - 1, sc.period)
        for s in range(len(starts)):
            final_formation_errors(state.pose[s], 0, prm.formation.clearance, state.final[s])
    tolerances = formation_tolerances(sc)
    out = []
    for state, s in where:
        events = decode_events(names, state.ev_i[s], state.ev_f[s], int(state.ev_n[s, 0]))
        dicts = [e.as_dict() for e in events]
        metrics = summarize(names, sc.D, sc.R_bar, dicts, state.min_pair[s],
                            state.max_range[s], state.final[s], state.counts[s],
                            tolerances, sc.period)
        n = int(state.ev_n[s, 1])
        traj = {'t': state.traj_t[s, :n].tolist(),
                'robots': {nm: state.traj[s, :n, i].tolist() for i, nm in enumerate(names)},
                'mode': {nm: ['ll' if m else 'vr' for m in state.traj_mode[s, :n, i]]
                         for i, nm in enumerate(names)}}
        if cut is not None:
            metrics['cut_short'] = cut
        out.append({'events': events, 'event_dicts': dicts, 'metrics': metrics,
                    'trajectory': traj})
    return out

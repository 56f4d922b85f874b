"""Events as the engine writes them: rows of two buffers (ints and floats) that the nodes and
the runner turn into ``switching.Event`` objects. One writer (``emit``) for every kind."""

import typing

import numpy as np

from .jit import jitable

SWITCH_TO_LL = 'switch_to_ll'
RETURN_TO_VR = 'return_to_vr'
UNRESOLVED = 'unresolved'
RANGE_GUARD = 'range_guard'
STALLED = 'stalled'
KINDS = (SWITCH_TO_LL, RETURN_TO_VR, UNRESOLVED, 'singular', 'saturated', 'limited',
         'input_lost', 'resumed', 'filtered', RANGE_GUARD, STALLED, 'filter_stop',
         'reference_yield', 'reference_resume')
(K_SWITCH, K_RETURN, K_UNRESOLVED, K_SINGULAR, K_SATURATED, K_LIMITED, K_INPUT_LOST,
 K_RESUMED, K_FILTERED, K_RANGE_GUARD, K_STALLED, K_FILTER_STOP, K_REF_YIELD,
 K_REF_RESUME) = range(len(KINDS))

# a follower's input status (the 'other' of an input_lost event)
STATUS_NAMES = ('ok', 'no_reference', 'no_leaders', 'no_supervision')

# int columns: kind, robot, leader 1, leader 2, other (a robot, or a status for input_lost),
# case, design, target_in_area
EI_KIND, EI_ROBOT, EI_L1, EI_L2, EI_OTHER, EI_CASE, EI_DESIGN, EI_IN_AREA = range(8)
EV_INTS = 8
# float columns: t, l_desired (2), target (2), theta_a, theta_b, l_final (2), l_error, the
# phase's T_r
(EF_T, EF_LD0, EF_LD1, EF_TX, EF_TY, EF_THETA_A, EF_THETA_B, EF_LF0, EF_LF1, EF_LERR,
 EF_TR) = range(11)
EV_FLOATS = 11


assert K_REF_RESUME == len(KINDS) - 1 and KINDS[K_REF_RESUME] == 'reference_resume'


class EventBuffers(typing.NamedTuple):
    """Where events are written: ``ints`` (rows of EV_INTS), ``floats`` (rows of EV_FLOATS)
    and ``count`` ([events written, then, in the engine, trajectory rows])."""

    ints: object
    floats: object
    count: object


@jitable
def emit(events, kind, t, robot, other):
    """Append an event (kind, t, robot, other); returns its row, or -1 when the buffers are
    full (``count[0]`` still counts it, so the caller can run again with room for all)."""
    row = events.count[0]
    events.count[0] = row + 1
    if row >= len(events.ints):
        return -1
    events.ints[row][EI_KIND] = kind
    events.ints[row][EI_ROBOT] = robot
    events.ints[row][EI_OTHER] = other
    events.floats[row][EF_T] = t
    return row


def new_buffers(rows):
    """EventBuffers of ``rows`` rows for one caller (the nodes' wrappers): numpy arrays, the
    engine's types, so that the same buffers serve the compiled functions and Python."""
    return EventBuffers(np.full((rows, EV_INTS), -1, np.int64), np.zeros((rows, EV_FLOATS)),
                        np.zeros(1, np.int64))

"""Which core functions the offline engine compiles.

``@jitable`` marks a plain Python function, and returns it unchanged: the nodes call it as
Python (a robot's computer needs no compiler), while ``core.engine`` registers every marked
function with numba and compiles the step loop that calls them, so the runner, the batch
and the nodes run one text of each equation. A marked function uses only what both sides
read alike: floats, ints, tuples, and ``a[i][j]`` indexing of lists or numpy arrays.
"""

import math

JITABLE = []


def jitable(fn):
    JITABLE.append(fn)
    return fn


@jitable
def norm2(dx, dy):
    """|(dx, dy)|. Not math.hypot: CPython's and numba's hypot differ in the last bit, and
    the nodes (Python) and the engine (compiled) must compute the same floats."""
    return math.sqrt(dx * dx + dy * dy)

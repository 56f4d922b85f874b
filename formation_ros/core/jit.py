"""Which core functions the offline engine compiles.

``@jitable`` marks a plain Python function, and returns it unchanged: the nodes call it as
Python (a robot's computer needs no compiler), while ``core.engine`` registers every marked
function with numba and compiles the step loop that calls them, so the runner, the batch
and the nodes run one text of each equation (the supervisor's switching logic, whose
designs take seconds in Python, is compiled the same way where numba is: SwitchingLogic).
A marked function uses only what both sides read alike: floats, ints, tuples, and
``a[i][j]`` indexing of lists or numpy arrays.
"""

import math

JITABLE = []
INLINED = set()


def jitable(fn=None, *, inline=False):
    """Mark ``fn`` for the engine; ``inline=True``: a function called every step, which the
    engine inlines into the loop (x1.3 the steps/s for a compile three times as long,
    docs/performance.md). numba compiles an inlined function on its own too and re-types it
    at every call site, again at each level it is inlined into; a leaf of a few lines on
    floats and tuples needs no ``inline``: LLVM inlines the call into the loop anyway."""
    def mark(f):
        JITABLE.append(f)
        if inline:
            INLINED.add(f)
        return f
    return mark if fn is None else mark(fn)


@jitable
def norm2(dx, dy):
    """|(dx, dy)|. Not math.hypot: CPython's and numba's hypot differ in the last bit, and
    the nodes (Python) and the engine (compiled) must compute the same floats."""
    return math.sqrt(dx * dx + dy * dy)

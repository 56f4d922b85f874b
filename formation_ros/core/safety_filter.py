"""The safety filter stage: between a follower's nominal law and its saturation, as the
Robotarium's barrier certificates and ChoiRbot's ``filter_desired_input`` sit.

A filter is one module (``no_filter``, ``safety_layer``: the speed barrier, ``cbf``: barrier
certificates) with ``NAME``, its block of ``PARAMETERS`` (and, if its values must agree
with others, ``check_parameters``), ``own_parameters(sc)`` (a tuple of its own numbers)
and a jitable ``filter_command(nominal, me, heard, flight, D, box, dt, base, common,
own)`` returning (v, omega, by, stopped): ``by`` the robot that made it change the command
(-1: unchanged), ``stopped`` when no admissible command exists and it answered a stop. It
joins by one line, ``FILTERS`` below. What it is given: ``me`` = (the follower's index,
its pose, its last command's v and omega: its base's motion as far as it knows), ``heard``
(hold.Heard: every robot it holds), ``flight`` (disturbance.InFlight: its commands not yet
acting), the body radius D, ``box`` (the
commands saturation and the limits leave unchanged: limits.command_box), the period dt,
the ``base`` (robot_model.Base: every prediction uses its model) and ``common`` (margin,
rate, R_bar: the barrier filters' shared numbers).
"""

import typing

from .jit import jitable
from .limits import command_box
from .params import Param, check_choice, joined
from .registry import codes, dispatch, modules
from .robot_model import model_fit
from .strategy import STRATEGIES

FILTERS = modules('no_filter', 'safety_layer', 'cbf')
FILTER_CODES = codes(FILTERS)
NO_FILTER = FILTER_CODES['none']

PARAMETERS = joined(
    {'safety_filter': Param('string', "The stage between a follower's nominal law and its "
                            "saturation: " + ', '.join(f"'{f.NAME}'" for f in FILTERS) +
                            " or 'auto' (the strategy's: " + ', '.join(
                                f'{s.safety_filter} for {name}'
                                for name, s in STRATEGIES.items()) + ')', 'auto',
                            choices=tuple(FILTER_CODES) + ('auto',)),
     'safety_margin': Param('double', 'Barrier filters: keep every body distance above '
                            '2 D + this [m]', 0.25, low=0.0, low_open=False),
     'safety_rate': Param('double', 'Barrier filters: the barrier rate gamma, h_dot >= '
                          '-gamma h [1/s]', 4.0, low=0.0)},
    *(f.PARAMETERS for f in FILTERS))


def check_parameters(val):
    """'auto' resolved to the strategy's filter; each filter's own checks."""
    if val['safety_filter'] == 'auto':
        val['safety_filter'] = STRATEGIES[val['strategy']].safety_filter
    check_choice('safety_filter', val['safety_filter'], FILTER_CODES)
    for f in FILTERS:
        if hasattr(f, 'check_parameters'):
            f.check_parameters(val)


class Filter(typing.NamedTuple):
    """The filter stage of a scenario: the filter's code, the barrier filters' shared
    (margin, rate, R_bar) and every filter's own numbers (one tuple per filter)."""

    code: int
    common: tuple
    own: tuple


def filter_of(sc):
    """The Filter of a Scenario."""
    return Filter(FILTER_CODES[sc.safety_filter], (sc.safety_margin, sc.safety_rate, sc.R_bar),
                  tuple(f.own_parameters(sc) for f in FILTERS))


safety_filter = dispatch(
    'safety_filter', FILTERS, 'filter_command',
    ('filt', 'nominal', 'me', 'heard', 'flight', 'D', 'box', 'dt', 'base'),
    ('nominal', 'me', 'heard', 'flight', 'D', 'box', 'dt', 'base', 'filt.common'), 'filt.code',
    'filt.own',
    doc='The stage of ``filt`` (a Filter) on the nominal (v, omega): (v, omega, by, stopped) '
        '(module docstring).')


@jitable
def filter_stage(filt, base, nominal, me, u_prev, heard, flight, D, bounds, dt):
    """A follower's nominal command through the stage as the pipeline runs it (the
    follower's, and the lookahead's rollouts): the base's fit (robot_model.model_fit), then
    the filter of ``filt`` within the commands that saturation at ``bounds`` and the base's
    limits leave unchanged from the last command ``u_prev`` (limits.command_box); ``me`` =
    (the follower's index, its pose): (v, omega, by, stopped)."""
    v, w = model_fit(base, nominal)
    return safety_filter(filt, (v, w), (me[0], me[1], u_prev[0], u_prev[1]), heard, flight, D,
                         command_box(u_prev, dt, bounds, base.limits), dt, base)

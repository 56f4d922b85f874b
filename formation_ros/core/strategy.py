"""The switching strategies as a capability table: what each does at the four places where
strategies differ (switching.py's ``switching_update`` reads the capabilities, never a
strategy's name or code). A new strategy is one more row of ``STRATEGIES``.

- ``switches``: a robot may yield by l-l control (Fig. 1); without it nobody switches
  (every follower tracks its VR through the safety filter: the CBF baseline).
- ``on_collision``: the collision check (eq. 5) makes the lower-priority robot yield (the
  paper's Fig. 1); without it only a robot that stalls yields (``guards``): every robot
  tracks its VR through the safety filter, which keeps it clear, and l-l control is what
  gets a held robot past the one holding it.
- ``on_hold``: (with ``guards``, without ``on_collision``) a robot in VR that collides
  (eq. 5) with a higher-priority robot yields once it has been held back (switching._held:
  its speed far below what VR asks for 0.25 s, longer on a base with an acceleration
  limit), not only after the progress check.
- ``on_closing``: (with ``on_hold``) a robot in VR that collides (eq. 5) with a
  higher-priority robot it closes in on (their distance falling faster than
  switching.CLOSING_SPEED, on the speeds as heard) or that is nearer than 2 D + margin
  yields at once, as Fig. 1 asks: their paths cross, or the pair is inside the body distance
  the safety layer keeps; one beside it that does not close in is left to the layer until
  held.
- ``lower_yields``: (with ``on_hold``) a robot in VR held back by a lower-priority robot
  (the nearest toward its formation target) has that one yield for it at once, as the
  progress check makes it after up to 2 s (switching._held_by_lower; assumption iv).
- ``designs``: P_x and T_r of each phase by lookahead_design (lookahead.py), not the paper's
  fixed or automatic P_x (sec. 3.4) and fixed T_r.
- ``waits``: (with ``designs``) a robot in VR whose design keeps no rollout takes no phase:
  it stays in VR under its safety filter, which keeps it clear, and is designed for again
  switching.FALLBACK_WAIT later; without it, it takes the design's fallback (the candidate
  that stayed clear longest), a phase no rollout vouched for, which in crowds began chains
  of further fallbacks (docs/comparison.md, session 23).
- ``guards``: a robot in l-l stays checked: a nearer pair of leaders re-plans its phase, a
  phase that carries it beyond R_bar - D ends (range_guard), a robot that far stays in VR
  until VR brings it back, and a robot in VR whose formation error stalls yields as if it
  collided (stalled).
- ``yields``: on a base with an acceleration limit the reference slows when a follower
  cannot keep clear of it alone (reference_yield.py).
- ``safety_filter``: the filter that ``safety_filter: auto`` means under it.
- ``braking``: the row whose switching (capabilities) applies on a base that brakes (an
  acceleration limit or a motor lag: robot_model.brakes), if any. The designed strategy
  ('lookahead') yields on a base that changes speed at once when held back (by a higher
  robot, or holding one back: ``lower_yields``), as the field's barrier filtering with
  switching only where a robot stalls: crowds settled there as fast as the CBF, where
  yielding at every collision ('collision') cost a phase each (docs/comparison.md,
  session 21). On a base that
  brakes, at a collision only where it closes in on the other robot, else once held
  ('closing'): there each l-l phase begun costs a stop and a start, and crowds settled
  sooner and more often so (docs/real_bases.md, session 18).
"""

import typing

from .params import Param, check_choice


class Capabilities(typing.NamedTuple):
    """What the switching logic does under a strategy (module docstring)."""

    switches: bool
    designs: bool
    guards: bool
    on_collision: bool
    on_hold: bool
    on_closing: bool
    lower_yields: bool
    waits: bool


class Strategy(typing.NamedTuple):
    """A row of the table: the capabilities and the filter of ``safety_filter: auto``."""

    switches: bool
    designs: bool
    guards: bool
    safety_filter: str
    yields: bool = False
    on_collision: bool = True
    on_hold: bool = False
    on_closing: bool = False
    lower_yields: bool = False
    waits: bool = False
    braking: str = ''

    @property
    def capabilities(self):
        return Capabilities(self.switches, self.designs, self.guards, self.on_collision,
                            self.on_hold, self.on_closing, self.lower_yields, self.waits)


STRATEGIES = {
    'paper': Strategy(switches=True, designs=False, guards=False, safety_filter='none'),
    'lookahead': Strategy(switches=True, designs=True, guards=True,
                          safety_filter='speed_barrier', yields=True, on_collision=False,
                          on_hold=True, lower_yields=True, waits=True, braking='closing'),
    'cbf': Strategy(switches=False, designs=False, guards=False, safety_filter='cbf'),
    'collision': Strategy(switches=True, designs=True, guards=True,
                          safety_filter='speed_barrier', yields=True, braking='closing'),
    'guarded': Strategy(switches=True, designs=True, guards=True,
                        safety_filter='speed_barrier', yields=True, on_collision=False),
    'held': Strategy(switches=True, designs=True, guards=True, safety_filter='speed_barrier',
                     yields=True, on_collision=False, on_hold=True),
    'closing': Strategy(switches=True, designs=True, guards=True,
                        safety_filter='speed_barrier', yields=True, on_collision=False,
                        on_hold=True, on_closing=True, waits=True),
}

PARAMETERS = {
    'strategy': Param('string', "Switching strategy: 'paper' (Fig. 1 and sec. 3.4 as printed), "
                      "'lookahead' (VR tracking through the speed barrier; a robot yields by an "
                      "l-l phase whose P_x and T_r are chosen by rolling the laws forward "
                      "when it is held back, or stalls, or holds a higher one back; on a base "
                      "that brakes it switches as 'closing'; docs/comparison.md) or 'cbf' (no "
                      "switching: VR tracking through barrier certificates, "
                      "docs/comparison.md) or 'collision' (lookahead's designed phases at "
                      "every collision, eq. 5, as Fig. 1: the default before session 21) or "
                      "'guarded' (VR tracking through lookahead's "
                      "safety layer; only a robot that stalls yields, by a designed l-l "
                      "phase) or 'held' (as guarded, and a colliding robot the safety "
                      "layer has held for 0.25 s yields) or 'closing' (as held, and a robot "
                      "that collides with one it closes in on yields at once)", 'lookahead',
                      choices=tuple(STRATEGIES)),
}


def check_parameters(val):
    check_choice('strategy', val['strategy'], STRATEGIES)


def strategy_of(sc):
    """The Strategy of a Scenario."""
    return STRATEGIES[sc.strategy]


def capabilities_of(sc):
    """The Capabilities of a Scenario's strategy on its base: the ``braking`` row's where
    the base brakes (robot_model.brakes)."""
    from .robot_model import base_of, brakes
    row = strategy_of(sc)
    if row.braking and brakes(base_of(sc), sc.period):
        row = STRATEGIES[row.braking]
    return row.capabilities

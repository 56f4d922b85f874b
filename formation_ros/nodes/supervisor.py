"""The supervisor: the communication range and the priority switching of Fig. 1.

It reads every robot's odometry and, once a step's odometry of all robots is in:
  1. runs the core's SwitchingLogic (collision check of every pair, lower priority yields);
  2. sends each follower, on ``<follower>/supervision``, one message for the step: its mode
     (with the l-l assignment) and the states of the robots it needs (the reference; in l-l
     its two leaders), each only while that robot is within R_bar of it (a relay; the
     others are listed as dropped); publishes the links that are up on /supervisor/links;
  3. publishes every switch on /supervisor/events and each robot's mode on ``<robot>/mode``
     (both latched);
  4. where the reference yields (core/reference_yield.py: a strategy that yields, on bases
     with an acceleration limit), tells it on ``<reference>/supervision`` each step whom it
     yields for (its 'reference_yield' and 'reference_resume' events with the others).
One message per follower and step, not a relay per robot heard: a publish across processes
costs more than anything else the supervisor does in a step (docs/performance.md).
"""

import functools
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import MarkerArray

from ..core.collision import heard_robots, pair_distance_list, robot_distance, robot_pairs
from ..core.scenario import ScenarioError
from ..core.events import new_buffers
from ..core.reference_yield import reference_yield_update, yield_rules_of
from ..core.switching import SwitchingLogic, decode_events
from ..core.timebase import ns_to_time
from ..wire import qos
from ..wire.cdr import decode
from ..wire.messages import (RejectCounter, decoded, heard_from, make_event, LinksMessage,
                             make_mode, make_supervision, make_yield, odometry_problem)
from ..wire.topics import (DISTANCES_TOPIC, EVENTS_TOPIC, LINKS_TOPIC, MARKERS_TOPIC,
                           mode_topic, odom_topic, supervision_topic)
from . import node_params
from .common import NODE_OPTIONS, end_process, run_node, wall_clock
from .faults import DelayLine, InjectedLoss, injected_delay
from .health import OK, Health, StepClock
from .markers import distances_message, safety_markers
from .params import declare_own, declare_scenario


OWN = node_params.SUPERVISOR


# realtime: incomplete ticks kept while waiting for their last odometry
INBOX_TICKS = 8


class Outgoing:
    """A follower's supervision of a step, encoded when it is first sent: in the world
    process a follower's goes out right after its odometry, so the first follower can act
    while the later ones' are still being encoded."""

    __slots__ = ('pub', 'make', 'data')

    def __init__(self, pub, make):
        self.pub, self.make, self.data = pub, make, None

    def publish(self):
        if self.data is None:
            self.data = self.make()
        self.pub.publish(self.data)


class SupervisorNode(Node):
    def __init__(self, in_process_odometry=False, **kwargs):
        """``in_process_odometry``: the sim of this process hands over every odometry
        message (take_odometry) instead of a subscription (the world process), and a
        step's supervision of each follower is held until the sim has published that
        follower's odometry (release_supervision)."""
        super().__init__('supervisor', **NODE_OPTIONS, **kwargs)
        self.in_process_odometry = in_process_odometry
        self.sc = sc = declare_scenario(self)
        self.take_odometry = self.on_odom if sc.mode == 'lockstep' else self.on_odom_realtime
        self.logic = SwitchingLogic(sc)
        if self.logic.compiled:
            # the compiled logic's first call types its arguments (3.4 ms of CPU at 24
            # followers, then 0.2): a throwaway logic takes it here, not the loop's first step
            SwitchingLogic(sc).update(0.0, {rb.name: rb.pose for rb in sc.robots})
        self.names = [rb.name for rb in sc.robots]
        self.pairs = robot_pairs(self.names)
        self.links_message = LinksMessage(self.pairs)
        self.ref = sc.reference.name
        self.followers = [rb.name for rb in sc.followers]
        self.events = []
        self.paused = False         # realtime: stale odometry only, nothing relayed (on_timer)
        # a safety filter hears every robot within R_bar, not only the reference and leaders
        self.hears_all = sc.safety_filter != 'none'
        self.everyone = {n: [o for o in self.names if o != n] for n in self.followers}
        self.inbox = {}
        self.last_step_wall = 0.0   # realtime: when the last step was taken (monotonic)
        self.latest = {}            # realtime: the newest odometry of each robot
        self.last = None            # (ns, [Outgoing, ...]) of the last step
        self.held = {}              # in-process odometry: follower -> its step's Outgoing
        self.after_release = None   # what is published once every held supervision is out
        self.links_up = None        # the last links published: up or not, pair by pair
        self.yield_rules = yield_rules_of(sc)
        self.yielding = [-1]        # the follower the reference yields for (-1: none)
        # the robots told each step: every follower, and the reference where it may yield
        self.supervised = self.followers + ([self.ref] if self.yield_rules.on else [])
        self.supervision_pub = {n: self.create_publisher(DiagnosticArray, supervision_topic(n),
                                                         qos.STREAM) for n in self.supervised}
        self.mode_pub = {n: self.create_publisher(DiagnosticArray, mode_topic(n), qos.LATCHED)
                         for n in self.names}
        self.event_pub = self.create_publisher(DiagnosticArray, EVENTS_TOPIC,
                                               qos.EVENTS)
        self.links_pub = self.create_publisher(DiagnosticArray, LINKS_TOPIC, qos.LATCHED)
        self.marker_pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, qos.LATCHED)
        self.distance_pub = self.create_publisher(Float64MultiArray, DISTANCES_TOPIC, qos.STREAM)
        self.cfg = declare_own(self, OWN)
        self.relay_loss = InjectedLoss('relay_drop_rate', self.cfg['relay_drop_rate'],
                                       self.cfg['fault_seed'])
        self.relay_delay = injected_delay('relay_delay', self.cfg['relay_delay'])
        if self.cfg['realtime_supervision'] not in ('on_arrival', 'timer'):
            raise ScenarioError("realtime_supervision: expected 'on_arrival' or 'timer', got "
                                f"{self.cfg['realtime_supervision']!r}")
        self.on_arrival = self.cfg['realtime_supervision'] == 'on_arrival'
        self.relay_lines = {n: DelayLine(self.relay_delay) for n in self.names}
        self.good = {}              # the last good odometry message of each robot
        self.rejects = RejectCounter(self)
        self.dropped_relays = 0
        self.step_clock = StepClock()   # each step's compute (docs/performance.md)
        self.health = Health(self, lambda: (OK, f'supervising {len(self.names)} robots', {}),
                             lambda: {'rejected': self.rejects.total,
                                      'relays dropped': self.dropped_relays})
        self.next_markers = 0
        self.odom_subs = []
        # subscribe to odometry only once every follower listens: the sim, which waits for
        # these subscriptions, then starts a graph in which no step's message is lost
        self.ready_timer = self.create_timer(0.01, self.check_ready, clock=wall_clock())
        for n in self.names:
            self.mode_pub[n].publish(make_mode(0, n, None))

    @property
    def ready(self):
        """Listening to odometry: every follower listens to its supervision (check_ready)."""
        return self.ready_timer.is_canceled()

    def check_ready(self):
        for n in self.supervised:
            if self.supervision_pub[n].get_subscription_count() < 1:
                return
        self.ready_timer.cancel()
        lockstep = self.sc.mode == 'lockstep'
        if not self.in_process_odometry:
            self.odom_subs = [self.create_subscription(
                Odometry, odom_topic(n), lambda data, n=n: self.take_odometry(data, odom_topic(n)),
                qos.STREAM_READER, raw=True) for n in self.names]
        if not lockstep:
            self.create_timer(self.sc.period, self.on_timer)
        self.get_logger().info(f'{self.sc.name}: supervising {", ".join(self.names)}')

    def checked(self, d):
        """The OdomData of a raw Odometry message if usable, else the robot's last good one
        (None if it has none)."""
        field = odometry_problem(d, self.get_clock().now().nanoseconds,
                                 self.cfg['max_stamp_age'], self.cfg['max_stamp_lead'])
        if field is None:
            self.good[d.robot] = d
            return d
        self.rejects.reject(odom_topic(d.robot), field)
        return self.good.get(d.robot)

    def on_odom_realtime(self, data, topic='odometry'):
        """Realtime: supervision follows the odometry as it arrives, a step as soon as every
        robot's odometry of one sim tick (one stamp) is in; the timer steps only when no
        tick has been complete for 1.5 periods (a message lost)."""
        d = decoded(self.rejects, topic, decode, data)
        good = None if d is None else self.checked(d)
        if good is None:
            return
        self.latest[good.robot] = good
        if good is not d or not self.on_arrival:    # a stand-in belongs to no tick
            return
        tick = self.complete_tick(d.ns, d.robot, d)
        if tick is None:
            return
        self.last_step_wall = time.monotonic()
        self.step(d.ns, tick, from_tick=True)

    def on_timer(self):
        """Realtime fallback: no complete tick for 1.5 periods -> a step with the newest
        odometry of every robot."""
        now = time.monotonic()
        late = 1.5 * self.sc.period if self.on_arrival else 0.0
        if len(self.latest) == len(self.names) and now - self.last_step_wall > late:
            stamp = self.get_clock().now().nanoseconds
            age = (stamp - max(d.ns for d in self.latest.values())) * 1e-9
            if age > self.cfg['max_stamp_age']:
                # no odometry for longer than a follower accepts (the run has ended, the sim
                # stopped): relaying it would be rejected by every follower, a warning a
                # second each; pause until odometry comes again (the followers' watchdogs
                # stop them meanwhile)
                if not self.paused:
                    self.paused = True
                    self.get_logger().info(f'no odometry for {age:.2f} s (the sim stopped?): '
                                           'supervision paused until it comes again')
                return
            if self.paused:
                self.paused = False
                self.get_logger().info('odometry again: supervision resumed')
            self.last_step_wall = now
            self.step(stamp, dict(self.latest))

    def on_odom(self, data, topic='odometry'):
        """Lockstep: a step once the odometry of every robot for one stamp is in; a rejected
        message stands in with the robot's last good odometry."""
        d = decoded(self.rejects, topic, decode, data)
        if d is None:
            return
        good = self.checked(d)
        if good is None:
            return
        # the step is the one the message names, even when its last good stand-in is older
        ns = d.ns
        if self.last is not None and ns < self.last[0]:
            return
        tick = self.complete_tick(ns, good.robot, good)
        if tick is None:
            return
        if self.last is not None and ns == self.last[0]:    # a re-published step: resend
            for out in self.last[1]:
                out.publish()
            return
        self.step(ns, tick, from_tick=True)

    def complete_tick(self, ns, name, msg):
        """Keep ``msg`` as robot ``name``'s odometry of the tick stamped ``ns``: the tick,
        {robot: odometry}, once every robot's is in (it and any older tick are then dropped),
        else None. More than INBOX_TICKS ticks waiting: the oldest will not complete."""
        tick = self.inbox.setdefault(ns, {})
        tick[name] = msg
        if len(tick) < len(self.names):
            if len(self.inbox) > INBOX_TICKS:
                del self.inbox[min(self.inbox)]
            return None
        for old in [k for k in self.inbox if k <= ns]:
            del self.inbox[old]
        return tick

    def step(self, ns, msgs, from_tick=False):
        """One supervision step on the odometry ``msgs`` of stamp ``ns``. ``from_tick``: the
        step is one sim tick's (lockstep, or realtime on arrival); in the world process its
        supervisions are then held until the sim has published each follower's odometry
        (release_supervision), so a follower finds its own odometry of the tick when its
        supervision comes."""
        started, started_cpu = time.perf_counter(), time.thread_time()
        sc = self.sc
        t = ns_to_time(ns)
        heard = {n: heard_from(d) for n, d in msgs.items()}
        poses = {n: (h.x, h.y, h.theta) for n, h in heard.items()}
        before = dict(self.logic.modes)
        for ev in self.logic.update(t, poses, {n: (h.v, h.omega) for n, h in heard.items()}):
            self.events.append(ev)
            self.event_pub.publish(make_event(ns, ev))
        for n in self.names:
            if self.logic.modes[n] is not before[n]:
                self.mode_pub[n].publish(make_mode(ns, n, self.logic.modes[n]))
        # every pair's distance in a list, the links up in a tuple; a dict of the pairs only
        # when it is published (the cost per step: docs/performance.md)
        rho = pair_distance_list(poses, self.pairs)
        up = tuple(r <= sc.R_bar for r in rho)
        if up != self.links_up:
            self.links_pub.publish(self.links_message.encode(ns, up, rho))
        self.links_up = up
        sent = {}
        if self.yield_rules.on:
            sent[self.ref] = self.reference_yield(ns, t, heard)
        delayed = self.delayed(ns, heard)
        for n in self.followers:
            assignment = self.logic.modes[n]
            heard, dropped = [], []
            needed = heard_robots(self.ref, assignment)
            for other in (self.everyone[n] if self.hears_all else needed):
                if robot_distance(poses[n], poses[other]) > sc.R_bar or \
                        delayed[other] is None or \
                        self.relay_loss.drops():
                    if other in needed:
                        dropped.append(other)
                else:
                    heard.append(delayed[other])
            self.dropped_relays += len(dropped)
            sent[n] = Outgoing(self.supervision_pub[n], functools.partial(
                make_supervision, ns, n, assignment, heard, dropped))
        if self.in_process_odometry and from_tick:
            self.held = sent
        else:
            for out in sent.values():
                out.publish()
        self.last = (ns, list(sent.values()))
        period = self.cfg['marker_period']
        if period > 0 and (ns >= self.next_markers or self.logic.modes != before):
            self.next_markers = ns + int(period * 1e9)
            views = functools.partial(self.publish_views, ns, poses, dict(self.logic.modes),
                                      self.links(up, rho))
            if self.held:       # after the followers' supervisions: off their critical path
                self.after_release = views
            else:
                views()
        self.step_clock.add(time.perf_counter() - started, time.thread_time() - started_cpu)

    def on_shutdown(self):
        """The steps' compute, one line in the log (against a 100 Hz loop)."""
        if self.step_clock.seconds:
            self.get_logger().info(f'supervisor: {self.step_clock.line()}')

    def reference_yield(self, ns, t, heard):
        """The step's yield decision (core/reference_yield.py) on what the supervisor
        observes, its events published; the reference's supervision (Outgoing)."""
        buf = new_buffers(2)
        reference_yield_update(t, [(heard[n].x, heard[n].y, heard[n].theta) for n in self.names],
                               [(heard[n].v, heard[n].omega) for n in self.names],
                               self.yield_rules, self.yielding, buf)
        for ev in decode_events(self.names, buf.ints, buf.floats, buf.count[0]):
            self.events.append(ev)
            self.event_pub.publish(make_event(ns, ev))
        k = self.yielding[0]
        return Outgoing(self.supervision_pub[self.ref], functools.partial(
            make_yield, ns, self.ref, self.names[k] if k >= 0 else None))

    def publish_views(self, ns, poses, modes, links):
        """The safety circles (markers) and the pair distances of a step, for a viewer."""
        # built only while someone listens (a recorder, RViz, Foxglove): they are costly
        # for the paper's scenario (docs/performance.md)
        if self.marker_pub.get_subscription_count() > 0:
            self.marker_pub.publish(safety_markers(ns, self.sc, poses, modes))
        self.distance_pub.publish(distances_message(links))

    def links(self, up, rho):
        """{(a, b): (up, distance)} of every pair in the scenario's robot order."""
        return dict(zip(self.pairs, zip(up, rho)))

    def release_supervision(self, robot):
        """In-process odometry: send the robot's held supervision (the sim has just published
        its odometry)."""
        held = self.held.pop(robot, None)
        if held is not None:
            held.publish()
        if not self.held and self.after_release is not None:
            views, self.after_release = self.after_release, None
            views()

    def delayed(self, ns, msgs):
        """Each robot's state as relayed (Heard): the current one, or (relay_delay > 0) the
        newest that is at least relay_delay old, None while there is none yet."""
        if self.relay_delay <= 0:
            return msgs
        out = {}
        for n, m in msgs.items():
            self.relay_lines[n].put(ns, m)
            got = self.relay_lines[n].arrived(ns)
            out[n] = None if got is None else got[1]
        return out

def main(args=None):
    end_process(run_node(SupervisorNode, args, 'supervisor'))


if __name__ == '__main__':
    main()

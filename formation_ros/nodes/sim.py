"""The sim: integrates every robot's unicycle kinematics and stands in for the ceiling camera.

For each robot it subscribes ``<robot>/cmd_vel`` and publishes ``<robot>/odom`` (ground truth,
or with the scenario's odom_noise added; frame 'world', the twist is the command applied
during the last step; a command_delay holds each command that long). Modes:
  * lockstep: publishes /clock and step k's odometry, waits until every robot's command for
    step k has arrived (matched on stamps when commands are stamped), then integrates. A
    missing command is re-requested (the step is re-published) and, after lockstep_timeout
    wall seconds, reported and taken as zero.
  * realtime: once the graph is matched as for lockstep, a wall timer at ``rate`` Hz
    integrates with the latest command; a command older than cmd_timeout (sim seconds; 0
    disables) is taken as zero.
"""

import time

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Bool

from ..core.camera import (FRAME_FLOATS, VIEW_FLOATS, Sight, camera_act, camera_observe,
                           camera_of, camera_start, frames_in_flight)
from ..core.disturbance import delayed_command, observed_pose
from ..core.robot_model import base_of, heading_trig, model_step
from ..core.scenario import ScenarioError
from ..core.timebase import step_nanoseconds
from ..core.validation import bad_twist_field
from ..wire import qos
from ..wire.cdr import OdometryWriter, decode_twist, decode_twist_stamped
from ..wire.messages import DECODE_ERRORS, RejectCounter, set_stamp
from ..wire.topics import CLOCK_TOPIC, ORIGIN_TOPIC, READY_TOPIC, cmd_vel_topic, odom_topic
from . import node_params
from .common import NODE_OPTIONS, end_process, run_node, wall_clock
from .faults import DelayLine, InjectedLoss, injected_delay
from .health import ERROR, OK, WARN, Health
from .params import declare_own, declare_scenario

OWN = node_params.SIM
PROGRESS_PERIOD = 1.0       # wall seconds between the lockstep sim's progress lines
GRAPH_CHECK_PERIOD = 1.0    # wall seconds between the checks for another graph on the domain
# a sim that found another graph stays in the domain this long before it stops, so the other
# graph's sim (checking every GRAPH_CHECK_PERIOD) finds it too: had it left at once, the other
# run would go on with a bag that heard both (seen once in ~10 forced runs)
REFUSAL_LINGER = 3.0 * GRAPH_CHECK_PERIOD
EXIT_ANOTHER_GRAPH = 3


class SimNode(Node):
    def __init__(self, **kwargs):
        super().__init__('sim', **NODE_OPTIONS, **kwargs)
        self.sc = declare_scenario(self)
        self.cfg = declare_own(self, OWN)
        sc = self.sc
        self.names = [rb.name for rb in sc.robots]
        self.pose = {rb.name: tuple(rb.pose) for rb in sc.robots}
        self.trig = {n: heading_trig(p) for n, p in self.pose.items()}
        self.applied = {n: (0.0, 0.0) for n in self.names}
        self.latest = {n: None for n in self.names}        # (ns received, (v, w), stamp ns)
        self.pending = {}
        self.lockstep = sc.mode == 'lockstep'
        self.dt = sc.period
        self.steps = sc.steps
        self.base = base_of(sc)      # the base's model and limits (core/robot_model.py)
        # the disturbances of the scenario (core/disturbance.py): noisy odometry, late commands
        self.noise = (sc.odom_noise[0], sc.odom_noise[1], sc.noise_seed)
        self.queue = {n: [[0.0, 0.0] for _ in range(sc.delay_steps)] for n in self.names}
        # the camera (core/camera.py): frames on their way, the last arrived, its view, the
        # commands that reached each base, per robot
        self.camera = camera_of(sc)
        ring = frames_in_flight(self.camera)
        self.sight = Sight([[[0.0] * FRAME_FLOATS for _ in range(ring)] for _ in self.names],
                           [[0.0] * FRAME_FLOATS for _ in self.names],
                           [[0.0] * VIEW_FLOATS for _ in self.names],
                           [[[0.0, 0.0] for _ in range(ring)] for _ in self.names])
        for i, n in enumerate(self.names):
            camera_start(self.sight, i, self.pose[n])
        self.k = 0
        self.started = False
        self.end = Future()         # done with the step count when the run is (spin on it)
        self.exit_code = 0
        self.rejects = RejectCounter(self)
        # injected faults on the command path (the link from the robots): drops and a delay
        self.cmd_loss = InjectedLoss('cmd_drop_rate', self.cfg['cmd_drop_rate'],
                                     self.cfg['fault_seed'])
        self.cmd_delay = injected_delay('cmd_delay', self.cfg['cmd_delay'])
        if self.cmd_delay > 0.0 and self.lockstep:
            raise ScenarioError(f"cmd_delay: must be 0 in lockstep (there the core's "
                                f"command_delay holds commands), got {self.cmd_delay}")
        self.dropped_cmds = 0
        self.cmd_lines = {n: DelayLine(self.cmd_delay) for n in self.names}
        self.missing = 0
        self.resent = 0             # lockstep: steps re-published for a missing command
        self.absent = set()         # lockstep: robots given up on until they command again
        self.step_wall = None       # when the current step was first published
        self.resend_wall = None     # when it was last published (a re-publish is not a new wait)
        self.settled_at = None
        self.next_graph_check = 0.0
        self.refused_at = None      # wall time another graph was found (the run stopped)
        self.next_progress = 0.0
        self.next_clock = 0
        self.origin_sent = False
        stamped = self.cfg['enable_stamped_cmd_vel']
        self.odom_pub = {}
        self.cmd_sub = {}
        for n in self.names:
            self.odom_pub[n] = self.create_publisher(Odometry, odom_topic(n), qos.STREAM)
            self.cmd_sub[n] = self.create_subscription(
                TwistStamped if stamped else Twist, cmd_vel_topic(n),
                lambda data, n=n: self.on_cmd(n, data), qos.STREAM_READER, raw=True)
        self.read_cmd = decode_twist_stamped if stamped else decode_twist
        self.odom_writer = {n: OdometryWriter(n) for n in self.names}
        self.in_process = []        # (ready, take, after) of readers in this process
        self.clock_pub = self.create_publisher(ClockMsg, CLOCK_TOPIC, qos.CLOCK)
        self.origin_pub = self.create_publisher(ClockMsg, ORIGIN_TOPIC, qos.LATCHED)
        self.recorder_ready = not self.cfg['wait_for_recorder']
        if not self.recorder_ready:
            self.create_subscription(Bool, READY_TOPIC, self.on_recorder_ready,
                                     qos.LATCHED)
        self.health = Health(self, self.check_health, lambda: {
            'rejected': self.rejects.total, 'steps re-published': self.resent,
            'commands dropped (injected)': self.dropped_cmds,
            'missing commands': self.missing})
        self.timer = self.create_timer(0.01 if self.lockstep else self.dt, self.on_timer,
                                       clock=wall_clock())
        self.get_logger().info(
            f'{sc.name}: {len(self.names)} robots, {sc.mode}, dt = {self.dt:g} s, '
            f'{self.steps} steps')

    # -------------------------------------------------------------- commands
    def on_cmd(self, name, data):
        """A raw TwistStamped (or Twist) command: read straight from its CDR bytes."""
        if self.finished:
            return
        try:
            stamp, v, w = self.read_cmd(data)
            u = (v, w)
            field = bad_twist_field(*u)
        except DECODE_ERRORS as exc:
            stamp, u, field = None, None, f'bytes ({type(exc).__name__}: {exc})'
        if u is None:                   # unreadable: nothing to match a step with
            self.rejects.reject(cmd_vel_topic(name), field)
            return
        if self.cmd_loss.drops():
            self.dropped_cmds += 1          # an injected loss: as if it never came
            return
        if field is not None:
            # rejected: counted, named, and the last good command holds (never integrated)
            self.rejects.reject(cmd_vel_topic(name), f'twist.{field} (not finite)')
            u = self.applied[name]
        if self.lockstep:
            want = step_nanoseconds(self.k, self.dt)
            if stamp is not None and stamp != want:
                if name in self.absent and stamp < want:
                    # an absent robot is back (its command, for a step the sim did not wait
                    # for, came late): wait for it again from the next step on
                    self.absent.discard(name)
                    self.get_logger().info(f'{name} commands again: waiting for it each step')
                return              # a command for another step (a resend): ignore
            if self.started and name not in self.pending:
                if name in self.absent:
                    self.absent.discard(name)
                    self.get_logger().info(f'{name} commands again: waiting for it each step')
                self.pending[name] = u
                if len(self.pending) + len(self.absent - set(self.pending)) >= len(self.names):
                    self.advance()
        else:
            now = self.get_clock().now().nanoseconds
            if self.cmd_delay > 0.0:
                self.cmd_lines[name].put(now, u)
            else:
                self.latest[name] = (now, u)

    # -------------------------------------------------------------- stepping
    def publish_step(self):
        if self.lockstep:
            ns = step_nanoseconds(self.k, self.dt)
            if ns >= self.next_clock or self.k >= self.steps:
                self.next_clock = ns + int(self.cfg['clock_period'] * 1e9)
                clk = ClockMsg()
                set_stamp(clk.clock, ns)
                self.clock_pub.publish(clk)
        else:                       # realtime: the ground truth is stamped with the wall
            ns = self.get_clock().now().nanoseconds
        if self.k == 0 and not self.origin_sent:
            self.origin_sent = True
            origin = ClockMsg()
            set_stamp(origin.clock, ns)
            self.origin_pub.publish(origin)
        self.publish_odometry(ns)
        self.step_wall = self.resend_wall = time.monotonic()

    def observed(self, i, n):
        """Robot n's (pose, twist) as its odometry reports step k: the pose with the
        noise, or with a camera its last frame predicted to now with the commands since
        (core/camera.py)."""
        sxy, sth, seed = self.noise
        if not self.camera.on:
            return observed_pose(self.pose[n], sxy, sth, seed, self.k, i), self.applied[n]
        return camera_observe(self.camera, self.base, self.sight, i, self.pose[n],
                              self.applied[n], (sxy, sth), seed, self.k)

    def publish_odometry(self, ns):
        out = []
        for i, n in enumerate(self.names):
            pose, twist = self.observed(i, n)
            out.append((n, self.odom_writer[n].encode(ns, pose, *twist)))
        readers = [r for r in self.in_process if r[0]()]   # as a subscription: none before
        followed = set().union(*(after for _, _, after in readers))
        # a robot nothing follows (the reference) first: on its way while the readers step
        for n, data in out:
            if n not in followed:
                self.odom_pub[n].publish(data)
        for _, take, _ in readers:
            for _, data in out:
                take(data)
        for n, data in out:
            if n in followed:
                self.odom_pub[n].publish(data)
                for _, _, after in readers:
                    if n in after:
                        after[n]()

    def add_in_process_reader(self, ready, take, after=None):
        """A node in this process that reads every robot's odometry: handed the very bytes
        published, as rclcpp's intra-process communication would (no DDS round, no executor
        event), all of a step's before the odometry of a robot in ``after`` goes out;
        ``ready()`` says when it listens. It stands for one of the expected_subscribers.
        ``after``: {robot: callable} run right after that robot's odometry is published:
        the supervisor sends a follower's supervision there, so the two reach the follower
        together (one wake-up instead of two). The other robots' odometry (the
        reference's) goes out before the reader takes the step."""
        self.in_process.append((ready, take, dict(after or {})))

    def integrate(self, commands):
        for i, n in enumerate(self.names):
            sent = delayed_command(self.queue[n], self.k, commands[n])
            if self.camera.on:
                camera_act(self.sight, i, self.k, sent)
            self.pose[n], self.trig[n], self.applied[n], _ = model_step(
                self.base, self.pose[n], self.trig[n], sent, self.applied[n], self.dt)

    def advance(self):
        commands, self.pending = self.pending, {}
        for n in self.absent:
            commands.setdefault(n, (0.0, 0.0))
        self.step_with(commands)

    def step_with(self, commands):
        """Integrate one step under ``commands``, publish the next, finish at the end."""
        self.integrate(commands)
        self.k += 1
        self.publish_step()
        if self.k >= self.steps:
            self.finish()

    @property
    def rejected(self):
        """Commands rejected so far (the counts by topic: ``rejects.counts``)."""
        return self.rejects.total

    @property
    def finished(self):
        return self.end.done()

    def finish(self):
        self.end.set_result(self.k)
        self.get_logger().info(
            f'done: {self.k} steps, t = {self.k * self.dt:g} s, '
            f'{self.rejected} rejected and {self.missing} missing commands, '
            f'{self.resent} steps re-published')

    def on_recorder_ready(self, msg):
        self.recorder_ready = self.recorder_ready or msg.data

    def graph_ready(self):
        if not self.recorder_ready:
            return False
        if not all(ready() for ready, _, _ in self.in_process):
            return False
        need = self.cfg['expected_subscribers'] - len(self.in_process) + \
            (1 if self.cfg['wait_for_recorder'] else 0)
        for n in self.names:
            if self.odom_pub[n].get_subscription_count() < need:
                return False
            if self.cmd_sub[n].get_publisher_count() < 1:
                return False
        return True

    def check_health(self):
        """ERROR: robots given up on; WARN: a step waits past resend_period."""
        state = {'step': self.k, 'of': self.steps}
        if self.absent:
            return ERROR, f'no commands from {", ".join(sorted(self.absent))}', state
        if self.lockstep and self.started and not self.finished and self.step_wall and \
                time.monotonic() - self.step_wall > self.cfg['resend_period']:
            waiting = sorted(set(self.names) - set(self.pending) - self.absent)
            return WARN, f'step {self.k} waits for {", ".join(waiting)}', state
        return OK, 'running' if self.started else 'waiting for the graph', state

    def another_graph(self):
        """What shows another graph on this ROS domain (None: nothing): a second publisher
        on a topic only the sim publishes, or two nodes of one name."""
        for topic in [CLOCK_TOPIC] + [odom_topic(n) for n in self.names]:
            if self.count_publishers(topic) > 1:
                return f'{self.count_publishers(topic)} publishers on {topic}'
        seen = set()
        for name, ns in self.get_node_names_and_namespaces():
            full = f'{ns.rstrip("/")}/{name}'
            if full in seen:
                return f'two nodes named {full}'
            seen.add(full)
        return None

    def refuse_shared_domain(self):
        """Every GRAPH_CHECK_PERIOD: another graph on this domain would mix its messages with
        this one's (a wrong result that looks right); stop the run and say why. The node stays
        REFUSAL_LINGER s in the domain before it ends, so the other graph stops too."""
        now = time.monotonic()
        if self.refused_at is not None:
            if now - self.refused_at >= REFUSAL_LINGER:
                self.exit_code = EXIT_ANOTHER_GRAPH     # the process ends on it (common.spin)
                self.finish()
            return True
        if now < self.next_graph_check:
            return False
        self.next_graph_check = now + GRAPH_CHECK_PERIOD
        why = self.another_graph()
        if why is None:
            return False
        domain = self.context.get_domain_id()
        self.get_logger().error(
            f'another graph runs on ROS_DOMAIN_ID {domain} ({why}): its messages would mix '
            f'with this run\'s; stopped at step {self.k}. Run on a domain of its own '
            '(ROS_DOMAIN_ID=N; scripts/run_graph.sh picks a free one unless it is set)')
        self.refused_at = now
        return True

    def on_timer(self):
        if self.finished or self.refuse_shared_domain():
            return
        if not self.started:
            # both modes start once every robot listens and commands: a realtime run that
            # started before would spend its first steps on robots not yet there
            if not self.graph_ready():
                self.settled_at = None
                return
            if self.settled_at is None:
                self.settled_at = time.monotonic()
            if time.monotonic() - self.settled_at < self.cfg['settle_time']:
                return
            self.started = True
            self.get_logger().info('graph matched: step 0')
            self.next_progress = time.monotonic() + PROGRESS_PERIOD
            self.publish_step()
            return
        if not self.lockstep:
            return self.realtime_step()
        if time.monotonic() >= self.next_progress:
            # read by `formation progress`, which shows a bar while run_graph.sh waits
            self.next_progress += PROGRESS_PERIOD
            self.get_logger().info(f'progress: step {self.k} of {self.steps}')
        now = time.monotonic()
        if now - self.step_wall > self.cfg['lockstep_timeout']:
            missing = sorted(set(self.names) - set(self.pending) - self.absent)
            self.get_logger().error(
                f'step {self.k}: no command from {", ".join(missing)} after '
                f'{self.cfg["lockstep_timeout"]:g} s; it stops (zero command) and the sim no '
                'longer waits for it until it commands again')
            self.missing += len(missing)
            self.absent.update(missing)
            self.advance()
        elif now - self.resend_wall > self.cfg['resend_period']:
            self.resent += 1
            self.publish_odometry(step_nanoseconds(self.k, self.dt))
            self.resend_wall = now

    def realtime_step(self):
        now = self.get_clock().now().nanoseconds
        if self.cmd_delay > 0.0:                    # injected delay: the commands now due
            for n, line in self.cmd_lines.items():
                got = line.arrived(now)
                if got is not None:
                    self.latest[n] = (got[0] + line.delay, got[1])
        timeout = self.cfg['cmd_timeout']
        commands = {}
        for n in self.names:
            last = self.latest[n]
            if last is None or (timeout > 0 and (now - last[0]) * 1e-9 > timeout):
                commands[n] = (0.0, 0.0)
            else:
                commands[n] = last[1]
        self.step_with(commands)


def main(args=None):
    end_process(run_node(SimNode, args, 'sim'))


if __name__ == '__main__':
    main()

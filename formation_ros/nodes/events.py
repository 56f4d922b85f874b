"""Collect what the supervisor published on /supervisor/events (latched), as core Events."""

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock as ClockMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ..wire import qos
from ..wire.messages import parse_event, since_origin, stamp_to_ns
from ..wire.topics import EVENTS_TOPIC, ORIGIN_TOPIC


class EventListener(Node):
    def __init__(self, **kwargs):
        super().__init__('formation_events', **kwargs)
        self.events = []
        self.origin = None          # the run's step 0 stamp [ns] (the sim latches it)
        self.sub = self.create_subscription(DiagnosticArray, EVENTS_TOPIC,
                                            lambda m: self.events.append(parse_event(m)),
                                            qos.EVENTS)
        self.create_subscription(ClockMsg, ORIGIN_TOPIC, self.on_origin, qos.LATCHED)

    def on_origin(self, msg):
        self.origin = stamp_to_ns(msg.clock)


def collect_events(wait=5.0, settle=1.0, args=None):
    """Events published so far, their times since the run's origin: wait up to ``wait`` s
    for the supervisor, then ``settle`` s for its latched history. Returns (events,
    matched)."""
    ctx = rclpy.Context()
    rclpy.init(args=args, context=ctx)
    node = executor = None
    try:
        node = EventListener(context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + wait
        while node.sub.get_publisher_count() == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        matched = node.sub.get_publisher_count() > 0
        end = time.monotonic() + (settle if matched else 0.0)
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return sorted(since_origin(node.events, node.origin), key=lambda e: e.t), matched
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)

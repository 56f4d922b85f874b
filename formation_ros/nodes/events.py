"""Collect what the supervisor published on /supervisor/events (latched), as core Events."""

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from . import qos
from .wire import parse_event


class EventListener(Node):
    def __init__(self, **kwargs):
        super().__init__('formation_events', **kwargs)
        self.events = []
        self.sub = self.create_subscription(DiagnosticArray, '/supervisor/events',
                                            lambda m: self.events.append(parse_event(m)),
                                            qos.EVENTS)


def collect_events(wait=5.0, settle=1.0, args=None):
    """Events published so far: wait up to ``wait`` s for the supervisor, then ``settle`` s
    for its latched history. Returns (events, matched)."""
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
        return sorted(node.events, key=lambda e: e.t), matched
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)

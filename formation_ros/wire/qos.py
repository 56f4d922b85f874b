"""The QoS profiles every publisher and subscriber of the graph shares (cf. turtlesim qos.hpp).

Lockstep needs every message of a step delivered, so the streams are published reliable (a
reliable writer matches every reader: a robot base's, the recorder's); the graph's own nodes read
them best effort (STREAM_READER). Latched state (modes, links, events) is transient-local so a
late joiner (a recorder, `formation events`) gets it.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# How the graph's nodes read the streams (odometry, commands, supervision). A best-effort reader
# matches a reliable or a best-effort writer (any robot base's odom, any teleop), and Fast DDS
# runs no reliable protocol (heartbeats, acknowledgements) towards it (faster:
# docs/performance.md). A message lost on the way is rare over shared
# memory, and lockstep recovers it as it recovers any missing command: the sim re-publishes
# the step after resend_period, the supervisor resends its supervision, a robot its command.
STREAM_READER = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                           reliability=ReliabilityPolicy.BEST_EFFORT,
                           durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
EVENTS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                   reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

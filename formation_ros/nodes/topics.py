"""Every topic of the graph with its type and QoS: one list for the recorder, the Foxglove
layout and the README table."""

from . import qos

ODOM = 'nav_msgs/msg/Odometry'
TWIST_STAMPED = 'geometry_msgs/msg/TwistStamped'
TWIST = 'geometry_msgs/msg/Twist'
DIAGNOSTICS = 'diagnostic_msgs/msg/DiagnosticArray'
CLOCK = 'rosgraph_msgs/msg/Clock'
MARKERS = 'visualization_msgs/msg/MarkerArray'

EVENTS_TOPIC = '/supervisor/events'
LINKS_TOPIC = '/supervisor/links'
MARKERS_TOPIC = '/supervisor/markers'
DISTANCES_TOPIC = '/supervisor/distances'
# the stamp of the run's step 0 (latched, by the sim): realtime stamps are wall time, and
# the tools print times since this origin
ORIGIN_TOPIC = '/formation/origin'
FLOAT_ARRAY = 'std_msgs/msg/Float64MultiArray'


def graph_topics(scenario, cmd_vel_stamped=True):
    """[(topic, type name, QoSProfile)] of every topic the graph of ``scenario`` publishes."""
    ref = scenario.reference.name
    out = [('/clock', CLOCK, qos.CLOCK), (ORIGIN_TOPIC, CLOCK, qos.LATCHED),
           (EVENTS_TOPIC, DIAGNOSTICS, qos.EVENTS),
           (LINKS_TOPIC, DIAGNOSTICS, qos.LATCHED), (MARKERS_TOPIC, MARKERS, qos.LATCHED),
           (DISTANCES_TOPIC, FLOAT_ARRAY, qos.STREAM)]
    for rb in scenario.robots:
        n = rb.name
        out += [(f'/{n}/odom', ODOM, qos.STREAM),
                (f'/{n}/cmd_vel', TWIST_STAMPED if cmd_vel_stamped else TWIST, qos.STREAM),
                (f'/{n}/mode', DIAGNOSTICS, qos.LATCHED)]
        if n != ref:
            out += [(f'/{n}/supervision', DIAGNOSTICS, qos.STREAM),
                    (f'/{n}/events', DIAGNOSTICS, qos.EVENTS)]
    return out

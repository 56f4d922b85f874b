"""Every node's own parameters (beyond the scenario's): {name: (default, description)}.

In one place so that a `-p name:=value` given to every process of the graph is known to
each of them, and a misspelt name is still refused (params.declare_scenario).
"""

# one name and meaning for every node that publishes, subscribes or records cmd_vel (nav2's
# name for it)
STAMPED = {'enable_stamped_cmd_vel': (True, 'cmd_vel is geometry_msgs/TwistStamped (Jazzy '
                                            'bases) or, false, Twist')}

# the seed of the faults injected on a link (nodes/faults.py), the sim's and the supervisor's
FAULT_SEED = {'fault_seed': (1, 'seed of the injected drops (runs repeat exactly)')}

ROBOT = {
    'robot': ('', "this robot's name in the scenario; empty: the node's namespace"),
    **STAMPED,
}

SIM = {
    'cmd_timeout': (0.5, 'a command older than this [s] is taken as zero; 0 disables'),
    **STAMPED,
    'lockstep_timeout': (10.0, 'lockstep: wall seconds to wait for a command before '
                         'reporting it and taking zero'),
    'resend_period': (0.5, 'lockstep: wall seconds after which a step is re-published'),
    'settle_time': (0.3, 'wall seconds between the graph being matched and step 0'),
    'expected_subscribers': (2, 'odometry subscribers per robot before starting '
                             '(supervisor and the robot itself)'),
    'clock_period': (0.01, 'lockstep: sim seconds between /clock messages (every node on sim '
                     'time reads it; the control itself runs on the stamps); 0: every step'),
    'wait_for_recorder': (False, 'also wait for the recorder (/recorder/ready) '
                          'and its odometry subscriptions before step 0'),
    'cmd_drop_rate': (0.0, 'fault injection: share [0, 1) of received commands dropped (a '
                      'lossy link to the robots; lockstep recovers them by re-publishing)'),
    'cmd_delay': (0.0, 'fault injection, realtime: apply each received command this late '
                  '[s] (a slow link to the robots)'),
    **FAULT_SEED,
}

SUPERVISOR = {
    'marker_period': (0.1, 'sim seconds between safety-geometry MarkerArrays; 0 disables'),
    'relay_drop_rate': (0.0, 'fault injection: share [0, 1) of relayed messages dropped'),
    'relay_delay': (0.0, 'fault injection: relay each robot\'s odometry this late [s]'),
    **FAULT_SEED,
    'max_stamp_age': (1.0, 'reject odometry stamped more than this [s] in the past'),
    'max_stamp_lead': (0.5, 'reject odometry stamped more than this [s] in the future'),
    'realtime_supervision': ('on_arrival', "realtime: 'on_arrival', a step as soon as a sim "
                             "tick's odometry is in; 'timer', a step at every period with the "
                             'newest odometry'),
}

FOLLOWER = {
    'max_stamp_age': (1.0, 'reject a message stamped more than this [s] in the past'),
    'max_stamp_lead': (0.5, 'reject a message stamped more than this [s] in the future'),
}

REFERENCE = {
    'source': ('path', "'path': the scenario's reference path; 'teleop': forward teleop_topic"),
    'teleop_topic': ('teleop/cmd_vel', 'teleop input (geometry_msgs/Twist), source teleop'),
    'teleop_timeout': (0.5, 'teleop: a Twist older than this [s] is taken as zero'),
    'odom_timeout': (0.5, 'realtime: stop when the own odometry is older than this [s] '
                     '(the base or the sim is gone); 0 disables'),
}

RECORDER = {
    'output': ('', 'rosbag2 folder to create (must not exist)'),
    'chunk_period': (0.1, 'wall seconds between chunk flushes: the most a SIGKILL loses'),
    **STAMPED,
}

LIVE = {
    'live_host': ('127.0.0.1', 'the Foxglove WebSocket server binds here (0.0.0.0: every '
                  'interface, for the app on another machine)'),
    'live_port': (8765, 'its port (0: any free one)'),
    **STAMPED,
}

ALL = {k for spec in (ROBOT, SIM, SUPERVISOR, FOLLOWER, REFERENCE, RECORDER, LIVE)
       for k in spec}


def scenario_overrides(overrides):
    """The (name, value) pairs of ``overrides`` that are the scenario's, not a node's own."""
    return [(k, v) for k, v in overrides if k not in ALL]

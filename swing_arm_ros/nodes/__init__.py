"""The node layer: the rclpy nodes, thin adapters between ROS topics and the model (no maths).

They may import the bag, messages and model layers, rclpy and the message packages; never
an application (the bench's bare nodes live under :mod:`swing_arm_ros.apps.bench`).

This file imports nothing from rclpy, so tools that only watch node processes can use it.
"""

import json
from pathlib import Path

#: Prefix of the one line each node writes when it stops (read by swing-arm pipeline).
STATS_PREFIX = 'swing_arm_ros.stats '
#: The environment variable naming the file a node appends its stats line to when it stops
#: (``-``: its stdout). Unset, as for a person running a node by hand: no stats line.
STATS_FILE_ENV = 'SWING_ARM_STATS_FILE'


def read_stats(path: Path | str) -> list[dict]:
    """The stats of every node that wrote to ``path`` (see :data:`STATS_FILE_ENV`), in the
    order they stopped; [] when there is no such file."""
    try:
        text = Path(path).read_text(encoding='utf-8', errors='replace')
    except FileNotFoundError:
        return []
    return [json.loads(line[len(STATS_PREFIX):]) for line in text.splitlines()
            if line.startswith(STATS_PREFIX)]


def stats_environment(env: dict[str, str], path: Path | str) -> dict[str, str]:
    """``env`` with :data:`STATS_FILE_ENV` set to ``path``: the environment of a node process
    whose stats go to a file of its own."""
    return {**env, STATS_FILE_ENV: str(path)} if path else dict(env)

#: Every parameter a node of the pipeline declares (a params file under /** gives each node
#: all of them; a name outside this set is a typo and the nodes warn about it).
PARAMETER_NAMES = frozenset({
    # the arm (kinematics_node: lengths and shoulder_height; trajectory_node, metrics_node: all)
    'arm_file', 'upper_arm_length', 'lower_arm_length', 'hand_racket_length',
    'shoulder_height', 'upper_arm_mass', 'lower_arm_mass', 'hand_racket_mass',
    'upper_arm_com_fraction', 'lower_arm_com_fraction', 'hand_racket_com_fraction', 'gravity',
    # trajectory_node
    'swing_file', 'sample_period', 'playback_speed', 'loop', 'start_delay',
    'wait_for_subscribers', 'discovery_wait', 'autostart',
    # kinematics_node and metrics_node
    'input', 'executor',
    'marker_link_color', 'marker_joint_color', 'marker_racket_color', 'marker_trail_color',
    'marker_link_width', 'marker_joint_diameter', 'marker_racket_head_length',
    'marker_racket_head_width', 'marker_racket_head_thickness', 'marker_trail_length',
    'marker_every', 'robot_description', 'publish_tf',
    # metrics_node
    'record', 'bag_directory', 'exit_at_end', 'end_timeout', 'split_seconds', 'min_free_mb',
    # player_node
    'bag', 'rate', 'start_offset', 'topics', 'verify', 'clock',
    # foxglove_node
    'foxglove_host', 'foxglove_port',
})


def parameter_arguments(params: dict[str, object]) -> list[str]:
    """``-p name:=value`` arguments (after ``--ros-args``) that give a node process ``params``:
    a bool as ROS writes it (true/false), a path as a YAML string whatever its text ('0.1',
    'a: b', '-x' stay strings), anything else as its ``str``."""
    args: list[str] = []
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        if isinstance(value, Path):
            text = "'" + text.replace("'", "''") + "'"
        args += ['-p', f'{key}:={text}']
    return args

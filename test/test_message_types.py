"""The package's own typestore (messages/message_types.py) against rosbags' ROS2_JAZZY store.

Run as a script, this file prints that module afresh from the installed rosbags:
``python test/test_message_types.py > swing_arm_ros/messages/message_types.py``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

# The types the package publishes and records (messages/topics.py): the roots of the
# closure the module must hold (the types they name, e.g. a Marker's CompressedImage).
ROOTS = ('sensor_msgs/msg/JointState', 'trajectory_msgs/msg/JointTrajectory',
         'geometry_msgs/msg/PoseArray', 'std_msgs/msg/UInt32', 'std_msgs/msg/String',
         'visualization_msgs/msg/MarkerArray', 'tf2_msgs/msg/TFMessage')

JAZZY = get_typestore(Stores.ROS2_JAZZY)


def _names(desc) -> list[str]:
    kind, rest = desc
    if kind == Nodetype.NAME:
        return [rest]
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return _names(rest[0])
    return []


def closure(roots=ROOTS) -> list[str]:
    """Every type the roots name, themselves included, from rosbags' Jazzy store."""
    found: set[str] = set()
    stack = list(roots)
    while stack:
        name = stack.pop()
        if name not in found:
            found.add(name)
            stack.extend(n for _, desc in JAZZY.fielddefs[name][1] for n in _names(desc))
    return sorted(found)


def _literal(value) -> str:
    if isinstance(value, Nodetype):
        return f'T.{value.name}'
    if isinstance(value, tuple):
        inner = ', '.join(_literal(v) for v in value)
        return f'({inner},)' if len(value) == 1 else f'({inner})'
    if isinstance(value, list):
        return '[' + ', '.join(_literal(v) for v in value) + ']'
    return repr(value)


def module_source() -> str:
    lines = [
        '"""The message types the package writes, as rosbags\' ROS 2 Jazzy typestore defines '
        'them.',
        '',
        'GENERATED from rosbags\' ROS2_JAZZY store by ``python test/test_message_types.py``;',
        'test_message_types.py checks that every definition here is that store\'s. A typestore',
        'made of these alone (:mod:`.cdr`) serializes, names and hashes them as the whole store',
        'does, without loading rosbags\' chain of distribution stores at every node start.',
        '"""',
        '',
        'from rosbags.interfaces import Nodetype as T',
        '',
        'FIELDDEFS = {',
    ]
    for name in closure():
        consts, fields = JAZZY.fielddefs[name]
        lines.append(f'    {name!r}: (')
        if consts:
            lines.append('        [')
            lines.extend(f'            {_literal(const)},' for const in consts)
            lines.append('        ],')
        else:
            lines.append('        [],')
        lines.append('        [')
        for field in fields:
            lines.append(f'            {_literal(field)},')
        lines.append('        ],')
        lines.append('    ),')
    lines.append('}')
    return '\n'.join(lines) + '\n'


def test_the_module_is_what_rosbags_jazzy_store_defines():
    from swing_arm_ros.messages import message_types

    assert Path(message_types.__file__).read_text(encoding='utf-8') == module_source(), (
        'regenerate: python test/test_message_types.py > swing_arm_ros/messages/message_types.py')
    assert set(message_types.FIELDDEFS) == set(closure())
    for name, definition in message_types.FIELDDEFS.items():
        assert definition == JAZZY.fielddefs[name], name


def test_every_published_type_is_there_and_named_and_hashed_as_jazzy_does():
    from swing_arm_ros.messages.cdr import TYPESTORE
    from swing_arm_ros.messages.topics import TOPICS

    assert {t.msgtype for t in TOPICS} <= set(ROOTS)
    for name in closure():
        assert TYPESTORE.generate_msgdef(name, ros_version=2) == JAZZY.generate_msgdef(
            name, ros_version=2), name
        assert TYPESTORE.hash_rihs01(name) == JAZZY.hash_rihs01(name), name


def test_a_message_serializes_to_the_bytes_of_the_whole_store():
    from swing_arm_ros.messages.cdr import TYPESTORE

    ours, theirs = TYPESTORE.types, JAZZY.types
    def pose(store, k):  # noqa: E306
        return store['geometry_msgs/msg/Pose'](
            position=store['geometry_msgs/msg/Point'](x=k, y=-k, z=0.25),
            orientation=store['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.6, w=0.8))
    def pose_array(store):  # noqa: E306
        stamp = store['builtin_interfaces/msg/Time'](sec=12, nanosec=345)
        return store['geometry_msgs/msg/PoseArray'](
            header=store['std_msgs/msg/Header'](stamp=stamp, frame_id='world'),
            poses=[pose(store, float(k)) for k in range(4)])
    name = 'geometry_msgs/msg/PoseArray'
    raw = bytes(TYPESTORE.serialize_cdr(pose_array(ours), name))
    assert raw == bytes(JAZZY.serialize_cdr(pose_array(theirs), name))
    back = JAZZY.deserialize_cdr(raw, name)
    assert back.header.frame_id == 'world' and back.poses[3].position.y == -3.0


def test_node_processes_load_none_of_rosbags_distribution_stores():
    code = ('import sys\n'
            'import swing_arm_ros.nodes.trajectory_node, swing_arm_ros.nodes.kinematics_node\n'
            'import swing_arm_ros.nodes.metrics_node\n'
            "print(sorted(m for m in sys.modules if m.startswith('rosbags.typesys.stores.ros')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == '[]', out


if __name__ == '__main__':
    sys.stdout.write(module_source())

"""The URDF carries what the model knows, checked by peers that read only the URDF and a bag.

Pinocchio builds the arm from the URDF alone (urdfdom, the parser robot_state_publisher and
RViz use) and its RNEA, fed the positions, velocities and accelerations a simulated bag
carries, gives the efforts that bag carries on /swing/joint_trajectory and /joint_states, to
1e-13 relative (docs/urdf.md), on the shipped swing, an uneven one and another arm. The bag is
read with rosbags; our dynamics code is not called here. The URDF's <limit> ranges flag the
same samples out of range as /swing/metrics does.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from conftest import FOREHAND_CSV, TABLE_2_DEG
from swing_arm_ros.apps.cli import main
from urdf_peer import JOINTS, SHIPPED_URDF as SHIPPED, rnea_torques, urdf_model
#: The RNEA agreement claimed in docs/urdf.md: |tau_bag - tau_pinocchio| <= 1e-13 of the
#: sample's largest |tau| (measured: 2.6e-15 shipped, 3.4e-15 uneven; a margin of 30).
RELATIVE = 1e-13
#: A joint within this of its limit is on it, not past it (docs: range_of_motion's 1e-9 rad).
RANGE_TOLERANCE = 1e-9
#: Narrower ranges (deg) than the default, so that the shipped swing leaves every one, and
#: heavier links, for the other arm.
OTHER_ARM = '''\
upper_arm_mass: 2.5
hand_racket_mass: 0.9
hand_racket_com_offset: [0.0, 0.01, -0.02]
lower_arm_inertia: [[0.0096, 0.0004, 0.0], [0.0004, 0.0018, 0.0], [0.0, 0.0, 0.0092]]
joint_limits_deg: [[20, 100], [-10, 150], [10, 120], [-150, -40], [-40, 50], [-10, 20]]
'''


def _uneven_swing(path):
    """Table 2's angles at uneven times (denser at the start), written as a swing file."""
    u = np.linspace(0.0, 1.0, len(TABLE_2_DEG))
    times = 0.02 + 0.35 * u ** 1.3
    lines = ['# Table 2 angles at uneven times; time in s, angles in degrees',
             'time_s,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg']
    lines += [','.join(repr(float(v)) for v in (t, *q)) for t, q in zip(times, TABLE_2_DEG)]
    path.write_text('\n'.join(lines) + '\n')
    return path


def _read_bag(path) -> dict[str, list]:
    """Every message of the topics used here, deserialized by rosbags."""
    wanted = {'/swing/joint_trajectory', '/joint_states', '/swing/metrics',
              '/robot_description'}
    messages: dict[str, list] = {topic: [] for topic in wanted}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic in wanted]
        for connection, _, raw in reader.messages(connections=connections):
            messages[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    return messages


def _simulate(tmp_path, name, swing, *arm_args):
    bag = tmp_path / name
    assert main(['simulate', str(swing), '--bag', str(bag), *arm_args]) == 0
    return _read_bag(bag)


def _urdf_text(tmp_path, *arm_args) -> str:
    out = tmp_path / 'arm.urdf'
    assert main(['urdf', *arm_args, '-o', str(out)]) == 0
    return out.read_text(encoding='utf-8')


_pinocchio = urdf_model


def _states(messages):
    points = [m.points[0] for m in messages['/swing/joint_trajectory']]
    q, qd, qdd, effort = (np.array([getattr(p, name) for p in points])
                          for name in ('positions', 'velocities', 'accelerations', 'effort'))
    states = messages['/joint_states']
    assert all(tuple(s.name) == JOINTS for s in states) and len(states) == len(points)
    np.testing.assert_array_equal(np.array([s.position for s in states]), q)
    return q, qd, qdd, effort, np.array([s.effort for s in states])


def _assert_rnea_equals_the_bag(model, messages):
    q, qd, qdd, trajectory_effort, joint_states_effort = _states(messages)
    expected = rnea_torques(q, qd, qdd, model)
    scale = np.abs(expected).max(axis=1, keepdims=True)
    for effort in (trajectory_effort, joint_states_effort):
        worst = (np.abs(effort - expected) / scale).max()
        assert worst <= RELATIVE, worst
    assert np.abs(expected).max() > 100.0  # a swing that loads the joints, not a still arm
    return (np.abs(trajectory_effort - expected) / scale).max()


@pytest.fixture(scope='module')
def other_arm(tmp_path_factory):
    path = tmp_path_factory.mktemp('arm') / 'other_arm.yaml'
    path.write_text(OTHER_ARM)
    return path


def test_shipped_urdf_is_urdfdoms_and_its_rnea_gives_the_bags_efforts(tmp_path):
    model = _pinocchio(SHIPPED.read_text(encoding='utf-8'))
    assert pin.buildModelFromUrdf(str(SHIPPED)).nq == 6  # the file itself, by path
    worst = _assert_rnea_equals_the_bag(model, _simulate(tmp_path, 'shipped', FOREHAND_CSV))
    print(f'shipped swing: worst relative difference {worst:.1e}')


def test_rnea_on_the_shipped_urdf_gives_an_uneven_swings_efforts(tmp_path):
    model = _pinocchio(SHIPPED.read_text(encoding='utf-8'))
    swing = _uneven_swing(tmp_path / 'uneven.csv')
    worst = _assert_rnea_equals_the_bag(model, _simulate(tmp_path, 'uneven', swing))
    print(f'uneven swing: worst relative difference {worst:.1e}')


def test_another_arm_changes_the_urdf_and_robot_description_alike(tmp_path, other_arm):
    text = _urdf_text(tmp_path, '--arm', str(other_arm))
    messages = _simulate(tmp_path, 'other', FOREHAND_CSV, '--arm', str(other_arm))
    assert [m.data for m in messages['/robot_description']] == [text]
    assert text != SHIPPED.read_text(encoding='utf-8')
    _assert_rnea_equals_the_bag(_pinocchio(text), messages)


def _out_of_range_flags(messages) -> np.ndarray:
    metrics = messages['/swing/metrics']
    names = list(metrics[0].name)
    columns = [names.index(f'out_of_range_{joint}') for joint in JOINTS]
    return np.array([[m.position[c] for c in columns] for m in metrics])


@pytest.mark.parametrize('narrow', [False, True], ids=['default arm', 'narrow ranges'])
def test_out_of_range_flags_are_the_urdfs_limits_sample_by_sample(tmp_path, other_arm, narrow):
    arm_args = ('--arm', str(other_arm)) if narrow else ()
    model = _pinocchio(_urdf_text(tmp_path, *arm_args))
    messages = _simulate(tmp_path, 'bag', FOREHAND_CSV, *arm_args)
    q = _states(messages)[0]
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    expected = (q < lower - RANGE_TOLERANCE) | (q > upper + RANGE_TOLERANCE)
    flags = _out_of_range_flags(messages)
    assert set(np.unique(flags)) <= {0.0, 1.0}
    np.testing.assert_array_equal(flags == 1.0, expected)
    outside = expected.sum(axis=0)
    if narrow:  # every joint leaves its narrowed range at some samples, and not at others
        assert np.all(outside > 0) and np.all(outside < len(q)), outside
    else:  # Table 2's q6 starts 25 deg past the range (docs/dynamics.md, Range of motion)
        assert outside[5] > 0 and expected[0, 5], outside

"""/robot_description, /tf and /tf_static in a simulated bag: the URDF, and transforms that
compose to /arm/poses for every sample (1e-12 m), in bytes rosbags and Foxglove's decoder read."""

from __future__ import annotations

import numpy as np
import pytest

from swing_arm_ros.apps.simulate import simulate
from swing_arm_ros.bag.reader import read_messages
from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.messages.transforms import tf_message, tf_message_rosbags
from swing_arm_ros.model.arm.arm_model import ArmModel
from swing_arm_ros.model.arm.robot import JointFrames, joint_transforms, static_transforms
from swing_arm_ros.model.arm.urdf import urdf_xml
from tf_compose import tf_against_poses

START_NS = 1_700_000_000_123_456_789


@pytest.fixture(scope='module')
def bag(tmp_path_factory, forehand):
    path = tmp_path_factory.mktemp('tf') / 'bag'
    simulate(forehand, path, start_ns=START_NS)
    return path, read_messages(path)


def test_tf_composed_with_tf_static_equals_the_poses_of_every_sample(bag):
    _, msgs = bag
    compared, position, rotation = tf_against_poses(msgs)
    assert compared == len(msgs[topics.POSES]) == 101
    assert position < 1e-12 and rotation < 1e-12, (position, rotation)


def test_tf_is_stamped_with_each_sample_and_names_the_urdf_frames(bag):
    _, msgs = bag
    state_stamps = [cdr.stamp_ns(m) for _, m in msgs[topics.JOINT_STATES]]
    tf_messages = [m for _, m in msgs[topics.TF]]
    assert [cdr.stamp_ns(m) for m in tf_messages] == state_stamps
    assert [t for t, _ in msgs[topics.TF]] == state_stamps  # logged at the sample's stamp
    for message in tf_messages:
        assert {cdr.stamp_ns(t) for t in message.transforms} == {cdr.stamp_ns(message)}
        assert [(t.header.frame_id, t.child_frame_id) for t in message.transforms] == [
            ('shoulder_base', 'shoulder'), ('shoulder', 'upper_arm'), ('elbow', 'forearm'),
            ('forearm', 'wrist'), ('wrist', 'hand'), ('hand', 'racket')]
    (log_time, static), = msgs[topics.TF_STATIC]
    assert log_time == cdr.stamp_ns(static) == START_NS
    assert [(t.header.frame_id, t.child_frame_id) for t in static.transforms] == [
        ('world', 'shoulder_base'), ('upper_arm', 'elbow'), ('racket', 'racket_centre')]
    shoulder = static.transforms[0].transform.translation
    assert (shoulder.x, shoulder.y, shoulder.z) == (0.0, 0.0, 1.70)


def test_robot_description_is_the_urdf(bag):
    _, msgs = bag
    (log_time, description), = msgs[topics.ROBOT_DESCRIPTION]
    assert log_time == START_NS and description.data == urdf_xml(ArmModel())


def test_tf_decodes_with_mcap_ros2_support_from_the_bags_own_schema(bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, msgs = bag
    (storage,) = path.glob('*.mcap')
    with open(storage, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [(schema.name, message.log_time, value) for schema, _, message, value
                   in reader.iter_decoded_messages(topics=[topics.TF, topics.TF_STATIC])]
    assert len(decoded) == 102
    expected = {cdr.stamp_ns(m): m for _, m in msgs[topics.TF]}
    for schema, log_time, value in decoded:
        assert schema == 'tf2_msgs/msg/TFMessage'
        if len(value.transforms) == 6:
            want = expected[log_time].transforms[3].transform.rotation
            got = value.transforms[3].transform.rotation
            assert (got.x, got.y, got.z, got.w) == (want.x, want.y, want.z, want.w)


def test_our_tf_writer_writes_rosbags_bytes():
    rng = np.random.default_rng(3)
    arm = ArmModel(upper_arm_length=0.31, shoulder_height=1.62)
    stamps = [0, 1, 999_999_999, 1_000_000_000, START_NS, -1_500_000_000]
    for stamp in stamps:
        frames = joint_transforms(rng.uniform(-4, 4, 6), arm)
        assert tf_message(stamp, frames) == tf_message_rosbags(stamp, frames)
        static = static_transforms(arm)
        assert tf_message(stamp, static) == tf_message_rosbags(stamp, static)
    odd = JointFrames(names=('a', 'b'), parents=('w', 'frame_with_odd_name'),
                      children=('xyz', 'q'), translations=rng.normal(size=(1, 2, 3)),
                      quaternions=rng.normal(size=(1, 2, 4)))
    assert tf_message(7, odd) == tf_message_rosbags(7, odd)

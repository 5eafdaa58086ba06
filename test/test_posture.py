"""The single-sample paths of the model (issue 14: the live nodes' N = 1 on Python floats)
against the vectorized model on random postures, to 1e-12: one model, live and offline."""

from __future__ import annotations

import numpy as np
import pytest

from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.messages.markers import arm_markers_rosbags
from swing_arm_ros.messages.streaming import JointSample, KinematicsStep, MetricsStep
from swing_arm_ros.messages.transforms import RobotFrames, tf_message_rosbags
from swing_arm_ros.model.arm_model import ArmModel
from swing_arm_ros.model.dynamics import inverse_dynamics, posture_dynamics
from swing_arm_ros.model.kinematics import (arm_kinematics, point_motion, posture_kinematics,
                                            rotation_to_quaternion)
from swing_arm_ros.model.metrics import swing_metrics
from swing_arm_ros.model.robot import joint_transforms

RNG = np.random.default_rng(1414)
COUNT = 200
ARMS = (ArmModel(), ArmModel(upper_arm_length=0.31, hand_racket_length=0.7, shoulder_height=1.5,
                             hand_racket_com_offset=(0.01, -0.02, 0.03)))


def _close(got, expected):
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
    ok = ~np.isnan(expected)
    scale = np.maximum(1.0, np.abs(expected[ok]))
    assert np.max(np.abs(got[ok] - expected[ok]) / scale, initial=0.0) <= 1e-12


def _samples():
    return (RNG.uniform(-np.pi, np.pi, (COUNT, 6)), RNG.uniform(-40, 40, (COUNT, 6)),
            RNG.uniform(-2000, 2000, (COUNT, 6)))


@pytest.mark.parametrize('arm', ARMS)
def test_posture_kinematics_equals_the_batch(arm):
    q, qd, qdd = _samples()
    batch = arm_kinematics(q, arm, velocities=qd, accelerations=qdd)
    quaternions, motion = rotation_to_quaternion(batch.rotations), point_motion(batch)
    for i in range(COUNT):
        one = posture_kinematics(q[i], qd[i], qdd[i], arm)
        _close(one.points, batch.positions[i].ravel())
        _close(one.quaternions, quaternions[i].ravel())
        _close(one.motion, motion[i])
        poses = np.concatenate([batch.positions[i], quaternions[i]], axis=1).ravel()
        _close(one.poses, poses)
        assert one.poses == [v for k in range(4) for v in (*one.points[3 * k:3 * k + 3],
                                                           *one.quaternions[4 * k:4 * k + 4])]


@pytest.mark.parametrize('arm', ARMS)
def test_posture_dynamics_equals_the_batch(arm):
    q, qd, qdd = _samples()
    batch = inverse_dynamics(q, qd, qdd, arm)
    for i in range(COUNT):
        one = posture_dynamics(q[i], qd[i], qdd[i], arm)
        _close(one.torques, batch.torques[i])
        _close(one.shoulder_force, batch.shoulder_force[i])
        _close(one.shoulder_moment, batch.shoulder_moment[i])
        _close([one.kinetic_energy, one.potential_energy],
               [batch.kinetic_energy[i], batch.potential_energy[i]])


@pytest.mark.parametrize('arm', ARMS)
def test_metrics_step_equals_swing_metrics_of_the_batch(arm):
    q, qd, qdd = _samples()
    qdd[7] = np.nan  # a sample without accelerations (joint_states input)
    points = arm_kinematics(q, arm).positions
    expected = swing_metrics(arm, positions=q, velocities=qd, accelerations=qdd,
                             points=points).values
    step = MetricsStep(arm)
    for i in range(COUNT):
        data = step(JointSample(1000 + i, q[i], qd[i], qdd[i]), points[i])
        _close(cdr.decode(topics.METRICS, data).position, expected[i])


def test_kinematics_step_publishes_the_batch_values():
    arm = ArmModel()
    q, qd, qdd = _samples()
    qdd[3] = np.nan  # unknown accelerations: point accelerations NaN
    batch = arm_kinematics(q, arm, velocities=qd, accelerations=np.nan_to_num(qdd))
    quaternions, motion = rotation_to_quaternion(batch.rotations), point_motion(batch)
    motion[3, 3:] = np.nan
    step = KinematicsStep(arm)
    for i in range(30):
        poses, point_motion_bytes, markers = step(JointSample(i, q[i], qd[i], qdd[i]))
        message = cdr.decode(topics.POSES, poses)
        _close(cdr.pose_positions(message), batch.positions[i])
        _close(cdr.pose_quaternions(message), quaternions[i])
        _close(cdr.decode(topics.POINT_MOTION, point_motion_bytes).position, motion[i])
        if i % step.style.every == 0:
            trail = batch.positions[max(0, i + 1 - step.style.trail_length):i + 1, 3]
            expected = arm_markers_rosbags(i, batch.positions[i], quaternions[i, 3], trail,
                                           step.style)
            assert len(markers) == len(expected)
            got_msg = cdr.decode(topics.MARKERS, markers)
            exp_msg = cdr.decode(topics.MARKERS, expected)
            for got_marker, exp_marker in zip(got_msg.markers, exp_msg.markers):
                _close([[p.x, p.y, p.z] for p in got_marker.points],
                       [[p.x, p.y, p.z] for p in exp_marker.points])
        else:
            assert markers is None


@pytest.mark.parametrize('arm', ARMS)
def test_tf_of_one_sample_equals_rosbags_of_the_vectorized_transforms(arm):
    frames = RobotFrames(arm)
    q, _, _ = _samples()
    q[10:] *= 3  # beyond half a turn too, where cos(q/2) < 0
    batch = joint_transforms(q, arm)
    zeros = batch.quaternions[batch.quaternions == 0.0]
    assert zeros.size and not np.signbit(zeros).any()  # a zero component is +0.0
    for i in range(20):
        stamp = 1_700_000_000_000_000_000 + i * 3_500_000
        assert frames.sample(stamp, q[i]) == tf_message_rosbags(stamp, batch, row=i)
        assert frames.samples([stamp], q[i:i + 1])[0] == frames.sample(stamp, q[i])

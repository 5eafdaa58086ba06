"""Forward kinematics against the paper's closed forms, an independent DH product, and calculus."""

from __future__ import annotations

import numpy as np
import pytest

from closed_forms import elbow_4b, racket_4d, wrist_4c
from swing_arm_ros.model.arm.kinematics import DH_TABLE_PRINTED, arm_kinematics
from swing_arm_ros.model.swing.trajectory import SplineTrajectory


@pytest.fixture(scope='module')
def random_q():
    return np.random.default_rng(7).uniform(-np.pi, np.pi, size=(500, 6))


def _shifted(points, arm):
    points = points.copy()
    points[:, 2] += arm.shoulder_height
    return points


def test_elbow_is_eq_4b(arm, random_q):
    got = arm_kinematics(random_q, arm).positions
    np.testing.assert_allclose(got[:, 1], _shifted(elbow_4b(random_q, arm.upper_arm_length), arm),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 0], [[0, 0, arm.shoulder_height]] * len(random_q), atol=0)


def test_wrist_is_eq_4c(arm, random_q):
    expected = wrist_4c(random_q, arm.upper_arm_length, arm.lower_arm_length)
    np.testing.assert_allclose(arm_kinematics(random_q, arm).positions[:, 2],
                               _shifted(expected, arm), rtol=0, atol=1e-12)


def test_racket_centre_is_eq_4d(arm, random_q):
    expected = racket_4d(random_q, arm.upper_arm_length, arm.lower_arm_length,
                         arm.hand_racket_length)
    np.testing.assert_allclose(arm_kinematics(random_q, arm).positions[:, 3],
                               _shifted(expected, arm), rtol=0, atol=1e-12)
    # The wrist-to-racket link keeps its length l3 = 56.20 cm whatever the joints.
    wrist = wrist_4c(random_q, arm.upper_arm_length, arm.lower_arm_length)
    np.testing.assert_allclose(np.linalg.norm(expected - wrist, axis=1), 0.5620, atol=1e-12)


def _eq1(theta, d, alpha, a):
    """Eq. 1 typed from the paper."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -ca * st, sa * st, a * ct], [st, ca * ct, -sa * ct, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1]])


def _table_1_product(q, arm):
    """Frames 0..7 of the product of Table 1's seven matrices as printed (row 0 theta = 0)."""
    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}
    frames = [np.eye(4)]
    for joint, offset, d, alpha, a in DH_TABLE_PRINTED:
        theta = np.deg2rad(offset) + (q[joint] if joint is not None else 0.0)
        frames.append(frames[-1] @ _eq1(theta, lengths[d], np.deg2rad(alpha), lengths[a]))
    return frames


def test_chain_equals_table_1_product_with_base_rotation(arm, random_q):
    # (x, y, z)_paper = (y, -x, z)_Table1: the base rotation Rz(-90 deg), then the shoulder lift.
    base = np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 1, arm.shoulder_height], [0, 0, 0, 1.]])
    kin = arm_kinematics(random_q[:50], arm)
    for n, q in enumerate(random_q[:50]):
        frames = [base @ f for f in _table_1_product(q, arm)]
        for point, (origin, orientation) in enumerate(((0, 2), (3, 3), (5, 5), (7, 7))):
            np.testing.assert_allclose(kin.positions[n, point], frames[origin][:3, 3], atol=1e-12)
            np.testing.assert_allclose(kin.rotations[n, point], frames[orientation][:3, :3],
                                       atol=1e-12)


def test_neutral_posture_hangs_straight_down(arm):
    kin = arm_kinematics(np.deg2rad([90, 0, 0, 0, 0, 0]), arm)
    drops = np.cumsum([0, arm.upper_arm_length, arm.lower_arm_length, arm.hand_racket_length])
    expected = np.zeros((4, 3))
    expected[:, 2] = arm.shoulder_height - drops
    np.testing.assert_allclose(kin.positions[0], expected, atol=1e-15)


def test_quaternions_are_unit_and_match_rotations(arm, random_q):
    kin = arm_kinematics(random_q, arm)
    quat = kin.quaternions()
    np.testing.assert_allclose(np.linalg.norm(quat, axis=-1), 1.0, atol=1e-12)
    x, y, z, w = np.moveaxis(quat, -1, 0)
    # Rotation matrix from the quaternion, written out (independent of scipy).
    r00 = 1 - 2 * (y * y + z * z)
    r12 = 2 * (y * z - x * w)
    r21 = 2 * (y * z + x * w)
    np.testing.assert_allclose(r00, kin.rotations[..., 0, 0], atol=1e-12)
    np.testing.assert_allclose(r12, kin.rotations[..., 1, 2], atol=1e-12)
    np.testing.assert_allclose(r21, kin.rotations[..., 2, 1], atol=1e-12)


def test_point_velocity_and_acceleration_are_time_derivatives(arm, forehand):
    spline = SplineTrajectory.from_swing(forehand)
    t = np.linspace(0.002, 0.348, 1500)
    h = 1e-6

    def kin(times):
        s = spline.sample(times)
        return arm_kinematics(s.positions, arm, velocities=s.velocities,
                              accelerations=s.accelerations)

    now, before, after = kin(t), kin(t - h), kin(t + h)
    fd_v = (after.positions - before.positions) / (2 * h)
    fd_a = (after.velocities - before.velocities) / (2 * h)
    # Central differences with h = 1 us: truncation ~ h^2 * p''' and rounding ~ 1e-16 / h.
    np.testing.assert_allclose(now.velocities, fd_v, rtol=0, atol=1e-5)
    np.testing.assert_allclose(now.accelerations, fd_a, rtol=0, atol=2e-3)
    assert np.abs(now.velocities[:, 0]).max() == 0.0  # the shoulder is fixed
    assert now.speeds[:, 3].max() > 10  # the racket moves: the check is not vacuous


def test_single_posture_equals_batch(arm, random_q):
    batch = arm_kinematics(random_q[:3], arm, velocities=random_q[3:6],
                           accelerations=random_q[6:9])
    for i in range(3):
        one = arm_kinematics(random_q[i], arm, velocities=random_q[3 + i],
                             accelerations=random_q[6 + i])
        np.testing.assert_allclose(one.positions[0], batch.positions[i], rtol=0, atol=1e-15)
        np.testing.assert_allclose(one.accelerations[0], batch.accelerations[i], rtol=0,
                                   atol=1e-13)

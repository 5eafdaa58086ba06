"""The per-sample fast paths against the general code they stand in for: CDR
templates byte for byte against rosbags' serializer, their readers against rosbags'
deserializer (and falling back for any other layout), the spline at one time against scipy."""

from __future__ import annotations

import numpy as np
import pytest

from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.messages.markers import MarkerStyle, arm_markers, arm_markers_rosbags
from swing_arm_ros.messages.streaming import (InvalidSample, decode_joint_sample,
                                              decode_pose_points, sample_from_joint_state,
                                              sample_from_trajectory)
from swing_arm_ros.messages.templates import CdrTemplate, LayoutError, Slot
from swing_arm_ros.model.arm.arm_model import ArmModel
from swing_arm_ros.model.costs.metrics import metric_names
from swing_arm_ros.model.arm.kinematics import JOINT_NAMES, POINT_MOTION_NAMES
from swing_arm_ros.model.swing.trajectory import SplineTrajectory, sample_times

RNG = np.random.default_rng(14)


def _stamps(count):
    return [0, 1, 999_999_999, 1_000_000_000, 2**31 * 10**9 - 1] + [
        int(s) for s in RNG.integers(0, 2**31 * 10**9, count)]


@pytest.mark.parametrize('with_effort', [False, True])
def test_joint_state_and_trajectory_bytes_equal_rosbags(with_effort):
    for stamp in _stamps(50):
        q, qd, qdd, tau = RNG.normal(scale=10.0, size=(4, 6))
        effort = tau if with_effort else None
        time_s = float(RNG.uniform(0.0, 100.0))
        assert cdr.joint_state(stamp, q, qd, effort=effort) == cdr._joint_state_rosbags(
            stamp, q, qd, effort=effort)
        assert cdr.joint_trajectory(stamp, time_s, q, qd, qdd, effort=effort) == \
            cdr._joint_trajectory_rosbags(stamp, time_s, q, qd, qdd, effort=effort)


def test_special_doubles_keep_their_bits():
    values = np.array([np.nan, -np.nan, np.inf, -np.inf, -0.0, 5e-324])
    assert cdr.joint_state(7, values, values[::-1], effort=values) == \
        cdr._joint_state_rosbags(7, values, values[::-1], effort=values)


def test_pose_array_and_named_scalars_bytes_equal_rosbags():
    names = metric_names(ArmModel())
    for stamp in _stamps(50):
        points, quaternions = RNG.normal(size=(4, 3)), RNG.normal(size=(4, 4))
        assert cdr.pose_array(stamp, points, quaternions) == cdr._pose_array_rosbags(
            stamp, points, quaternions)
        for label_set in (names, POINT_MOTION_NAMES, ('one',)):
            values = RNG.normal(size=len(label_set))
            assert cdr.named_scalars(stamp, label_set, values) == \
                cdr._named_scalars_rosbags(stamp, label_set, values)


def test_other_shapes_still_go_through_rosbags():
    q = RNG.normal(size=3)  # three joints: not the template's layout
    assert cdr.joint_state(5, q, q) == cdr._joint_state_rosbags(5, q, q)
    points, quaternions = RNG.normal(size=(2, 3)), RNG.normal(size=(2, 4))
    assert cdr.pose_array(5, points, quaternions) == cdr._pose_array_rosbags(
        5, points, quaternions)
    assert len(cdr.decode(topics.POSES, cdr.pose_array(5, points, quaternions)).poses) == 2


@pytest.mark.parametrize('trail_length', [1, 2, 7, 100])
def test_markers_bytes_equal_rosbags(trail_length):
    styles = (MarkerStyle(), MarkerStyle(link_color=(0.1, 0.2, 0.3, 0.4), link_width=0.05,
                                         trail_length=120))
    for style in styles:
        for stamp in _stamps(3):
            points, quaternion = RNG.normal(size=(4, 3)), RNG.normal(size=4)
            trail = RNG.normal(size=(trail_length, 3))
            assert arm_markers(stamp, points, quaternion, trail, style) == \
                arm_markers_rosbags(stamp, points, quaternion, trail, style)


def test_reading_our_layouts_equals_rosbags_decoding():
    for stamp in _stamps(20):
        q, qd, qdd, tau = RNG.normal(size=(4, 6))
        for effort in (None, tau):
            data = cdr.joint_trajectory(stamp, 0.25, q, qd, qdd, effort=effort)
            assert cdr.read_joint_values(topics.JOINT_TRAJECTORY, data) is not None
            fast = decode_joint_sample(topics.JOINT_TRAJECTORY, sample_from_trajectory, data)
            slow = sample_from_trajectory(cdr.decode(topics.JOINT_TRAJECTORY, data))
            data = cdr.joint_state(stamp, q, qd, effort=effort)
            assert cdr.read_joint_values(topics.JOINT_STATES, data) is not None
            fast_js = decode_joint_sample(topics.JOINT_STATES, sample_from_joint_state, data)
            slow_js = sample_from_joint_state(cdr.decode(topics.JOINT_STATES, data))
            for a, b in ((fast, slow), (fast_js, slow_js)):
                assert a.stamp_ns == b.stamp_ns == stamp
                for name in ('positions', 'velocities', 'accelerations'):
                    np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        points, quaternions = RNG.normal(size=(4, 3)), RNG.normal(size=(4, 4))
        got_stamp, got = decode_pose_points(cdr.pose_array(stamp, points, quaternions))
        assert got_stamp == stamp
        np.testing.assert_array_equal(got, points)


def test_other_layouts_are_not_read_by_the_template():
    q = RNG.normal(size=6)
    reordered = cdr._serialize(cdr._JointState(
        header=cdr.header(3), name=list(JOINT_NAMES[::-1]), position=q[::-1].copy(),
        velocity=q[::-1].copy(), effort=np.empty(0)))
    assert cdr.read_joint_values(topics.JOINT_STATES, reordered) is None
    sample = decode_joint_sample(topics.JOINT_STATES, sample_from_joint_state, reordered)
    np.testing.assert_array_equal(sample.positions, q)  # rosbags' path put them in order
    # Our layout but one byte of a joint name changed: not ours, so rosbags decodes it.
    ours = bytearray(cdr.joint_state(3, q, q))
    ours[ours.index(b'q3_elbow')] = ord('x')
    assert cdr.read_joint_values(topics.JOINT_STATES, bytes(ours)) is None
    with pytest.raises(InvalidSample, match='missing joint'):
        decode_joint_sample(topics.JOINT_STATES, sample_from_joint_state, bytes(ours))
    # A non-finite value in our layout is refused as before.
    bad = q.copy()
    bad[2] = np.inf
    with pytest.raises(InvalidSample, match='not finite'):
        decode_joint_sample(topics.JOINT_STATES, sample_from_joint_state,
                            cdr.joint_state(3, bad, q))
    with pytest.raises(InvalidSample, match='not finite'):
        decode_pose_points(cdr.pose_array(3, np.full((4, 3), np.nan), np.zeros((4, 4))))
    with pytest.raises(InvalidSample, match='cannot be decoded'):
        decode_pose_points(b'\x00\x01\x00\x00garbage')


def test_a_layout_whose_markers_are_missing_is_refused():
    with pytest.raises(LayoutError):
        CdrTemplate(lambda values: cdr.end_of_swing(1), [Slot('2d')])


@pytest.fixture(scope='module')
def spline(forehand):
    return SplineTrajectory.from_swing(forehand)


def test_spline_at_one_time_equals_the_vectorized_spline_bit_for_bit(spline):
    """at() (the live N = 1 path), a scalar call and the vectorized (N,) evaluation that
    simulate uses do the same operations in the same order: equal, not only close (a sample
    on a joint limit must fall on the same side live and offline)."""
    times = np.concatenate([RNG.uniform(spline.start - 0.01, spline.end + 0.01, 500),
                            spline.knot_times, sample_times(spline.start, spline.end, 0.0035)])
    batch = spline.sample(times)
    vectorized = (spline.positions(times), spline.velocities(times),
                  spline.accelerations(times))
    for row, reference in enumerate((batch.positions, batch.velocities, batch.accelerations)):
        np.testing.assert_array_equal(vectorized[row], reference)
    for i, t in enumerate(times):
        got = spline.at(float(t))
        for row, reference in enumerate((spline.positions(t), spline.velocities(t),
                                         spline.accelerations(t))):
            np.testing.assert_array_equal(got[row], reference)
            np.testing.assert_array_equal(got[row], vectorized[row][i])


def test_rows_of_a_block_equal_rosbags_message_by_message():
    """fill_rows (a block of samples at once) gives rosbags' bytes of every sample, the
    special doubles' bits included; restamping rewrites only the stamps."""
    stamps = np.array(_stamps(40), dtype=np.int64)
    n = len(stamps)
    q, qd, qdd, tau = RNG.normal(scale=10.0, size=(4, n, 6))
    q[0] = [np.nan, -np.nan, np.inf, -np.inf, -0.0, 5e-324]
    times = RNG.uniform(0.0, 100.0, n)
    times[:3] = [0.0, 0.0035, 1.5e-9]  # a duration that rounds on the nanosecond
    trajectory_rows = cdr.joint_trajectory_rows(stamps, times, q, qd, qdd, tau)
    state_rows = cdr.joint_state_rows(stamps, q, qd, tau)
    assert trajectory_rows.shape[0] == state_rows.shape[0] == n
    for i in range(n):
        stamp = int(stamps[i])
        assert trajectory_rows[i].tobytes() == cdr._joint_trajectory_rosbags(
            stamp, float(times[i]), q[i], qd[i], qdd[i], effort=tau[i]), i
        assert state_rows[i].tobytes() == cdr._joint_state_rosbags(
            stamp, q[i], qd[i], effort=tau[i]), i
    later = stamps[::-1].copy()
    cdr.restamp_rows(topics.JOINT_TRAJECTORY, trajectory_rows, later)
    cdr.restamp_rows(topics.JOINT_STATES, state_rows, later)
    for i in (0, 7, n - 1):
        assert trajectory_rows[i].tobytes() == cdr._joint_trajectory_rosbags(
            int(later[i]), float(times[i]), q[i], qd[i], qdd[i], effort=tau[i])
        assert state_rows[i].tobytes() == cdr._joint_state_rosbags(
            int(later[i]), q[i], qd[i], effort=tau[i])


@pytest.mark.parametrize('loop,block', [(False, 7), (False, 512), (True, 64)])
def test_trajectory_step_equals_the_single_sample_path(forehand, loop, block):
    """TrajectoryStep's block (the vectorized spline and inverse dynamics) gives, sample by
    sample, the bytes of the N = 1 path (the spline at one time, RNEA on floats) to 1e-12,
    over block edges, passes of a looping swing and a changed start and arm."""
    from swing_arm_ros.messages.streaming import TrajectoryStep
    from swing_arm_ros.model.arm.dynamics import posture_dynamics
    from swing_arm_ros.model.swing.sample_schedule import SampleSchedule

    trajectory = SplineTrajectory.from_swing(forehand)
    count = len(sample_times(trajectory.start, trajectory.end, 0.0035))
    schedule = SampleSchedule(t0=trajectory.start, period=0.0035, count=count,
                              playback_speed=0.7, loop=loop)
    arm = ArmModel()
    step = TrajectoryStep(trajectory, schedule, arm, block=block)
    heavier = ArmModel(upper_arm_mass=3.0)
    indices = list(range(0, 3 * count if loop else count))
    for n in indices:
        if n == 150:
            step.arm = arm = heavier
        start = 10**18 if n < 60 else 2 * 10**18  # a second play restamps the block
        trajectory_bytes, state_bytes = step(n, start)
        stamp = start + schedule.offset_ns(n)
        t = schedule.swing_time(n)
        q, qd, qdd = trajectory.at(t)
        tau = posture_dynamics(q, qd, qdd, arm).torques
        got = cdr.read_joint_values(topics.JOINT_TRAJECTORY, trajectory_bytes)
        assert got[0] == stamp
        np.testing.assert_allclose(np.array(got[1:]), [q, qd, qdd], rtol=1e-12, atol=1e-12)
        message = cdr.decode(topics.JOINT_TRAJECTORY, trajectory_bytes)
        point = message.points[0]
        np.testing.assert_allclose(point.effort, tau, rtol=1e-12, atol=1e-9)
        duration = point.time_from_start.sec + point.time_from_start.nanosec * 1e-9
        assert duration == pytest.approx(t - trajectory.start, abs=1e-9)
        state = cdr.decode(topics.JOINT_STATES, state_bytes)
        assert cdr.stamp_ns(state) == stamp
        np.testing.assert_array_equal(state.position, point.positions)
        np.testing.assert_array_equal(state.effort, point.effort)


def test_trajectory_step_gives_the_bytes_swing_arm_simulate_writes(forehand):
    """The live trajectory node's messages equal, byte for byte, the ones simulate builds
    sample by sample from the whole swing (sample_swing: spline, inverse dynamics)."""
    from swing_arm_ros.messages.streaming import TrajectoryStep
    from swing_arm_ros.model.swing.sample_schedule import SampleSchedule
    from swing_arm_ros.model.sampled_swing import sample_swing

    arm = ArmModel()
    trajectory = SplineTrajectory.from_swing(forehand)
    count = len(sample_times(trajectory.start, trajectory.end, 0.0035))
    schedule = SampleSchedule(t0=trajectory.start, period=0.0035, count=count)
    times = schedule.swing_times(np.arange(count))
    swing = sample_swing(trajectory, arm, times)
    joints, torques = swing.joints, swing.dynamics.torques
    step = TrajectoryStep(trajectory, schedule, arm, block=40)  # three blocks
    start = 1_700_000_000_123_456_789
    for i, offset in enumerate(schedule.offsets_ns(np.arange(count)).tolist()):
        stamp = start + offset
        trajectory_bytes, state_bytes = step(i, start)
        assert trajectory_bytes == cdr.joint_trajectory(
            stamp, times[i] - times[0], joints.positions[i], joints.velocities[i],
            joints.accelerations[i], effort=torques[i]), i
        assert state_bytes == cdr.joint_state(stamp, joints.positions[i], joints.velocities[i],
                                              effort=torques[i]), i

"""`swing-arm simulate`: a bag rosbags reads back, holding the model's numbers."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader

from bag_checks import assert_bag_offers_what_the_graph_showed
from conftest import FOREHAND_CSV
from swing_arm_ros.apps.simulate import simulate
from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.model.arm.dynamics import inverse_dynamics
from swing_arm_ros.model.arm.kinematics import JOINT_NAMES
from swing_arm_ros.model.costs.metrics import metric_names
from swing_arm_ros.model.sampled_swing import POINT_MOTION_NAMES


def read_bag(path):
    """{topic: [(log time, decoded message)]} of a bag, and its connections by topic."""
    out, connections = {}, {}
    with Reader(path) as reader:
        for conn in reader.connections:
            connections[conn.topic] = conn
        for conn, timestamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append(
                (timestamp, cdr.decode(conn.topic, raw, conn.msgtype)))
    return out, connections


@pytest.fixture(scope='module')
def simulated(tmp_path_factory, forehand, arm):
    path = tmp_path_factory.mktemp('sim') / 'bag'
    result = simulate(forehand, path, arm=arm, start_ns=1_700_000_000_000_000_000)
    return result, *read_bag(path)


@pytest.mark.ros
def test_every_topic_with_the_type_and_qos_the_live_publishers_offer(simulated, graph_offers):
    """Offline, no DDS: the bag still says what the live nodes' publishers offer (read from
    the ROS graph), so a replay of it offers the same."""
    result, msgs, connections = simulated
    assert_bag_offers_what_the_graph_showed(result.bag_path, graph_offers)
    # 101 samples (0 .. 0.35 s every 0.0035 s), markers every 10th, latched topics once.
    expected = {topics.KNOTS: 1, topics.END: 1, topics.MARKERS: 11, topics.ROBOT_DESCRIPTION: 1,
                topics.TF_STATIC: 1}
    for topic in graph_offers:
        assert connections[topic].msgtype == graph_offers[topic]['type']
        assert len(msgs[topic]) == expected.get(topic, 101) == result.counts[topic], topic
    meta = yaml.safe_load((result.bag_path / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert all(t['topic_metadata']['type_description_hash'].startswith('RIHS01_')
               for t in info['topics_with_message_count'])


def test_decoded_poses_equal_the_model(simulated):
    result, msgs, _ = simulated
    kin = result.swing.kinematics
    poses = msgs[topics.POSES]
    got = np.array([cdr.pose_positions(m) for _, m in poses])
    np.testing.assert_array_equal(got, kin.positions)
    np.testing.assert_array_equal(np.array([cdr.pose_quaternions(m) for _, m in poses]),
                                  kin.quaternions())
    assert {m.header.frame_id for _, m in poses} == {'world'}


def test_joint_states_metrics_and_motion_equal_the_model(simulated, arm):
    result, msgs, _ = simulated
    swing = result.swing
    states = [m for _, m in msgs[topics.JOINT_STATES]]
    assert all(list(m.name) == list(JOINT_NAMES) for m in states)
    np.testing.assert_array_equal(np.array([m.position for m in states]), swing.joints.positions)
    np.testing.assert_array_equal(np.array([m.velocity for m in states]), swing.joints.velocities)
    points = [m.points[0] for _, m in msgs[topics.JOINT_TRAJECTORY]]
    np.testing.assert_array_equal(np.array([p.accelerations for p in points]),
                                  swing.joints.accelerations)
    tfs = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in points])
    np.testing.assert_allclose(tfs, swing.times, atol=1e-9)
    metric_msgs = [m for _, m in msgs[topics.METRICS]]
    assert list(metric_msgs[0].name) == list(metric_names(arm))
    np.testing.assert_array_equal(np.array([m.position for m in metric_msgs]),
                                  swing.metrics.values)
    motion = [m for _, m in msgs[topics.POINT_MOTION]]
    assert list(motion[0].name) == list(POINT_MOTION_NAMES)
    np.testing.assert_array_equal(np.array([m.position for m in motion]), swing.point_motion)


def test_joint_states_and_trajectory_points_carry_the_joint_torques(simulated, arm):
    result, msgs, _ = simulated
    joints = result.swing.joints
    torques = inverse_dynamics(joints.positions, joints.velocities, joints.accelerations,
                               arm).torques
    states = [m for _, m in msgs[topics.JOINT_STATES]]
    np.testing.assert_array_equal(np.array([m.effort for m in states]), torques)
    points = [m.points[0] for _, m in msgs[topics.JOINT_TRAJECTORY]]
    np.testing.assert_array_equal(np.array([p.effort for p in points]), torques)
    metric_msgs = [m for _, m in msgs[topics.METRICS]]
    names = list(metric_msgs[0].name)
    torque_columns = [names.index(f'torque_{j}') for j in JOINT_NAMES]
    np.testing.assert_array_equal(np.array([m.position for m in metric_msgs])[:, torque_columns],
                                  torques)


def test_export_carries_the_torques_and_dynamics_metrics(simulated, tmp_path):
    import csv

    from swing_arm_ros.bag.export import export_csv

    result = simulated[0]
    export_csv(result.bag_path, tmp_path / 'csv', [topics.JOINT_STATES, topics.METRICS])
    with open(tmp_path / 'csv' / 'joint_states.csv', newline='') as handle:
        states = list(csv.DictReader(handle))
    with open(tmp_path / 'csv' / 'swing__metrics.csv', newline='') as handle:
        metrics = list(csv.DictReader(handle))
    torques = result.swing.dynamics.torques
    assert [float(r['effort[q3_elbow_flexion]']) for r in states] == torques[:, 2].tolist()
    assert [float(r['position[torque_q3_elbow_flexion]']) for r in metrics] == (
        torques[:, 2].tolist())
    assert {'position[discomfort]', 'position[out_of_range_q5_wrist_flexion]',
            'position[shoulder_force_z]', 'position[total_energy]'} <= set(metrics[0])


def test_stamps_are_spaced_by_swing_time(simulated):
    _, msgs, _ = simulated
    for topic in topics.SAMPLE_TOPICS:
        stamps = np.array([cdr.stamp_ns(m) for _, m in msgs[topic]])
        log_times = np.array([t for t, _ in msgs[topic]])
        np.testing.assert_array_equal(stamps, log_times)
        np.testing.assert_allclose(np.diff(stamps), 3_500_000, atol=1)
    (_, end), = msgs[topics.END]
    assert end.data == 101
    (_, knots), = msgs[topics.KNOTS]
    assert len(knots.points) == 18
    np.testing.assert_allclose(np.rad2deg(knots.points[0].positions),
                               [40, -35, 20, -45, -40, -45], atol=1e-12)


@pytest.mark.slow
def test_cli_writes_a_bag_refuses_to_overwrite_and_prints_a_summary(tmp_path):
    bag = tmp_path / 'cli_bag'
    cmd = [sys.executable, '-m', 'swing_arm_ros.apps.cli', 'simulate', str(FOREHAND_CSV),
           '--bag', str(bag), '--sample-period', '0.001']
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert '/arm/poses' in run.stdout and '351' in run.stdout
    assert 'racket_centre' in run.stdout and '337.55' in run.stdout
    with Reader(bag) as reader:
        # six per-sample topics (with /tf), 36 marker arrays, knots, end, robot_description,
        # tf_static
        assert reader.message_count == 6 * 351 + 36 + 4
    again = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert again.returncode == 2
    assert again.stderr.strip() == (f'swing-arm: error: {bag} exists already; not overwriting '
                                    'it (choose a new --bag path)')
    bad_period = subprocess.run(cmd[:-1] + ['-1'], capture_output=True, text=True, check=False)
    assert bad_period.returncode == 2 and 'must be a positive number' in bad_period.stderr


def test_cli_rejects_a_bad_arm_file(tmp_path):
    arm = tmp_path / 'arm.yaml'
    arm.write_text('upper_arm_length: -1\n')
    run = subprocess.run([sys.executable, '-m', 'swing_arm_ros.apps.cli', 'simulate', '--arm',
                          str(arm), '--bag', str(tmp_path / 'b')], capture_output=True,
                         text=True, check=False)
    assert run.returncode == 2
    assert run.stderr.strip() == (f'swing-arm: error: {arm}: upper_arm_length must be '
                                  'positive, got -1')

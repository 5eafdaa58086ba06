"""Bags as first-class files: the shipped sample bag, writer formats, swing-arm info and export.

No ROS processes here but one (the graph_offers fixture, for the sample's QoS): rosbags, the
``mcap`` library with ``mcap-ros2-support`` (the schema path Foxglove takes) and the command
line as a user runs it.
"""

from __future__ import annotations

import csv
import re
import shutil
import sqlite3
import subprocess
import sys

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from bag_checks import assert_bag_offers_what_the_graph_showed
from conftest import REPO, damaged_sample_bag, truncated_sample_bag
from swing_arm_ros.bag.export import csv_file_name, export_csv, flatten_message
from swing_arm_ros.bag.info import bag_info, format_bag_info
from swing_arm_ros.bag.reader import (BagPlayback, read_messages, read_recorded_swing,
                                      resolve_bag_path)
from swing_arm_ros.bag.writer import SwingBagWriter
from swing_arm_ros.errors import BagError
from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.model.arm.kinematics import JOINT_NAMES, arm_kinematics

SAMPLE = REPO / 'bags' / 'sample_forehand'
SAMPLE_MCAP = SAMPLE / 'sample_forehand_0.mcap'
SWING_ARM = [sys.executable, '-m', 'swing_arm_ros.apps.cli']
#: How to bring the sample up to date when the pipeline's topics or model change on purpose.
RERECORD = ('re-record the sample: rm -r bags/sample_forehand && test/isolated.sh '
            '.venv/bin/swing-arm pipeline --bag bags/sample_forehand')
#: Per-sample topics of a forehand sampled every 0.0035 s: 101 messages each.
SAMPLES = 101

#: What Jazzy's rosbag2_storage parser (yaml.hpp, qos.cpp) reads from a version 9 bag.
REQUIRED_BAG_KEYS = {'version', 'storage_identifier', 'duration', 'starting_time',
                     'message_count', 'topics_with_message_count', 'relative_file_paths',
                     'compression_format', 'compression_mode', 'files', 'custom_data',
                     'ros_distro'}
REQUIRED_TOPIC_KEYS = {'name', 'type', 'serialization_format', 'offered_qos_profiles',
                       'type_description_hash'}
REQUIRED_QOS_KEYS = {'history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
                     'liveliness', 'liveliness_lease_duration',
                     'avoid_ros_namespace_conventions'}
#: rmw's policy names (rmw_qos_*_policy_to_str), the words version 9 uses.
QOS_WORDS = {'history': {'system_default', 'keep_last', 'keep_all'},
             'reliability': {'system_default', 'reliable', 'best_effort', 'best_available'},
             'durability': {'system_default', 'transient_local', 'volatile', 'best_available'},
             'liveliness': {'system_default', 'automatic', 'manual_by_topic', 'best_available'}}


def _metadata(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


def _run(*args, timeout=60):
    """``swing-arm ARGS`` as a user runs it (a new process)."""
    return subprocess.run([*SWING_ARM, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, check=False, cwd=REPO)


def _main(capsys, *args):
    """``swing-arm ARGS`` in this process (the same code path, without the start-up cost)."""
    from swing_arm_ros.apps.cli import main

    capsys.readouterr()
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, out.out, out.err)


def _assert_one_line_error(run, path):
    assert run.returncode == 2, (run.stdout, run.stderr)
    assert 'Traceback' not in run.stderr, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('swing-arm: error: '), run.stderr
    assert str(path) in lines[0], lines[0]


# --------------------------------------------------------------------------- the sample bag


def test_sample_bag_is_as_small_and_complete_as_the_readme_says():
    files = sorted(p.name for p in SAMPLE.iterdir())
    assert files == ['metadata.yaml', 'sample_forehand_0.mcap']
    size = sum(p.stat().st_size for p in SAMPLE.iterdir())
    readme = ' '.join((REPO / 'README.md').read_text().split())
    stated = re.search(r'`bags/sample_forehand/` is a swing recorded by the live pipeline '
                       r'\((\d+) KiB, (\d+) messages[,;)]', readme)
    assert stated, 'README.md no longer states the sample bag\'s size and message count'
    assert round(size / 1024) == int(stated.group(1)), f'the sample bag is {size} bytes'
    assert _metadata(SAMPLE)['message_count'] == int(stated.group(2))
    counts = {t: len(m) for t, m in read_messages(SAMPLE).items()}
    assert set(counts) == {spec.name for spec in topics.TOPICS}, RERECORD
    for spec in topics.TOPICS:
        if spec.per_sample:
            assert counts[spec.name] == SAMPLES, spec.name
        else:
            assert counts[spec.name] >= 1, spec.name
    assert counts[topics.KNOTS] == counts[topics.END] == 1


def test_sample_metadata_holds_what_jazzy_rosbag2_requires():
    meta = _metadata(SAMPLE)
    assert REQUIRED_BAG_KEYS <= meta.keys()
    assert meta['version'] == 9
    assert meta['ros_distro'] == 'jazzy'
    assert meta['storage_identifier'] == 'mcap'
    assert meta['relative_file_paths'] == ['sample_forehand_0.mcap']
    assert isinstance(meta['custom_data'], dict)  # a map, as yaml-cpp decodes it
    assert all(isinstance(v, str) for v in meta['custom_data'].values())
    assert meta['compression_mode'] == '' and meta['compression_format'] == ''
    (file_info,) = meta['files']
    assert file_info['path'] == 'sample_forehand_0.mcap'
    assert file_info['message_count'] == meta['message_count']
    assert isinstance(meta['duration']['nanoseconds'], int)
    assert isinstance(meta['starting_time']['nanoseconds_since_epoch'], int)
    listed = meta['topics_with_message_count']
    assert sum(t['message_count'] for t in listed) == meta['message_count']
    assert {t['topic_metadata']['name'] for t in listed} == {s.name for s in topics.TOPICS}, \
        RERECORD
    for entry in listed:
        topic = entry['topic_metadata']
        assert REQUIRED_TOPIC_KEYS <= topic.keys(), topic['name']
        spec = topics.TOPIC_BY_NAME[topic['name']]
        assert topic['type'] == spec.msgtype and topic['serialization_format'] == 'cdr'
        assert re.fullmatch(r'RIHS01_[0-9a-f]{64}', topic['type_description_hash'])
        assert topic['type_description_hash'] == cdr.TYPESTORE.hash_rihs01(spec.msgtype)
        (qos,) = topic['offered_qos_profiles']  # v9: a YAML list of full profiles, no string
        assert isinstance(qos, dict) and set(qos) == REQUIRED_QOS_KEYS, topic['name']
        for policy, words in QOS_WORDS.items():
            assert qos[policy] in words, (topic['name'], policy, qos[policy])
        for duration in ('deadline', 'lifespan', 'liveliness_lease_duration'):
            assert set(qos[duration]) == {'sec', 'nsec'}
        assert qos['reliability'] == 'reliable' and qos['depth'] == spec.depth
        assert qos['durability'] == ('transient_local' if spec.latched else 'volatile')


@pytest.mark.ros
def test_sample_offers_what_the_live_publishers_offer(graph_offers):
    """The shipped bag's types, type hashes and QoS are what the three nodes' publishers
    show in the ROS graph (this test starts them), as ros2 bag record would have found."""
    assert_bag_offers_what_the_graph_showed(SAMPLE, graph_offers)


def test_sample_decodes_with_rosbags():
    with Reader(SAMPLE) as reader:
        assert reader.message_count == _metadata(SAMPLE)['message_count']
        counts = {}
        for conn, _, raw in reader.messages():
            message = cdr.TYPESTORE.deserialize_cdr(raw, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.topic == topics.POSES:
                assert len(message.poses) == 4 and message.header.frame_id == 'world'
        assert counts == {c.topic: c.msgcount for c in reader.connections}


def test_sample_decodes_with_mcap_and_mcap_ros2_support():
    """Independently of rosbags: the MCAP library reads the file and decodes every message
    from the schemas the file carries (ros2msg text), as Foxglove does."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    by_topic: dict[str, list] = {}
    with open(SAMPLE_MCAP, 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        for channel in summary.channels.values():
            offered = yaml.safe_load(channel.metadata['offered_qos_profiles'])
            spec = topics.TOPIC_BY_NAME[channel.topic]
            assert offered[0]['durability'] == ('transient_local' if spec.latched
                                                else 'volatile')
        for schema, channel, _, decoded in reader.iter_decoded_messages():
            assert schema.name == topics.TOPIC_BY_NAME[channel.topic].msgtype
            by_topic.setdefault(channel.topic, []).append(decoded)
        (record,) = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
    embedded = yaml.safe_load(record.metadata['serialized_metadata'])
    assert embedded['version'] == 9 and embedded['ros_distro'] == 'jazzy'
    assert summary.statistics.message_count == _metadata(SAMPLE)['message_count']
    assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {'zstd'}
    assert all(c.compressed_size < c.uncompressed_size for c in summary.chunk_indexes)

    ours = read_messages(SAMPLE)
    assert {t: len(m) for t, m in by_topic.items()} == {t: len(m) for t, m in ours.items()}
    got = np.array([[[p.position.x, p.position.y, p.position.z] for p in m.poses]
                    for m in by_topic[topics.POSES]])
    want = np.array([cdr.pose_positions(m) for _, m in ours[topics.POSES]])
    np.testing.assert_array_equal(got, want)
    metric = by_topic[topics.METRICS][0]
    assert list(metric.name) == list(ours[topics.METRICS][0][1].name)
    np.testing.assert_array_equal(metric.position, ours[topics.METRICS][0][1].position)
    assert list(by_topic[topics.JOINT_STATES][0].name) == list(JOINT_NAMES)
    assert by_topic[topics.END][0].data == SAMPLES
    assert len(by_topic[topics.KNOTS][0].points) == 18


def test_sample_holds_the_models_numbers(arm):
    """The sample is current: its poses are the chain (eqs. 1-4) of its own joint states
    (if the model changes on purpose, see RERECORD)."""
    msgs = read_messages(SAMPLE, [topics.JOINT_STATES, topics.POSES])
    states = {cdr.stamp_ns(m): m for _, m in msgs[topics.JOINT_STATES]}
    poses = {cdr.stamp_ns(m): m for _, m in msgs[topics.POSES]}
    stamps = sorted(states)
    assert sorted(poses) == stamps
    q = np.array([states[s].position for s in stamps])
    np.testing.assert_allclose(np.array([cdr.pose_positions(poses[s]) for s in stamps]),
                               arm_kinematics(q, arm).positions, rtol=0, atol=1e-9,
                               err_msg=RERECORD)
    swing = read_recorded_swing(SAMPLE)
    assert len(swing.times) == SAMPLES
    assert swing.counts[topics.POSES] == SAMPLES


# --------------------------------------------------------------------------- writer formats


def _write_small(path, **options):
    with SwingBagWriter(path, **options) as bag:
        bag.write(topics.KNOTS, 1_000, cdr.knots(
            1_000, np.array([0.0, 1.0]), np.zeros((2, 6)), np.zeros((2, 6)), np.zeros((2, 6))))
        for i in range(5):
            stamp = 2_000 + i * 1_000_000
            bag.write(topics.JOINT_STATES, stamp, cdr.joint_state(
                stamp, np.full(6, 0.1 * i), np.zeros(6)))
        bag.write(topics.END, 10_000_000, cdr.end_of_swing(5))
    return bag


@pytest.mark.parametrize('storage, version', [('mcap', 9), ('mcap', 8), ('sqlite3', 9),
                                              ('sqlite3', 8)])
def test_writer_formats_read_back_with_the_real_distro(tmp_path, storage, version):
    path = tmp_path / 'bag'
    _write_small(path, storage=storage, version=version)
    meta = _metadata(path)
    assert meta['version'] == version and meta['storage_identifier'] == storage
    assert meta['ros_distro'] == 'jazzy'
    assert meta['custom_data']['recorded_by'].startswith('swing_arm_ros ')
    (qos_entry,) = [t['topic_metadata']['offered_qos_profiles']
                    for t in meta['topics_with_message_count']
                    if t['topic_metadata']['name'] == topics.KNOTS]
    if version == 8:  # a YAML string inside YAML, integer enums (Iron)
        assert isinstance(qos_entry, str)
        assert yaml.safe_load(qos_entry)[0]['durability'] == 1  # transient local
    else:
        assert qos_entry[0]['durability'] == 'transient_local'
    counts = {t: len(m) for t, m in read_messages(path).items()}
    assert counts[topics.JOINT_STATES] == 5 and counts[topics.END] == 1
    storage_file = path / f'bag.{"mcap" if storage == "mcap" else "db3"}'
    if storage == 'sqlite3':
        with sqlite3.connect(storage_file) as db:
            assert db.execute('SELECT ros_distro FROM schema').fetchall() == [('jazzy',)]
            (embedded,) = db.execute('SELECT metadata FROM metadata').fetchone()
    else:
        from mcap.reader import make_reader
        with open(storage_file, 'rb') as stream:
            (record,) = make_reader(stream).iter_metadata()
            embedded = record.metadata['serialized_metadata']
    assert yaml.safe_load(embedded)['ros_distro'] == 'jazzy'
    assert yaml.safe_load(embedded)['version'] == version


def test_bag_format_options_for_commands_that_write_bags(tmp_path):
    import argparse

    from swing_arm_ros.bag.writer import add_bag_format_arguments, bag_format_options

    parser = argparse.ArgumentParser()
    add_bag_format_arguments(parser)
    assert bag_format_options(parser.parse_args([])) == {
        'storage': 'mcap', 'version': 9, 'compression': 'zstd'}
    options = bag_format_options(parser.parse_args(['--storage', 'sqlite3', '--bag-version',
                                                    '8']))
    _write_small(tmp_path / 'bag', **options)
    assert _metadata(tmp_path / 'bag')['storage_identifier'] == 'sqlite3'


def test_writer_refuses_unknown_formats(tmp_path):
    with pytest.raises(BagError, match='storage'):
        SwingBagWriter(tmp_path / 'a', storage='rosbag1')
    with pytest.raises(BagError, match='version'):
        SwingBagWriter(tmp_path / 'b', version=5)
    with pytest.raises(BagError, match='compression'):
        SwingBagWriter(tmp_path / 'c', compression='lzma')
    assert not any(tmp_path.iterdir())


# --------------------------------------------------------------------------- info


def test_info_shows_what_ros2_bag_info_shows_and_the_swing():
    info = bag_info(SAMPLE)
    assert info.storage == 'mcap' and info.version == 9 and info.ros_distro == 'jazzy'
    meta = _metadata(SAMPLE)
    assert info.message_count == meta['message_count']
    assert info.start_ns == meta['starting_time']['nanoseconds_since_epoch']
    assert info.duration_ns == meta['duration']['nanoseconds']
    by_name = {t.name: t for t in info.topics}
    assert by_name[topics.POSES].count == SAMPLES
    assert by_name[topics.KNOTS].latched and not by_name[topics.POSES].latched
    text = '\n'.join(format_bag_info(info))
    assert 'Storage id:        mcap' in text and 'ROS Distro:        jazzy' in text
    assert ('Topic: /arm/poses | Type: geometry_msgs/msg/PoseArray | Count: 101 | '
            'Serialization Format: cdr') in text
    assert 'QoS: reliable, transient_local, keep_last 1 (latched)' in text
    assert 'QoS: reliable, volatile, keep_last 1000' in text
    assert 'racket_centre    56.97 m/s at 0.2555 s' in text
    assert 'segmental_mass        5.891 ->    15.050' in text


def _split_work(times, power):
    """(positive, negative) work of a power linear between samples: each interval's
    trapezoid, split at the zero where the power changes sign (written here)."""
    positive = negative = 0.0
    for t0, t1, p0, p1 in zip(times[:-1], times[1:], power[:-1], power[1:]):
        dt = t1 - t0
        if p0 * p1 < 0:
            share = abs(p0) / (abs(p0) + abs(p1))
            parts = (p0 * share * dt / 2, p1 * (1 - share) * dt / 2)
        else:
            parts = ((p0 + p1) / 2 * dt,)
        positive += sum(v for v in parts if v > 0)
        negative += sum(v for v in parts if v < 0)
    return positive, negative


TORQUE_LINE = re.compile(r'^\s*(q\w+)\s+([\d.]+) N m at ([\d.]+) s\s+([+-][\d.]+) /\s+'
                         r'([+-][\d.]+) J\s+effort\s+(\S+) N\^2 m\^2 s$')


def test_info_prints_the_sample_bags_own_torques_loads_and_ranges():
    """The torque lines `swing-arm info` prints for the sample bag against Pinocchio's RNEA on
    the shipped URDF, fed the bag's own joint samples (read with rosbags): peak |tau| and
    when, the work done each way and the effort, each to the digits printed."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from urdf_peer import rnea_torques

    with AnyReader([SAMPLE], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        connections = [c for c in reader.connections if c.topic == topics.JOINT_TRAJECTORY]
        points = [reader.deserialize(raw, c.msgtype).points[0]
                  for c, _, raw in reader.messages(connections=connections)]
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in points])
    q, qd, qdd = (np.array([getattr(p, name) for p in points])
                  for name in ('positions', 'velocities', 'accelerations'))
    tau = rnea_torques(q, qd, qdd)
    text = '\n'.join(format_bag_info(bag_info(SAMPLE)))
    printed = {m.group(1): m for m in map(TORQUE_LINE.match, text.splitlines()) if m}
    assert sorted(printed) == sorted(JOINT_NAMES)
    for k, joint in enumerate(JOINT_NAMES):
        line = printed[joint]
        peak = int(np.argmax(np.abs(tau[:, k])))
        positive, negative = _split_work(times, tau[:, k] * qd[:, k])
        assert float(line.group(2)) == pytest.approx(abs(tau[peak, k]), abs=0.05 + 1e-9), joint
        assert float(line.group(3)) == pytest.approx(times[peak], abs=5e-5 + 1e-12), joint
        assert float(line.group(4)) == pytest.approx(positive, abs=0.05 + 1e-9), joint
        assert float(line.group(5)) == pytest.approx(negative, abs=0.05 + 1e-9), joint
        assert float(line.group(6)) == pytest.approx(np.trapezoid(tau[:, k] ** 2, times),
                                                     rel=5e-4), joint
    assert 'shoulder load (trunk on arm): peak force' in text
    assert 'q5_wrist_flexion    0.0840 .. 0.1785 s (28 samples' in text


def test_info_command(tmp_path):
    run = _run('info', SAMPLE)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith('Files:             sample_forehand_0.mcap\n')
    assert 'Duration:' in run.stdout and 'Start:' in run.stdout and 'End:' in run.stdout
    # A bag without the swing topics still gets its info, and says why there is no summary.
    other = tmp_path / 'states_only'
    with SwingBagWriter(other, topics=(topics.TOPIC_BY_NAME[topics.JOINT_STATES],)) as bag:
        bag.write(topics.JOINT_STATES, 5, cdr.joint_state(5, np.zeros(6), np.zeros(6)))
    run = _run('info', other)
    assert run.returncode == 0, run.stderr
    assert 'Swing: no summary (holds no complete sample' in run.stdout


def test_corrupt_truncated_and_foreign_bags_give_one_line_errors(tmp_path, capsys):
    truncated = truncated_sample_bag(tmp_path)
    damaged = damaged_sample_bag(tmp_path)
    bad_yaml = tmp_path / 'bad_yaml'
    shutil.copytree(SAMPLE, bad_yaml)
    (bad_yaml / 'metadata.yaml').write_text('rosbag2_bagfile_information: [\n')
    missing_key = tmp_path / 'missing_key'
    shutil.copytree(SAMPLE, missing_key)
    meta = yaml.safe_load((missing_key / 'metadata.yaml').read_text())
    del meta['rosbag2_bagfile_information']['topics_with_message_count']
    (missing_key / 'metadata.yaml').write_text(yaml.safe_dump(meta))
    not_a_bag = tmp_path / 'empty_dir'
    not_a_bag.mkdir()
    for bag in (truncated, damaged, bad_yaml, missing_key, not_a_bag, tmp_path / 'nowhere'):
        _assert_one_line_error(_main(capsys, 'info', bag), bag)
    _assert_one_line_error(_main(capsys, 'export', truncated, '--csv', tmp_path / 'c'), truncated)
    _assert_one_line_error(_main(capsys, 'export', damaged, '--csv', tmp_path / 'c2'), damaged)
    _assert_one_line_error(_main(capsys, 'play', truncated), truncated)
    _assert_one_line_error(_run('info', damaged), damaged)  # and as a new process


def test_bag_paths_resolve_like_ros2_bag(tmp_path):
    assert resolve_bag_path(SAMPLE / 'metadata.yaml') == SAMPLE
    assert resolve_bag_path(SAMPLE_MCAP) == SAMPLE
    lone = tmp_path / 'lone'
    lone.mkdir()
    shutil.copy(SAMPLE_MCAP, lone / 'x.mcap')  # a recording that lost its metadata.yaml
    assert resolve_bag_path(lone) == lone / 'x.mcap'
    info = bag_info(lone)
    assert info.storage == 'mcap' and info.message_count == _metadata(SAMPLE)['message_count']
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        resolve_bag_path(REPO / 'README.md')


# --------------------------------------------------------------------------- export


def test_flatten_names_columns_by_joint_and_field():
    state = cdr.decode(topics.JOINT_STATES, cdr.joint_state(
        1_500_000_001, np.arange(6) * 0.1, np.arange(6) * -1.0))
    flat = flatten_message(state)
    assert flat['header.stamp.sec'] == '1' and flat['header.stamp.nanosec'] == '500000001'
    assert flat['position[q3_elbow_flexion]'] == repr(0.2)
    assert flat['velocity[q6_wrist_deviation]'] == '-5.0'
    assert not any(key.startswith('name') or key.startswith('effort') for key in flat)
    poses = cdr.decode(topics.POSES, cdr.pose_array(
        7, np.arange(12.0).reshape(4, 3), np.tile([0.0, 0.0, 0.0, 1.0], (4, 1))))
    flat = flatten_message(poses)
    assert flat['header.frame_id'] == 'world' and flat['poses[3].position.z'] == '11.0'
    assert flat['poses[0].orientation.w'] == '1.0'
    assert csv_file_name('/swing/joint_trajectory') == 'swing__joint_trajectory.csv'
    assert csv_file_name('/joint_states') == 'joint_states.csv'


def test_export_every_topic_to_csv_with_named_columns(tmp_path):
    result = export_csv(SAMPLE, tmp_path / 'csv')
    assert {t.topic for t in result.topics} == {s.name for s in topics.TOPICS}
    assert not result.skipped
    decoded = read_messages(SAMPLE)
    for exported in result.topics:
        assert exported.path.name == csv_file_name(exported.topic)
        assert exported.rows == len(decoded[exported.topic])
    with open(tmp_path / 'csv' / 'swing__metrics.csv', newline='') as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == SAMPLES
    metrics = [m for _, m in decoded[topics.METRICS]]
    assert [float(r['position[stress_segmental_mass]']) for r in rows] == [
        float(m.position[0]) for m in metrics]  # every digit kept
    assert rows[0]['bag_time_s'].count('.') == 1
    assert [int(r['log_time_ns']) for r in rows] == [t for t, _ in decoded[topics.METRICS]]
    with open(tmp_path / 'csv' / 'swing__joint_trajectory.csv', newline='') as handle:
        header = next(csv.reader(handle))
    assert header[:2] == ['log_time_ns', 'bag_time_s']
    assert 'points[0].accelerations[q1_shoulder_about_x]' in header
    assert 'points[0].time_from_start.nanosec' in header


def test_export_command_and_topic_selection(tmp_path, capsys):
    run = _main(capsys, 'export', SAMPLE, '--csv', tmp_path / 'out', '--topics', topics.END,
                topics.POSES)
    assert run.returncode == 0, run.stderr
    assert sorted(p.name for p in (tmp_path / 'out').iterdir()) == ['arm__poses.csv',
                                                                    'swing__end.csv']
    ((logged, _),) = read_messages(SAMPLE, [topics.END])[topics.END]
    header, row = (tmp_path / 'out' / 'swing__end.csv').read_text().splitlines()
    assert header == 'log_time_ns,bag_time_s,data'
    seconds = (logged - _metadata(SAMPLE)['starting_time']['nanoseconds_since_epoch']) / 1e9
    assert row.split(',')[0] == str(logged) and row.split(',')[2] == str(SAMPLES)
    assert float(row.split(',')[1]) == pytest.approx(seconds, abs=1e-9)
    run = _main(capsys, 'export', SAMPLE, '--csv', tmp_path / 'out2', '--topics', '/no/such')
    _assert_one_line_error(run, SAMPLE)


def test_a_bag_of_foreign_messages_is_read_with_its_own_definitions(tmp_path):
    """A bag made elsewhere (as by ros2 bag record) with a message type Jazzy lacks: its
    definition travels in the bag, so info, export and the player's schedule all work."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    definition = 'float64 speed\nstring label\nint32[] counts\n'
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(definition, 'racket_msgs/msg/Hit'))
    hit = store.types['racket_msgs/msg/Hit']
    path = tmp_path / 'foreign'
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.SQLITE3)
    with writer:
        conn = writer.add_connection('/racket/hit', 'racket_msgs/msg/Hit', typestore=store)
        for i in range(3):
            writer.write(conn, 1_000 + i * 10_000_000, bytes(store.serialize_cdr(
                hit(speed=50.0 + i, label=f'hit {i}', counts=np.array([i, i + 1], np.int32)),
                'racket_msgs/msg/Hit')))
    info = bag_info(path)
    assert info.storage == 'sqlite3' and info.topics[0].msgtype == 'racket_msgs/msg/Hit'
    assert 'no summary' in '\n'.join(format_bag_info(info))
    result = export_csv(path, tmp_path / 'csv')
    with open(result.topics[0].path, newline='') as handle:
        rows = list(csv.DictReader(handle))
    assert [r['speed'] for r in rows] == ['50.0', '51.0', '52.0']
    assert rows[2]['label'] == 'hit 2' and rows[2]['counts[1]'] == '3'
    playback = BagPlayback(path, rate=2.0)
    offsets = [e.offset_s for e in playback.events()]
    assert offsets == pytest.approx([0.0, 0.005, 0.010], abs=1e-12)


def test_writer_paths_refused_and_named(tmp_path):
    from swing_arm_ros.bag.writer import timestamped_bag_path

    blocker = tmp_path / 'a_file'
    blocker.write_text('x')
    with pytest.raises(BagError, match=f'cannot create the bag directory {blocker / "sub"}'):
        SwingBagWriter(blocker / 'sub' / 'bag')
    path = timestamped_bag_path(tmp_path / 'bags', prefix='swing')
    assert path.parent == tmp_path / 'bags'
    assert re.fullmatch(r'swing_\d{8}_\d{6}_\d{6}', path.name)
    assert not path.exists()


def test_playback_refuses_a_negative_offset_and_an_empty_bag(tmp_path):
    with pytest.raises(BagError, match='start offset must be >= 0 s, got -1'):
        BagPlayback(SAMPLE, start_offset=-1.0)
    empty = tmp_path / 'empty'
    with SwingBagWriter(empty):
        pass
    with pytest.raises(BagError, match=f'{empty}: the bag holds no messages'):
        BagPlayback(empty)
    nothing = tmp_path / 'nothing_here'
    nothing.mkdir()
    (nothing / 'notes.txt').write_text('no bag')
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        resolve_bag_path(nothing)
    with pytest.raises(BagError, match='/dev/null: not a rosbag2 bag'):
        resolve_bag_path('/dev/null')  # neither a file nor a directory

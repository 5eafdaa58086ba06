"""The bag writer's cheaper per-message write and metadata (bag/mcap_storage.py) write what
rosbags writes, byte for byte, and refuse what rosbags refuses."""

from __future__ import annotations

import random
import re
import threading

import pytest
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from swing_arm_ros.bag.mcap_storage import BagWriter
from swing_arm_ros.bag.writer import offered_qos
from swing_arm_ros.messages import topics
from swing_arm_ros.messages.cdr import TYPESTORE

_TOPICS = (topics.JOINT_STATES, topics.JOINT_TRAJECTORY, topics.POSES, topics.METRICS,
           topics.TF)


def _type(name: str) -> str:
    return topics.TOPIC_BY_NAME[name].msgtype


def _write_bag(writer_class: type[Writer], path, storage: StoragePlugin,
               compression: CompressionMode, seed: int) -> list[tuple[str, int, bytes]]:
    """Messages of varied sizes on five topics (two of one type), timestamps partly out of
    order, bytes and memoryviews, enough to fill several 1 MiB chunks; returns them."""
    rng = random.Random(seed)
    writer = writer_class(path, version=9, storage_plugin=storage)
    if compression != CompressionMode.NONE:
        writer.set_compression(compression, CompressionFormat.ZSTD)
    # what the metadata holds beyond counts and times: QoS profiles, custom data, one value
    # past 80 columns, characters outside ASCII
    writer.set_custom_data('recorded_by', 'swing_arm_ros (test)')
    writer.set_custom_data('note', ' '.join(['a long custom value'] * 8) + ' (Zürich, 5 µs)')
    written = []
    with writer:
        connections = [writer.add_connection(name, _type(name), typestore=TYPESTORE,
                                             offered_qos_profiles=[offered_qos(
                                                 topics.TOPIC_BY_NAME[name])])
                       for name in _TOPICS]
        connections.append(writer.add_connection('/other/joint_states',
                                                 _type(topics.JOINT_STATES),
                                                 typestore=TYPESTORE))
        stamp = 1_700_000_000_000_000_000
        for n in range(15000):
            connection = rng.choice(connections)
            stamp += rng.randrange(0, 1_000_000)
            at = stamp - rng.randrange(0, 50_000_000) if n % 7 == 0 else stamp
            data = rng.randbytes(rng.randrange(0, 400))
            writer.write(connection, at, memoryview(data) if n % 3 == 0 else data)
            written.append((connection.topic, at, data))
    return written


@pytest.mark.parametrize('compression', [CompressionMode.STORAGE, CompressionMode.NONE])
def test_mcap_files_equal_rosbags_own_byte_for_byte(tmp_path, compression):
    ours, theirs = tmp_path / 'ours' / 'bag', tmp_path / 'theirs' / 'bag'
    written = _write_bag(BagWriter, ours, StoragePlugin.MCAP, compression, seed=3)
    _write_bag(Writer, theirs, StoragePlugin.MCAP, compression, seed=3)
    ours_file, theirs_file = (p / 'bag.mcap' for p in (ours, theirs))
    if compression == CompressionMode.NONE:
        assert ours_file.stat().st_size > 3 * 2**20  # chunks of 1 MiB: several closed
    assert ours_file.read_bytes() == theirs_file.read_bytes()
    assert (ours / 'metadata.yaml').read_text() == (theirs / 'metadata.yaml').read_text()
    with Reader(ours) as reader:
        read = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert sorted(read, key=lambda m: m[1]) == sorted(written, key=lambda m: m[1])


def test_sqlite3_bags_read_back_the_same(tmp_path):
    ours, theirs = tmp_path / 'ours' / 'bag', tmp_path / 'theirs' / 'bag'
    written = _write_bag(BagWriter, ours, StoragePlugin.SQLITE3, CompressionMode.NONE, seed=5)
    _write_bag(Writer, theirs, StoragePlugin.SQLITE3, CompressionMode.NONE, seed=5)
    assert (ours / 'metadata.yaml').read_text() == (theirs / 'metadata.yaml').read_text()
    with Reader(ours) as reader:
        read = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
    assert read == sorted(written, key=lambda m: m[1])


def test_message_compression_is_rosbags_own(tmp_path):
    ours, theirs = tmp_path / 'ours' / 'bag', tmp_path / 'theirs' / 'bag'
    _write_bag(BagWriter, ours, StoragePlugin.MCAP, CompressionMode.MESSAGE, seed=7)
    _write_bag(Writer, theirs, StoragePlugin.MCAP, CompressionMode.MESSAGE, seed=7)
    assert (ours / 'bag.mcap').read_bytes() == (theirs / 'bag.mcap').read_bytes()


def test_unknown_connections_and_a_closed_bag_are_refused(tmp_path):
    other = Writer(tmp_path / 'other', version=9, storage_plugin=StoragePlugin.MCAP)
    writer = BagWriter(tmp_path / 'bag', version=9, storage_plugin=StoragePlugin.MCAP)
    with other, writer:
        foreign = other.add_connection('/x', _type(topics.TF), typestore=TYPESTORE)
        foreign_second = other.add_connection('/y', _type(topics.TF), typestore=TYPESTORE)
        ours = writer.add_connection('/y', _type(topics.TF), typestore=TYPESTORE)
        writer.write(ours, 1, b'\0' * 8)
        with pytest.raises(WriterError, match='unknown connection'):
            writer.write(foreign_second, 2, b'\0' * 8)  # id 2: beyond our one connection
        with pytest.raises(WriterError, match='unknown connection'):
            writer.write(foreign, 3, b'\0' * 8)  # id 1, but another topic
    assert writer.counts == {1: 1}
    with pytest.raises(WriterError, match='not opened'):
        BagWriter(tmp_path / 'never', version=9).write(ours, 4, b'')


@pytest.mark.parametrize('version', [9, 8])
def test_connections_are_refused_as_rosbags_refuses_them(tmp_path, version):
    def refusals(writer_class, path):
        errors = []
        never = writer_class(path / 'never', version=version)
        writer = writer_class(path / 'bag', version=version, storage_plugin=StoragePlugin.MCAP)
        attempts = [
            lambda: never.add_connection('/x', _type(topics.TF), typestore=TYPESTORE),
            lambda: writer.add_connection('/x', _type(topics.TF)),  # no definition
            lambda: writer.add_connection('/x', _type(topics.TF), typestore=TYPESTORE),
        ]
        with writer:
            writer.add_connection('/x', _type(topics.TF), typestore=TYPESTORE)
            for attempt in attempts:
                with pytest.raises(WriterError) as error:
                    attempt()
                errors.append(str(error.value))
        return errors

    def same(errors):  # the connection's repr names its writer's class and address
        return [re.sub(r'<[\w.]+ object at 0x[0-9a-f]+>', '<writer>', e) for e in errors]

    ours, theirs = refusals(BagWriter, tmp_path / 'ours'), refusals(Writer, tmp_path / 'theirs')
    assert same(ours) == same(theirs)
    assert 'not opened' in ours[0] and 'message definition' in ours[1]
    assert 'only be added once' in ours[2]


def test_a_failed_chunk_write_is_raised_and_the_chunk_thread_ends(tmp_path):
    writer = BagWriter(tmp_path / 'bag', version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connection = writer.add_connection('/x', _type(topics.TF), typestore=TYPESTORE)
    writer.storage.bio.close()  # the file is gone from under the storage (as a dead disk)
    try:
        for n in range(20_000):  # several 1 MiB chunks: the first one's write fails ...
            writer.write(connection, n, b'\0' * 200)
    except ValueError as exc:  # ... and a later chunk's write says so, if it was done by then
        assert 'closed file' in str(exc)
    with pytest.raises(ValueError, match='closed file'):
        writer.close()  # close says so in any case, and ends the chunk thread
    assert not [t for t in threading.enumerate() if t.name.startswith('mcap_chunks')]

"""rosbags' MCAP storage and rosbag2 writer, cheaper per message and without the chunk stall
(the same bytes).

rosbags' ``McapWriter.write`` builds each message record in a BytesIO of its own from five
``int.to_bytes`` calls, and ``Writer.write`` looks the connection up in a list whose
dataclass entries it compares field by field: about 3 us a message, 6 messages a sample in
metrics_node (17 us of its budget). Here the record's 31-byte head is one ``struct`` pack
and the connection check is by id, about 1 us.

Every 1 MiB of messages rosbags closes the chunk in the ``write`` that filled it: zstd
compresses it and the chunk and its message indexes go to the file, 3-4 ms in the
recording callback every quarter second at 1 kHz. Here a full chunk is swapped for an empty
one and written by a thread of the storage's own, in order (zstd releases the GIL while it
compresses); ``close`` waits for them before it writes the summary, and a failed chunk
write (a full disk) is raised by the next chunk's ``write`` or by ``close``.

rosbags writes YAML through ruamel.yaml, whose Python representer is slow: each topic's
offered QoS when it is added (0.4 ms each, 11 topics in our recorder) and, in ``close``, the
bag's metadata twice (metadata.yaml, and the copy the MCAP file keeps; 5 ms each). A split
recording opens and closes a file a second, so that was some 15 ms of Python holding the GIL
every second of a live recording. Here the same text comes from PyYAML's libyaml dumper
(0.1 and 1.3 ms).

Everything else (schemas, channels, the summary) is rosbags' own code, and the file and
metadata.yaml are byte for byte what rosbags writes (test_mcap_storage checks it). Both
classes lean on rosbags' attributes, so requirements.txt pins rosbags; that test fails first
if a new version moves them.
"""


from __future__ import annotations

import struct
from collections import defaultdict
from concurrent.futures import Future, ThreadPoolExecutor, wait
from io import BytesIO
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import yaml
from rosbags.interfaces import (Connection, ConnectionExtRosbag2, MessageDefinition,
                                MessageDefinitionFormat, Qos)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.errors import WriterError
from rosbags.rosbag2.metadata import dump_qos_v8, dump_qos_v9
from rosbags.rosbag2.storage_mcap import McapWriter, PendingChunk

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: A message record's head: opcode 0x05, record length, channel id, sequence (0, as rosbags
#: writes it), log time, publish time (both the message's timestamp).
_MESSAGE_HEAD = struct.Struct('<BQHIQQ')
_HEAD_FIELDS = 2 + 4 + 8 + 8  # the record length counts what follows the length itself
#: rosbags starts a new chunk when the open one grows past this (``McapWriter.write``).
_CHUNK_BYTES = 2**20
#: libyaml's dumper, when PyYAML was built with it (its wheels are).
_DUMPER = getattr(yaml, 'CSafeDumper', None)


#: A chunk record's head, before the compression's name: opcode 0x06, record length, message
#: start and end time, uncompressed size, CRC (0, as rosbags writes it).
_CHUNK_HEAD = struct.Struct('<BQQQQI')


def _string(text: str) -> bytes:
    data = text.encode()
    return struct.pack('<I', len(data)) + data


class McapStorage(McapWriter):
    """rosbags' MCAP storage whose ``write`` packs the message record in one go and whose
    full chunks are compressed and written on a thread of its own."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        super().__init__(path, compression)
        self._chunk_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix='mcap_chunks')
        self._chunk_writes: list[Future] = []

    def close_chunk(self) -> None:
        """Hand the open chunk to the chunk thread and start an empty one."""
        self._raise_chunk_errors(wait_for_all=False)
        chunk = self.chunk
        self.chunk = PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
        self._chunk_writes.append(self._chunk_thread.submit(self._write_chunk, chunk))

    def _raise_chunk_errors(self, *, wait_for_all: bool) -> None:
        """Raise the first failed chunk write; forget the finished ones."""
        if wait_for_all:
            wait(self._chunk_writes)
        pending = []
        for write in self._chunk_writes:
            if write.done():
                write.result()
            else:
                pending.append(write)
        self._chunk_writes = pending

    def _write_chunk(self, chunk: PendingChunk) -> None:
        """rosbags' ``close_chunk`` of ``chunk``, the same bytes: the Chunk record, a Message
        Index record per channel, and the Chunk Index record kept for the summary."""
        data = chunk.bio.getvalue()
        compressed = self.compressor(data)
        name = _string(self.compression)
        bio = self.bio
        chunk_start = bio.tell()
        bio.write(_CHUNK_HEAD.pack(0x06, 8 + 8 + 8 + 4 + len(name) + 8 + len(compressed),
                                   chunk.message_start_time, chunk.message_end_time,
                                   len(data), 0))
        bio.write(name)
        bio.write(struct.pack('<Q', len(compressed)))
        bio.write(compressed)
        chunk_end = bio.tell()
        offsets = []
        for cid, messages in chunk.msgs.items():
            offsets.append((cid, bio.tell()))
            count = len(messages)
            bio.write(struct.pack(f'<BQHI{2 * count}Q', 0x07, 2 + 4 + 16 * count, cid,
                                  16 * count, *(v for message in messages for v in message)))
        index = BytesIO()
        index.write(struct.pack('<QQQQI', chunk.message_start_time, chunk.message_end_time,
                                chunk_start, chunk_end - chunk_start, 10 * len(offsets)))
        for cid, offset in offsets:
            index.write(struct.pack('<HQ', cid, offset))
        index.write(struct.pack('<Q', bio.tell() - chunk_end))
        index.write(name)
        index.write(struct.pack('<QQ', len(compressed), len(data)))
        self.chunks.append(index)

    def close(self, version: int, metadata: str) -> None:
        try:
            if self.chunk.bio.tell():
                self.close_chunk()
            self._raise_chunk_errors(wait_for_all=True)
        finally:
            self._chunk_thread.shutdown(wait=True)
        super().close(version, metadata)  # the chunk is empty: rosbags writes the summary

    def abort(self) -> None:
        self._chunk_thread.shutdown(wait=True)
        super().abort()

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        cid = connection.id
        if timestamp < self.message_start_time:
            self.message_start_time = timestamp
        if timestamp > self.message_end_time:
            self.message_end_time = timestamp
        self.channel_stats[cid] += 1
        chunk = self.chunk
        if timestamp < chunk.message_start_time:
            chunk.message_start_time = timestamp
        if timestamp > chunk.message_end_time:
            chunk.message_end_time = timestamp
        bio = chunk.bio
        chunk.msgs[cid].append((timestamp, bio.tell()))
        size = data.nbytes if isinstance(data, memoryview) else len(data)
        bio.write(_MESSAGE_HEAD.pack(0x05, _HEAD_FIELDS + size, cid, 0, timestamp, timestamp))
        bio.write(data)
        if bio.tell() > _CHUNK_BYTES:
            self.close_chunk()


class BagWriter(Writer):
    """rosbags' rosbag2 Writer on :class:`McapStorage`, checking connections by id."""

    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: McapStorage}

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        storage = self.storage
        if not storage:
            raise WriterError('Bag was not opened.')
        cid = connection.id
        known = self.connections[cid - 1] if 0 < cid <= len(self.connections) else None
        if known is not connection and known != connection:
            raise WriterError(f'Tried to write to unknown connection {connection!r}.')
        if self.compression_mode == CompressionMode.MESSAGE:  # each message compressed
            super().write(connection, timestamp, data)
            return
        storage.write(connection, timestamp, data)
        self.counts[cid] += 1
        if timestamp < self.min_timestamp:
            self.min_timestamp = timestamp
        if timestamp > self.max_timestamp:
            self.max_timestamp = timestamp

    def add_connection(self, topic: str, msgtype: str, *, typestore: Typestore | None = None,
                       msgdef: str | None = None, rihs01: str | None = None,
                       serialization_format: str = 'cdr',
                       offered_qos_profiles: Sequence[Qos] = ()) -> Connection:
        """rosbags' ``Writer.add_connection`` (0.11.9), with version 9's offered QoS profiles
        dumped by libyaml (the same text)."""
        if self.version < 9 or _DUMPER is None:  # version 8's QoS are a string of its own
            return super().add_connection(
                topic, msgtype, typestore=typestore, msgdef=msgdef, rihs01=rihs01,
                serialization_format=serialization_format,
                offered_qos_profiles=offered_qos_profiles)
        if not self.storage:
            raise WriterError('Bag was not opened.')
        if msgdef is None or rihs01 is None:
            if not typestore:
                raise WriterError('Cannot determine message definition. Use either the '
                                  'typestore or msgdef+rihs01 arguments.')
            msgdef, _ = typestore.generate_msgdef(msgtype, ros_version=2)
            rihs01 = typestore.hash_rihs01(msgtype)
        idl = msgdef.startswith('=' * 80 + '\nIDL: ')
        connection = Connection(
            id=len(self.connections) + 1, topic=topic, msgtype=msgtype,
            msgdef=MessageDefinition(
                MessageDefinitionFormat.IDL if idl else MessageDefinitionFormat.MSG, msgdef),
            digest=rihs01, msgcount=0,
            ext=ConnectionExtRosbag2(serialization_format=serialization_format,
                                     offered_qos_profiles=list(offered_qos_profiles)),
            owner=self)
        for known in self.connections:
            if (known.topic == connection.topic and known.msgtype == connection.msgtype
                    and known.ext == connection.ext):
                raise WriterError(f'Connection can only be added once: {connection!r}.')
        if msgtype not in self.added_types:
            self.storage.add_msgtype(connection)
            self.added_types.add(msgtype)
        self.storage.add_connection(connection,
                                    _dump(dump_qos_v9(list(offered_qos_profiles))).strip())
        self.connections.append(connection)
        self.counts[connection.id] = 0
        return connection

    def close(self) -> None:
        """rosbags' ``Writer.close`` (0.11.9): the storage's summary, then metadata.yaml, with
        the metadata dumped by libyaml (the same text as rosbags' ruamel.yaml, a quarter of
        the time). Whole-file compression, or a PyYAML without libyaml, is rosbags' own."""
        if self.compression_mode == CompressionMode.FILE or _DUMPER is None or not self.storage:
            super().close()
            return
        stored = self.compression_mode in {CompressionMode.NONE, CompressionMode.STORAGE}
        name = self.storage.path.name
        duration = max(0, self.max_timestamp - self.min_timestamp)
        start = self.min_timestamp
        count = sum(self.counts.values())
        dump_qos = dump_qos_v9 if self.version >= 9 else dump_qos_v8
        information = {
            'version': self.version,
            'storage_identifier': self.storage_plugin.name.lower(),
            'relative_file_paths': [name],
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [
                {'topic_metadata': {
                    'name': x.topic,
                    'type': x.msgtype,
                    'serialization_format': x.ext.serialization_format,
                    'offered_qos_profiles': dump_qos(x.ext.offered_qos_profiles),
                    'type_description_hash': x.digest},
                 'message_count': self.counts[x.id]}
                for x in self.connections if isinstance(x.ext, ConnectionExtRosbag2)],
            'compression_format': '' if stored else self.compression_format,
            'compression_mode': '' if stored else self.compression_mode.name.lower(),
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': count}],
            'custom_data': self.custom_data or None,
            'ros_distro': 'rosbags',
        }
        text = _dump({'rosbag2_bagfile_information': information})
        self.storage.close(self.version, _dump(information).strip())
        self.storage = None
        staged = self.metapath.with_suffix('.yaml.tmp')
        staged.write_text(text, 'utf8')
        staged.replace(self.metapath)


def _dump(data: dict) -> str:
    """YAML as rosbags' ruamel.yaml writes it (``typ='safe'``, block style): sorted keys,
    sequences not indented, 80 columns, characters as they are."""
    return yaml.dump(data, Dumper=_DUMPER, default_flow_style=False, allow_unicode=True)

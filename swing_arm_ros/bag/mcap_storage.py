"""rosbags' MCAP storage and rosbag2 writer with a cheaper per-message write (same bytes).

rosbags' ``McapWriter.write`` builds each message record in a BytesIO of its own from five
``int.to_bytes`` calls, and ``Writer.write`` looks the connection up in a list whose
dataclass entries it compares field by field: about 3 us a message, 6 messages a sample in
metrics_node (17 us of its budget). Here the record's 31-byte head is one ``struct`` pack
and the connection check is by id, about 1 us. Everything else (schemas, channels, chunks,
their compression and indexes, the summary, metadata.yaml) is rosbags' own code; the file
is byte for byte what rosbags writes (test_bag_writer checks it).

Both classes lean on rosbags' storage attributes, so requirements.txt pins rosbags; the
byte-for-byte test fails first if a new version moves them.
"""

from __future__ import annotations

import struct

from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionMode
from rosbags.rosbag2.errors import WriterError
from rosbags.rosbag2.storage_mcap import McapWriter

#: A message record's head: opcode 0x05, record length, channel id, sequence (0, as rosbags
#: writes it), log time, publish time (both the message's timestamp).
_MESSAGE_HEAD = struct.Struct('<BQHIQQ')
_HEAD_FIELDS = 2 + 4 + 8 + 8  # the record length counts what follows the length itself
#: rosbags starts a new chunk when the open one grows past this (``McapWriter.write``).
_CHUNK_BYTES = 2**20


class McapStorage(McapWriter):
    """rosbags' MCAP storage whose ``write`` packs the message record in one go."""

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

"""Writing the pipeline's topics to a rosbag2 bag (MCAP storage, metadata version 9).

:class:`SwingBagWriter` is a context manager over rosbags' Writer that registers the
pipeline's topics with their offered QoS, writes CDR bytes as they are, counts them, and
always closes the bag (a rosbags bag that is not closed has no metadata.yaml and is lost).
"""

from __future__ import annotations

import datetime as _dt
import os
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.errors import WriterError

from .errors import BagError
from .messages import TYPESTORE
from .topics import TOPICS, TopicSpec

#: rmw's "infinite" duration, as ``ros2 bag record`` writes it for default QoS durations.
_INFINITE = QosTime(sec=9223372036, nsec=854775807)

#: Where bags go unless told otherwise (created on demand).
DEFAULT_BAG_ROOT = Path('bags')


def offered_qos(spec: TopicSpec) -> Qos:
    """The QoS a topic's publisher offers, as rosbag2 metadata records it."""
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=spec.depth,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL if spec.latched else QosDurability.VOLATILE,
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


def timestamped_bag_path(root: Path | str = DEFAULT_BAG_ROOT, prefix: str = 'swing') -> Path:
    """A new directory name under ``root``: ``<prefix>_YYYYmmdd_HHMMSS_ffffff``."""
    now = _dt.datetime.now().strftime('%Y%m%d_%H%M%S_%f')
    return Path(root) / f'{prefix}_{now}'


def check_bag_path(path: Path | str) -> Path:
    """Refuse a bag path that exists or whose parent cannot be written; create the parent."""
    path = Path(path)
    if path.exists():
        raise BagError(f'{path} exists already; not overwriting it (choose a new --bag path)')
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BagError(f'cannot create the bag directory {parent}: {exc.strerror}') from None
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BagError(f'cannot write a bag into {parent}: permission denied')
    return path


class SwingBagWriter:
    """Write the pipeline's topics, as CDR bytes, to a new MCAP bag.

    Use as a context manager; ``write`` takes a topic name of :data:`~.topics.TOPICS`.
    ``counts`` holds the messages written per topic.
    """

    def __init__(self, path: Path | str, *, topics: tuple[TopicSpec, ...] = TOPICS,
                 version: int = 9) -> None:
        self.path = check_bag_path(path)
        self._writer = Writer(self.path, version=version, storage_plugin=StoragePlugin.MCAP)
        self._topics = topics
        self._connections: dict = {}
        self.counts: dict[str, int] = {spec.name: 0 for spec in topics}
        self.closed = False

    def open(self) -> SwingBagWriter:
        try:
            self._writer.open()
        except WriterError as exc:
            raise BagError(f'cannot open bag {self.path}: {exc}') from None
        for spec in self._topics:
            self._connections[spec.name] = self._writer.add_connection(
                spec.name, spec.msgtype, typestore=TYPESTORE,
                offered_qos_profiles=[offered_qos(spec)])
        return self

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write one message's CDR bytes, logged at ``timestamp_ns``."""
        self._writer.write(self._connections[topic], int(timestamp_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        """Finish the bag (metadata.yaml, MCAP summary); safe to call twice."""
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> SwingBagWriter:
        return self.open()

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()

"""Reading rosbag2 bags: any bag's topics and messages, the pipeline's swing, playback timing.

No rclpy here. Every bag, ours or one made by ``ros2 bag record`` (MCAP or sqlite3, metadata
version 4 to 9), is opened with rosbags; anything that goes wrong with it (a missing path, a
corrupt or truncated file, metadata rosbag2 would reject) is a :class:`~.errors.BagError`
whose one line names the path.

- :func:`open_bag`, :func:`iter_raw`, :func:`verify_bag`: a bag's connections and its raw
  CDR messages, checked against the bag's own message counts.
- :func:`bag_typestore`: Jazzy's types plus any the bag defines itself (its own messages).
- :func:`read_messages`, :func:`read_recorded_swing`: decoded messages; the pipeline's swing.
- :class:`BagPlayback`: the playback schedule of ``player_node`` (rate, start offset, topic
  selection, loop): (wall-clock offset, topic, raw bytes) in order, testable without ROS.
"""

from __future__ import annotations

import math
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import numpy as np
from rosbags.interfaces import Connection, MessageDefinitionFormat, Qos, QosDurability
from rosbags.rosbag2 import Reader

from ..errors import BagError
from ..messages import cdr, topics
from ..model.costs.metrics import SwingMetrics


class CorruptBagError(BagError):
    """A bag whose metadata reads but whose messages do not (a damaged storage file)."""


#: Files that stand for their bag: a storage file or metadata.yaml.
STORAGE_SUFFIXES = ('.mcap', '.db3')


@dataclass(frozen=True)
class RecordedSwing:
    """A bag's per-topic message counts and its swing, rows ordered by sample stamp.

    ``times`` are swing times (the trajectory points' time_from_start; see
    :func:`read_recorded_swing` for bags without them), ``stamps_ns`` the samples' header
    stamps; ``point_motion`` and ``metrics`` rows belong to those stamps.
    """

    path: Path
    counts: dict[str, int]
    stamps_ns: np.ndarray
    times: np.ndarray
    point_motion: np.ndarray
    metrics: SwingMetrics


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def resolve_bag_path(path: Path | str) -> Path:
    """The path rosbags opens for ``path``: a bag directory, or a lone .mcap/.db3 file.

    metadata.yaml or a storage file inside a bag directory stand for the directory; a
    directory without metadata.yaml (a recording that was killed) is read through its one
    storage file, if it has exactly one.
    """
    path = Path(path)
    if path.is_file():
        if path.name == 'metadata.yaml':
            return path.parent
        if path.suffix.lower() in STORAGE_SUFFIXES:
            return path.parent if (path.parent / 'metadata.yaml').is_file() else path
        raise BagError(f'{path}: not a rosbag2 bag (a bag is a directory with metadata.yaml, '
                       'or an .mcap or .db3 file)')
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    if not path.is_dir():
        raise BagError(f'{path}: not a rosbag2 bag')
    if (path / 'metadata.yaml').is_file():
        return path
    storage_files = sorted(p for p in path.iterdir() if p.suffix.lower() in STORAGE_SUFFIXES)
    if len(storage_files) == 1:
        return storage_files[0]
    if storage_files or any(p.suffix.lower() in STORAGE_SUFFIXES for p in path.glob('*/*')):
        raise BagError(f'{path}: has no metadata.yaml (was its recorder killed?); run '
                       f'`swing-arm recover {path}` to make it readable')
    raise BagError(f'{path}: not a rosbag2 bag (it has no metadata.yaml)')


@contextmanager
def open_bag(path: Path | str) -> Iterator[Reader]:
    """An open rosbags Reader of the bag at ``path``; every failure is a one-line BagError."""
    source = resolve_bag_path(path)
    try:
        reader = Reader(source)
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags and its storages raise many kinds
        raise BagError(f'{path}: cannot be read as a rosbag2 bag: {_first_line(exc)}') from None
    try:
        yield reader
    finally:
        with suppress(Exception):
            reader.close()


def iter_raw(reader: Reader, path: Path | str, connections: Sequence[Connection] = (),
             start: int | None = None, stop: int | None = None
             ) -> Iterator[tuple[Connection, int, bytes]]:
    """(connection, log time ns, CDR bytes) in log-time order; a damaged file is an error.

    Neither rosbag2 nor rosbags writes chunk checksums, so a damaged MCAP chunk can also
    read as fewer messages, without any error: a pass over the whole bag (no ``start`` or
    ``stop``) therefore checks each connection's count against the bag's metadata too.
    Both cases raise :class:`CorruptBagError`.
    """
    stream = reader.messages(connections=connections, start=start, stop=stop)
    whole = start is None and stop is None
    seen: dict[int, int] = {}
    while True:
        try:
            item = next(stream)
        except StopIteration:
            break
        except Exception as exc:  # noqa: BLE001 - corrupt chunks raise anything
            raise CorruptBagError(f'{path}: corrupt or truncated bag: '
                                  f'{_first_line(exc)}') from None
        if whole:
            seen[item[0].id] = seen.get(item[0].id, 0) + 1
        yield item
    if whole:
        expected = list(connections) or list(reader.connections)
        if sum(c.msgcount for c in expected) > 0:
            short = [f'{c.topic} {seen.get(c.id, 0)} of {c.msgcount}' for c in expected
                     if seen.get(c.id, 0) != c.msgcount]
            if short:
                raise CorruptBagError(
                    f'{path}: damaged bag: its storage holds other message counts than its '
                    f'metadata ({"; ".join(short[:3])}{"; ..." if len(short) > 3 else ""})')


def verify_bag(path: Path | str) -> int:
    """Read every message of a bag once (no decoding); its message count, or CorruptBagError."""
    with open_bag(path) as reader:
        return sum(1 for _ in iter_raw(reader, path))


def bag_typestore(connections: Iterable[Connection]) -> Any:
    """The package's typestore when the bag holds its types alone; else rosbags' whole Jazzy
    typestore, plus the message types a bag defines that Jazzy lacks.

    A bag of someone else's messages carries their definitions (MCAP schemas, the sqlite3
    message_definitions table); types that cannot be had stay unknown (not decodable).
    """
    others = [c for c in connections if c.msgtype not in cdr.TYPESTORE.fielddefs]
    if not others:
        return cdr.TYPESTORE
    from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    missing = {c.msgtype: c.msgdef for c in others if c.msgtype not in store.fielddefs}
    for msgtype, msgdef in missing.items():
        try:
            if msgdef.format == MessageDefinitionFormat.MSG and msgdef.data:
                types = get_types_from_msg(msgdef.data, msgtype)
            elif msgdef.format == MessageDefinitionFormat.IDL and msgdef.data:
                types = get_types_from_idl(msgdef.data)
            else:
                continue
            store.register({k: v for k, v in types.items() if k not in store.fielddefs})
        except Exception:  # noqa: BLE001 - an unparsable definition: leave the type unknown
            continue
    return store


def decodable(typestore: Any, msgtype: str) -> bool:
    return msgtype in typestore.fielddefs


def decode_recorded(store: Any, conn: Any, raw: bytes, path: Path | str) -> object:
    """One recorded message, decoded; a BagError naming the bag and topic if it cannot be."""
    try:
        return store.deserialize_cdr(raw, conn.msgtype)
    except Exception as exc:  # noqa: BLE001 - whatever the bytes make the decoder raise
        raise BagError(f'{path}: a {conn.topic} message cannot be decoded as '
                       f'{conn.msgtype}: {_first_line(exc)}') from None


def read_messages(path: Path | str, topic_names: Iterable[str] | None = None
                  ) -> dict[str, list[tuple[int, object]]]:
    """{topic: [(log time ns, decoded message), ...]} of every connection of a bag.

    ``topic_names`` limits it to those topics (each still gets a key when it is in the bag).
    """
    wanted = None if topic_names is None else set(topic_names)
    out: dict[str, list[tuple[int, object]]] = {}
    with open_bag(path) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        store = bag_typestore(connections)
        for conn in connections:
            out.setdefault(conn.topic, [])
        if not connections:
            return out
        for conn, timestamp, raw in iter_raw(reader, path, connections):
            out[conn.topic].append((timestamp, decode_recorded(store, conn, raw, path)))
    return out


def count_messages(path: Path | str) -> dict[str, int]:
    """Messages per topic, counted in the storage (not taken from metadata.yaml)."""
    with open_bag(path) as reader:
        counts = {c.topic: 0 for c in reader.connections}
        for conn, _, _ in iter_raw(reader, path, reader.connections):
            counts[conn.topic] += 1
    return counts


def _storage_size(path: Path | str) -> int:
    source = resolve_bag_path(path)
    files = [p for p in source.iterdir() if p.is_file()] if source.is_dir() else [source]
    return sum(p.stat().st_size for p in files)


def _seconds(duration: Any) -> float:
    return duration.sec + duration.nanosec * 1e-9


def read_recorded_swing(path: Path | str) -> RecordedSwing:
    """The swing a bag of the pipeline's topics holds (see :class:`RecordedSwing`).

    Samples are the stamps that /arm/point_motion and /swing/metrics share (with
    /swing/joint_trajectory, when the bag has it). Without /swing/joint_trajectory (a chain
    fed only /joint_states) swing times are the stamps' seconds since the first sample. The
    topics may sit under one ROS namespace (/left/swing/metrics), as a namespaced run
    records them.
    """
    counts = count_messages(path)
    try:
        # none of our swing topics under any namespace: the root (and "no complete sample")
        namespace = topics.find_namespace(counts, (topics.POINT_MOTION, topics.METRICS)) or ''
    except ValueError as exc:
        raise BagError(f'{path}: {exc}') from None
    needed = (topics.JOINT_TRAJECTORY, topics.POINT_MOTION, topics.METRICS)
    decoded = {name[len(namespace):]: messages for name, messages in
               read_messages(path, [namespace + topic for topic in needed]).items()}
    try:
        swing_time = {cdr.stamp_ns(m): _seconds(m.points[0].time_from_start)
                      for _, m in decoded.get(topics.JOINT_TRAJECTORY, [])}
        motion = {cdr.stamp_ns(m): np.asarray(m.position)
                  for _, m in decoded.get(topics.POINT_MOTION, [])}
        metric_msgs = {cdr.stamp_ns(m): m for _, m in decoded.get(topics.METRICS, [])}
    except (AttributeError, IndexError) as exc:
        raise BagError(f'{path}: unexpected messages on the swing topics: '
                       f'{_first_line(exc)}') from None
    stamps = sorted(set(motion) & set(metric_msgs))
    if swing_time:
        stamps = sorted(set(stamps) & set(swing_time))
    elif stamps:
        swing_time = {s: (s - stamps[0]) * 1e-9 for s in stamps}
    if not stamps:
        raise BagError(f'{path}: holds no complete sample (/arm/point_motion and '
                       '/swing/metrics, and /swing/joint_trajectory if recorded, with one '
                       'stamp)')
    names = tuple(metric_msgs[stamps[0]].name)
    return RecordedSwing(
        path=Path(path), counts=counts, stamps_ns=np.array(stamps, dtype=np.int64),
        times=np.array([swing_time[s] for s in stamps]),
        point_motion=np.array([motion[s] for s in stamps]),
        metrics=SwingMetrics(names=names,
                             values=np.array([metric_msgs[s].position for s in stamps])))


# --------------------------------------------------------------------------- playback


def effective_qos(profiles: Sequence[Qos]) -> Qos | None:
    """The one QoS to offer for a topic recorded with ``profiles`` (rosbag2's rule).

    All offers alike in what decides compatibility (reliability, durability, deadline,
    liveliness and its lease): that profile. None when there were no offers or they differ
    (the player then offers the default: reliable, volatile, keep last 10).
    """
    if not profiles:
        return None
    first = profiles[0]
    key = (first.reliability, first.durability, first.deadline, first.liveliness,
           first.liveliness_lease_duration)
    for other in profiles[1:]:
        if (other.reliability, other.durability, other.deadline, other.liveliness,
                other.liveliness_lease_duration) != key:
            return None
    return first


@dataclass(frozen=True)
class PlayedTopic:
    """A topic the player republishes: its type, recorded QoS offers and message count."""

    name: str
    msgtype: str
    offered_qos: tuple[Qos, ...]
    count: int

    @property
    def qos(self) -> Qos | None:
        return effective_qos(self.offered_qos)

    @property
    def latched(self) -> bool:
        qos = self.qos
        return qos is not None and qos.durability == QosDurability.TRANSIENT_LOCAL


@dataclass(frozen=True)
class PlaybackEvent:
    """One message to publish ``offset_s`` wall seconds after playback started."""

    offset_s: float
    topic: str
    data: bytes
    log_time_ns: int
    loop_index: int


#: The topics whose first message starts a swing: the joint samples.
JOINT_SAMPLE_TOPICS = (topics.JOINT_STATES, topics.JOINT_TRAJECTORY)


def lead_seconds(path: Path | str) -> float:
    """Seconds from the bag's first message to its first joint sample (0 without one): what a
    recorder wrote before the swing began (a pipeline bag: the latched description, knots and
    /tf_static, then the nodes' discovery wait)."""
    with open_bag(path) as reader:
        samples = [c for c in reader.connections if c.topic in JOINT_SAMPLE_TOPICS]
        if not samples or reader.message_count == 0:
            return 0.0
        for _, t, _ in iter_raw(reader, path, samples, start=reader.start_time):
            return max(t - reader.start_time, 0) * 1e-9
    return 0.0


#: Bags up to this size (bytes) are read through once before playback starts, so that a damaged
#: file is refused before the first message goes out rather than found midway.
VERIFY_LIMIT = 256 * 1024 * 1024

#: A loop of a bag whose played span is shorter than this lasts this long (wall seconds),
#: so that a bag of one instant does not republish as fast as the CPU allows.
MIN_LOOP_SECONDS = 0.1


@dataclass
class BagPlayback:
    """What and when to play from a bag: the schedule behind ``player_node``.

    Messages keep their recorded spacing (log times), divided by ``rate``. Playback starts
    ``start_offset`` s after the bag's first message; a latched (transient local) topic's
    last message before that point is played first, so late joiners still get it. With
    ``topics`` only those are played: requested topics the bag lacks are named in
    ``warnings`` (an error when it has none of them). With ``loop`` the bag is played again
    after its end, each loop as long as the played span of the bag.
    """

    path: Path | str
    rate: float = 1.0
    start_offset: float = 0.0
    topics: Sequence[str] | None = None
    loop: bool = False
    verify: bool = True
    played: dict[str, PlayedTopic] = field(init=False)
    warnings: list[str] = field(init=False)
    start_ns: int = field(init=False)
    end_ns: int = field(init=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.rate, (int, float)) and math.isfinite(self.rate)
                and self.rate > 0):
            raise BagError(f'{self.path}: playback rate must be a positive number, '
                           f'got {self.rate!r}')
        if not (math.isfinite(self.start_offset) and self.start_offset >= 0):
            raise BagError(f'{self.path}: start offset must be >= 0 s, got {self.start_offset!r}')
        self.warnings = []
        with open_bag(self.path) as reader:
            connections = list(reader.connections)
            if reader.message_count == 0 or not connections:
                raise BagError(f'{self.path}: the bag holds no messages')
            bag_start, bag_end = reader.start_time, reader.end_time - 1
        by_topic: dict[str, list[Connection]] = {}
        for conn in connections:
            by_topic.setdefault(conn.topic, []).append(conn)
        requested = list(dict.fromkeys(self.topics)) if self.topics else list(by_topic)
        missing = [t for t in requested if t not in by_topic]
        if missing and len(missing) == len(requested):
            raise BagError(f'{self.path}: has none of the topics to play '
                           f'({", ".join(missing)}); it has {", ".join(sorted(by_topic))}')
        if missing:
            self.warnings.append(f'{self.path}: has no {", ".join(missing)}; playing '
                                 'the other topics')
        self.played = {}
        for name in requested:
            if name not in by_topic:
                continue
            conns = by_topic[name]
            msgtypes = list(dict.fromkeys(c.msgtype for c in conns))
            if len(msgtypes) > 1:
                self.warnings.append(f'{self.path}: {name} was recorded with several types '
                                     f'({", ".join(msgtypes)}); playing only {msgtypes[0]}')
            conns = [c for c in conns if c.msgtype == msgtypes[0]]
            count = sum(c.msgcount for c in conns)
            offers = tuple(q for c in conns for q in getattr(c.ext, 'offered_qos_profiles', ()))
            self.played[name] = PlayedTopic(name, msgtypes[0], offers, count)
            if count == 0:
                self.warnings.append(f'{self.path}: {name} has no messages')
        self.start_ns = bag_start + int(round(self.start_offset * 1e9))
        self.end_ns = bag_end
        if self.start_ns > bag_end:
            raise BagError(f'{self.path}: start offset {self.start_offset} s is past the bag\'s '
                           f'end ({(bag_end - bag_start) * 1e-9:.3f} s after its start)')
        if self.verify and _storage_size(self.path) <= VERIFY_LIMIT:
            verify_bag(self.path)

    @property
    def loop_seconds(self) -> float:
        """Wall seconds of one pass over the bag."""
        return max((self.end_ns - self.start_ns) * 1e-9 / self.rate, MIN_LOOP_SECONDS)

    def bag_time_ns(self, offset_s: float) -> int:
        """The bag's time (log time, ns) ``offset_s`` wall seconds into playback: what
        ``/clock`` says then (with ``loop`` it starts again with every pass)."""
        if self.loop:
            offset_s = math.fmod(max(offset_s, 0.0), self.loop_seconds)
        return min(self.start_ns + round(max(offset_s, 0.0) * self.rate * 1e9), self.end_ns)

    def _selected(self, reader: Reader) -> list[Connection]:
        return [c for c in reader.connections if c.topic in self.played
                and c.msgtype == self.played[c.topic].msgtype]

    def _one_pass(self, loop_index: int, base_s: float) -> Iterator[PlaybackEvent]:
        with open_bag(self.path) as reader:
            selected = self._selected(reader)
            latched = [c for c in selected if self.played[c.topic].latched]
            if latched and self.start_ns > reader.start_time:
                last: dict[str, tuple[int, bytes]] = {}
                for conn, t, data in iter_raw(reader, self.path, latched, stop=self.start_ns):
                    last[conn.topic] = (t, bytes(data))
                for topic, (t, data) in sorted(last.items(), key=lambda kv: kv[1][0]):
                    yield PlaybackEvent(base_s, topic, data, t, loop_index)
            start = self.start_ns if self.start_ns > reader.start_time else None
            for conn, t, data in iter_raw(reader, self.path, selected, start=start):
                yield PlaybackEvent(base_s + (t - self.start_ns) * 1e-9 / self.rate,
                                    conn.topic, bytes(data), t, loop_index)

    def events(self) -> Iterator[PlaybackEvent]:
        """Every message to play, in order, with its wall offset; endless with ``loop``."""
        loop_index = 0
        while True:
            yield from self._one_pass(loop_index, loop_index * self.loop_seconds)
            if not self.loop:
                return
            loop_index += 1

"""``swing-arm info``, ``swing-arm export`` and ``swing-arm play``: bags as first-class files.

- :func:`bag_info` / :func:`format_bag_info`: what ``ros2 bag info`` shows (files, size,
  storage, ROS distro, metadata version, duration, start and end, per-topic type, count,
  serialization format and offered QoS), plus the swing summary (peak speeds, stress at start
  and end, energy range) computed from the bag's own messages when it holds the pipeline's
  topics.
- :func:`export_csv`: every topic to one CSV file with named columns (see
  :func:`flatten_message`), for spreadsheets, MATLAB and pandas.
- ``swing-arm play`` runs :mod:`~swing_arm_ros.nodes.player_node` in this process; rclpy is
  imported only then, so the other subcommands start without it.

Neither rclpy nor rosbags is imported until a command runs, so that registering these
subcommands keeps ``swing-arm`` quick to start.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import datetime as _dt
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .errors import BagError

# --------------------------------------------------------------------------- info


@dataclass(frozen=True)
class QosSummary:
    """One offered QoS profile, in rosbag2's words (``reliable``, ``transient_local``...)."""

    reliability: str
    durability: str
    history: str
    depth: int

    def __str__(self) -> str:
        history = f'keep_last {self.depth}' if self.history == 'keep_last' else self.history
        return f'{self.reliability}, {self.durability}, {history}'


@dataclass(frozen=True)
class TopicSummary:
    name: str
    msgtype: str
    count: int
    serialization_format: str
    offered_qos: tuple[QosSummary, ...]

    @property
    def latched(self) -> bool:
        return bool(self.offered_qos) and all(q.durability == 'transient_local'
                                              for q in self.offered_qos)


@dataclass(frozen=True)
class BagInfo:
    """A bag's metadata and, when it holds the pipeline's topics, its swing summary."""

    path: Path
    files: tuple[tuple[str, int], ...]
    storage: str
    version: int | None
    ros_distro: str | None
    compression: str
    start_ns: int
    end_ns: int
    message_count: int
    topics: tuple[TopicSummary, ...]
    swing_lines: tuple[str, ...]
    swing_problem: str | None

    @property
    def size_bytes(self) -> int:
        return sum(size for _, size in self.files)

    @property
    def duration_ns(self) -> int:
        return max(self.end_ns - self.start_ns, 0) if self.message_count else 0


def _qos_summary(qos: Any) -> QosSummary:
    return QosSummary(reliability=qos.reliability.name.lower(),
                      durability=qos.durability.name.lower(),
                      history=qos.history.name.lower(), depth=int(qos.depth))


def _read_metadata_yaml(bag_dir: Path) -> dict[str, Any]:
    import yaml

    try:
        document = yaml.safe_load((bag_dir / 'metadata.yaml').read_text('utf8'))
        return dict(document['rosbag2_bagfile_information'])
    except Exception:  # noqa: BLE001 - rosbags already accepted it; only extras come from here
        return {}


def bag_info(path: Path | str, *, swing: bool = True) -> BagInfo:
    """The metadata of the bag at ``path`` (see :class:`BagInfo`); BagError if unreadable."""
    from .bag_reader import open_bag, resolve_bag_path

    source = resolve_bag_path(path)
    with open_bag(path) as reader:
        connections = list(reader.connections)
        count = reader.message_count
        start_ns = reader.start_time if count else 0
        end_ns = reader.end_time - 1 if count else 0
        storage_metadata = getattr(reader.storage, 'metadata', None)
        chunk_compression = _chunk_compression(reader)
    if source.is_dir():
        meta = _read_metadata_yaml(source)
        files = tuple((Path(p).name, (source / Path(p).name).stat().st_size)
                      for p in meta.get('relative_file_paths', []))
        storage = str(meta.get('storage_identifier', ''))
        version = meta.get('version')
        distro = meta.get('ros_distro')
        compression = (f'{meta.get("compression_format")} ({meta.get("compression_mode")})'
                       if meta.get('compression_mode') else chunk_compression)
    else:
        files = ((source.name, source.stat().st_size),)
        storage = {'.mcap': 'mcap', '.db3': 'sqlite3'}[source.suffix.lower()]
        version = None
        distro = getattr(storage_metadata, 'ros_distro', None)
        compression = chunk_compression
    grouped: dict[str, list[Any]] = {}
    for conn in connections:
        grouped.setdefault(conn.topic, []).append(conn)
    topic_summaries = tuple(
        TopicSummary(name=name, msgtype=conns[0].msgtype,
                     count=sum(c.msgcount for c in conns),
                     serialization_format=getattr(conns[0].ext, 'serialization_format', 'cdr'),
                     offered_qos=tuple(_qos_summary(q) for c in conns
                                       for q in getattr(c.ext, 'offered_qos_profiles', ())))
        for name, conns in sorted(grouped.items()))
    swing_lines: tuple[str, ...] = ()
    problem = None
    if swing:
        swing_lines, problem = _swing_summary(path)
    return BagInfo(path=Path(path), files=files, storage=storage,
                   version=int(version) if isinstance(version, int) else None,
                   ros_distro=str(distro) if distro else None, compression=compression,
                   start_ns=start_ns, end_ns=end_ns, message_count=count,
                   topics=topic_summaries, swing_lines=swing_lines, swing_problem=problem)


def _chunk_compression(reader: Any) -> str:
    """'zstd (MCAP chunks)' and the like for compressed MCAP chunks, else 'none'."""
    storages = getattr(reader.storage, 'storages', None) or [reader.storage]
    kinds = sorted({chunk.compression for storage in storages
                    for chunk in getattr(storage, 'chunks', ()) if chunk.compression})
    return f'{", ".join(kinds)} (MCAP chunks)' if kinds else 'none'


def _swing_summary(path: Path | str) -> tuple[tuple[str, ...], str | None]:
    from .bag_reader import CorruptBagError, read_recorded_swing
    from .summary import format_swing

    try:
        recorded = read_recorded_swing(path)
        return tuple(format_swing(recorded.times, recorded.point_motion,
                                  recorded.metrics)), None
    except CorruptBagError:
        raise
    except BagError as exc:
        reason = str(exc)
        prefix = f'{path}: '
        return (), reason[len(prefix):] if reason.startswith(prefix) else reason
    except (KeyError, ValueError, IndexError) as exc:
        return (), f'the swing topics hold unexpected values ({exc})'


def _size_text(size: int) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if size < 1024 or unit == 'GiB':
            return f'{size} B' if unit == 'B' else f'{size:.1f} {unit}'
        size /= 1024
    return f'{size} B'  # pragma: no cover


def _time_text(stamp_ns: int) -> str:
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    when = _dt.datetime.fromtimestamp(sec).strftime('%b %e %Y %H:%M:%S')
    return f'{when}.{nsec:09d} ({sec}.{nsec:09d})'


def format_bag_info(info: BagInfo) -> list[str]:
    """``ros2 bag info``'s layout, QoS per topic, then the swing summary."""
    def row(label: str, value: object) -> str:
        return f'{label + ":" if label else "":<19}{value}'

    duration_sec, duration_nsec = divmod(info.duration_ns, 1_000_000_000)
    lines = [row('Files', ', '.join(name for name, _ in info.files)),
             row('Bag size', _size_text(info.size_bytes)),
             row('Storage id', info.storage),
             row('ROS Distro', info.ros_distro or 'unknown'),
             row('Metadata version', info.version if info.version is not None else 'unknown'),
             row('Compression', info.compression),
             row('Duration', f'{duration_sec}.{duration_nsec:09d}s'),
             row('Start', _time_text(info.start_ns) if info.message_count else '-'),
             row('End', _time_text(info.end_ns) if info.message_count else '-'),
             row('Messages', info.message_count)]
    label = 'Topic information'
    for topic in info.topics:
        qos = ' / '.join(str(q) for q in info_qos(topic)) or 'not recorded'
        lines.append(row(label, f'Topic: {topic.name} | Type: {topic.msgtype} | Count: '
                     f'{topic.count} | Serialization Format: {topic.serialization_format}'))
        lines.append(row('', f'  QoS: {qos}{" (latched)" if topic.latched else ""}'))
        label = ''
    if not info.topics:
        lines.append(row(label, 'none'))
    lines.append('')
    if info.swing_lines:
        lines.append('Swing (from the bag\'s own messages):')
        lines += [f'  {line}' for line in info.swing_lines]
    else:
        lines.append(f'Swing: no summary ({info.swing_problem})')
    return lines


def info_qos(topic: TopicSummary) -> list[QosSummary]:
    """The distinct offered QoS profiles of a topic, in recorded order."""
    return list(dict.fromkeys(topic.offered_qos))


# --------------------------------------------------------------------------- export


def _is_message(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _message_fields(message: Any) -> list[str]:
    return [f.name for f in dataclasses.fields(message) if not f.name.startswith('__')]


def _names_of(message: Any) -> list[str] | None:
    """A message's per-joint (or per-value) names: JointState.name, trajectories' joint_names."""
    for attribute in ('name', 'joint_names'):
        names = getattr(message, attribute, None)
        if (isinstance(names, list) and names and all(isinstance(n, str) and n for n in names)
                and len(set(names)) == len(names)):
            return list(names)
    return None


def _scalar(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return '1' if value else '0'
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _flatten(value: Any, key: str, out: dict[str, str], names: list[str] | None) -> None:
    if _is_message(value):
        own = _names_of(value)
        skip = set()
        if own is not None:
            names = own
            skip = {'name', 'joint_names'}
        for name in _message_fields(value):
            if name in skip:
                continue
            _flatten(getattr(value, name), f'{key}.{name}' if key else name, out, names)
    elif isinstance(value, np.ndarray):
        if value.dtype in (np.uint8, np.int8):
            out[key] = value.tobytes().hex()
        else:
            labels = names if names is not None and len(names) == value.size else None
            for i, item in enumerate(value.reshape(-1).tolist()):
                out[f'{key}[{labels[i] if labels else i}]'] = _scalar(item)
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _flatten(item, f'{key}[{i}]', out, names)
    else:
        out[key] = _scalar(value)


def flatten_message(message: Any) -> dict[str, str]:
    """A decoded message as {column: text}, one column per leaf value.

    Columns are field paths: ``header.stamp.sec``, ``poses[0].position.x``. Arrays that run
    parallel to the message's names are keyed by name instead of index, so a JointState gives
    ``position[q1_shoulder_about_x]`` and /swing/metrics ``position[stress_segmental_mass]``
    (the names list itself is then not repeated); trajectory points likewise,
    ``points[0].positions[q1_shoulder_about_x]``. Floats keep every digit (``repr``), booleans
    are 1/0, byte arrays one hex string.
    """
    out: dict[str, str] = {}
    _flatten(message, '', out, None)
    return out


def _exact_seconds(nanoseconds: int) -> str:
    """Integer nanoseconds as exact decimal seconds ('0.580002850', '-1.000000000')."""
    sign = '-' if nanoseconds < 0 else ''
    sec, nsec = divmod(abs(int(nanoseconds)), 1_000_000_000)
    return f'{sign}{sec}.{nsec:09d}'


def csv_file_name(topic: str) -> str:
    """``/swing/joint_trajectory`` -> ``swing__joint_trajectory.csv`` (ROS names never hold
    ``__``, so the mapping cannot collide)."""
    return topic.strip('/').replace('/', '__') + '.csv'


@dataclass(frozen=True)
class ExportedTopic:
    topic: str
    msgtype: str
    path: Path
    rows: int
    columns: int


@dataclass(frozen=True)
class Export:
    out_dir: Path
    topics: tuple[ExportedTopic, ...]
    skipped: tuple[str, ...]


#: The columns every CSV starts with: the log time (ns since the epoch, as the bag stores
#: it) and the seconds since the bag's first message.
TIME_COLUMNS = ('log_time_ns', 'bag_time_s')


def export_csv(path: Path | str, out_dir: Path | str,
               topic_names: Iterable[str] | None = None) -> Export:
    """Every topic of a bag (or those of ``topic_names``) to ``out_dir/<topic>.csv``.

    Two passes over the bag: the first finds each topic's columns (the union over its
    messages, in first-seen order), the second writes the rows; a message lacking a column
    leaves the cell empty. Files of the same names in ``out_dir`` are replaced. Topics whose
    type the bag does not define (and Jazzy lacks) are skipped and named in ``skipped``.
    """
    from .bag_reader import bag_typestore, decodable, decode_recorded, iter_raw, open_bag

    out_dir = Path(out_dir)
    wanted = None if topic_names is None else list(dict.fromkeys(topic_names))
    with open_bag(path) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        present = {c.topic for c in connections}
        if wanted is not None and (missing := [t for t in wanted if t not in present]):
            raise BagError(f'{path}: has no {", ".join(missing)}')
        store = bag_typestore(connections)
        skipped = sorted({f'{c.topic} ({c.msgtype}: no definition in the bag)'
                          for c in connections if not decodable(store, c.msgtype)})
        connections = [c for c in connections if decodable(store, c.msgtype)]
        start_ns = reader.start_time
        columns: dict[str, dict[str, None]] = {c.topic: {} for c in connections}
        types = {c.topic: c.msgtype for c in connections}

        def rows():
            for conn, timestamp, raw in iter_raw(reader, path, connections):
                message = decode_recorded(store, conn, raw, path)
                yield conn.topic, timestamp, flatten_message(message)

        if connections:
            for topic, _, flat in rows():
                columns[topic].update(dict.fromkeys(flat))
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise BagError(f'{out_dir}: cannot create the export directory: '
                           f'{exc.strerror or exc}') from None
        files: dict[str, Any] = {}
        writers: dict[str, Any] = {}
        counts = {topic: 0 for topic in columns}
        try:
            for topic, names in columns.items():
                target = out_dir / csv_file_name(topic)
                try:
                    files[topic] = open(target, 'w', newline='', encoding='utf-8')
                except OSError as exc:
                    raise BagError(f'{target}: cannot write: {exc.strerror or exc}') from None
                writers[topic] = csv.writer(files[topic])
                writers[topic].writerow([*TIME_COLUMNS, *names])
            if connections:
                for topic, timestamp, flat in rows():
                    writers[topic].writerow(
                        [timestamp, _exact_seconds(timestamp - start_ns),
                         *(flat.get(name, '') for name in columns[topic])])
                    counts[topic] += 1
        finally:
            for handle in files.values():
                handle.close()
    exported = tuple(ExportedTopic(topic, types[topic], out_dir / csv_file_name(topic),
                                   counts[topic], len(TIME_COLUMNS) + len(columns[topic]))
                     for topic in sorted(columns))
    return Export(out_dir=out_dir, topics=exported, skipped=tuple(skipped))


# --------------------------------------------------------------------------- command line


def _cmd_info(args: argparse.Namespace) -> int:
    print('\n'.join(format_bag_info(bag_info(args.bag))))
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    result = export_csv(args.bag, args.csv, args.topics or None)
    width = max((len(t.topic) for t in result.topics), default=5)
    lines = [f'  {t.topic:<{width}}  {t.rows:>6d} rows  {t.columns:>5d} columns  '
             f'{t.path.name}' for t in result.topics]
    print('\n'.join([f'exported {len(result.topics)} topic(s) of {args.bag} to {args.csv}:',
                     *lines]))
    for skipped in result.skipped:
        print(f'swing-arm: warning: not exported: {skipped}', file=sys.stderr)
    return 0


#: The player's rate bounds (its ``rate`` parameter's range).
MIN_RATE, MAX_RATE = 1e-3, 1e3


def _rate(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not (math.isfinite(value) and MIN_RATE <= value <= MAX_RATE):
        raise argparse.ArgumentTypeError(f'must be between {MIN_RATE} and {MAX_RATE}, got {text}')
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f'must be a number of seconds >= 0, got {text}')
    return value


def _remap(text: str) -> str:
    source, sep, target = text.partition(':=')
    if not sep or not source or not target:
        raise argparse.ArgumentTypeError(f'expected FROM:=TO, got {text!r}')
    return text


def _cmd_play(args: argparse.Namespace) -> int:
    from .bag_reader import BagPlayback

    # Check the bag and the choices before any rclpy: a bad bag is one line, exit status 2.
    BagPlayback(args.bag, rate=args.rate, start_offset=args.start_offset,
                topics=args.topics or None, loop=args.loop)
    overrides: dict[str, Any] = {
        'bag': str(args.bag), 'rate': args.rate, 'loop': args.loop,
        'start_offset': args.start_offset, 'wait_for_subscribers': args.wait_for_subscribers,
        'start_delay': args.start_delay, 'exit_at_end': not args.keep_alive}
    if args.topics:
        overrides['topics'] = list(args.topics)
    ros_args = ['swing-arm play']
    if args.remap:
        ros_args += ['--ros-args', *[item for rule in args.remap for item in ('-r', rule)]]
    # DDS stays on this host unless the user said otherwise (as for swing-arm pipeline).
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    from .nodes.player_node import PlayerNode
    from .nodes.ros_adapter import run
    return run(lambda: [PlayerNode(overrides=overrides)], ros_args)


def add_info_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``swing-arm info BAG``."""
    parser = subparsers.add_parser(
        'info', help='what ros2 bag info shows, with QoS, and the swing summary of a bag',
        description='Print a rosbag2 bag\'s files, size, storage, distro, metadata version, '
        'duration, start and end, and per topic its type, message count and offered QoS; '
        'then peak speeds and stress range read from the bag\'s own messages.')
    parser.add_argument('bag', type=Path, metavar='BAG',
                        help='a bag directory (or its metadata.yaml, .mcap or .db3 file)')
    parser.set_defaults(func=_cmd_info)
    return parser


def add_export_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``swing-arm export BAG --csv DIR [--topics T ...]``."""
    parser = subparsers.add_parser(
        'export', help='every topic of a bag flattened to CSV files with named columns',
        description='Write one CSV file per topic (/a/b -> DIR/a__b.csv): log time in ns and '
        's since the bag\'s start, then one named column per field (header.stamp.sec, '
        'poses[0].position.x, position[q1_shoulder_about_x]).')
    parser.add_argument('bag', type=Path, metavar='BAG', help='a bag directory')
    parser.add_argument('--csv', type=Path, required=True, metavar='DIR',
                        help='output directory (created if missing; its files of the same '
                        'names are replaced)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='only these topics (default: every topic)')
    parser.set_defaults(func=_cmd_export)
    return parser


def add_play_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``swing-arm play BAG [--rate X] [--loop] [--start-offset S] ...``."""
    parser = subparsers.add_parser(
        'play', help='play a rosbag2 bag back onto its topics with the recorded timing',
        description='Republish a rosbag2 bag (MCAP or sqlite3, ours or ros2 bag record\'s) '
        'with the recorded timing and QoS (latched topics stay latched), as player_node in '
        'this process. DDS stays on this host unless ROS_AUTOMATIC_DISCOVERY_RANGE says '
        'otherwise.')
    parser.add_argument('bag', type=Path, metavar='BAG', help='a bag directory')
    parser.add_argument('--rate', type=_rate, default=1.0, metavar='X',
                        help='playback speed factor (default 1.0; 2.0 is twice as fast)')
    parser.add_argument('--loop', action='store_true', help='play again from the start at '
                        'the end, until interrupted')
    parser.add_argument('--start-offset', type=_seconds, default=0.0, metavar='S',
                        help='start this many seconds into the bag (default 0)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='play only these topics (default: all); missing ones are '
                        'named in a warning')
    parser.add_argument('--remap', action='append', type=_remap, default=[],
                        metavar='FROM:=TO', help='publish topic FROM as TO (repeatable)')
    parser.add_argument('--wait-for-subscribers', action='store_true',
                        help='start once every played topic has a subscriber')
    parser.add_argument('--start-delay', type=_seconds, default=0.0, metavar='S',
                        help='seconds to wait before the first message (default 0)')
    parser.add_argument('--keep-alive', action='store_true',
                        help='keep running after the end (latched topics stay available)')
    parser.set_defaults(func=_cmd_play)
    return parser


"""Reading a swing back from a rosbag2 bag of the pipeline's topics (live or simulated)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from . import messages, topics
from .errors import BagError
from .metrics import SwingMetrics


@dataclass(frozen=True)
class RecordedSwing:
    """A bag's per-topic message counts and its swing, rows ordered by sample stamp.

    ``times`` are swing times (the trajectory points' time_from_start), ``stamps_ns`` the
    samples' header stamps; ``point_motion`` and ``metrics`` rows belong to those stamps.
    """

    path: Path
    counts: dict[str, int]
    stamps_ns: np.ndarray
    times: np.ndarray
    point_motion: np.ndarray
    metrics: SwingMetrics


def read_messages(path: Path | str) -> dict[str, list[tuple[int, object]]]:
    """{topic: [(log time ns, decoded message), ...]} of every connection of a bag."""
    path = Path(path)
    out: dict[str, list[tuple[int, object]]] = {}
    try:
        with Reader(path) as reader:
            for conn in reader.connections:
                out.setdefault(conn.topic, [])
            for conn, timestamp, raw in reader.messages():
                out[conn.topic].append((timestamp, messages.decode(conn.topic, raw,
                                                                   conn.msgtype)))
    except FileNotFoundError:
        raise BagError(f'{path}: no such bag') from None
    except ReaderError as exc:
        raise BagError(f'{path}: cannot be read as a rosbag2 bag: {exc}') from None
    return out


def read_recorded_swing(path: Path | str) -> RecordedSwing:
    """The swing a bag of the pipeline's topics holds (see :class:`RecordedSwing`)."""
    decoded = read_messages(path)
    counts = {topic: len(items) for topic, items in decoded.items()}
    swing_time = {messages.stamp_ns(m): m.points[0].time_from_start.sec
                  + m.points[0].time_from_start.nanosec * 1e-9
                  for _, m in decoded.get(topics.JOINT_TRAJECTORY, [])}
    motion = {messages.stamp_ns(m): np.asarray(m.position)
              for _, m in decoded.get(topics.POINT_MOTION, [])}
    metric_msgs = {messages.stamp_ns(m): m for _, m in decoded.get(topics.METRICS, [])}
    stamps = sorted(set(swing_time) & set(motion) & set(metric_msgs))
    if not stamps:
        raise BagError(f'{path}: holds no complete sample (/swing/joint_trajectory, '
                       '/arm/point_motion and /swing/metrics with one stamp)')
    names = tuple(metric_msgs[stamps[0]].name)
    return RecordedSwing(
        path=Path(path), counts=counts, stamps_ns=np.array(stamps, dtype=np.int64),
        times=np.array([swing_time[s] for s in stamps]),
        point_motion=np.array([motion[s] for s in stamps]),
        metrics=SwingMetrics(names=names,
                             values=np.array([metric_msgs[s].position for s in stamps])))

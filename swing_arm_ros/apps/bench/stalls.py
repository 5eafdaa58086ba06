"""Where a live run's late samples come from: the clusters of samples over a lateness
threshold, with each hop's lateness at the cluster's worst sample, and the bag's split before
it if there was one.

A sample's lateness is taken at three places, all from the recorder's bag (its log time of a
message minus the sample's stamp): its joint sample (/swing/joint_trajectory), its poses
(/arm/poses, after the kinematics node) and its metrics (/swing/metrics, after the metrics
node). Where the lateness first appears names the process that fell behind: joint samples
already late at the recorder mean the publisher (trajectory node) sent them late or the
recorder (metrics node) read them late; poses late with joint samples on time, the relay
(kinematics node); only the metrics late, the recorder's own work. The bare chain has the
same three processes and topics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Samples closer than this (in samples) belong to the same stall.
STALL_GAP = 3
#: A stall whose first sample is stamped this close to a bag file's first message (before:
#: samples stamped just before a split wait for it too; after) is reported at that split.
SPLIT_WINDOW_MS = (-50.0, 100.0)


@dataclass(frozen=True)
class Stall:
    """A cluster of samples whose metrics went out more than the threshold late."""

    start_s: float  #: first late sample's stamp, seconds after the run's first sample
    end_s: float  #: last late sample's stamp, likewise
    samples: int  #: late samples in the cluster
    peak_ms: float  #: the worst sample's metrics lateness
    joint_ms: float  #: that sample's joint-sample lateness at the recorder
    poses_ms: float  #: that sample's poses lateness at the recorder
    behind: str  #: which process fell behind (see the module's docstring)
    split_ms: float | None  #: its first stamp from the nearest bag file's start, if close

    def describe(self) -> str:
        split = '' if self.split_ms is None else f'; at a split ({self.split_ms:+.0f} ms)'
        samples = f'{self.samples} sample{"s" if self.samples > 1 else ""}'
        return (f'{samples} at {self.start_s:.2f}-{self.end_s:.2f} s, peak {self.peak_ms:.1f} '
                f'ms (joint samples {self.joint_ms:.1f}, poses {self.poses_ms:.1f}: '
                f'{self.behind}{split})')


def _late_ms(pairs: np.ndarray, stamps: np.ndarray) -> np.ndarray:
    """Lateness (ms) of ``stamps`` from (stamp, log time) ``pairs`` that hold each of them."""
    order = np.argsort(pairs[:, 0], kind='stable')
    keys, logs = pairs[order, 0], pairs[order, 1]
    return (logs[np.searchsorted(keys, stamps)] - stamps) / 1e6


def _behind(joint_ms: float, poses_ms: float, peak_ms: float) -> str:
    if joint_ms >= 0.5 * peak_ms:
        return 'publisher or recorder behind'
    if poses_ms >= 0.5 * peak_ms:
        return 'relay behind'
    return "recorder's own work"


def find_stalls(*, joint: np.ndarray, poses: np.ndarray, metrics: np.ndarray, from_ns: int,
                first_ns: int, split_starts_ns: list[int] = (), threshold_ms: float = 5.0,
                count: int = 3) -> list[Stall]:
    """The ``count`` largest stalls (most late samples first) among the samples stamped from
    ``from_ns`` on that every topic holds. Each topic is (stamp, log time) pairs in ns;
    times are reported from ``first_ns``; ``split_starts_ns`` are the bag files' starts."""
    stamps = np.intersect1d(np.intersect1d(joint[:, 0], poses[:, 0]), metrics[:, 0])
    stamps = stamps[stamps >= from_ns]
    if len(stamps) == 0:
        return []
    late = _late_ms(metrics, stamps)
    over = np.flatnonzero(late > threshold_ms)
    if len(over) == 0:
        return []
    joint_ms, poses_ms = _late_ms(joint, stamps), _late_ms(poses, stamps)
    splits = np.asarray(split_starts_ns, dtype=np.int64)
    stalls = []
    for group in np.split(over, np.flatnonzero(np.diff(over) > STALL_GAP) + 1):
        worst = group[np.argmax(late[group])]
        start = int(stamps[group[0]])
        offsets = (start - splits) / 1e6
        near = offsets[(offsets >= SPLIT_WINDOW_MS[0]) & (offsets <= SPLIT_WINDOW_MS[1])]
        stalls.append(Stall(
            start_s=(start - first_ns) * 1e-9, end_s=(int(stamps[group[-1]]) - first_ns) * 1e-9,
            samples=len(group), peak_ms=float(late[worst]), joint_ms=float(joint_ms[worst]),
            poses_ms=float(poses_ms[worst]),
            behind=_behind(joint_ms[worst], poses_ms[worst], late[worst]),
            split_ms=float(near[np.argmin(np.abs(near))]) if len(near) else None))
    stalls.sort(key=lambda s: (-s.samples, -s.peak_ms))
    return stalls[:count]

"""When each sample of a played swing is due, and which swing time its stamp stands for.

A sample's stamp is the time the arm is in that state: ``start + (t - t0) / playback_speed``.
:class:`SampleSchedule` keeps that exact in integer nanoseconds. Sample ``n`` (counted over
every pass of a looping swing) is due ``offset_ns(n) = round(n * period / speed)`` after the
start, computed from ``n`` alone (no sum of periods, so no float error builds up over a
looping hour), and its swing time is taken back from that integer offset,
``t0 + offset_ns(n) * speed`` less the whole passes, so the state published with a stamp is
the spline at exactly the time the stamp implies (the nominal grid ``t0 + k * period`` is
missed by at most half a nanosecond of wall time). ``swing-arm simulate`` takes its sample
times from the same schedule, so a live bag and a simulated one sample the spline at the same
times, bit for bit. Pure Python and numpy, no rclpy: the node asks
"how many samples are due at this clock reading" and publishes them, each with its own stamp,
so a late timer tick never shifts the swing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_NS = 1_000_000_000


@dataclass(frozen=True)
class SampleSchedule:
    """``count`` samples ``period`` s of swing time apart from ``t0``, played at
    ``playback_speed`` (swing seconds per clock second); ``loop`` repeats the pass, the first
    sample of a pass one period after the last of the one before (stamps keep increasing)."""

    t0: float
    period: float
    count: int
    playback_speed: float = 1.0
    loop: bool = False

    def __post_init__(self) -> None:
        if not (self.period > 0 and math.isfinite(self.period)):
            raise ValueError(f'sample period must be positive, got {self.period}')
        if not (self.playback_speed > 0 and math.isfinite(self.playback_speed)):
            raise ValueError(f'playback speed must be positive, got {self.playback_speed}')
        if self.count < 1:
            raise ValueError(f'a swing needs at least one sample, got {self.count}')

    @property
    def pass_seconds(self) -> float:
        """Swing seconds of one pass, from its first sample to the next pass's first."""
        return self.count * self.period

    @property
    def total(self) -> int | None:
        """Samples of the whole play: ``count``, or None (endless) with ``loop``."""
        return None if self.loop else self.count

    def offset_ns(self, n: int) -> int:
        """Clock nanoseconds from the start (sample 0's stamp) to sample ``n``'s stamp."""
        return round(n * self.period * _NS / self.playback_speed)

    def swing_time(self, n: int) -> float:
        """The swing time (s, the swing file's clock) sample ``n``'s stamp stands for."""
        passes = n // self.count
        return (self.t0 + self.offset_ns(n) * self.playback_speed / _NS
                - passes * self.pass_seconds)

    def offsets_ns(self, n: np.ndarray) -> np.ndarray:
        """:meth:`offset_ns` of every sample index in ``n`` (int64), bit for bit the same."""
        n = np.asarray(n, dtype=np.int64)
        return np.round(n * self.period * _NS / self.playback_speed).astype(np.int64)

    def swing_times(self, n: np.ndarray) -> np.ndarray:
        """:meth:`swing_time` of every sample index in ``n``, bit for bit the same: the
        offline path (``swing-arm simulate``) samples the spline where a live run does."""
        n = np.asarray(n, dtype=np.int64)
        passes = n // self.count
        return (self.t0 + self.offsets_ns(n) * self.playback_speed / _NS
                - passes * self.pass_seconds)

    def due(self, elapsed_ns: int) -> int:
        """How many samples are due ``elapsed_ns`` after the start (offset <= elapsed), capped
        at :attr:`total`; 0 before the start."""
        if elapsed_ns < 0:
            return 0
        n = int(elapsed_ns * self.playback_speed / (self.period * _NS)) + 1
        while n > 0 and self.offset_ns(n - 1) > elapsed_ns:  # float guess, made exact
            n -= 1
        while self.offset_ns(n) <= elapsed_ns:
            n += 1
        return n if self.total is None else min(n, self.total)


def stamped_sample_times(start: float, end: float, period: float) -> np.ndarray:
    """The swing times a live run at playback speed 1 samples from ``start`` to ``end`` every
    ``period``: :func:`~.trajectory.sample_times`' grid on the nanosecond grid of its stamps,
    bit for bit what :class:`SampleSchedule` gives. ``swing-arm simulate`` and the report of
    a swing file sample there, so that they equal a live bag."""
    from .trajectory import sample_times

    count = len(sample_times(start, end, period))
    return SampleSchedule(t0=start, period=period, count=count).swing_times(np.arange(count))

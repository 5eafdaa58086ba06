"""The sample schedule: stamps exact in integer nanoseconds, swing times the stamps imply."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from swing_arm_ros.model.swing.sample_schedule import SampleSchedule


@pytest.mark.parametrize('speed', [1.0, 0.1, 3.0, 0.37])
def test_offsets_are_the_exact_rational_schedule_rounded_once(speed):
    schedule = SampleSchedule(t0=0.02, period=0.0035, count=101, playback_speed=speed,
                              loop=True)
    # n periods of swing time in clock ns, computed in exact rational arithmetic
    exact = [Fraction(n) * Fraction('0.0035') * 10**9 / Fraction(str(speed))
             for n in (0, 1, 100, 101, 1_028_571, 3_600_000)]
    for n, want in zip((0, 1, 100, 101, 1_028_571, 3_600_000), exact):
        assert abs(schedule.offset_ns(n) - want) <= Fraction(1, 2) + Fraction(1, 10**3)


@pytest.mark.parametrize('speed', [1.0, 0.1, 3.0])
def test_swing_time_is_what_the_stamp_implies_and_near_the_nominal_grid(speed):
    schedule = SampleSchedule(t0=0.02, period=0.0035, count=101, playback_speed=speed,
                              loop=True)
    for n in (0, 1, 50, 100, 101, 202, 5000):
        passes, k = divmod(n, 101)
        implied = 0.02 + schedule.offset_ns(n) * speed / 1e9 - passes * 101 * 0.0035
        assert schedule.swing_time(n) == implied
        assert abs(implied - (0.02 + k * 0.0035)) <= 0.5e-9 * speed + 1e-12


def test_the_vectorized_schedule_is_the_scalar_one_bit_for_bit():
    for speed in (1.0, 0.1, 3.0, 0.37):
        schedule = SampleSchedule(t0=0.013, period=0.001, count=351, playback_speed=speed,
                                  loop=True)
        n = np.arange(5000)
        assert schedule.offsets_ns(n).tolist() == [schedule.offset_ns(i) for i in n.tolist()]
        assert schedule.swing_times(n).tolist() == [schedule.swing_time(i) for i in n.tolist()]


def test_due_counts_the_samples_whose_stamp_has_come():
    schedule = SampleSchedule(t0=0.0, period=0.0035, count=101, playback_speed=3.0)
    assert schedule.due(-1) == 0
    assert schedule.due(0) == 1  # sample 0 is stamped at the start
    offset_1 = schedule.offset_ns(1)  # 1,166,667 ns
    assert offset_1 == 1_166_667
    assert schedule.due(offset_1 - 1) == 1 and schedule.due(offset_1) == 2
    assert schedule.due(10**12) == 101  # never more than the swing has
    looping = SampleSchedule(t0=0.0, period=0.0035, count=101, playback_speed=3.0, loop=True)
    assert looping.due(10**9) == 858  # 1 s at 3x: samples 0 .. 857 (857 x 1.1667 ms <= 1 s)
    offsets = [looping.offset_ns(n) for n in range(1000)]
    assert all(b > a for a, b in zip(offsets, offsets[1:]))


def test_bad_schedules_are_refused():
    for kwargs in ({'period': 0.0}, {'period': float('nan')}, {'playback_speed': 0.0},
                   {'count': 0}):
        args = {'t0': 0.0, 'period': 0.0035, 'count': 101, **kwargs}
        with pytest.raises(ValueError):
            SampleSchedule(**args)

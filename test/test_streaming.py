"""The per-sample steps' stream helpers, without ROS: the stamp join and its capacity, the
stamp guard, the lateness statistics."""

from __future__ import annotations

import subprocess
import sys

from swing_arm_ros.messages.streaming import LatenessStats, StampGuard, StampJoin


def test_stamp_join_pairs_by_stamp_and_drops_what_can_no_longer_pair():
    join = StampJoin()
    assert join.add(0, 10, 'q10') is None
    assert join.add(0, 20, 'q20') is None
    assert join.add(1, 20, 'p20') == ('q20', 'p20')  # 10 is older: its poses never come
    assert join.unpaired == [1, 0]
    assert join.add(1, 30, 'p30') is None
    assert join.add(0, 30, 'q30') == ('q30', 'p30')
    assert join.unpaired == [1, 0]


def test_stamp_join_holds_at_most_its_capacity():
    join = StampJoin(capacity=3)
    for stamp in range(5):  # five joint samples whose poses never come
        assert join.add(0, stamp, stamp) is None
    assert join.unpaired == [2, 0]  # the two oldest were let go, counted on side 0
    for stamp in range(10, 14):  # four poses without samples
        join.add(1, stamp, stamp)
    assert join.unpaired == [5, 1]  # the three samples, then the oldest pose
    assert join.add(0, 13, 'q') == ('q', 13)  # pairs; the older poses 11, 12 go
    assert join.unpaired == [5, 3]


def test_stamp_guard_tells_repeated_from_went_back():
    guard = StampGuard()
    assert [guard.check(s) for s in (5, 6, 6, 3, 4)] == [
        None, None, StampGuard.REPEATED, StampGuard.WENT_BACK, None]


def test_warming_up_changes_no_state_and_no_output():
    """A node warms its steps up before the first sample (templates, the arm's constants);
    the warm-up must leave the steps as they were: the same bytes for every later sample,
    markers on the same samples, the same eq. 9 references."""
    import numpy as np

    from swing_arm_ros.messages import topics
    from swing_arm_ros.messages.streaming import (JointSample, KinematicsStep, MetricsStep,
                                                  sample_from_trajectory, warm_up)
    from swing_arm_ros.messages.transforms import RobotFrames
    from swing_arm_ros.model.arm.arm_model import ArmModel

    arm = ArmModel(upper_arm_length=0.29)
    rng = np.random.default_rng(7)
    samples = [JointSample(1_000 + i, *rng.uniform(-2, 2, (3, 6))) for i in range(25)]
    points = rng.uniform(-1, 1, (25, 4, 3))
    cold_kin, warm_kin = KinematicsStep(arm), KinematicsStep(arm)
    cold_met, warm_met = MetricsStep(arm), MetricsStep(arm)
    frames = RobotFrames(arm)
    cold_kin(samples[0])
    warm_kin(samples[0])
    warm_up(warm_kin, frames, topics.JOINT_TRAJECTORY, sample_from_trajectory)
    warm_met.warm_up()
    assert warm_kin.samples == 1 and len(warm_kin._trail) == 1
    assert warm_met.start_heights is None and warm_met.previous_heights is None
    for i, sample in enumerate(samples[1:], start=1):
        assert warm_kin(sample) == cold_kin(sample)
        assert warm_met(sample, points[i]) == cold_met(sample, points[i])


def test_lateness_stats_summarize_in_ms_over_a_window_and_the_whole_run():
    stats = LatenessStats(window=100)
    assert stats.summary_ms() == {'count': 0, 'p50_ms': None, 'p99_ms': None, 'max_ms': None}
    for ms in range(1, 101):  # 1..100 ms
        stats.add(ms * 1_000_000)
    # linear interpolation between order statistics: p50 of 1..100 is 50.5, p99 is 99.01
    assert stats.summary_ms() == {'count': 100, 'p50_ms': 50.5, 'p99_ms': 99.01, 'max_ms': 100.0}
    for _ in range(100):  # a window of 2 ms each: the percentiles forget, max and count do not
        stats.add(2_000_000)
    assert stats.summary_ms() == {'count': 200, 'p50_ms': 2.0, 'p99_ms': 2.0, 'max_ms': 100.0}


def test_a_lateness_report_imports_nothing():
    """numpy's first percentile imports numpy.ma (some 12 ms); a live node's first report
    after the swing started must not pay that with samples waiting (it held up 10-20 samples
    at 1 kHz), so the statistics do it when they are made."""
    code = (
        'import sys\n'
        'from swing_arm_ros.messages.streaming import LatenessStats\n'
        'stats = LatenessStats()\n'
        'stats.add(1_500_000)\n'
        'before = set(sys.modules)\n'
        'stats.summary_ms()\n'
        'print(sorted(set(sys.modules) - before))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == '[]'

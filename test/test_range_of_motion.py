"""The range of motion on q1..q6: postures whose anatomical meaning is clear, checked through
the kinematics; Marler et al.'s discomfort with its published constants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import TABLE_2_DEG
from swing_arm_ros.model.arm.kinematics import arm_kinematics
from swing_arm_ros.model.arm.range_of_motion import (DISCOMFORT_G, NORMAL_RANGES_DEG,
                                                 clinical_angles_deg, dh_limits_deg, discomfort,
                                                 out_of_range_stretches, range_excess)
from swing_arm_ros.model.swing.trajectory import SplineTrajectory, sample_times

FORWARD, LEFT, UP = np.eye(3)


def _pose(arm, q_deg):
    """Unit directions of upper arm, forearm and hand-racket link, and frame 7's axes (the
    hand: x7 towards the racket, z7 the palm's normal, -y7 towards the thumb)."""
    kin = arm_kinematics(np.deg2rad(q_deg), arm)
    p = kin.positions[0]
    links = [(p[k + 1] - p[k]) / np.linalg.norm(p[k + 1] - p[k]) for k in range(3)]
    return links, kin.rotations[0, 3]


def _clinical(q_deg):
    return clinical_angles_deg(np.deg2rad(np.atleast_2d(q_deg)))[0]


def test_neutral_posture_is_the_anatomical_position(arm):
    """q = (90, 0, 0, 0, 0, 0): everything hangs straight down, the palm faces forward and the
    thumb out to the side (right arm): 90 deg of supination from the thumb-forward zero."""
    (upper, fore, hand), frame7 = _pose(arm, [90, 0, 0, 0, 0, 0])
    for direction in (upper, fore, hand):
        np.testing.assert_allclose(direction, -UP, atol=1e-15)
    np.testing.assert_allclose(frame7[:, 2], FORWARD, atol=1e-15)  # palm
    np.testing.assert_allclose(-frame7[:, 1], -LEFT, atol=1e-15)  # thumb: lateral
    np.testing.assert_allclose(_clinical([90, 0, 0, 0, 0, 0]), [0, 0, 0, 90, 0, 0], atol=1e-12)


def test_shoulder_abduction_adduction_flexion_extension(arm):
    (upper, *_), _ = _pose(arm, [0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(upper, -LEFT, atol=1e-15)  # out sideways: abducted 90
    assert _clinical([0, 0, 0, 0, 0, 0])[0] == pytest.approx(90)
    (upper, *_), _ = _pose(arm, [120, 0, 0, 0, 0, 0])
    assert upper @ LEFT == pytest.approx(math.sin(math.radians(30)))  # across: adducted 30
    assert _clinical([120, 0, 0, 0, 0, 0])[0] == pytest.approx(-30)
    (upper, *_), _ = _pose(arm, [90, 90, 0, 0, 0, 0])
    np.testing.assert_allclose(upper, FORWARD, atol=1e-15)  # straight forward: flexed 90
    assert _clinical([90, 90, 0, 0, 0, 0])[1] == pytest.approx(90)
    (upper, *_), _ = _pose(arm, [90, -30, 0, 0, 0, 0])
    assert upper @ FORWARD == pytest.approx(-0.5)  # behind the body: extended 30
    assert _clinical([90, -30, 0, 0, 0, 0])[1] == pytest.approx(-30)


def test_elbow_flexion_and_its_limits(arm):
    (upper, fore, _), _ = _pose(arm, [90, 0, 90, 0, 0, 0])
    np.testing.assert_allclose(upper, -UP, atol=1e-15)
    np.testing.assert_allclose(fore, FORWARD, atol=1e-15)  # the forearm forward: flexed 90
    (_, fore, _), _ = _pose(arm, [90, 0, 150, 0, 0, 0])
    assert fore @ UP == pytest.approx(math.sin(math.radians(60)))  # fully flexed, 150
    limits = arm.joint_limits_rad
    q = np.deg2rad([[90, 0, 150, 0, 0, 0], [90, 0, 151, 0, 0, 0], [90, 0, -5, 0, 0, 0]])
    excess = np.rad2deg(range_excess(q, limits)[:, 2])
    np.testing.assert_allclose(excess, [0.0, 1.0, -5.0], atol=1e-9)


def test_forearm_mid_position_and_supination(arm):
    """q4 = -90 deg: palm towards the body, thumb forward (the clinical zero); q4 = -10:
    supinated 80 deg, AAOS's limit; turning q4 up from -90 brings the palm forward."""
    _, frame7 = _pose(arm, [90, 0, 0, -90, 0, 0])
    np.testing.assert_allclose(frame7[:, 2], LEFT, atol=1e-15)  # palm: medial
    np.testing.assert_allclose(-frame7[:, 1], FORWARD, atol=1e-15)  # thumb: forward
    assert _clinical([90, 0, 0, -90, 0, 0])[3] == pytest.approx(0)
    _, frame7 = _pose(arm, [90, 0, 0, -10, 0, 0])
    assert frame7[:, 2] @ FORWARD == pytest.approx(math.sin(math.radians(80)))
    assert _clinical([90, 0, 0, -10, 0, 0])[3] == pytest.approx(80)
    assert _clinical([90, 0, 0, -170, 0, 0])[3] == pytest.approx(-80)  # pronated 80


def test_wrist_flexion_is_towards_the_palm_and_ulnar_deviation_towards_the_little_finger(arm):
    """In any posture (with |q6| < 90 deg: q5 turns about an axis in the palm's plane, fixed
    before q6), raising q5 turns the hand towards the palm (z7) and raising q6 towards the
    little finger (+y7): the joint names' flexion and (ulnar) deviation."""
    (_, _, hand), _ = _pose(arm, [90, 0, 0, 0, 40, 0])
    assert hand @ FORWARD == pytest.approx(math.sin(math.radians(40)))  # palm was forward
    (_, _, hand), _ = _pose(arm, [90, 0, 0, 0, 0, 20])
    assert hand @ LEFT == pytest.approx(math.sin(math.radians(20)))  # little finger medial
    rng = np.random.default_rng(5)
    for q in rng.uniform(-150, 150, (20, 6)) * [1, 1, 1, 1, 1, 0.5]:
        _, frame7 = _pose(arm, q)
        for joint, towards in ((4, frame7[:, 2]), (5, frame7[:, 1])):
            moved = q.copy()
            moved[joint] += 1.0
            (_, _, hand), _ = _pose(arm, moved)
            assert (hand - frame7[:, 0]) @ towards > 0


def test_dh_limits_are_the_clinical_table_mapped(arm):
    assert dh_limits_deg() == ((-90.0, 130.0), (-60.0, 180.0), (0.0, 150.0), (-170.0, -10.0),
                               (-70.0, 80.0), (-20.0, 30.0))
    assert arm.joint_limits_deg == dh_limits_deg()
    # AAOS normal ranges (Norkin and White, 5th ed., Table A.1), clinical degrees, negative
    # the opposite motion: abduction 180 (adduction 40, the neutral-zero method's), flexion
    # 180 / extension 60, elbow flexion 150 / extension 0, supination 80 / pronation 80,
    # wrist flexion 80 / extension 70, ulnar deviation 30 / radial 20.
    clinical = [(-40, 180), (-60, 180), (0, 150), (-80, 80), (-70, 80), (-20, 30)]
    ends = clinical_angles_deg(np.deg2rad(np.array(dh_limits_deg()).T))
    for joint, (negative, positive) in enumerate(clinical):
        assert sorted(ends[:, joint]) == pytest.approx([negative, positive], abs=1e-12)
        rng = NORMAL_RANGES_DEG[joint]
        assert (-rng.negative_deg, rng.positive_deg) == (negative, positive)


def test_discomfort_uses_marlers_published_constants(arm):
    """Mid-range everywhere: only the displacement terms, sum ((q - q^N) / range)^2 / 1e6;
    one joint at its upper limit adds 1; 10 % of the range inside it adds
    [0.5 (sin(0.5 + 1.571) + 1)]^100 = 0.0018."""
    limits = np.array(arm.joint_limits_deg)
    middle = limits.mean(axis=1)
    span = limits[:, 1] - limits[:, 0]
    neutral = np.array(arm.neutral_posture_deg)
    by_hand = (((middle - neutral) / span) ** 2).sum() / DISCOMFORT_G
    assert DISCOMFORT_G == 1e6

    def value(q_deg):
        return float(discomfort(np.deg2rad(q_deg), arm.joint_limits_rad,
                                arm.neutral_posture_rad)[0])

    assert value(middle) == pytest.approx(by_hand, rel=1e-9)
    at_limit = middle.copy()
    at_limit[2] = limits[2, 1]
    assert value(at_limit) == pytest.approx(1.0, abs=1e-5)
    inside = middle.copy()
    inside[2] = limits[2, 1] - 0.1 * span[2]
    ten_percent = (0.5 * (math.sin(0.5 + 1.571) + 1)) ** 100
    assert ten_percent == pytest.approx(0.0018, abs=1e-5)
    assert value(inside) == pytest.approx(ten_percent, abs=1e-5)


def test_out_of_range_stretches_from_excess_rows():
    times = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    excess = np.zeros((5, 6))
    excess[1:3, 4] = [-0.1, -0.3]
    excess[4, 4] = 0.05
    parts = out_of_range_stretches(times, excess)
    assert [(p.joint, p.start_s, p.end_s, p.samples) for p in parts] == [
        (4, 0.1, 0.2, 2), (4, 0.4, 0.4, 1)]
    assert parts[0].worst_excess_deg == pytest.approx(math.degrees(-0.3))
    assert parts[0].worst_time_s == 0.2 and parts[0].duration_s == pytest.approx(0.2)


def test_table_2_wrist_leaves_its_range_as_the_paper_warns(forehand, arm):
    """The paper warns that q5, q6 'may overpass the anatomical limitation of the wrist'.
    Table 2's q5 reaches -120 deg at 0.1441 s: 50 deg past AAOS's 70 deg of extension; its
    q6 starts at -45: 25 deg past the 20 deg of radial deviation."""
    trajectory = SplineTrajectory.from_swing(forehand)
    excess = np.rad2deg(range_excess(forehand.angles_rad, arm.joint_limits_rad))
    np.testing.assert_allclose(excess[:, 4].min(), TABLE_2_DEG[:, 4].min() + 70)
    assert excess[7, 4] == pytest.approx(-50) and excess[0, 5] == pytest.approx(-25)
    times = sample_times(trajectory.start, trajectory.end, 0.0035)
    parts = out_of_range_stretches(times, range_excess(trajectory.positions(times),
                                                       arm.joint_limits_rad))
    wrist = [p for p in parts if p.joint == 4]
    assert len(wrist) == 1 and wrist[0].start_s < 0.1029 < 0.1441 < wrist[0].end_s

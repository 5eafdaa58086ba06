"""Eqs. 7-10 against hand computation from Table 2 and closed forms."""

from __future__ import annotations

import re

import numpy as np
import pytest

from closed_forms import TABLE_2_SPLINE, points_4abcd, speeds_by_differences
from conftest import REPO, TABLE_2_DEG
from swing_arm_ros.model.arm.kinematics import arm_kinematics
from swing_arm_ros.model.costs.metrics import (com_heights, metric_names, potential_energy,
                                         potential_energy_change, stress, swing_metrics)
from swing_arm_ros.model.sampled_swing import sample_swing
from swing_arm_ros.model.swing.trajectory import SplineTrajectory, sample_times

# Table 2's first row by hand: |40 - 90|, |-35|, |20|, |-45|, |-40|, |-45| degrees.
FIRST_ROW_DISPLACEMENT_DEG = np.array([50, 35, 20, 45, 40, 45])


@pytest.mark.parametrize('weight_set, expected_deg', [
    ('segmental_mass', 2.17 * 50 + 2.17 * 35 + 1.27 * 20 + 1.27 * 45 + 0.83 * 40 + 0.83 * 45),
    ('accumulated_mass', 4.27 * 85 + 2.10 * 65 + 0.83 * 85),
    ('segment_length', 28.04 * 85 + 30.69 * 65 + 56.20 * 85),
])
def test_stress_at_t0_is_the_hand_computation(arm, forehand, weight_set, expected_deg):
    if weight_set == 'segmental_mass':
        assert expected_deg == pytest.approx(337.55, abs=1e-9)
    spline = SplineTrajectory.from_swing(forehand)
    got = stress(spline.positions(np.array([0.0])), arm.weights(weight_set),
                 arm.neutral_posture_rad)
    np.testing.assert_allclose(np.rad2deg(got), [expected_deg], rtol=1e-12)


def test_stress_grows_along_the_swing_for_every_weight_set(arm, forehand):
    # Figure 9: stress ends far above where it started whatever the weights.
    q = np.deg2rad(TABLE_2_DEG)
    for name in arm.weight_sets:
        s = stress(q, arm.weights(name), arm.neutral_posture_rad)
        assert s[-1] > 1.5 * s[0]


def test_potential_energy_at_the_neutral_posture_is_closed_form(arm):
    # Arm hanging: each COM is f * length below its proximal joint.
    kin = arm_kinematics(np.deg2rad([90, 0, 0, 0, 0, 0]), arm)
    l1, l2, l3 = arm.link_lengths
    f1, f2, f3 = arm.com_fractions
    h0 = arm.shoulder_height
    heights = [h0 - f1 * l1, h0 - l1 - f2 * l2, h0 - l1 - l2 - f3 * l3]
    np.testing.assert_allclose(com_heights(kin.positions, arm.com_fractions)[0], heights,
                               atol=1e-15)
    expected = 9.81 * (2.17 * heights[0] + 1.27 * heights[1] + 0.83 * heights[2])
    got = potential_energy(com_heights(kin.positions, arm.com_fractions), arm.segment_masses,
                           arm.gravity)
    np.testing.assert_allclose(got, [expected], rtol=1e-14)


def test_energy_change_is_eq_9():
    masses, g = np.array([2.0, 1.0, 0.5]), 10.0
    h = np.array([[1.0, 1.0, 1.0], [1.1, 0.9, 1.0], [1.1, 0.9, 1.3]])
    step = potential_energy_change(h[1:], h[:-1], masses, g)
    np.testing.assert_allclose(step, [400 * 0.01 + 100 * 0.01, 25 * 0.09], rtol=1e-12)


def test_swing_metrics_streamed_one_by_one_equal_the_batch(arm, forehand):
    spline = SplineTrajectory.from_swing(forehand)
    swing = sample_swing(spline, arm, sample_times(0, 0.35, 0.0035))
    kin = swing.kinematics
    heights = com_heights(kin.positions, arm.com_fractions)
    j = swing.joints
    rows = []
    for i in range(len(j.times)):
        one = swing_metrics(arm, positions=j.positions[i], velocities=j.velocities[i],
                            accelerations=j.accelerations[i], points=kin.positions[i],
                            previous_heights=heights[i - 1] if i else None,
                            start_heights=heights[0])
        rows.append(one.values[0])
    np.testing.assert_allclose(np.array(rows), swing.metrics.values, rtol=1e-13, atol=1e-12)
    assert swing.metrics['potential_energy_change_step'][0] == 0.0
    assert swing.metrics['potential_energy_change_from_start'][0] == 0.0


def test_eq_10_readings(arm):
    qd = np.array([[1.0, -2.0, 0, 0, 0, 3.0]])
    qdd = np.array([[0, 0, 2.0, 0, -1.0, 0]])
    m = swing_metrics(arm, positions=np.deg2rad([[90, 0, 0, 0, 0, 0]]), velocities=qd,
                      accelerations=qdd, points=arm_kinematics(np.zeros(6), arm).positions)
    w = arm.weights('segmental_mass')
    assert m['inconsistency_segmental_mass'][0] == pytest.approx(w[0] + 2 * w[1] + 3 * w[5])
    assert m['nonsmoothness_segmental_mass'][0] == pytest.approx(4 * w[2] + w[4])
    assert m['stress_segmental_mass'][0] == 0.0
    assert m.names == metric_names(arm)


def _pipeline_swing(arm, forehand):
    """The swing as the demo samples it: every 0.0035 s of 0 .. 0.35 s (101 samples)."""
    return sample_swing(SplineTrajectory.from_swing(forehand), arm, sample_times(0, 0.35, 0.0035))


def test_peak_speeds_are_finite_differences_of_eqs_4(arm, forehand):
    """The model's analytic speeds against central differences of the closed forms (eqs.
    4a-4d) along a not-a-knot spline of Table 2 built apart from the package. The paper's
    text says impact near 0.15-0.2 s; its data put the racket's peak at 0.2555 s."""
    swing = _pipeline_swing(arm, forehand)
    independent = speeds_by_differences(swing.times)
    np.testing.assert_allclose(swing.point_motion[:, :3], independent[:, 1:], rtol=0, atol=1e-6)
    peaks = swing.peak_speeds()
    for k, point in ((1, 'elbow'), (2, 'wrist'), (3, 'racket_centre')):
        i = int(np.argmax(independent[:, k]))
        speed, at = peaks[point]
        assert speed == pytest.approx(independent[i, k], abs=1e-6), point
        assert at == pytest.approx(0.0035 * i, abs=1e-12), point
    assert peaks['racket_centre'][0] == pytest.approx(56.9746, abs=1e-4)
    assert peaks['racket_centre'][1] == pytest.approx(0.2555, abs=1e-12)  # sample 73
    # Between the samples the peak is a little higher and earlier: 57.05 m/s at 0.2548 s.
    fine = np.linspace(0.254, 0.256, 2001)  # 1 us apart
    model = sample_swing(SplineTrajectory.from_swing(forehand), arm, fine).point_motion[:, 2]
    np.testing.assert_allclose(model, speeds_by_differences(fine)[:, 3], rtol=0, atol=1e-6)
    assert fine[np.argmax(model)] == pytest.approx(0.254795, abs=2e-6)
    assert model.max() == pytest.approx(57.0546, abs=1e-4)


def _readme_demo():
    """The numbers of the README's demo output (swing-arm pipeline's summary)."""
    text = (REPO / 'README.md').read_text()
    peaks = {name: (float(v), float(t)) for name, v, t in re.findall(
        r'^  (elbow|wrist|racket_centre) +([\d.]+) m/s at ([\d.]+) s$', text, re.M)}
    stress = {name: tuple(map(float, values)) for name, *values in re.findall(
        r'^  (\w+_mass|segment_length) +([\d.]+) -> +([\d.]+) +\(([\d.]+) -> ([\d.]+)\)$',
        text, re.M)}
    energy = re.search(r'^potential energy \(eq\. 8\): ([\d.]+) \.\. ([\d.]+) J; largest step '
                       r'change \(eq\. 9\) ([\d.]+) J\^2 at ([\d.]+) s', text, re.M)
    assert len(peaks) == 3 and len(stress) == 3 and energy, 'README demo output not found'
    return peaks, stress, tuple(map(float, energy.groups()))


def _printed(value, text_value):
    """``value`` rounds to what the README prints (as many decimals as it shows)."""
    decimals = len(str(text_value).split('.')[1]) if '.' in str(text_value) else 0
    return value == pytest.approx(text_value, abs=0.5 * 10 ** -decimals + 1e-12)


def test_the_readme_demo_numbers_are_independent_calculations():
    """Every number of the README's demo summary, recomputed without the package: peak
    speeds by finite differences of eqs. 4a-4d, stress (eq. 7) by hand from Table 2's first
    and last rows, potential energy (eqs. 8-9) from the closed-form points and the centre of
    mass fractions (Winter: 0.436, 0.430; hand-to-racket 0.329) and masses 2.17, 1.27, 0.83."""
    peaks, stress, (energy_min, energy_max, step_max, step_at) = _readme_demo()
    t = np.arange(101) * 0.0035
    speeds = speeds_by_differences(t)
    for k, point in ((1, 'elbow'), (2, 'wrist'), (3, 'racket_centre')):
        i = int(np.argmax(speeds[:, k]))
        assert _printed(speeds[i, k], peaks[point][0]) and t[i] == pytest.approx(
            peaks[point][1], abs=1e-9), point
    first, last = np.abs(TABLE_2_DEG[0] - [90, 0, 0, 0, 0, 0]), np.abs(
        TABLE_2_DEG[-1] - [90, 0, 0, 0, 0, 0])
    weights = {'segmental_mass': [2.17, 2.17, 1.27, 1.27, 0.83, 0.83],
               'accumulated_mass': [4.27, 4.27, 2.10, 2.10, 0.83, 0.83],
               'segment_length': [28.04, 28.04, 30.69, 30.69, 56.20, 56.20]}
    for name, w in weights.items():
        start_deg, end_deg = float(np.dot(w, first)), float(np.dot(w, last))
        start_rad, end_rad, printed_start_deg, printed_end_deg = stress[name]
        assert _printed(start_deg, printed_start_deg) and _printed(end_deg, printed_end_deg)
        assert _printed(np.deg2rad(start_deg), start_rad), name
        assert _printed(np.deg2rad(end_deg), end_rad), name
    points = points_4abcd(TABLE_2_SPLINE(t))
    fractions, masses = (0.436, 0.430, 0.329), np.array([2.17, 1.27, 0.83])
    heights = np.stack([(points[:, j] + f * (points[:, j + 1] - points[:, j]))[:, 2]
                        for j, f in enumerate(fractions)], axis=1)
    energy = 9.81 * heights @ masses  # eq. 8: P = sum m g h, h above the ground
    assert _printed(energy.min(), energy_min) and _printed(energy.max(), energy_max)
    step = ((masses * 9.81) ** 2 * np.diff(heights, axis=0) ** 2).sum(axis=1)  # eq. 9
    assert _printed(step.max(), step_max)
    assert t[1 + int(np.argmax(step))] == pytest.approx(step_at, abs=1e-9)


def test_energy_along_the_swing_is_eqs_8_and_9_of_the_closed_forms(arm, forehand):
    swing = _pipeline_swing(arm, forehand)
    points = points_4abcd(TABLE_2_SPLINE(swing.times))
    np.testing.assert_allclose(swing.kinematics.positions, points, rtol=0, atol=1e-12)
    heights = np.stack([(points[:, j] + f * (points[:, j + 1] - points[:, j]))[:, 2]
                        for j, f in enumerate((0.436, 0.430, 0.329))], axis=1)
    masses = np.array([2.17, 1.27, 0.83])
    np.testing.assert_allclose(swing.metrics['potential_energy'], 9.81 * heights @ masses,
                               rtol=1e-14)
    step = ((masses * 9.81) ** 2 * np.diff(heights, axis=0) ** 2).sum(axis=1)
    np.testing.assert_allclose(swing.metrics['potential_energy_change_step'],
                               np.concatenate([[0.0], step]), rtol=1e-10, atol=1e-15)
    from_start = ((masses * 9.81) ** 2 * (heights - heights[0]) ** 2).sum(axis=1)
    np.testing.assert_allclose(swing.metrics['potential_energy_change_from_start'], from_start,
                               rtol=1e-10, atol=1e-15)

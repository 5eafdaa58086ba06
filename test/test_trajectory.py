"""The spline of Table 2: through every node, exact derivatives; the degree-10 fit of Figure 4."""

from __future__ import annotations

import numpy as np
import pytest

from closed_forms import TABLE_2_TIMES, least_squares_polynomial
from conftest import TABLE_2_DEG
from swing_arm_ros.model.swing.trajectory import SplineTrajectory, fit_polynomial, sample_times


@pytest.fixture(scope='module')
def spline(forehand):
    return SplineTrajectory.from_swing(forehand)


def test_spline_passes_through_all_18_nodes(spline, forehand):
    at_nodes = np.rad2deg(spline.positions(forehand.times))
    np.testing.assert_allclose(at_nodes, TABLE_2_DEG, rtol=0, atol=1e-9)


def test_derivatives_agree_with_finite_differences(spline):
    t = np.linspace(0.001, 0.349, 2001)
    h = 1e-6
    fd_velocity = (spline.positions(t + h) - spline.positions(t - h)) / (2 * h)
    fd_acceleration = (spline.velocities(t + h) - spline.velocities(t - h)) / (2 * h)
    scale_v = np.abs(spline.velocities(t)).max()
    scale_a = np.abs(spline.accelerations(t)).max()
    np.testing.assert_allclose(spline.velocities(t), fd_velocity, rtol=0, atol=1e-6 * scale_v)
    np.testing.assert_allclose(spline.accelerations(t), fd_acceleration, rtol=0,
                               atol=1e-6 * scale_a)


def test_not_a_knot_ends_match_matlab_spline(spline, forehand):
    # Not-a-knot: the third derivative is continuous at the second and the second-last knot,
    # i.e. the first two (and last two) cubic pieces are one cubic.
    t = forehand.times
    third = spline._spline.derivative(3)
    for knot in (t[1], t[-2]):
        left, right = third(knot - 1e-9), third(knot + 1e-9)
        np.testing.assert_allclose(left, right, rtol=1e-6, atol=1e-6)
    # ... and it is not a natural spline: the end curvature is not zero.
    assert np.abs(spline.accelerations(t[0])).max() > 1.0


def test_degree_10_polynomial_misses_a_node_of_q1_and_the_spline_none(spline, forehand):
    q1 = forehand.angles_deg[:, 0]
    poly = fit_polynomial(forehand.times, q1, 10)
    fine = np.linspace(0, 0.35, 701)
    independent = least_squares_polynomial(TABLE_2_TIMES, TABLE_2_DEG[:, 0], 10, fine)
    np.testing.assert_allclose(poly(fine), independent, rtol=0, atol=1e-8)
    poly_miss = np.abs(poly(forehand.times) - q1)
    spline_miss = np.abs(np.rad2deg(spline.positions(forehand.times)[:, 0]) - q1)
    assert poly_miss.max() > 1.0, poly_miss
    assert spline_miss.max() < 1e-9


def test_polynomial_of_full_degree_interpolates(forehand):
    q1 = forehand.angles_deg[:, 0]
    poly = fit_polynomial(forehand.times, q1, 17)
    np.testing.assert_allclose(poly(forehand.times), q1, atol=1e-6)
    with pytest.raises(ValueError):
        fit_polynomial(forehand.times, q1, 18)


def test_sample_times_give_the_papers_100_marks():
    t = sample_times(0.0, 0.35, 0.0035)
    assert len(t) == 101
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.35, abs=1e-15)
    np.testing.assert_allclose(np.diff(t), 0.0035, atol=1e-15)
    assert len(sample_times(0.0, 0.35, 0.001)) == 351
    with pytest.raises(ValueError):
        sample_times(0, 1, 0)


def _uneven_knots(rng, count):
    """Strictly increasing knot times, intervals from 0.01 to 10 in random order."""
    return np.cumsum(rng.uniform(0.01, 1.0, count) * rng.choice([1.0, 10.0], count))


#: Our spline minus scipy's, relative to the largest value, per derivative order. Both solve
#: the same system by different eliminations; on 1000 seeds of this test the largest
#: differences were 3.3e-12, 5.0e-12, 3.4e-11 and 2.6e-10 (the third derivative, a
#: difference of slopes over h^2, is the worst conditioned; against exact rational
#: arithmetic ours was no further off than scipy's).
SCIPY_TOLERANCE = (1e-10, 1e-10, 1e-9, 1e-8)


@pytest.mark.parametrize('count', [2, 3, 4, 5, 18, 200])
def test_spline_equals_scipys_not_a_knot_cubic(rng, count):
    # The spline is ours (numpy, so trajectory_node needs no scipy); scipy's CubicSpline with
    # bc_type='not-a-knot' is the independent reference: values, 1st-3rd derivatives, at the
    # knots, between them and beyond both ends, for 1, 6 and K columns of values.
    from scipy.interpolate import CubicSpline

    from swing_arm_ros.model.swing.cubic_spline import not_a_knot_spline
    x = _uneven_knots(rng, count)
    times = np.concatenate([x, rng.uniform(x[0] - 1.0, x[-1] + 1.0, 300)])
    for values in (rng.normal(size=count), rng.normal(size=(count, 6)), np.eye(count)):
        ours, scipys = not_a_knot_spline(x, values), CubicSpline(x, values, axis=0)
        for order, tolerance in enumerate(SCIPY_TOLERANCE):
            got = (ours.derivative(order) if order else ours)(times)
            want = scipys(times, order)
            assert got.shape == want.shape
            np.testing.assert_allclose(got, want, rtol=0,
                                       atol=tolerance * (np.abs(want).max() + 1))


def test_spline_of_table_2_equals_scipys_to_1e_12(spline, forehand):
    from scipy.interpolate import CubicSpline
    reference = CubicSpline(forehand.times, forehand.angles_rad, axis=0, bc_type='not-a-knot')
    t = np.linspace(-0.01, 0.36, 3701)
    for got, order in ((spline.positions(t), 0), (spline.velocities(t), 1),
                       (spline.accelerations(t), 2)):
        want = reference(t, order)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
    assert spline.positions(0.1).shape == (6,)


def test_spline_refuses_knots_it_cannot_interpolate():
    from swing_arm_ros.model.swing.cubic_spline import not_a_knot_spline
    for times, values, message in (([0.0], [1.0], 'at least 2'),
                                   ([0.0, 1.0, 1.0, 2.0], np.zeros(4), 'strictly increasing'),
                                   ([0.0, np.nan, 2.0], np.zeros(3), 'strictly increasing'),
                                   ([0.0, 1.0, 2.0], np.zeros(4), '3 knot times')):
        with pytest.raises(ValueError, match=message):
            not_a_knot_spline(np.array(times), np.array(values))

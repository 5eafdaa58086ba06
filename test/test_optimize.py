"""The optimizer's mathematics: the spline as a matrix, the per-swing costs and their
gradients, the constraints' Jacobians, two problems with known answers, the reachable speed.

Every reference is computed here independently: scipy's CubicSpline of the knots, the
trapezoid rule, eqs. 7-10 and Marler's discomfort by hand on the closed forms' points,
Pinocchio's RNEA on the shipped URDF, finite differences of whole costs, and the
least-squares solution of a quadratic problem by a linear solve.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from closed_forms import points_4abcd
from swing_arm_ros.errors import OptimizationError
from swing_arm_ros.model.arm.arm_model import ArmModel
from swing_arm_ros.model.arm.kinematics import arm_kinematics
from swing_arm_ros.model.optimization.optimize import (SwingProblem, optimize_swing, peak_speed_time,
                                          reachable_speed, recorded_impact)
from swing_arm_ros.model.swing.spline_basis import spline_basis, subdivided_times
from swing_arm_ros.model.optimization.swing_constraints import (Bounds, KnotMap, SwingConstraints,
                                                   range_bounds)
from swing_arm_ros.model.costs.swing_costs import (KINDS, SwingCosts, cost_definitions, parse_cost,
                                             sample_partials)
from swing_arm_ros.model.swing.trajectory import SplineTrajectory
from urdf_peer import rnea_torques

PERIOD = 0.0035
COST_NAMES = tuple(cost_definitions(ArmModel()))


@pytest.fixture(scope='module')
def grid(forehand):
    return np.arange(101) * PERIOD  # 0 .. 0.35 s, the pipeline's samples


@pytest.fixture(scope='module')
def wobbled(forehand):
    """The forehand's knots moved by up to 0.1 rad (a point away from any special case)."""
    return forehand.angles_rad + 0.1 * np.sin(np.arange(108.0) * 1.7).reshape(18, 6)


def test_spline_basis_is_the_not_a_knot_spline(forehand, wobbled):
    times = np.linspace(0.0, 0.35, 337)
    basis = spline_basis(forehand.times, times)
    spline = CubicSpline(forehand.times, wobbled, bc_type='not-a-knot')
    q, qd, qdd = basis.joint_samples(wobbled)
    np.testing.assert_allclose(q, spline(times), rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, spline(times, 1), rtol=0, atol=1e-10)
    np.testing.assert_allclose(qdd, spline(times, 2), rtol=0, atol=1e-8)
    parts = subdivided_times(forehand.times, 4)
    assert len(parts) == 17 * 4 + 1 and set(forehand.times) <= set(parts)


#: Eq. 7's weight sets and neutral posture (the paper), the range of motion (docs/dynamics.md's
#: table, degrees) and Winter's centre-of-mass fractions, typed in for the references below.
WEIGHTS = {'segmental_mass': np.array([2.17, 2.17, 1.27, 1.27, 0.83, 0.83]),
           'accumulated_mass': np.array([4.27, 4.27, 2.10, 2.10, 0.83, 0.83]),
           'segment_length': np.array([28.04, 28.04, 30.69, 30.69, 56.20, 56.20])}
NEUTRAL = np.deg2rad([90.0, 0.0, 0.0, 0.0, 0.0, 0.0])
RANGES = np.deg2rad([[-90, 130], [-60, 180], [0, 150], [-170, -10], [-70, 80], [-20, 30]])
FRACTIONS, MASSES, GRAVITY = np.array([0.436, 0.430, 0.329]), np.array([2.17, 1.27, 0.83]), 9.81


def _marler_discomfort(q):
    """Marler et al. 2005 as Abdel-Malek and Arora print it (eqs. 3.13-3.16), G = 1e6 and
    gamma 1, typed in here: (1/G) sum dq^2 + sum of the two penalties."""
    lower, upper = RANGES[:, 0], RANGES[:, 1]
    span = upper - lower

    def penalty(r):
        return (0.5 * (np.sin(5.0 * r + 1.571) + 1.0)) ** 100

    return ((((q - NEUTRAL) / span) ** 2).sum(axis=1) / 1e6
            + (penalty((upper - q) / span) + penalty((q - lower) / span)).sum(axis=1))


def _com_heights(q):
    """Heights (N, 3) of the segments' centres of mass on the lines of eqs. 4a-4d's points."""
    points = points_4abcd(q)
    return np.stack([points[:, j, 2] + f * (points[:, j + 1, 2] - points[:, j, 2])
                     for j, f in enumerate(FRACTIONS)], axis=1)


def test_costs_are_eqs_7_to_10_discomfort_and_effort_integrated(forehand, arm, grid):
    """Each per-swing cost against its integrand computed here (eqs. 7, 9 and 10 by hand on
    eqs. 4a-4d's points, Marler's discomfort typed in, the effort from Pinocchio's RNEA on
    the shipped URDF), integrated by the trapezoid rule on the same grid."""
    spline = CubicSpline(forehand.times, forehand.angles_rad, bc_type='not-a-knot')
    q, qd, qdd = spline(grid), spline(grid, 1), spline(grid, 2)
    values = SwingCosts(arm, grid, start_positions=q[0], reference_positions=q).values(q, qd,
                                                                                       qdd)
    assert set(values) == set(cost_definitions(arm))
    heights = _com_heights(q)
    integrands = {f'stress_{name}': np.abs(q - NEUTRAL) @ w for name, w in WEIGHTS.items()}
    integrands['inconsistency_segmental_mass'] = np.abs(qd) @ WEIGHTS['segmental_mass']
    integrands['nonsmoothness_segment_length'] = qdd ** 2 @ WEIGHTS['segment_length']
    integrands['discomfort'] = _marler_discomfort(q)
    integrands['potential_energy_change_from_start'] = (
        (MASSES * GRAVITY) ** 2 * (heights - heights[0]) ** 2).sum(axis=1)
    integrands['effort'] = (rnea_torques(q, qd, qdd) ** 2).sum(axis=1)
    for name, integrand in integrands.items():
        assert values[name] == pytest.approx(np.trapezoid(integrand, grid), rel=1e-12), name
    assert values['effort'] == pytest.approx(96958.157, rel=1e-7)  # docs/optimizer.md: 9.696e4
    assert values['displacement'] == 0.0
    # eq. 9 per second: (m g dh/dt)^2 with dh/dt by central differences of the COM heights
    h = 1e-6
    rate = ((_com_heights(spline(grid + h)) - _com_heights(spline(grid - h))) / (2 * h)
            * MASSES * GRAVITY) ** 2
    assert values['potential_energy_change'] == pytest.approx(
        np.trapezoid(rate.sum(axis=1), grid), rel=1e-7)
    # ... and the sum of eq. 9's step changes over the period, to the sampling
    step = np.concatenate([[0.0], ((MASSES * GRAVITY) ** 2
                                   * np.diff(heights, axis=0) ** 2).sum(axis=1)])
    assert values['potential_energy_change'] == pytest.approx(
        np.trapezoid(step, grid) / PERIOD ** 2, rel=0.05)


@pytest.mark.parametrize('name', COST_NAMES)
def test_cost_gradients_match_finite_differences(name, forehand, arm, grid, wobbled):
    basis = spline_basis(forehand.times, grid)
    costs = SwingCosts(arm, grid, start_positions=wobbled[0],
                       reference_positions=basis.values @ forehand.angles_rad)

    def total(knots):
        return costs.sample_gradients({name: 1.0}, *basis.joint_samples(knots))[0]

    value, sample_gradient = costs.sample_gradients({name: 1.0}, *basis.joint_samples(wobbled))
    gradient = sum(matrix.T @ sample_gradient[kind]
                   for matrix, kind in zip(basis.matrices, KINDS))
    for k, j in ((1, 0), (4, 1), (8, 2), (11, 3), (14, 4), (17, 5), (9, 5), (3, 3)):
        step = np.zeros_like(wobbled)
        step[k, j] = 1e-6
        numeric = (total(wobbled + step) - total(wobbled - step)) / 2e-6
        assert gradient[k, j] == pytest.approx(numeric, rel=2e-5, abs=1e-7 * abs(value)), (k, j)


def test_sample_partials_are_exact_for_a_quadratic():
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.normal(size=(5, 6)) for _ in range(3))

    def function(q, qd, qdd):
        return np.stack([(q ** 2).sum(-1), (qd * qdd).sum(-1)], axis=-1)

    value, partials = sample_partials(function, q, qd, qdd)
    np.testing.assert_allclose(value[:, 0], (q ** 2).sum(1), rtol=1e-15)
    np.testing.assert_allclose(partials['q'][:, 0], 2 * q, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(partials['qd'][:, 1], qdd, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(partials['qdd'][:, 1], qd, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(partials['q'][:, 1], 0.0)


def test_constraint_jacobian_matches_finite_differences(forehand, arm, wobbled):
    trajectory = SplineTrajectory.from_swing(forehand)
    bounds = Bounds(limits=arm.joint_limits_rad, impact=recorded_impact(trajectory, arm),
                    max_joint_speed=np.full(6, 30.0), max_torque=np.full(6, 300.0))
    knot_map = KnotMap(forehand.times, wobbled, np.arange(1, 18))
    times = subdivided_times(forehand.times, 2)[1:]
    constraints = SwingConstraints(arm, knot_map, bounds, times)
    x = knot_map.variables(wobbled)
    g, jac = constraints.evaluate(x)
    # range, speed and torque: 12 rows per time each (6 joints, two sides); impact: 2
    assert g.shape == (36 * len(times) + 2,)
    assert jac.shape == (g.size, 102) and constraints.slack.shape == g.shape
    for column in (0, 13, 47, 62, 101):
        e = np.zeros_like(x)
        e[column] = 1e-6
        numeric = (constraints.evaluate(x + e)[0] - constraints.evaluate(x - e)[0]) / 2e-6
        np.testing.assert_allclose(jac[:, column], numeric, rtol=1e-5, atol=1e-6)


def test_range_allowance_lasts_the_first_knot_interval(forehand, arm):
    times = np.array([0.0, 0.01, 0.0205, forehand.times[1], 0.1])
    lower, upper = range_bounds(times, forehand.times, forehand.angles_rad[0],
                                arm.joint_limits_rad)
    q6_start = np.deg2rad(-45.0)  # 25 deg past radial deviation's 20 deg
    np.testing.assert_allclose(lower[:3, 5], q6_start)
    np.testing.assert_allclose(lower[3:, 5], np.deg2rad(-20.0))
    np.testing.assert_allclose(lower[:, :5], arm.joint_limits_rad[:5, 0][None].repeat(5, 0))
    np.testing.assert_allclose(upper, arm.joint_limits_rad[:, 1][None].repeat(5, 0))


def _problem(forehand, weights, bounds, end=None):
    return SwingProblem(knot_times=forehand.times, reference_angles=forehand.angles_rad,
                        cost_weights=weights, bounds=bounds, fix_end=end is not None,
                        end_angles=end)


def _spline_matrices(times, grid):
    return CubicSpline(times, np.eye(len(times)), bc_type='not-a-knot')(grid)


def test_least_displacement_with_a_moved_end_is_the_least_squares_solution(forehand, arm,
                                                                           grid):
    """Start and end fixed, the end moved by 0.3 rad; cost: integral of |q - q_recorded|^2.
    The cost is quadratic in the free knots: its minimum solves the normal equations."""
    end = forehand.angles_rad[-1] + 0.3
    result = optimize_swing(_problem(forehand, {'displacement': 1.0},
                                     Bounds(limits=None, impact=None), end), arm)
    spline = _spline_matrices(forehand.times, grid)
    weights = np.trapezoid(np.eye(len(grid)), grid, axis=1)
    free = spline[:, 1:-1]
    target = (spline @ forehand.angles_rad - np.outer(spline[:, 0], forehand.angles_rad[0])
              - np.outer(spline[:, -1], end))
    expected = np.linalg.solve(free.T @ (weights[:, None] * free),
                               free.T @ (weights[:, None] * target))
    assert result.converged
    np.testing.assert_allclose(result.knot_angles[1:-1], expected, rtol=0, atol=1e-4)
    np.testing.assert_array_equal(result.knot_angles[0], forehand.angles_rad[0])
    np.testing.assert_array_equal(result.knot_angles[-1], end)


def _assert_smoothest_swing_is_the_straight_line(forehand, arm):
    """Cost: integral of sum w (d2q/dt2)^2 with both ends fixed; zero only for a spline
    linear in time, so the knots lie on the line between the two postures."""
    end = forehand.angles_rad[-1] + 0.3
    result = optimize_swing(_problem(forehand, {'nonsmoothness_segmental_mass': 1.0},
                                     Bounds(limits=None, impact=None), end), arm)
    share = (forehand.times - forehand.times[0]) / (forehand.times[-1] - forehand.times[0])
    line = forehand.angles_rad[0] + np.outer(share, end - forehand.angles_rad[0])
    assert result.converged
    np.testing.assert_allclose(result.knot_angles, line, rtol=0, atol=1e-3)
    assert result.cost < 1e-6 * 9.7e5  # of the recorded swing's 9.7e5


@pytest.mark.slow
def test_smoothest_swing_between_two_postures_is_a_straight_line(forehand, arm):
    _assert_smoothest_swing_is_the_straight_line(forehand, arm)


@pytest.mark.slow
@pytest.mark.parametrize('seed', [3, 4, 5])
def test_the_smoothest_swing_does_not_hang_on_the_last_bits(forehand, arm, monkeypatch, seed):
    """The spline's matrices changed in their last bits (2e-16 relative, as another BLAS or
    another spline solver rounds them) give the same optimum. Before the objective was
    rescaled where SLSQP stopped, these seeds stopped it at a cost of 14.4 (knots 0.078 rad
    off the line), SLSQP's ftol being absolute on the cost over its first value 1.3e8."""
    import swing_arm_ros.model.optimization.optimize as optimize_module
    rng = np.random.default_rng(seed)

    def nudged(knot_times, times):
        basis = spline_basis(knot_times, times)
        return type(basis)(knot_times=basis.knot_times, times=basis.times, **{
            name: matrix * (1 + 2e-16 * rng.standard_normal(matrix.shape))
            for name, matrix in (('values', basis.values), ('first', basis.first),
                                 ('second', basis.second))})

    monkeypatch.setattr(optimize_module, 'spline_basis', nudged)
    _assert_smoothest_swing_is_the_straight_line(forehand, arm)


def test_reachable_speed_bounds_every_swing_in_range(forehand, arm):
    """No knots inside the ranges move the racket centre faster than the bound at impact."""
    trajectory = SplineTrajectory.from_swing(forehand)
    impact = recorded_impact(trajectory, arm)
    bounds = Bounds(limits=arm.joint_limits_rad, impact=impact)
    bound = reachable_speed(_problem(forehand, {'effort': 1.0}, bounds), arm)
    rng = np.random.default_rng(5)
    limits = arm.joint_limits_rad
    knots = rng.uniform(limits[:, 0], limits[:, 1], size=(2000, 18, 6))
    # the extremes of the box, where the bound is nearly attained
    knots[:1000] = np.where(rng.random((1000, 18, 6)) < 0.5, limits[:, 0], limits[:, 1])
    knots[:, 0] = forehand.angles_rad[0]
    spline = CubicSpline(forehand.times, knots, axis=1, bc_type='not-a-knot')
    kin = arm_kinematics(spline(impact.time), arm, velocities=spline(impact.time, 1))
    speeds = kin.speeds[:, 3]
    assert speeds.max() < bound
    # docs/optimizer.md's rule, computed here: dq_j/dt at the impact time is linear in the knots
    # (scipy's spline of the unit vectors gives the weights); over the box of ranges, with
    # the start knot fixed, its largest magnitude is the sum of |weight| x the far end; the
    # racket centre is at most l1 + l2 + l3 from q1's and q2's axes, l2 + l3 from q3's and l3
    # from the others'.
    weights = CubicSpline(forehand.times, np.eye(len(forehand.times)),
                          bc_type='not-a-knot')(impact.time, 1)
    start = weights[0] * forehand.angles_rad[0]
    free = weights[1:, None]
    top = start + np.where(free > 0, free * RANGES[:, 1], free * RANGES[:, 0]).sum(axis=0)
    bottom = start + np.where(free > 0, free * RANGES[:, 0], free * RANGES[:, 1]).sum(axis=0)
    reach = np.array([0.2804 + 0.3069 + 0.5620] * 2 + [0.3069 + 0.5620] + [0.5620] * 3)
    assert bound == pytest.approx(np.maximum(np.abs(top), np.abs(bottom)) @ reach, rel=1e-12)
    assert bound == pytest.approx(1029.5, abs=0.05)  # docs/optimizer.md's value, to its digits
    with pytest.raises(OptimizationError, match='cannot reach 2000.0 m/s'):
        optimize_swing(_problem(forehand, {'effort': 1.0}, Bounds(
            limits=limits, impact=recorded_impact(trajectory, arm, racket_speed=2000.0))), arm)


def test_impact_is_the_recorded_peak_racket_speed(forehand, arm):
    trajectory = SplineTrajectory.from_swing(forehand)
    fine = np.arange(0.25, 0.26, 1e-6)
    kin = arm_kinematics(trajectory.positions(fine), arm, velocities=trajectory.velocities(fine))
    at = peak_speed_time(trajectory, arm)
    assert at == pytest.approx(fine[np.argmax(kin.speeds[:, 3])], abs=2e-6)
    impact = recorded_impact(trajectory, arm)
    assert impact.speed == pytest.approx(kin.speeds[:, 3].max(), rel=1e-9)
    slow = recorded_impact(trajectory, arm, racket_speed=33.0)
    np.testing.assert_allclose(slow.velocity, impact.velocity * 33.0 / impact.speed)
    for bad in (0.0, -0.1, 0.36, float('nan')):
        with pytest.raises(OptimizationError, match='outside the swing'):
            recorded_impact(trajectory, arm, impact_time=bad)


@pytest.mark.parametrize('text, message', [
    ('efort', "unknown cost 'efort'"), ('effort=x', 'must be a number'),
    ('effort=-1', 'finite number >= 0'), ('effort=0', 'at least one cost weight'),
    ('effort,effort=2', 'named twice'), ('effort=inf', 'finite number >= 0')])
def test_bad_costs_are_one_line_errors(arm, text, message):
    with pytest.raises(OptimizationError, match=message) as error:
        parse_cost(text, arm)
    assert '\n' not in str(error.value)


def test_weighted_sums_parse(arm):
    assert parse_cost('effort', arm) == {'effort': 1.0}
    assert parse_cost(' stress_segmental_mass=1, effort=0.01', arm) == {
        'stress_segmental_mass': 1.0, 'effort': 0.01}


def test_a_time_limit_keeps_the_best_iterate_whatever_the_machines_speed(forehand, arm):
    """No constraints: every iterate is feasible, so max_seconds=0 stops SLSQP at its first
    iterate (the clock has always passed 0 by then) and keeps it, not converged."""
    end = forehand.angles_rad[-1] + 0.3
    result = optimize_swing(_problem(forehand, {'displacement': 1.0},
                                     Bounds(limits=None, impact=None), end), arm,
                            max_seconds=0.0)
    assert not result.converged and result.message == 'stopped at --max-seconds 0'
    assert result.iterations == 1 and len(result.history) == 1
    np.testing.assert_array_equal(result.knot_angles[-1], end)

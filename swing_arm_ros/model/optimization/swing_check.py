"""How a swing meets an optimization's bounds, and what it costs: the numbers
``swing-arm optimize`` prints for the recorded swing and for its optimum, by direct
evaluation of the spline through the knots (not the solver's own constraint values).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arm.arm_model import ArmModel
from ..arm.dynamics import inverse_dynamics
from ..arm.kinematics import arm_kinematics
from ..costs.swing_costs import SwingCosts
from ..swing.spline_basis import spline_basis
from ..swing.trajectory import SplineTrajectory, sample_times
from .swing_constraints import Bounds, range_bounds

#: Step of the fine grid of the checks, s (10 us).
FINE_STEP = 1.0e-5


def check_swing(problem, arm: ArmModel, knots: np.ndarray, *,
                fine_step: float = FINE_STEP) -> dict[str, float]:
    """How a swing's knots (K, 6) meet ``problem``'s bounds: the racket centre's position
    error (m), velocity error (fraction of the target speed) and speed at the impact time;
    the worst range excess (rad) on a ``fine_step`` grid after the start (with the start
    posture's first-interval allowance); the largest joint speed and torque against their
    bounds (ratios, same grid)."""
    bounds: Bounds = problem.bounds
    knot_times = np.asarray(problem.knot_times, dtype=float)
    trajectory = SplineTrajectory(knot_times, knots)
    out: dict[str, float] = {}
    if bounds.impact is not None:
        impact = bounds.impact
        kin = arm_kinematics(trajectory.positions(impact.time), arm,
                             velocities=trajectory.velocities(impact.time))
        out['position_error_m'] = float(np.linalg.norm(kin.positions[0, 3] - impact.position))
        out['velocity_error_fraction'] = float(
            np.linalg.norm(kin.velocities[0, 3] - impact.velocity) / impact.speed)
        out['racket_speed_m_s'] = float(np.linalg.norm(kin.velocities[0, 3]))
    times = sample_times(trajectory.start, trajectory.end, fine_step)
    q = trajectory.positions(times)
    out['worst_range_excess_rad'] = 0.0
    if bounds.limits is not None:
        lower, upper = range_bounds(times, knot_times, knots[0], bounds.limits)
        after = times > knot_times[0]
        excess = np.maximum(lower - q, q - upper)[after]
        out['worst_range_excess_rad'] = float(max(0.0, excess.max()))
    if bounds.max_joint_speed is not None:
        out['joint_speed_ratio'] = float(
            (np.abs(trajectory.velocities(times)) / bounds.max_joint_speed).max())
    if bounds.max_torque is not None:
        tau = inverse_dynamics(q, trajectory.velocities(times), trajectory.accelerations(times),
                               arm).torques
        out['torque_ratio'] = float((np.abs(tau) / bounds.max_torque).max())
    return out


@dataclass(frozen=True)
class SwingEvaluation:
    """One swing's numbers: every per-swing cost (by name), the checks of
    :func:`check_swing`, per joint the peak |tau| (N m) and peak |dq/dt| (rad/s) on the
    fine grid, and per joint the largest excess over its normal range (rad, signed: + above
    the upper limit; with the optimization's allowance for a joint that starts outside)."""

    costs: dict[str, float]
    checks: dict[str, float]
    peak_torques: np.ndarray
    peak_joint_speeds: np.ndarray
    range_excess: np.ndarray


def evaluate_swing(problem, arm: ArmModel, knots: np.ndarray, *, cost_period: float,
                   fine_step: float = FINE_STEP) -> SwingEvaluation:
    """:class:`SwingEvaluation` of knots (K, 6) rad; costs on the ``cost_period`` grid, the
    displacement from ``problem.reference_angles``."""
    knot_times = np.asarray(problem.knot_times, dtype=float)
    times = sample_times(knot_times[0], knot_times[-1], cost_period)
    basis = spline_basis(knot_times, times)
    costs = SwingCosts(arm, times, start_positions=knots[0],
                       reference_positions=basis.values @ problem.reference_angles)
    values = costs.values(*basis.joint_samples(knots))
    trajectory = SplineTrajectory(knot_times, knots)
    fine = sample_times(knot_times[0], knot_times[-1], fine_step)
    q, qd = trajectory.positions(fine), trajectory.velocities(fine)
    tau = inverse_dynamics(q, qd, trajectory.accelerations(fine), arm).torques
    lower, upper = range_bounds(fine, knot_times, knots[0], arm.joint_limits_rad)
    after = fine > knot_times[0]
    above, below = (q - upper)[after].max(axis=0), (q - lower)[after].min(axis=0)
    excess = np.where(above > -below, np.maximum(above, 0), np.minimum(below, 0))
    return SwingEvaluation(costs=values, checks=check_swing(problem, arm, knots,
                                                            fine_step=fine_step),
                           peak_torques=np.abs(tau).max(axis=0),
                           peak_joint_speeds=np.abs(qd).max(axis=0), range_excess=excess)

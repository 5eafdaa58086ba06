"""A whole swing computed offline: spline samples, joint points, point motion, inverse
dynamics and metrics.

This is the model's one entry point for N samples at once (``swing-arm simulate``, reports,
tests); the live nodes call the same functions with N = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm.arm_model import ArmModel
from .arm.dynamics import ArmDynamics, inverse_dynamics
# POINT_MOTION_NAMES and point_motion moved to .kinematics; still importable from here.
from .arm.kinematics import (MOVING_POINTS, POINT_MOTION_NAMES, ArmKinematics,  # noqa: F401
                             arm_kinematics, point_motion)
from .costs.metrics import SwingMetrics, swing_metrics
from .swing.trajectory import JointSamples, SplineTrajectory


@dataclass(frozen=True)
class SampledSwing:
    """Everything the pipeline publishes, for N samples of one swing."""

    joints: JointSamples
    kinematics: ArmKinematics
    point_motion: np.ndarray
    metrics: SwingMetrics
    dynamics: ArmDynamics

    @property
    def times(self) -> np.ndarray:
        return self.joints.times

    def peak_speeds(self) -> dict[str, tuple[float, float]]:
        """For elbow, wrist and racket centre: (peak speed m/s, swing time s of the peak)."""
        return peak_speeds(self.times, self.point_motion)


def peak_speeds(times: np.ndarray, motion: np.ndarray) -> dict[str, tuple[float, float]]:
    """(peak speed m/s, time of the peak) of each moving point, from point-motion rows."""
    speeds = motion[:, :len(MOVING_POINTS)]
    peaks = np.argmax(speeds, axis=0)
    return {name: (float(speeds[i, k]), float(times[i]))
            for k, (name, i) in enumerate(zip(MOVING_POINTS, peaks))}


def sample_swing(trajectory: SplineTrajectory, arm: ArmModel, times: np.ndarray) -> SampledSwing:
    """Evaluate the spline, the chain (eqs. 1-4), the inverse dynamics and the metrics
    (eqs. 7-10 and after) at ``times``."""
    joints = trajectory.sample(times)
    kin = arm_kinematics(joints.positions, arm, velocities=joints.velocities,
                         accelerations=joints.accelerations)
    dynamics = inverse_dynamics(joints.positions, joints.velocities, joints.accelerations, arm)
    metrics = swing_metrics(arm, positions=joints.positions, velocities=joints.velocities,
                            accelerations=joints.accelerations, points=kin.positions,
                            dynamics=dynamics)
    return SampledSwing(joints=joints, kinematics=kin, point_motion=point_motion(kin),
                        metrics=metrics, dynamics=dynamics)

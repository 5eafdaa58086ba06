"""``swing-arm simulate``: a swing file to a rosbag2 bag offline, without DDS.

The bag holds the same topics, types and message contents the live pipeline publishes
(see :mod:`swing_arm_ros.topics`); stamps start at the wall-clock time of the run and are
spaced by the swing's own time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import messages, topics
from .arm_model import ArmModel
from .bag_writer import SwingBagWriter
from .markers import MarkerStyle, arm_markers
from .metrics import metric_names
from .sampled_swing import POINT_MOTION_NAMES, SampledSwing, sample_swing
from .swing_file import SwingData
from .trajectory import SplineTrajectory, sample_times

#: The paper's Figure 7 spacing: 100 marks over 0.35 s.
DEFAULT_SAMPLE_PERIOD = 0.0035


@dataclass(frozen=True)
class Simulation:
    """What a simulation wrote: the bag, its per-topic counts and the swing it computed."""

    bag_path: Path
    counts: dict[str, int]
    swing: SampledSwing
    compute_seconds: float
    write_seconds: float


def simulate(swing: SwingData, bag_path: Path, *, arm: ArmModel | None = None,
             sample_period: float = DEFAULT_SAMPLE_PERIOD,
             start_ns: int | None = None,
             marker_style: MarkerStyle | None = None,
             bag_options: dict | None = None) -> Simulation:
    """Sample ``swing`` every ``sample_period`` s of swing time and write every topic to a bag.

    ``bag_options`` go to :class:`~.bag_writer.SwingBagWriter` (storage, version, compression).
    """
    arm = arm or ArmModel()
    style = marker_style or MarkerStyle()
    started = time.perf_counter()
    trajectory = SplineTrajectory.from_swing(swing)
    times = sample_times(trajectory.start, trajectory.end, sample_period)
    sampled = sample_swing(trajectory, arm, times)
    quaternions = sampled.kinematics.quaternions()
    computed = time.perf_counter()

    start_ns = time.time_ns() if start_ns is None else int(start_ns)
    stamps = start_ns + np.round((times - times[0]) * 1e9).astype(np.int64)
    names = metric_names(arm)
    joints, kin = sampled.joints, sampled.kinematics
    with SwingBagWriter(bag_path, **(bag_options or {})) as bag:
        knot_q = trajectory.knot_angles
        bag.write(topics.KNOTS, start_ns, messages.knots(
            start_ns, trajectory.knot_times, knot_q, trajectory.velocities(trajectory.knot_times),
            trajectory.accelerations(trajectory.knot_times)))
        for i, stamp in enumerate(stamps.tolist()):
            bag.write(topics.JOINT_TRAJECTORY, stamp, messages.joint_trajectory(
                stamp, times[i] - times[0], joints.positions[i], joints.velocities[i],
                joints.accelerations[i]))
            bag.write(topics.JOINT_STATES, stamp, messages.joint_state(
                stamp, joints.positions[i], joints.velocities[i]))
            bag.write(topics.POSES, stamp, messages.pose_array(
                stamp, kin.positions[i], quaternions[i]))
            bag.write(topics.POINT_MOTION, stamp, messages.named_scalars(
                stamp, POINT_MOTION_NAMES, sampled.point_motion[i]))
            if i % style.every == 0:
                trail = kin.positions[max(0, i - style.trail_length + 1):i + 1, 3]
                bag.write(topics.MARKERS, stamp, arm_markers(
                    stamp, kin.positions[i], quaternions[i, 3], trail, style))
            bag.write(topics.METRICS, stamp, messages.named_scalars(
                stamp, names, sampled.metrics.values[i]))
        bag.write(topics.END, int(stamps[-1]), messages.end_of_swing(len(stamps)))
    written = time.perf_counter()
    return Simulation(bag_path=bag.path, counts=dict(bag.counts), swing=sampled,
                      compute_seconds=computed - started, write_seconds=written - computed)

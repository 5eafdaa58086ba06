"""Model, offline (no DDS): per-sample cost of the spline, FK, point motion and metrics at
N = 1e3 .. 1e6 beside baselines (batched matrices, scipy quaternions, Pinocchio), and the
per-sample work each node does around DDS (N = 1)."""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from .timing import best_seconds, linear_fit, mean_call_us


def batched_matrix_fk(q: np.ndarray, arm: Any) -> tuple[np.ndarray, np.ndarray]:
    """Baseline: the batched product of the seven 4x4 matrices of eq. 1 (N, 7, 4, 4).

    The textbook vectorization: each row's homogeneous transform built for all N samples,
    multiplied with ``np.matmul``; returns the four points (N, 4, 3) and their frames'
    rotations (N, 4, 3, 3), as :func:`~.kinematics.arm_kinematics` defines them.
    """
    from ...model.arm.kinematics import DH_TABLE, ORIGIN_FRAMES, POINT_FRAMES

    q = np.atleast_2d(q)
    n = len(q)
    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}
    frame = np.zeros((n, 4, 4))
    frame[:, [0, 1, 2, 3], [0, 1, 2, 3]] = 1.0
    frame[:, 2, 3] = arm.shoulder_height
    frames = [frame]
    for joint, offset_deg, d_name, alpha_deg, a_name in DH_TABLE:
        theta = np.deg2rad(offset_deg) + (q[:, joint] if joint is not None else np.zeros(n))
        alpha = np.deg2rad(alpha_deg)
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        d, a = lengths[d_name], lengths[a_name]
        m = np.zeros((n, 4, 4))
        m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3] = ct, -ca * st, sa * st, a * ct
        m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st, ca * ct, -sa * ct, a * st
        m[:, 2, 1], m[:, 2, 2], m[:, 2, 3] = sa, ca, d
        m[:, 3, 3] = 1.0
        frame = frame @ m
        frames.append(frame)
    positions = np.stack([frames[f][:, :3, 3] for f in ORIGIN_FRAMES], axis=1)
    rotations = np.stack([frames[f][:, :3, :3] for f in POINT_FRAMES], axis=1)
    return positions, rotations


def _pinocchio_model(arm: Any):
    """A Pinocchio model of the DH chain, with frames at the four points and the links'
    inertias on their DH frames (3, 5, 7), gravity -|g| z; None if Pinocchio is absent."""
    try:
        import pinocchio as pin
    except Exception:  # noqa: BLE001 - optional peer: any import failure means skip it
        return None
    return _pinocchio_chain(pin, arm)


def _pinocchio_chain(pin: Any, arm: Any):  # pragma: no cover - needs requirements-bench.txt
    """The DH chain as a Pinocchio model (``_pinocchio_model``; pin imported)."""
    from ...model.arm.kinematics import DH_TABLE

    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}

    def rz(deg):
        return pin.SE3(pin.utils.rotate('z', np.deg2rad(deg)), np.zeros(3))

    def tail(d, a, alpha_deg):  # Tz(d) Tx(a) Rx(alpha): the part of eq. 1 after the joint
        return (pin.SE3(np.eye(3), np.array([a, 0.0, d]))
                * pin.SE3(pin.utils.rotate('x', np.deg2rad(alpha_deg)), np.zeros(3)))

    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -arm.gravity]), np.zeros(3))
    link_of_row = {2: 0, 4: 1, 6: 2}  # the rows whose tails end in frames 3, 5, 7
    placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, arm.shoulder_height]))
    parent = 0
    frame_of_point = {}
    frame_index = 0
    for row, (joint, offset, d_name, alpha, a_name) in enumerate(DH_TABLE):
        if joint is None:
            placement = placement * rz(offset) * tail(lengths[d_name], lengths[a_name], alpha)
        else:
            parent = model.addJoint(parent, pin.JointModelRZ(), placement * rz(offset),
                                    f'q{joint + 1}')
            placement = tail(lengths[d_name], lengths[a_name], alpha)
            if row in link_of_row:
                link = link_of_row[row]
                model.appendBodyToJoint(parent, pin.Inertia(
                    float(arm.segment_masses[link]), np.array(arm.link_centres_of_mass[link]),
                    np.array(arm.link_inertias[link])), placement)
        frame_index = row + 1
        if frame_index in (3, 5, 7):
            frame_of_point[frame_index] = model.addFrame(pin.Frame(
                f'frame{frame_index}', parent, 0, placement, pin.FrameType.OP_FRAME))
    return pin, model, frame_of_point


#: The offline model's rows: name, what it measures, whether it is a baseline or peer.
MODEL_ROWS = (
    ('spline', 'spline: q, dq/dt, d2q/dt2 of 6 joints', False),
    ('fk_positions', 'FK: the 4 points (joint_point_positions)', False),
    ('fk_frames', 'FK: 4 points + rotation matrices (arm_kinematics)', False),
    ('fk_poses', 'FK: 4 points + orientations as quaternions', False),
    ('fk_motion', 'FK + point velocities, accelerations (+ norms)', False),
    ('inverse_dynamics', 'inverse dynamics: RNEA torques, shoulder load, energy', False),
    ('metrics', 'metrics: eqs. 7-10, dynamics, range of motion (swing_metrics)', False),
    ('whole_model', 'whole model: sample_swing + quaternions', False),
    ('matrix_baseline', 'baseline: batched product of 7 eq. 1 matrices', True),
    ('scipy_quaternions', 'baseline: scipy Rotation.from_matrix().as_quat', True),
    ('pinocchio_loop', 'peer: Pinocchio framesForwardKinematics loop', True),
    ('pinocchio_rnea', 'peer: Pinocchio rnea, Python loop', True),
)
#: The rows that need Pinocchio.
PINOCCHIO_ROWS = ('pinocchio_loop', 'pinocchio_rnea')


def _model_cases(n: int, trajectory: Any, arm: Any, pin_model: Any) -> dict[str, Callable]:
    """Per row of :data:`MODEL_ROWS`, a call that does that row's work for N = ``n``."""
    from scipy.spatial.transform import Rotation

    from ...model.arm.dynamics import inverse_dynamics
    from ...model.arm.kinematics import arm_kinematics, joint_point_positions
    from ...model.costs.metrics import swing_metrics
    from ...model.sampled_swing import point_motion, sample_swing

    times = np.linspace(trajectory.start, trajectory.end, n) if n > 1 else np.array([0.2])
    joints = trajectory.sample(times)
    q, qd, qdd = joints.positions, joints.velocities, joints.accelerations
    kin = arm_kinematics(q, arm, velocities=qd, accelerations=qdd)
    rotations = kin.rotations.reshape(-1, 3, 3)
    cases = {
        'spline': lambda: trajectory.sample(times),
        'fk_positions': lambda: joint_point_positions(q, arm),
        'fk_frames': lambda: arm_kinematics(q, arm),
        'fk_poses': lambda: arm_kinematics(q, arm).quaternions(),
        'fk_motion': lambda: point_motion(arm_kinematics(q, arm, velocities=qd,
                                                         accelerations=qdd)),
        'inverse_dynamics': lambda: inverse_dynamics(q, qd, qdd, arm),
        'metrics': lambda: swing_metrics(arm, positions=q, velocities=qd, accelerations=qdd,
                                         points=kin.positions),
        'whole_model': lambda: sample_swing(trajectory, arm, times).kinematics.quaternions(),
        'matrix_baseline': lambda: batched_matrix_fk(q, arm),
        'scipy_quaternions': lambda: Rotation.from_matrix(rotations).as_quat(canonical=True),
    }
    if pin_model is not None:  # pragma: no cover - needs requirements-bench.txt (pin)
        pin, model, _ = pin_model
        data = model.createData()
        q_list = list(q)

        def pinocchio_loop():
            for qi in q_list:
                pin.framesForwardKinematics(model, data, qi)

        states = list(zip(q_list, list(qd), list(qdd)))

        def pinocchio_rnea():
            for qi, qdi, qddi in states:
                pin.rnea(model, data, qi, qdi, qddi)
        cases['pinocchio_loop'] = pinocchio_loop
        cases['pinocchio_rnea'] = pinocchio_rnea
    return cases


def _model_checks(trajectory: Any, arm: Any, pin_model: Any) -> dict[str, float]:
    """Largest differences between our results and the baselines' (sanity, not timing)."""
    from scipy.spatial.transform import Rotation

    from ...model.arm.kinematics import (arm_kinematics, joint_point_positions,
                                         rotation_to_quaternion)

    q = trajectory.positions(np.linspace(trajectory.start, trajectory.end, 500))
    q = np.concatenate([q, np.random.default_rng(6).uniform(-np.pi, np.pi, (500, 6))])
    kin = arm_kinematics(q, arm)
    base_pos, base_rot = batched_matrix_fk(q, arm)
    scipy_quat = Rotation.from_matrix(kin.rotations.reshape(-1, 3, 3)).as_quat(
        canonical=True).reshape(len(q), 4, 4)
    checks = {
        'fk_positions_vs_matrix_m': float(np.abs(joint_point_positions(q, arm) - base_pos).max()),
        'chain_positions_vs_matrix_m': float(np.abs(kin.positions - base_pos).max()),
        'rotations_vs_matrix': float(np.abs(kin.rotations - base_rot).max()),
        'quaternions_vs_scipy': float(np.abs(rotation_to_quaternion(kin.rotations)
                                             - scipy_quat).max()),
    }
    if pin_model is not None:  # pragma: no cover - needs requirements-bench.txt (pin)
        pin, model, point_frames = pin_model
        data = model.createData()
        got = []
        for qi in q:
            pin.framesForwardKinematics(model, data, qi)
            got.append([data.oMf[point_frames[f]].translation.copy() for f in (3, 5, 7)])
        checks['pinocchio_vs_ours_m'] = float(np.abs(np.array(got) - kin.positions[:, 1:]).max())
        from ...model.arm.dynamics import inverse_dynamics

        rng = np.random.default_rng(12)
        qd, qdd = rng.uniform(-30, 30, q.shape), rng.uniform(-2000, 2000, q.shape)
        expected = np.array([pin.rnea(model, data, *state).copy()
                             for state in zip(q, qd, qdd)])
        checks['rnea_vs_pinocchio_Nm'] = float(np.abs(
            inverse_dynamics(q, qd, qdd, arm).torques - expected).max())
    return checks


def model_benchmark(sizes: Sequence[int], *, log: Callable[[str], None]) -> dict[str, Any]:
    """Section 1: the offline model and its baselines, per call at N = 1 and at each N."""
    import gc
    import tracemalloc

    from ...defaults import default_swing_path
    from ...model.arm.arm_model import ArmModel
    from ...model.sampled_swing import sample_swing
    from ...model.swing.swing_file import load_swing
    from ...model.swing.trajectory import SplineTrajectory

    arm = ArmModel()
    trajectory = SplineTrajectory.from_swing(load_swing(default_swing_path()))
    pin_model = _pinocchio_model(arm)
    seconds: dict[str, dict[int, float]] = {name: {} for name, _, _ in MODEL_ROWS}
    log('  model N = 1 (per call)')
    for name, fn in _model_cases(1, trajectory, arm, pin_model).items():
        seconds[name][1] = best_seconds(fn, budget=0.2, min_reps=200, max_reps=5000)
    for n in sizes:
        log(f'  model N = {n:,}')
        big = n >= 1_000_000
        for name, fn in _model_cases(n, trajectory, arm, pin_model).items():
            seconds[name][n] = best_seconds(fn, budget=0.0 if big else 0.4,
                                            min_reps=3 if big else 5)
        gc.collect()
    rows = []
    for name, what, baseline in MODEL_ROWS:
        measured = seconds[name]
        if not measured:
            continue
        row: dict[str, Any] = {
            'name': name, 'what': what, 'baseline': baseline,
            'call_us_n1': measured[1] * 1e6,
            'us_per_sample': {str(n): measured[n] / n * 1e6 for n in sizes},
            'seconds': {str(n): measured[n] for n in sizes}}
        if len(sizes) >= 2:
            row['fit_fixed_us'], row['fit_us_per_sample'] = linear_fit(
                sizes, [measured[n] for n in sizes])
        rows.append(row)
    largest = max(sizes)
    log(f'  model peak memory at N = {largest:,}')
    times = np.linspace(trajectory.start, trajectory.end, largest)
    gc.collect()
    tracemalloc.start()
    sample_swing(trajectory, arm, times).kinematics.quaternions()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    try:
        import resource
        max_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    except ImportError:  # pragma: no cover - not on Linux
        max_rss = None
    return {
        'sizes': list(sizes),
        'rows': rows,
        'skipped': [] if pin_model is not None else [
            {'name': name, 'reason': 'pinocchio is not importable'} for name in PINOCCHIO_ROWS],
        'peak_memory': {'n': largest, 'tracemalloc_peak_bytes': int(peak),
                        'bytes_per_sample': peak / largest, 'process_max_rss_bytes': max_rss},
        'checks': _model_checks(trajectory, arm, pin_model),
    }


def node_work_benchmark(*, log: Callable[[str], None]) -> dict[str, Any]:
    """The per-sample work (N = 1) each node does besides rclpy: decode, model, encode, record."""
    from ...bag.split import SplitBagWriter
    from ...defaults import default_swing_path
    from ...messages import cdr, topics
    from ...messages.markers import MarkerStyle, arm_markers
    from ...messages.streaming import (KinematicsStep, MetricsStep, StampJoin, TrajectoryStep,
                                       decode_joint_sample, decode_pose_points,
                                       sample_from_trajectory)
    from ...messages.transforms import RobotFrames
    from ...model import posture
    from ...model.arm.arm_model import ArmModel
    from ...model.arm.dynamics import posture_dynamics
    from ...model.arm.kinematics import (POINT_MOTION_NAMES, arm_kinematics, point_motion,
                                         posture_kinematics)
    from ...model.costs.metrics import swing_metrics
    from ...model.swing.sample_schedule import SampleSchedule
    from ...model.swing.swing_file import load_swing
    from ...model.swing.trajectory import SplineTrajectory

    log('  per-sample node work (N = 1, no DDS)')
    arm = ArmModel()
    trajectory = SplineTrajectory.from_swing(load_swing(default_swing_path()))
    t = 0.2
    stamp = time.time_ns()
    q, qd, qdd = (trajectory.positions(t), trajectory.velocities(t),
                  trajectory.accelerations(t))
    jt_bytes = cdr.joint_trajectory(stamp, t, q, qd, qdd)  # rosbags' rows: the same since 14
    # what trajectory_node publishes, and the kinematics and metrics nodes decode: with effort
    live_jt_bytes = cdr.joint_trajectory(stamp, t, q, qd, qdd,
                                         effort=posture.posture_dynamics(q, qd, qdd, arm).torques)
    js_bytes = cdr.joint_state(stamp, q, qd)
    sample = sample_from_trajectory(cdr.decode(topics.JOINT_TRAJECTORY, jt_bytes))
    kinematics_step = KinematicsStep(arm)
    poses_bytes = kinematics_step(sample)[0]
    poses_msg = cdr.decode(topics.POSES, poses_bytes)
    points = cdr.pose_positions(poses_msg)
    metrics_step = MetricsStep(arm)
    metrics_bytes = metrics_step(sample, points)
    kin = arm_kinematics(q, arm, velocities=qd, accelerations=qdd)
    parts: dict[str, float] = {}

    def part(name, fn, calls=1000):
        parts[name] = mean_call_us(fn, calls=calls)

    part('spline_eval_3 (one time, vectorized code)', lambda: (
        trajectory.positions(t), trajectory.velocities(t), trajectory.accelerations(t)))
    part('spline_at (one time)', lambda: trajectory.at(t))
    # trajectory_node's step: a looping 1 kHz swing, blocks of samples computed by the
    # vectorized model; calls span whole blocks, so the block computes are in the mean
    trajectory_step = TrajectoryStep(trajectory, SampleSchedule(
        t0=trajectory.start, period=0.001, count=351, loop=True), arm)
    played = iter(range(10**12))
    part('trajectory_step (blocks amortized)', lambda: trajectory_step(next(played), stamp),
         calls=5 * trajectory_step.block)
    part('serialize_joint_trajectory', lambda: cdr.joint_trajectory(stamp, t, q, qd, qdd))
    part('serialize_joint_state', lambda: cdr.joint_state(stamp, q, qd))
    part('decode_joint_trajectory', lambda: cdr.decode(topics.JOINT_TRAJECTORY, jt_bytes))
    part('decode_and_sample_from_trajectory (rosbags)', lambda: sample_from_trajectory(
        cdr.decode(topics.JOINT_TRAJECTORY, jt_bytes)))
    part('decode_joint_sample', lambda: decode_joint_sample(
        topics.JOINT_TRAJECTORY, sample_from_trajectory, live_jt_bytes))
    part('fk_chain_n1 (arm_kinematics)', lambda: arm_kinematics(q, arm, velocities=qd,
                                                                accelerations=qdd))
    # the live nodes' one-posture model: the compiled kernel (if built) and the Python floats
    kernel = 'compiled kernel' if posture.COMPILED else 'not built: Python floats'
    ql, qdl, qddl = q.tolist(), qd.tolist(), qdd.tolist()
    part(f'posture_kinematics (FK, quaternions, motion; {kernel})',
         lambda: posture.posture_kinematics(q, qd, qdd, arm))
    part('posture_kinematics (Python floats)', lambda: posture_kinematics(ql, qdl, qddl, arm))
    part(f'posture_dynamics (RNEA; {kernel})', lambda: posture.posture_dynamics(q, qd, qdd, arm))
    part('posture_dynamics (Python floats)', lambda: posture_dynamics(ql, qdl, qddl, arm))
    point_list = points.ravel().tolist()
    part(f'posture_metrics (RNEA and eqs. 7-10; {kernel})', lambda: posture.posture_metrics(
        arm, positions=q, velocities=qd, accelerations=qdd, points=point_list,
        previous_heights=None, start_heights=None))
    part('point_motion_n1', lambda: point_motion(kin))
    part('quaternions_n1', lambda: kin.quaternions())
    part('serialize_pose_array', lambda: cdr.pose_array(stamp, kin.positions[0],
                                                        kin.quaternions()[0]))
    part('serialize_point_motion', lambda: cdr.named_scalars(
        stamp, POINT_MOTION_NAMES, np.zeros(len(POINT_MOTION_NAMES))))
    style = MarkerStyle()
    trail = np.repeat(kin.positions[0, 3:], style.trail_length, axis=0)
    part(f'arm_markers (every {style.every}th sample)', lambda: arm_markers(
        stamp, kin.positions[0], kin.quaternions()[0, 3], trail, style), calls=100)
    part('kinematics_step (incl. markers averaged)', lambda: kinematics_step(sample))
    part('decode_pose_array (rosbags)', lambda: cdr.decode(topics.POSES, poses_bytes))
    part('pose_positions', lambda: cdr.pose_positions(poses_msg))
    part('decode_pose_points', lambda: decode_pose_points(poses_bytes))
    frames = RobotFrames(arm)
    part('tf_frames', lambda: frames.sample(stamp, sample.positions))
    part('swing_metrics_n1 (vectorized)', lambda: swing_metrics(
        arm, positions=sample.positions, velocities=sample.velocities,
        accelerations=sample.accelerations, points=points.reshape(1, 4, 3)))
    part('metrics_step', lambda: metrics_step(sample, points))
    join = StampJoin()
    counter = iter(range(10**12))

    def join_pair():
        key = next(counter)
        join.add(0, key, sample)
        join.add(1, key, points)
    part('stamp_join_pair', join_pair)
    with tempfile.TemporaryDirectory(prefix='swing_arm_bench_') as tmp:
        # metrics_node's recorder: a split bag (one stamp here, so no split in the calls)
        with SplitBagWriter(Path(tmp) / 'bag', split_seconds=1.0) as bag:
            part('bag_write', lambda: bag.write(topics.JOINT_STATES, stamp, js_bytes),
                 calls=20000)
        split_stalls = _split_bag_stalls(Path(tmp) / 'split', js_bytes)
    del metrics_bytes
    nodes = {
        'trajectory_node': parts['trajectory_step (blocks amortized)'],
        'kinematics_node': parts['decode_joint_sample']
        + parts['kinematics_step (incl. markers averaged)'],
        'metrics_node': 6 * parts['bag_write'] + parts['decode_joint_sample']
        + parts['decode_pose_points'] + parts['stamp_join_pair'] + parts['tf_frames']
        + parts['metrics_step'],
    }
    return {'parts_us': parts, 'per_sample_us': nodes,
            'split_bag_close_ms': split_stalls['recording']['longest_write_ms'],
            'split_bag_stalls': split_stalls,
            'notes': {'trajectory_node': 'trajectory_step: both messages of a sample, '
                                         'computed by the vectorized model a block at a '
                                         'time (spline, inverse dynamics, CDR rows)',
                      'kinematics_node': 'decode_joint_sample + kinematics_step '
                                         '(FK, motion, quaternions, 2 serializations, markers)',
                      'metrics_node': '6 bag writes (5 topics and /tf) + decode_joint_sample '
                                      '+ decode_pose_points + join + /tf frames + '
                                      'metrics_step'}}


def _split_bag_stalls(path: Path, data: bytes) -> dict[str, dict[str, float]]:
    """2.2 s of 1 kHz, 5-topic samples written into metrics_node's split bag (two splits),
    paced at 1 kHz as a live recorder is (the closer thread opens and closes parts while
    the callback waits for the next message), once at CPython's default thread switch
    interval (5 ms) and once at a live recorder's (:func:`~...bag.split.shorten_thread_switching`).
    Per run: the longest single write (a split, a chunk's compression) and how late each
    sample's writes finished against its 1 kHz slot (p99, max, count over 5 ms)."""
    from ...bag.split import RECORDING_SWITCH_INTERVAL_S, SplitBagWriter
    from ...messages import topics

    results = {}
    saved = sys.getswitchinterval()
    try:
        for label, interval in (('default_5ms', 0.005),
                                ('recording', RECORDING_SWITCH_INTERVAL_S)):
            sys.setswitchinterval(interval)
            writer = SplitBagWriter(path / label, split_seconds=1.0).open()
            worst, late = 0.0, []
            start = time.time_ns()
            paced = time.perf_counter()
            try:
                for i in range(2_200):
                    for topic in topics.SAMPLE_TOPICS:
                        began = time.perf_counter()
                        writer.write(topic, start + i * 1_000_000, data)
                        worst = max(worst, time.perf_counter() - began)
                    late.append(time.perf_counter() - paced)
                    paced += 0.001
                    time.sleep(max(0.0, paced - time.perf_counter()))
            finally:
                writer.close()
            late_ms = np.array(late) * 1e3
            results[label] = {'longest_write_ms': worst * 1e3,
                              'late_p99_ms': float(np.percentile(late_ms, 99)),
                              'late_max_ms': float(late_ms.max()),
                              'late_over_5ms': int(np.count_nonzero(late_ms > 5.0))}
    finally:
        sys.setswitchinterval(saved)
    return results

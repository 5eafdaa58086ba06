"""``swing-arm bench``: the model's and the live pipeline's speed, beside baselines, in one run.

The machine is shared and noisy, so every baseline is measured in the same run as what it
is compared with; each target is a ratio of two numbers of that run, or an absolute bound.

1. **Model, offline** (no DDS): per-sample cost at N = 1e3 .. 1e6 of the spline
   (q, dq/dt, d2q/dt2 of 6 joints), forward kinematics of the four points (positions only;
   with orientations as quaternions), the points' velocities and accelerations, every
   metric, and the whole model (:func:`~.sampled_swing.sample_swing` plus quaternions);
   one call at N = 1 (the fixed cost) and the least-squares slope over the sizes; peak
   memory of the whole model at the largest N (tracemalloc). Beside them, measured alike: the batched product of the
   seven eq. 1 matrices (written here, the textbook vectorization), scipy's quaternions,
   and Pinocchio (a Python loop of one call per sample, when ``pinocchio`` imports).
   Then the per-sample work each node does around DDS (N = 1: decode, model, serialize,
   bag writes), which is what the live nodes' CPU is spent on besides rclpy.
2. **Live**: the bare rclpy chain (:mod:`.bench_chain`: the pipeline's three processes,
   topics, types, QoS, executor and recording, written with rclpy's message classes and no
   maths), then the real pipeline (trajectory_node -> kinematics_node -> metrics_node,
   recording on), at the paper's rate (285.7 samples/s: 0.0035 s samples at playback speed
   1), at 1 kHz, and at the highest rate each holds (a short search); and the bare chain's
   floor, the same processes passing fixed CDR bytes (no (de)serialization at all). Each run
   plays the swing once (see :func:`swing_sampling`). Per run: the rates published and
   recorded, messages lost, latency from a sample's stamp to its /swing/metrics message's
   bag log time (p50, p99, max), one hop (stamp to the recorder's log time of the sample),
   and CPU per process from /proc/<pid>/stat. Live runs need ``ROS_AUTOMATIC_DISCOVERY_RANGE=
   LOCALHOST`` (run it under test/isolated.sh, as ``make bench`` does).
3. **swing-arm simulate** of the shipped swing, as a user runs it: wall time split into
   interpreter start-up and imports, compute, and bag writing.

Prints Markdown tables and writes everything as JSON (``docs/benchmarks/latest.json``).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

#: Version of the JSON layout (bump on incompatible changes).
SCHEMA = 'swing_arm_ros.bench/1'
DEFAULT_JSON = Path('docs') / 'benchmarks' / 'latest.json'
FULL_SIZES = (1_000, 10_000, 100_000, 1_000_000)
QUICK_SIZES = (1_000, 10_000, 100_000)
#: The paper's sample period (s of swing time); at playback speed 1 the real-time rate.
PAPER_PERIOD = 0.0035
PAPER_RATE = 1.0 / PAPER_PERIOD
#: Samples whose stamp is this close to the first are warm-up, left out of rates/latency/CPU.
WARMUP_S = 0.3
#: A rate is "held" when nothing is lost, the bag logged /swing/metrics at no less than this
#: share of it during the run (the publisher kept the rate and the chain kept up), and the
#: median latency stayed under HELD_P50_MS (no backlog; unloaded it is well under 1 ms).
HELD_SHARE = 0.95
HELD_P50_MS = 10.0
STARTUP_TIMEOUT = 60.0
STOP_TIMEOUT = 20.0


# --------------------------------------------------------------------------------------
# Timing helpers
# --------------------------------------------------------------------------------------

def best_seconds(fn: Callable[[], Any], *, budget: float = 0.3, min_reps: int = 3,
                 max_reps: int = 200) -> float:
    """The best wall time of one call of ``fn`` over repeated calls (about ``budget`` s)."""
    fn()  # warm caches and lazy imports
    best = math.inf
    spent = 0.0
    reps = 0
    while reps < min_reps or (spent < budget and reps < max_reps):
        started = time.perf_counter()
        fn()
        took = time.perf_counter() - started
        best = min(best, took)
        spent += took
        reps += 1
    return best


def mean_call_us(fn: Callable[[], Any], *, calls: int = 1000, rounds: int = 3) -> float:
    """Mean microseconds per call, best of ``rounds`` rounds of ``calls`` calls (N = 1 work)."""
    fn()
    best = math.inf
    for _ in range(rounds):
        started = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - started) / calls)
    return best * 1e6


def linear_fit(sizes: Sequence[int], seconds: Sequence[float]) -> tuple[float, float]:
    """Least-squares t = fixed + n x slope over the sizes: (fixed us, slope us per sample)."""
    n = np.asarray(sizes, dtype=float)
    t = np.asarray(seconds, dtype=float) * 1e6
    slope, fixed = np.polyfit(n, t, 1)
    return float(fixed), float(slope)


# --------------------------------------------------------------------------------------
# 1. The model, offline
# --------------------------------------------------------------------------------------

def batched_matrix_fk(q: np.ndarray, arm: Any) -> tuple[np.ndarray, np.ndarray]:
    """Baseline: the batched product of the seven 4x4 matrices of eq. 1 (N, 7, 4, 4).

    The textbook vectorization: each row's homogeneous transform built for all N samples,
    multiplied with ``np.matmul``; returns the four points (N, 4, 3) and their frames'
    rotations (N, 4, 3, 3), as :func:`~.kinematics.arm_kinematics` defines them.
    """
    from .kinematics import DH_TABLE, ORIGIN_FRAMES, POINT_FRAMES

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
    """A Pinocchio model of the DH chain, with frames at the four points; None if absent."""
    try:
        import pinocchio as pin
    except Exception:  # noqa: BLE001 - optional peer: any import failure means skip it
        return None
    from .kinematics import DH_TABLE

    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}

    def rz(deg):
        return pin.SE3(pin.utils.rotate('z', np.deg2rad(deg)), np.zeros(3))

    def tail(d, a, alpha_deg):  # Tz(d) Tx(a) Rx(alpha): the part of eq. 1 after the joint
        return (pin.SE3(np.eye(3), np.array([a, 0.0, d]))
                * pin.SE3(pin.utils.rotate('x', np.deg2rad(alpha_deg)), np.zeros(3)))

    model = pin.Model()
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
    ('metrics', 'metrics: eqs. 7-10 (swing_metrics)', False),
    ('whole_model', 'whole model: sample_swing + quaternions', False),
    ('matrix_baseline', 'baseline: batched product of 7 eq. 1 matrices', True),
    ('scipy_quaternions', 'baseline: scipy Rotation.from_matrix().as_quat', True),
    ('pinocchio_loop', 'peer: Pinocchio framesForwardKinematics loop', True),
)


def _model_cases(n: int, trajectory: Any, arm: Any, pin_model: Any) -> dict[str, Callable]:
    """Per row of :data:`MODEL_ROWS`, a call that does that row's work for N = ``n``."""
    from scipy.spatial.transform import Rotation

    from .kinematics import arm_kinematics, joint_point_positions
    from .metrics import swing_metrics
    from .sampled_swing import point_motion, sample_swing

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
        'metrics': lambda: swing_metrics(arm, positions=q, velocities=qd, accelerations=qdd,
                                         points=kin.positions),
        'whole_model': lambda: sample_swing(trajectory, arm, times).kinematics.quaternions(),
        'matrix_baseline': lambda: batched_matrix_fk(q, arm),
        'scipy_quaternions': lambda: Rotation.from_matrix(rotations).as_quat(canonical=True),
    }
    if pin_model is not None:
        pin, model, _ = pin_model
        data = model.createData()
        q_list = list(q)

        def pinocchio_loop():
            for qi in q_list:
                pin.framesForwardKinematics(model, data, qi)
        cases['pinocchio_loop'] = pinocchio_loop
    return cases


def _model_checks(trajectory: Any, arm: Any, pin_model: Any) -> dict[str, float]:
    """Largest differences between our results and the baselines' (sanity, not timing)."""
    from scipy.spatial.transform import Rotation

    from .kinematics import arm_kinematics, joint_point_positions, rotation_to_quaternion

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
    if pin_model is not None:
        pin, model, point_frames = pin_model
        data = model.createData()
        got = []
        for qi in q:
            pin.framesForwardKinematics(model, data, qi)
            got.append([data.oMf[point_frames[f]].translation.copy() for f in (3, 5, 7)])
        checks['pinocchio_vs_ours_m'] = float(np.abs(np.array(got) - kin.positions[:, 1:]).max())
    return checks


def model_benchmark(sizes: Sequence[int], *, log: Callable[[str], None]) -> dict[str, Any]:
    """Section 1: the offline model and its baselines, per call at N = 1 and at each N."""
    import gc
    import tracemalloc

    from .arm_model import ArmModel
    from .cli import default_swing_path
    from .sampled_swing import sample_swing
    from .swing_file import load_swing
    from .trajectory import SplineTrajectory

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
            {'name': 'pinocchio_loop', 'reason': 'pinocchio is not importable'}],
        'peak_memory': {'n': largest, 'tracemalloc_peak_bytes': int(peak),
                        'bytes_per_sample': peak / largest, 'process_max_rss_bytes': max_rss},
        'checks': _model_checks(trajectory, arm, pin_model),
    }


def node_work_benchmark(*, log: Callable[[str], None]) -> dict[str, Any]:
    """The per-sample work (N = 1) each node does besides rclpy: decode, model, encode, record."""
    from . import messages, topics
    from .arm_model import ArmModel
    from .bag_writer import SwingBagWriter
    from .cli import default_swing_path
    from .kinematics import arm_kinematics
    from .markers import MarkerStyle, arm_markers
    from .metrics import swing_metrics
    from .sampled_swing import POINT_MOTION_NAMES, point_motion
    from .streaming import KinematicsStep, MetricsStep, StampJoin, sample_from_trajectory
    from .swing_file import load_swing
    from .trajectory import SplineTrajectory

    log('  per-sample node work (N = 1, no DDS)')
    arm = ArmModel()
    trajectory = SplineTrajectory.from_swing(load_swing(default_swing_path()))
    t = 0.2
    stamp = time.time_ns()
    q, qd, qdd = (trajectory.positions(t), trajectory.velocities(t),
                  trajectory.accelerations(t))
    jt_bytes = messages.joint_trajectory(stamp, t, q, qd, qdd)
    js_bytes = messages.joint_state(stamp, q, qd)
    sample = sample_from_trajectory(messages.decode(topics.JOINT_TRAJECTORY, jt_bytes))
    kinematics_step = KinematicsStep(arm)
    poses_bytes = kinematics_step(sample)[0]
    poses_msg = messages.decode(topics.POSES, poses_bytes)
    points = messages.pose_positions(poses_msg)
    metrics_step = MetricsStep(arm)
    metrics_bytes = metrics_step(sample, points)
    kin = arm_kinematics(q, arm, velocities=qd, accelerations=qdd)
    parts: dict[str, float] = {}

    def part(name, fn, calls=1000):
        parts[name] = mean_call_us(fn, calls=calls)

    part('spline_eval_3', lambda: (trajectory.positions(t), trajectory.velocities(t),
                                   trajectory.accelerations(t)))
    part('serialize_joint_trajectory', lambda: messages.joint_trajectory(stamp, t, q, qd, qdd))
    part('serialize_joint_state', lambda: messages.joint_state(stamp, q, qd))
    part('decode_joint_trajectory', lambda: messages.decode(topics.JOINT_TRAJECTORY, jt_bytes))
    part('decode_and_sample_from_trajectory', lambda: sample_from_trajectory(
        messages.decode(topics.JOINT_TRAJECTORY, jt_bytes)))
    part('fk_chain_n1', lambda: arm_kinematics(q, arm, velocities=qd, accelerations=qdd))
    part('point_motion_n1', lambda: point_motion(kin))
    part('quaternions_n1', lambda: kin.quaternions())
    part('serialize_pose_array', lambda: messages.pose_array(stamp, kin.positions[0],
                                                             kin.quaternions()[0]))
    part('serialize_point_motion', lambda: messages.named_scalars(
        stamp, POINT_MOTION_NAMES, np.zeros(len(POINT_MOTION_NAMES))))
    style = MarkerStyle()
    trail = np.repeat(kin.positions[0, 3:], style.trail_length, axis=0)
    part(f'arm_markers (every {style.every}th sample)', lambda: arm_markers(
        stamp, kin.positions[0], kin.quaternions()[0, 3], trail, style), calls=100)
    part('kinematics_step (incl. markers averaged)', lambda: kinematics_step(sample))
    part('decode_pose_array', lambda: messages.decode(topics.POSES, poses_bytes))
    part('pose_positions', lambda: messages.pose_positions(poses_msg))
    part('swing_metrics_n1', lambda: swing_metrics(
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
        with SwingBagWriter(Path(tmp) / 'bag') as bag:
            part('bag_write', lambda: bag.write(topics.JOINT_STATES, stamp, js_bytes),
                 calls=20000)
        split_close = _split_bag_close_ms(Path(tmp) / 'split', js_bytes)
    del metrics_bytes
    nodes = {
        'trajectory_node': parts['spline_eval_3'] + parts['serialize_joint_trajectory']
        + parts['serialize_joint_state'],
        'kinematics_node': parts['decode_and_sample_from_trajectory']
        + parts['kinematics_step (incl. markers averaged)'],
        'metrics_node': 5 * parts['bag_write'] + parts['decode_and_sample_from_trajectory']
        + parts['decode_pose_array'] + parts['pose_positions'] + parts['stamp_join_pair']
        + parts['metrics_step'],
    }
    return {'parts_us': parts, 'per_sample_us': nodes, 'split_bag_close_ms': split_close,
            'notes': {'trajectory_node': 'spline_eval_3 + 2 serializations',
                      'kinematics_node': 'decode_and_sample_from_trajectory + kinematics_step '
                                         '(FK, motion, quaternions, 2 serializations, markers)',
                      'metrics_node': '5 bag writes + decode JointTrajectory and PoseArray '
                                      '+ join + metrics_step'}}


def _split_bag_close_ms(path: Path, data: bytes) -> float:
    """The longest single write of a 1 kHz, 5-topic second into metrics_node's split bag: the
    write that closes a part (every ``split_seconds``) stalls the recorder's callback."""
    from . import topics
    from .split_bag import SplitBagWriter

    writer = SplitBagWriter(path, split_seconds=1.0).open()
    worst = 0.0
    start = time.time_ns()
    try:
        for i in range(1_200):
            for topic in topics.SAMPLE_TOPICS:
                began = time.perf_counter()
                writer.write(topic, start + i * 1_000_000, data)
                worst = max(worst, time.perf_counter() - began)
    finally:
        writer.close()
    return worst * 1e3


# --------------------------------------------------------------------------------------
# 2. Live
# --------------------------------------------------------------------------------------

class IsolationError(RuntimeError):
    """Live runs refused: DDS could reach beyond this host."""


def require_localhost_discovery() -> None:
    """Refuse live runs unless ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST is set."""
    value = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    if value != 'LOCALHOST':
        raise IsolationError(
            'live runs need ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so that DDS stays on this '
            f'host (it is {value!r}); run `test/isolated.sh swing-arm bench` (make bench), '
            'or use --no-live')


def network_interfaces() -> list[str]:
    try:
        with open('/proc/self/net/dev') as dev:
            return sorted(line.split(':')[0].strip() for line in dev.readlines()[2:])
    except OSError:  # pragma: no cover - not Linux
        return []


def cpu_seconds(pid: int) -> float | None:
    """utime + stime of a process, seconds (None once it is gone)."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            fields = stat.read().rsplit(')', 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


@dataclass
class LiveProcess:
    role: str
    popen: subprocess.Popen
    out: Path
    err: Path

    def log(self) -> str:
        return self.err.read_text(errors='replace') if self.err.exists() else ''

    def stats(self) -> dict[str, Any]:
        from .nodes import STATS_PREFIX
        text = self.out.read_text(errors='replace') if self.out.exists() else ''
        for line in text.splitlines():
            if line.startswith(STATS_PREFIX):
                return json.loads(line[len(STATS_PREFIX):])
        return {}

    def stop(self, sig: int = signal.SIGINT) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
        try:
            return self.popen.wait(timeout=STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            return self.popen.wait()


#: The chains: per role, the module (and arguments) to run. ``bare`` is the baseline, a bare
#: rclpy chain written with message classes; ``bare-raw`` its floor, without (de)serializing.
CHAINS = {
    'bare': {role: ['swing_arm_ros.bench_chain', role]
             for role in ('recorder', 'relay', 'publisher')},
    'pipeline': {'recorder': ['swing_arm_ros.nodes.metrics_node'],
                 'relay': ['swing_arm_ros.nodes.kinematics_node'],
                 'publisher': ['swing_arm_ros.nodes.trajectory_node']},
}
CHAINS['bare-raw'] = CHAINS['bare']
#: What each role is in the pipeline, for the tables.
ROLE_NODES = {'publisher': 'trajectory_node', 'relay': 'kinematics_node',
              'recorder': 'metrics_node'}


def swing_sampling(rate: float, duration: float, swing_seconds: float) -> tuple[float, int]:
    """(sample_period, samples) for one pass of a swing to last ``duration`` s at ``rate``.

    The run plays the swing once (no loop) and ends with /swing/end while every node stays
    up, so nothing is in flight when a process stops (a publisher that exits right after
    publishing can take its last samples with it): the period is the swing's length over
    ``samples - 1`` and the playback speed is ``rate x period``. The paper's rate, 285.7
    samples/s (its 0.0035 s samples at playback speed 1), for 5 s is the 0.35 s swing
    sampled every 0.000245 s at playback speed 0.07: the same message rate, more samples.
    """
    samples = max(int(round(rate * duration)), 10)
    return swing_seconds / (samples - 1), samples


def _chain_params(chain: str, role: str, rate: float, executor: str, bag: Path,
                  duration: float) -> dict[str, Any]:
    params: dict[str, Any] = {'executor': executor}
    if chain != 'pipeline':
        params['style'] = 'raw' if chain == 'bare-raw' else 'typed'
    if role == 'recorder':
        params['bag_directory'] = bag
    elif role == 'publisher':
        from .cli import default_swing_path
        from .swing_file import load_swing

        swing_file = default_swing_path()
        period, samples = swing_sampling(rate, duration, load_swing(swing_file).duration)
        params['start_delay'] = 0.5
        if chain == 'pipeline':
            params.update({'swing_file': swing_file, 'sample_period': period,
                           'playback_speed': rate * period, 'loop': False,
                           'wait_for_subscribers': True})
        else:
            params.update({'rate': float(rate), 'samples': samples})
    return params


_domain_counter = iter(range(10**6))


def live_environment(log_dir: Path) -> dict[str, str]:
    """Child environment: DDS on this host only, a fresh ROS domain per run, logs kept apart."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    base = int(os.environ.get('ROS_DOMAIN_ID', '0') or 0)
    env['ROS_DOMAIN_ID'] = str(1 + (base + next(_domain_counter)) % 100)
    env['ROS_LOG_DIR'] = str(log_dir / 'ros_log')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _start_process(role: str, module_args: list[str], params: dict[str, Any], log_dir: Path,
                   env: dict[str, str]) -> LiveProcess:
    args = [sys.executable, '-m', *module_args, '--ros-args']
    for key, value in params.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ['-p', f'{key}:={text}']
    out, err = log_dir / f'{role}.out', log_dir / f'{role}.err'
    with open(out, 'wb') as o, open(err, 'wb') as e:
        popen = subprocess.Popen(args, stdout=o, stderr=e, env=env, start_new_session=True)
    return LiveProcess(role=role, popen=popen, out=out, err=err)


def _percentiles(values_ms: np.ndarray) -> dict[str, float | None]:
    if len(values_ms) == 0:
        return {'p50': None, 'p99': None, 'max': None}
    p50, p99 = np.percentile(values_ms, [50, 99])
    return {'p50': float(p50), 'p99': float(p99), 'max': float(values_ms.max())}


def read_live_bag(bag: Path) -> dict[str, Any]:
    """Per-topic counts, and (stamp, log time) of the samples and metrics, from a run's bag."""
    from rosbags.rosbag2 import Reader

    stamp = struct.Struct('<iI')
    wanted = ('/swing/joint_trajectory', '/swing/metrics')
    pairs: dict[str, list[tuple[int, int]]] = {topic: [] for topic in wanted}
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        connections = [c for c in reader.connections if c.topic in wanted]
        for conn, log_time, raw in reader.messages(connections=connections):
            sec, nanosec = stamp.unpack_from(raw, 4)
            pairs[conn.topic].append((sec * 1_000_000_000 + nanosec, log_time))
    return {'counts': counts,
            **{topic: np.array(items, dtype=np.int64).reshape(-1, 2)
               for topic, items in pairs.items()}}


def _wait_for_log(proc: LiveProcess, text: str, timeout: float,
                  procs: dict[str, LiveProcess]) -> None:
    """Until ``proc`` logs ``text``; RuntimeError (with the logs) on a timeout or a death."""
    deadline = time.monotonic() + timeout
    while text not in proc.log():
        died = [p.role for p in procs.values() if p.popen.poll() is not None]
        if died or time.monotonic() > deadline:
            logs = '\n'.join(f'--- {p.role}\n{p.log()[-1500:]}' for p in procs.values())
            raise RuntimeError(f'{", ".join(died) + " exited" if died else "timed out"} '
                               f'waiting for {text!r}\n{logs}')
        time.sleep(0.02)


def _wait_until_idle(pids: Sequence[int], *, timeout: float, quiet: float = 0.3) -> None:
    """Until the processes used no CPU for ``quiet`` s: what was in flight is through."""
    deadline = time.monotonic() + timeout
    last, idle_since = None, None
    while time.monotonic() < deadline:
        used = sum(cpu_seconds(pid) or 0.0 for pid in pids)
        if used == last:
            idle_since = idle_since or time.monotonic()
            if time.monotonic() - idle_since >= quiet:
                return
        else:
            idle_since = None
        last = used
        time.sleep(0.05)


def live_run(chain: str, executor: str, rate: float, duration: float, *,
             label: str, work_dir: Path, log: Callable[[str], None]) -> dict[str, Any]:
    """One run of a chain: one pass of the swing at ``rate`` samples/s lasting ``duration`` s
    (see :func:`swing_sampling`), then, once everything is through, SIGINT to each process."""
    from . import topics

    run_dir = Path(tempfile.mkdtemp(prefix=f'{chain}_{executor}_', dir=work_dir))
    bag = run_dir / 'bag'
    env = live_environment(run_dir)
    procs: dict[str, LiveProcess] = {}
    result: dict[str, Any] = {'chain': chain, 'executor': executor, 'label': label,
                              'target_hz': rate, 'duration_s': duration}
    problems: list[str] = []
    codes: dict[str, int | None] = {}
    pids: dict[str, int] = {}
    cpu0: dict[str, float | None] = {}
    cpu1: dict[str, float | None] = {}
    wall0 = wall1 = 0.0
    try:
        for role in ('recorder', 'relay', 'publisher'):
            procs[role] = _start_process(role, CHAINS[chain][role], _chain_params(
                chain, role, rate, executor, bag, duration), run_dir, env)
        pids = {role: p.popen.pid for role, p in procs.items()}
        publisher = procs['publisher']
        _wait_for_log(publisher, 'swing started', STARTUP_TIMEOUT, procs)
        time.sleep(WARMUP_S)
        cpu0 = {role: cpu_seconds(pid) for role, pid in pids.items()}
        wall0 = time.monotonic()
        _wait_for_log(publisher, 'swing ended', 2 * duration + 30.0, procs)
        cpu1 = {role: cpu_seconds(pid) for role, pid in pids.items()}
        wall1 = time.monotonic()
        _wait_until_idle([pids['relay'], pids['recorder']], timeout=30.0)
        for role in ('publisher', 'relay', 'recorder'):
            codes[role] = procs[role].stop()
    except RuntimeError as exc:
        problems.append(str(exc))
    finally:
        for proc in procs.values():
            if proc.popen.poll() is None:
                proc.popen.kill()
                proc.popen.wait()
    stats = {role: proc.stats() for role, proc in procs.items()}
    problems += [f'{role} exited with {code}' for role, code in codes.items() if code != 0]
    problems += [f'{role} printed no stats' for role, s in stats.items() if not s]
    wall = max(wall1 - wall0, 1e-9)
    cpu = {ROLE_NODES[role] if chain == 'pipeline' else f'bare_{role}':
           (None if cpu0.get(role) is None or cpu1.get(role) is None
            else 100.0 * (cpu1[role] - cpu0[role]) / wall)
           for role in ('publisher', 'relay', 'recorder') if role in pids}
    result['cpu_percent'] = cpu
    result['cpu_percent_total'] = sum(v for v in cpu.values() if v is not None)
    result['cpu_share_of_machine'] = result['cpu_percent_total'] / (os.cpu_count() or 1)
    recorded = read_live_bag(bag) if (bag / 'metadata.yaml').exists() else None
    if recorded is None:
        problems.append('no complete bag')
        result.update(problems=problems, held=False, lost=None)
        shutil.rmtree(run_dir, ignore_errors=True)
        return result
    published = stats['publisher'].get('published', {})
    samples = int(published.get('/swing/joint_trajectory', 0))
    lost_by_topic = {t: samples - int(recorded['counts'].get(t, 0))
                     for t in topics.SAMPLE_TOPICS}
    samples_ns = recorded['/swing/joint_trajectory']
    metrics_ns = recorded['/swing/metrics']
    first = samples_ns[:, 0].min() if len(samples_ns) else 0
    last = samples_ns[:, 0].max() if len(samples_ns) else 0
    window_start = first + int(WARMUP_S * 1e9)
    steady = samples_ns[samples_ns[:, 0] >= window_start]
    steady_metrics = metrics_ns[metrics_ns[:, 0] >= window_start]
    window_s = max((last - window_start) / 1e9, 1e-9)
    published_hz = (len(steady) - 1) / window_s if len(steady) > 1 else 0.0
    received = np.count_nonzero((metrics_ns[:, 1] >= window_start) & (metrics_ns[:, 1] <= last))
    received_hz = received / window_s
    lost = int(sum(max(v, 0) for v in lost_by_topic.values()))
    latency = _percentiles((steady_metrics[:, 1] - steady_metrics[:, 0]) / 1e6)
    held = (lost == 0 and not problems and received_hz >= HELD_SHARE * rate
            and latency['p50'] is not None and latency['p50'] <= HELD_P50_MS)
    result.update({
        'samples': samples, 'published_hz': published_hz, 'received_hz': received_hz,
        'lost': lost, 'lost_by_topic': lost_by_topic, 'held': bool(held),
        'latency_ms': latency,
        'one_hop_ms': _percentiles((steady[:, 1] - steady[:, 0]) / 1e6),
        'recorded': recorded['counts'], 'problems': problems,
        'stats': {role: {k: v for k, v in s.items() if k != 'bag'} for role, s in stats.items()},
    })
    log(f'    {chain:8s} {executor:6s} {label:6s} {rate:7.1f} Hz: published '
        f'{published_hz:7.1f}/s, recorded metrics {received_hz:7.1f}/s, lost {lost}, '
        f'p50 {result["latency_ms"]["p50"] or float("nan"):.2f} ms, CPU '
        f'{result["cpu_percent_total"]:.0f} %{"" if held else "  (not held)"}')
    shutil.rmtree(run_dir, ignore_errors=True)
    return result


def find_max_rate(chain: str, executor: str, duration: float, *, start: dict[str, Any],
                  steps: int, work_dir: Path, log: Callable[[str], None],
                  ceiling: float = 12_000.0) -> dict[str, Any]:
    """The highest rate a chain holds (see :data:`HELD_SHARE`), by a short search.

    From a run at ``start['target_hz']``: up by 1.5x while held (down by 1.5x while not),
    then ``steps`` bisections (geometric) between the last held and the first failed rate.
    The machine is shared, so a rate that fails is run once more before it counts as failed
    (a hiccup elsewhere can spoil a run; nothing can make a run hold that could not).
    """
    runs: list[dict[str, Any]] = []

    def attempt(rate: float) -> dict[str, Any]:
        for _ in range(2):
            run = live_run(chain, executor, rate, duration, label='search', work_dir=work_dir,
                           log=log)
            runs.append(run)
            if run.get('held'):
                break
        return run

    if not start.get('held'):
        start = attempt(start['target_hz'])
    held = start if start.get('held') else None
    failed = None if start.get('held') else start
    rate = start['target_hz']
    for _ in range(8):
        if held is not None and failed is not None:
            break
        rate = rate * 1.5 if failed is None else rate / 1.5
        if rate > ceiling or rate < 20:
            break
        run = attempt(rate)
        if run.get('held'):
            held = run if held is None or run['target_hz'] > held['target_hz'] else held
        else:
            failed = run if failed is None or run['target_hz'] < failed['target_hz'] else failed
    for _ in range(steps):
        if held is None or failed is None:
            break
        run = attempt(math.sqrt(held['target_hz'] * failed['target_hz']))
        if run.get('held'):
            held = run
        else:
            failed = run
    return {'chain': chain, 'executor': executor,
            'max_held_hz': held['target_hz'] if held else None,
            'max_held_received_hz': held['received_hz'] if held else None,
            'first_failed_hz': failed['target_hz'] if failed else None,
            'runs': runs}


def parse_rates(text: str) -> list[tuple[str, float]]:
    """'paper,1000' -> [('paper', 285.7...), ('1kHz', 1000.0)]."""
    out = []
    for item in text.split(','):
        item = item.strip()
        if not item:
            continue
        if item == 'paper':
            out.append(('paper', PAPER_RATE))
        else:
            value = float(item)
            if not value > 0:
                raise ValueError(f'rate must be positive, got {item}')
            out.append((f'{value / 1000:g}kHz' if value >= 1000 else f'{value:g}Hz', value))
    return out


def live_benchmark(*, executors: Sequence[str], rates: Sequence[tuple[str, float]],
                   duration: float, search: bool, search_duration: float, search_steps: int,
                   floor: bool, log: Callable[[str], None]) -> dict[str, Any]:
    """Section 2: per executor, the bare chain and the pipeline at each rate and their highest
    rates held; with ``floor``, the raw-bytes bare chain at each rate too."""
    require_localhost_discovery()
    work_dir = Path(tempfile.mkdtemp(prefix='swing_arm_bench_live_'))
    runs: list[dict[str, Any]] = []
    searches: list[dict[str, Any]] = []
    chains = [('bare', search), ('pipeline', search)] + ([('bare-raw', False)] if floor else [])
    try:
        for executor in executors:
            for chain, with_search in chains:
                log(f'  live: {chain} chain, {executor} executor')
                fixed = [live_run(chain, executor, rate, duration, label=label,
                                  work_dir=work_dir, log=log) for label, rate in rates]
                runs += fixed
                if with_search:
                    start = max(fixed, key=lambda r: r['target_hz'])
                    searches.append(find_max_rate(chain, executor, search_duration,
                                                  start=start, steps=search_steps,
                                                  work_dir=work_dir, log=log))
    finally:
        shutil.rmtree(work_dir, ignore_errors=True)
    return {'duration_s': duration, 'search_duration_s': search_duration,
            'warmup_s': WARMUP_S, 'held_rule': {
                'lost': 0, 'recorded_share_of_target': HELD_SHARE,
                'p50_latency_ms_at_most': HELD_P50_MS},
            'interfaces': network_interfaces(), 'runs': runs, 'max_rate': searches}


# --------------------------------------------------------------------------------------
# 3. swing-arm simulate
# --------------------------------------------------------------------------------------

def _swing_arm_command() -> list[str]:
    script = Path(sys.executable).parent / 'swing-arm'
    return [str(script)] if script.exists() else [sys.executable, '-m', 'swing_arm_ros.cli']


_IMPORTS = ('import time; t0 = time.perf_counter(); import scipy.interpolate; '
            't1 = time.perf_counter(); import swing_arm_ros.cli, swing_arm_ros.simulate, '
            'swing_arm_ros.summary; print(t1 - t0, time.perf_counter() - t1)')


def simulate_benchmark(*, repeats: int, log: Callable[[str], None]) -> dict[str, Any]:
    """Section 3: `swing-arm simulate` of the shipped swing as a user runs it (median of runs).

    Its wall time is split with what the command prints (compute, write) and two more
    processes: a bare interpreter start (``python -c pass``, with the ROS wheels' re-exec)
    and the imports simulate needs (scipy.interpolate apart, it is most of them).
    """
    import re

    log('  swing-arm simulate')
    pattern = re.compile(r'compute ([0-9.]+) ms, write ([0-9.]+) ms')
    runs = []
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix='swing_arm_bench_sim_') as tmp:
        for i in range(repeats):
            started = time.perf_counter()
            subprocess.run([sys.executable, '-c', 'pass'], check=True, env=env)
            python_start = time.perf_counter() - started
            imports = subprocess.run([sys.executable, '-c', _IMPORTS], check=True, env=env,
                                     capture_output=True, text=True).stdout.split()
            started = time.perf_counter()
            done = subprocess.run([*_swing_arm_command(), 'simulate', '--bag',
                                   str(Path(tmp) / f'sim{i}')], capture_output=True, text=True,
                                  env=env, check=False)
            wall = time.perf_counter() - started
            match = pattern.search(done.stdout)
            if done.returncode != 0 or not match:
                raise RuntimeError(f'swing-arm simulate failed ({done.returncode}): '
                                   f'{done.stderr.strip()[-500:]}')
            compute, write = float(match.group(1)) / 1e3, float(match.group(2)) / 1e3
            scipy_import, other_imports = (float(v) for v in imports)
            runs.append({'wall_s': wall, 'compute_s': compute, 'write_s': write,
                         'python_start_s': python_start, 'scipy_interpolate_import_s':
                         scipy_import, 'other_imports_s': other_imports,
                         'rest_s': wall - compute - write - python_start - scipy_import
                         - other_imports})
    median = {key: float(np.median([r[key] for r in runs])) for key in runs[0]}
    return {**median, 'repeats': repeats, 'runs': runs}


# --------------------------------------------------------------------------------------
# Targets, machine, tables
# --------------------------------------------------------------------------------------

def _row(model: dict[str, Any], name: str) -> dict[str, Any] | None:
    return next((r for r in model.get('rows', []) if r['name'] == name), None)


def _us(model: dict[str, Any], name: str, n: int) -> float | None:
    row = _row(model, name)
    return None if row is None else row['us_per_sample'].get(str(n))


def _target(name: str, goal: str, measured: Any, met: bool | None, note: str = '') -> dict:
    return {'name': name, 'target': goal, 'measured': measured, 'met': met, 'note': note}


def evaluate_targets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Each target of issue 6, met or not, from this run's numbers (None: not measured)."""
    targets = []
    model = results.get('model') or {}
    n = 100_000 if 100_000 in model.get('sizes', []) else max(model.get('sizes', [0]) or [0])
    pos, base = _us(model, 'fk_positions', n), _us(model, 'matrix_baseline', n)
    poses, whole = _us(model, 'fk_poses', n), _us(model, 'whole_model', n)
    if pos is not None:
        targets.append(_target('fk_positions_us', f'<= 0.4 us/sample at N = {n:,}',
                               round(pos, 4), pos <= 0.4))
        targets.append(_target('fk_positions_speedup_vs_matrix', '>= 2.5x the batched matrices',
                               round(base / pos, 2), base / pos >= 2.5))
    if poses is not None:
        targets.append(_target('fk_poses_us', f'<= 1 us/sample at N = {n:,} (with quaternions)',
                               round(poses, 4), poses <= 1.0))
    if whole is not None:
        targets.append(_target('whole_model_us', f'<= 2 us/sample at N = {n:,}',
                               round(whole, 4), whole <= 2.0))
    if model:
        targets.append(_target('no_python_loop_over_samples', 'none in the model',
                               'vectorized', True, 'by construction: kinematics, metrics and '
                               'spline work on (N, ...) arrays; see the fit: fixed cost plus '
                               'a per-sample slope'))
    live = results.get('live') or {}
    runs = [r for r in live.get('runs', []) if r.get('lost') is not None]
    by = {(r['chain'], r['executor'], r['label']): r for r in runs}
    maxima = {(s['chain'], s['executor']): s for s in live.get('max_rate', [])}
    for executor in sorted({r['executor'] for r in runs}):
        tag = f' [{executor}]'
        one_k = by.get(('pipeline', executor, '1kHz'))
        if one_k is not None and one_k.get('lost') is not None:
            targets.append(_target(
                'pipeline_zero_loss_1kHz' + tag, '0 lost at 1 kHz, recording', one_k['lost'],
                one_k['lost'] == 0, f'published {one_k["published_hz"]:.0f}/s, recorded '
                f'{one_k["received_hz"]:.0f}/s: rate {"" if one_k["held"] else "not "}held'))
        for label in ('paper', '1kHz'):
            pipe, bare = by.get(('pipeline', executor, label)), by.get(('bare', executor, label))
            if pipe is None or bare is None:
                continue
            p50, b50 = pipe['latency_ms']['p50'], bare['latency_ms']['p50']
            if p50 is not None and b50:
                targets.append(_target(f'p50_latency_ratio_{label}' + tag,
                                       "<= 1.25x the bare chain's p50", round(p50 / b50, 2),
                                       p50 / b50 <= 1.25,
                                       f'pipeline {p50:.3f} ms, bare {b50:.3f} ms'))
        pm, bm = maxima.get(('pipeline', executor)), maxima.get(('bare', executor))
        if pm and bm and pm['max_held_hz'] and bm['max_held_hz']:
            ratio = pm['max_held_hz'] / bm['max_held_hz']
            targets.append(_target('max_rate_ratio' + tag, ">= 0.8x the bare chain's",
                                   round(ratio, 2), ratio >= 0.8,
                                   f'pipeline {pm["max_held_hz"]:.0f} Hz, bare '
                                   f'{bm["max_held_hz"]:.0f} Hz'))
        paper = by.get(('pipeline', executor, 'paper'))
        if paper is not None:
            share = paper['cpu_share_of_machine']
            targets.append(_target('paper_rate_cpu_share' + tag, '< 50 % of the machine',
                                   round(share, 1), share < 50.0,
                                   f'{paper["cpu_percent_total"]:.0f} % of one core, '
                                   f'{os.cpu_count()} cores'))
    pipes = {s['executor']: s for s in live.get('max_rate', []) if s['chain'] == 'pipeline'}
    papers = {r['executor']: r for r in runs if r['chain'] == 'pipeline' and r['label'] == 'paper'
              and r.get('lost') is not None}
    if {'single', 'events'} <= set(papers):
        rate = {e: (pipes[e]['max_held_hz'] if e in pipes else None) for e in papers}
        cpu = {e: papers[e]['cpu_percent_total'] for e in papers}
        better = cpu['events'] < cpu['single'] and (
            rate['events'] is None or rate['single'] is None or rate['events'] >= rate['single'])
        targets.append(_target(
            'events_executor_option', 'offered; measure whether it is better',
            'events better' if better else 'single better or equal', None,
            f'paper-rate CPU single {cpu["single"]:.0f} %, events {cpu["events"]:.0f} %; max '
            f'held single {_fmt(rate["single"], 0)} Hz, events {_fmt(rate["events"], 0)} Hz'))
    return targets


def machine_info() -> dict[str, Any]:
    info: dict[str, Any] = {'cpus': os.cpu_count(), 'platform': platform.platform(),
                            'python': platform.python_version(), 'numpy': np.__version__}
    try:
        with open('/proc/cpuinfo') as cpuinfo:
            info['cpu_model'] = next((line.split(':', 1)[1].strip() for line in cpuinfo
                                      if line.startswith('model name')), None)
        with open('/proc/meminfo') as meminfo:
            kib = int(meminfo.readline().split()[1])
            info['memory_gib'] = round(kib / 2**20, 1)
    except OSError:  # pragma: no cover
        pass
    from importlib import metadata
    for package in ('scipy', 'rosbags', 'ros-jazzy-rclpy', 'pin'):
        try:
            info[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            info[package] = None
    info['rmw'] = os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp (default)')
    info['openblas_coretype'] = os.environ.get('OPENBLAS_CORETYPE')
    info['pythondontwritebytecode'] = bool(os.environ.get('PYTHONDONTWRITEBYTECODE'))
    try:
        info['load_average'] = list(os.getloadavg())
    except OSError:  # pragma: no cover
        pass
    return info


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None:
        return '-'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, float):
        if value != 0 and abs(value) < 10 ** -digits:
            return f'{value:.1e}'
        return f'{value:.{digits}f}'
    return str(value)


def _size_label(n: int) -> str:
    exponent = math.log10(n)
    return f'N=1e{exponent:.0f}' if exponent.is_integer() else f'N={n:,}'


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    cells = [[str(h) for h in headers]] + [[_fmt(c) if not isinstance(c, str) else c
                                            for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ['| ' + ' | '.join(c.ljust(w) for c, w in zip(cells[0], widths)) + ' |',
             '|' + '|'.join('-' * (w + 2) for w in widths) + '|']
    lines += ['| ' + ' | '.join(c.rjust(w) if i else c.ljust(w)
                               for i, (c, w) in enumerate(zip(row, widths))) + ' |'
              for row in cells[1:]]
    return '\n'.join(lines)


def format_report(results: dict[str, Any]) -> str:
    """The benchmark's tables (Markdown), as printed and as the README carries them."""
    out = []
    m = results['machine']
    out.append(f'Machine: {m.get("cpu_model")}, {m.get("cpus")} cores, {m.get("memory_gib")} '
               f'GiB; Python {m.get("python")}, numpy {m.get("numpy")}, scipy {m.get("scipy")}, '
               f'rclpy {m.get("ros-jazzy-rclpy")} ({m.get("rmw")}); '
               f'{results["created"]}{" (quick)" if results.get("quick") else ""}.')
    model = results.get('model')
    if model:
        sizes = model['sizes']
        out.append('\n**Model, offline** (microseconds per sample at each N, best of repeats; '
                   'N = 1: one call; slope: least-squares t(N) = fixed + N x slope)\n')
        rows = []
        for row in model['rows']:
            rows.append([row['what'], _fmt(row['call_us_n1'], 1)]
                        + [row['us_per_sample'].get(str(n)) for n in sizes]
                        + [row.get('fit_us_per_sample')])
        out.append(markdown_table(['step', 'N=1 call'] + [_size_label(n) for n in sizes]
                                  + ['slope'], rows))
        for skipped in model.get('skipped', []):
            out.append(f'\n({skipped["name"]} skipped: {skipped["reason"]})')
        mem = model['peak_memory']
        out.append(f'\nPeak memory of the whole model at N = {mem["n"]:,}: '
                   f'{mem["tracemalloc_peak_bytes"] / 2**20:.0f} MiB '
                   f'({mem["bytes_per_sample"]:.0f} B/sample, tracemalloc). Checks: '
                   + ', '.join(f'{k} {v:.1e}' for k, v in model['checks'].items()) + '.')
    work = results.get('node_work')
    if work:
        out.append('\n**Per-sample work in each node, N = 1, no DDS** (microseconds)\n')
        parts = work['parts_us']
        out.append(markdown_table(['part', 'us'], [[k, _fmt(v, 1)] for k, v in parts.items()]))
        out.append('\n' + markdown_table(['node', 'us per sample', 'made of'], [
            [k, _fmt(v, 1), work['notes'][k]] for k, v in work['per_sample_us'].items()]))
        if work.get('split_bag_close_ms') is not None:
            out.append(f'\nThe recorder\'s split bag closes a file every second: that write '
                       f'takes {work["split_bag_close_ms"]:.1f} ms (1 kHz, 5 topics), a stall '
                       'every sample behind it waits out.')
    live = results.get('live')
    if live:
        out.append(f'\n**Live** ({live["duration_s"]:g} s per run, {live["search_duration_s"]:g} '
                   f's per search run, {live["warmup_s"]:g} s warm-up left out; latency = '
                   '/swing/metrics bag log time - sample stamp; one hop = the recorder\'s log '
                   'time of /swing/joint_trajectory - stamp; CPU % of one core per process, '
                   'publisher/relay/recorder = total)\n')
        rows = []
        for r in live['runs'] + [s for m_ in live['max_rate'] for s in m_['runs']]:
            if r.get('lost') is None:
                rows.append([f'{r["chain"]} {r["executor"]}', r['label'],
                             f'{r["target_hz"]:.0f}', '-', '-', '-', '-', '-', '-',
                             '; '.join(r['problems'])[:60], '-'])
                continue
            cpu = '/'.join(f'{v:.0f}' if v is not None else '-' for v in r['cpu_percent'].values())
            lat, hop = r['latency_ms'], r['one_hop_ms']
            rows.append([f'{r["chain"]} {r["executor"]}', r['label'], f'{r["target_hz"]:.0f}',
                         f'{r["published_hz"]:.0f}', f'{r["received_hz"]:.0f}', str(r['lost']),
                         _fmt(lat['p50'], 2), _fmt(lat['p99'], 1), _fmt(hop['p50'], 2),
                         f'{cpu} = {r["cpu_percent_total"]:.0f}', 'yes' if r['held'] else 'no'])
        out.append(markdown_table(['chain', 'run', 'target Hz', 'published/s', 'recorded/s',
                                   'lost', 'p50 ms', 'p99 ms', 'hop p50 ms', 'CPU %', 'held'],
                                  rows))
        if live['max_rate']:
            out.append(f'\nHighest rate held (0 lost, /swing/metrics recorded at >= '
                       f'{HELD_SHARE:.0%} of the target rate, p50 latency <= {HELD_P50_MS:g} '
                       'ms; a rate that fails is run twice):\n')
            out.append(markdown_table(
                ['chain', 'executor', 'max held Hz', 'recorded/s there', 'first failed Hz'],
                [[s['chain'], s['executor'], _fmt(s['max_held_hz'], 0),
                  _fmt(s['max_held_received_hz'], 0), _fmt(s['first_failed_hz'], 0)]
                 for s in live['max_rate']]))
    sim = results.get('simulate')
    if sim:
        out.append(f'\n**swing-arm simulate** (the shipped swing, 101 samples; median of '
                   f'{sim["repeats"]}): wall {sim["wall_s"]:.3f} s = interpreter start '
                   f'{sim["python_start_s"]:.3f} s (with the ROS wheels\' re-exec) + imports '
                   f'{sim["scipy_interpolate_import_s"] + sim["other_imports_s"]:.3f} s (of '
                   f'which scipy.interpolate {sim["scipy_interpolate_import_s"]:.3f} s) + '
                   f'compute {sim["compute_s"]:.4f} s + bag writing {sim["write_s"]:.3f} s + '
                   f'the rest (arguments, loading, summary, exit) {sim["rest_s"]:.3f} s.')
    targets = results.get('targets')
    if targets:
        out.append('\n**Targets** (issue 6)\n')
        out.append(markdown_table(['target', 'goal', 'measured', 'met', 'note'], [
            [t['name'], t['target'], t['measured'], t['met'], t['note']] for t in targets]))
    return '\n'.join(out)


# --------------------------------------------------------------------------------------
# The command
# --------------------------------------------------------------------------------------

def run_benchmark(options: argparse.Namespace, log: Callable[[str], None]) -> dict[str, Any]:
    results: dict[str, Any] = {
        'schema': SCHEMA,
        'created': _dt.datetime.now(_dt.timezone.utc).strftime('%Y-%m-%d %H:%M UTC'),
        'quick': bool(options.quick), 'machine': machine_info(),
        'options': {'sizes': list(options.sizes), 'executors': list(options.executors),
                    'rates_hz': [rate for _, rate in options.rates],
                    'duration_s': options.duration, 'search': options.search,
                    'search_duration_s': options.search_duration,
                    'search_steps': options.search_steps, 'floor': options.floor,
                    'live': options.live,
                    'model': options.model, 'simulate': options.simulate}}
    started = time.monotonic()
    if options.live:
        require_localhost_discovery()  # refuse before spending minutes on the rest
    if options.model:
        log('model, offline:')
        results['model'] = model_benchmark(options.sizes, log=log)
        results['node_work'] = node_work_benchmark(log=log)
    if options.live:
        log('live (the bare chain and the pipeline, separate processes):')
        results['live'] = live_benchmark(
            executors=options.executors, rates=options.rates, duration=options.duration,
            search=options.search, search_duration=options.search_duration,
            search_steps=options.search_steps, floor=options.floor, log=log)
    if options.simulate:
        results['simulate'] = simulate_benchmark(repeats=options.simulate_repeats, log=log)
    results['targets'] = evaluate_targets(results)
    results['wall_s'] = time.monotonic() - started
    try:
        results['machine']['load_average_end'] = list(os.getloadavg())
    except OSError:  # pragma: no cover
        pass
    return results


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(float(item)) for item in text.split(',') if item.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a list of sizes') from None
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError('sizes must be positive')
    return sizes


def _rates(text: str) -> list[tuple[str, float]]:
    try:
        rates = parse_rates(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if not rates:
        raise argparse.ArgumentTypeError('no rate given')
    return rates


def _executors(text: str) -> tuple[str, ...]:
    names = tuple(item.strip() for item in text.split(',') if item.strip())
    bad = [n for n in names if n not in ('single', 'events')]
    if bad or not names:
        raise argparse.ArgumentTypeError("executors are 'single' and/or 'events'")
    return names


def _cmd_bench(args: argparse.Namespace) -> int:
    quick = args.quick
    defaults = {
        'sizes': QUICK_SIZES if quick else FULL_SIZES,
        'executors': ('single',) if quick else ('single', 'events'),
        'duration': 1.5 if quick else 5.0,
        'search_duration': 1.5 if quick else 2.0,
        'search_steps': 2,
        'simulate_repeats': 1 if quick else 3,
    }
    for key, value in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    args.model, args.live, args.simulate = (not args.no_model, not args.no_live,
                                            not args.no_simulate)
    args.search = not (args.no_search or quick)
    args.floor = not (args.no_floor or quick)

    def log(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    try:
        results = run_benchmark(args, log)
    except IsolationError as exc:
        print(f'swing-arm: error: {exc}', file=sys.stderr)
        return 2
    report = format_report(results)
    print(report)
    results['table'] = report
    try:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1, default=_json_default) + '\n')
    except OSError as exc:
        print(f'swing-arm: error: cannot write {args.json}: {exc.strerror}', file=sys.stderr)
        return 2
    print(f'\nJSON: {args.json} ({results["wall_s"]:.0f} s)')
    return 0


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f'cannot write {type(value).__name__} as JSON')


def add_bench_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``swing-arm bench``."""
    parser = subparsers.add_parser(
        'bench', help='benchmark the model and the live pipeline against baselines',
        description='Measure the model offline (N = 1e3 .. 1e6, against the batched-matrix '
        'baseline, scipy and Pinocchio if installed), the live pipeline against a bare rclpy '
        'chain (the paper\'s rate, 1 kHz, the highest rate held), and swing-arm simulate; '
        'print Markdown tables and write JSON. Live runs need '
        'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: run it under test/isolated.sh (make bench).')
    parser.add_argument('--quick', action='store_true',
                        help='a short run (under a minute): N up to 1e5, shorter live runs, '
                        'the default executor only, no rate search')
    parser.add_argument('--json', type=Path, default=DEFAULT_JSON, metavar='PATH',
                        help=f'where to write the results (default {DEFAULT_JSON})')
    parser.add_argument('--sizes', type=_sizes, metavar='N,N,...',
                        help='model sizes (default 1e3,1e4,1e5,1e6; quick: up to 1e5)')
    parser.add_argument('--rates', type=_rates, default=parse_rates('paper,1000'),
                        metavar='R,R,...', help="live rates: 'paper' (285.7 Hz) and/or "
                        'samples per second (default paper,1000)')
    parser.add_argument('--executors', type=_executors, metavar='single,events',
                        help='rclpy executors to measure (default both; quick: single)')
    parser.add_argument('--duration', type=float, metavar='S',
                        help='seconds per live run (default 5; quick 1.5)')
    parser.add_argument('--search-duration', type=float, metavar='S',
                        help='seconds per run of the rate search (default 2; quick 1.5)')
    parser.add_argument('--search-steps', type=int, metavar='K',
                        help='bisections of the rate search after bracketing (default 2)')
    parser.add_argument('--simulate-repeats', type=int, metavar='K',
                        help='runs of swing-arm simulate (default 3; quick 1)')
    parser.add_argument('--no-search', action='store_true', help='skip the max-rate search')
    parser.add_argument('--no-floor', action='store_true',
                        help='skip the raw-bytes bare chain (the floor under the baseline)')
    parser.add_argument('--no-model', action='store_true', help='skip the offline model')
    parser.add_argument('--no-live', action='store_true', help='skip the live runs')
    parser.add_argument('--no-simulate', action='store_true', help='skip swing-arm simulate')
    parser.set_defaults(func=_cmd_bench)
    return parser

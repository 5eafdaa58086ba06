"""Hostile or buggy publishers on the nodes' inputs: drop, count, warn, keep running, stay right.

Real kinematics and metrics node processes; the test process publishes with rclpy. The fuzz
test draws from a fresh, printed seed (replay with SWING_ARM_TEST_SEED) and checks every
message it sent: the good ones came out as the forward kinematics of their joints, the bad
ones were dropped and counted under the reason the input rules give.
"""

from __future__ import annotations

from collections import Counter, defaultdict

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Pose, PoseArray
from sensor_msgs.msg import JointState

from ros_processes import START_TIMEOUT, TestNode, ros_env, start
from swing_arm_ros.model.arm.arm_model import ArmModel
from swing_arm_ros.model.arm.kinematics import JOINT_NAMES, arm_kinematics

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # every test here starts nodes: seconds each

Q = np.deg2rad([40.0, -35, 20, -45, -40, -45])
BASE_NS = 1_800_000_000_000_000_000
ARM = ArmModel()


def joint_state(stamp_ns, names=JOINT_NAMES, position=Q, velocity=None):
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in (np.zeros(len(position)) if velocity is None
                                       else velocity)]
    return msg


def stamp_of(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def pose_xyz(msg):
    return np.array([[p.position.x, p.position.y, p.position.z] for p in msg.poses])


def latest_status(diagnostics, node_name):
    for array in reversed(diagnostics):
        for status in array.status:
            if status.hardware_id == node_name:
                return {kv.key: kv.value for kv in status.values}
    return {}


def came_out(poses, stamp_ns, q) -> bool:
    """A pose array of ``stamp_ns`` whose points are the forward kinematics of ``q``."""
    want = arm_kinematics(np.asarray(q, dtype=float), ARM).positions[0]
    return any(stamp_of(p) == stamp_ns and len(p.poses) == 4
               and np.allclose(pose_xyz(p), want, rtol=0, atol=1e-12)
               for p in reversed(poses))  # the newest first: what a wait waits for


def start_chain(tmp_path, env):
    kinematics = start('kinematics_node', tmp_path, env, 'input:=joint_states')
    metrics = start('metrics_node', tmp_path, env, 'input:=joint_states',
                    f'bag_directory:={tmp_path / "bag"}')
    return kinematics, metrics


def connect(test, publisher, poses, procs, *, first_stamp) -> int:
    """Until both nodes subscribe to ``publisher`` and a probe's pose comes back (so the
    nodes' pose publisher reaches this test too); returns how many probes were sent, with
    stamps increasing from ``first_stamp``."""
    test.wait_matched(publisher, 2, procs)
    test.wait_publishers('/diagnostics', 2, procs)
    probes = 0
    while True:
        stamp = first_stamp + probes * 1000
        publisher.publish(joint_state(stamp))
        probes += 1
        try:
            test.spin_until(lambda: came_out(poses, stamp, Q), 0.5, 'a probe')
            return probes
        except AssertionError:
            for proc in procs:
                proc.check_running('the probes to come back')
            assert probes < 2 * START_TIMEOUT, 'no probe came back'


def test_bad_joint_states_are_dropped_counted_and_good_ones_still_right(tmp_path):
    env = ros_env(tmp_path)
    procs = start_chain(tmp_path, env)
    reorder = [3, 0, 5, 1, 4, 2]
    cases = [  # (what, message, kept)
        ('good', joint_state(BASE_NS + 1_000_000), True),
        ('reordered by name', joint_state(BASE_NS + 2_000_000,
                                          names=[JOINT_NAMES[i] for i in reorder],
                                          position=Q[reorder]), True),
        ('a joint missing', joint_state(BASE_NS + 3_000_000, names=JOINT_NAMES[:5],
                                        position=Q[:5]), False),
        ('a seventh joint', joint_state(BASE_NS + 4_000_000, names=(*JOINT_NAMES, 'thumb'),
                                        position=[*Q, 0.3]), True),
        ('no velocity', joint_state(BASE_NS + 5_000_000, velocity=[]), True),
        ('NaN position', joint_state(BASE_NS + 6_000_000, position=[np.nan, *Q[1:]]), False),
        ('inf velocity', joint_state(BASE_NS + 7_000_000, velocity=[np.inf] * 6), False),
        ('lengths differ', joint_state(BASE_NS + 8_000_000, position=Q[:5]), False),
        ('repeated stamp', joint_state(BASE_NS + 5_000_000), False),
        ('stamp went back', joint_state(BASE_NS + 500_000), True),
    ]
    with TestNode(env) as test:
        publisher = test.publisher(JointState, '/joint_states')
        poses = test.collect(PoseArray, '/arm/poses')
        diagnostics = test.collect(DiagnosticArray, '/diagnostics', depth=100)
        probes = connect(test, publisher, poses, procs, first_stamp=BASE_NS - 1_000_000)
        for _, msg, _ in cases:
            publisher.publish(msg)
        kept = [stamp_of(msg) for _, msg, keep in cases if keep]
        # Every kept case's pose is in before the burst floods this reader.
        test.spin_until(lambda: all(any(stamp_of(p) == s for p in poses) for s in kept), 60,
                        "the kept cases' poses", procs)
        burst_start = BASE_NS + 10_000_000
        for k in range(10_000):
            publisher.publish(joint_state(burst_start + k * 1000))
        final_stamp = BASE_NS + 50_000_000
        q_final = np.deg2rad([6.0, 180, 100, 105, 15, 20])
        publisher.publish(joint_state(final_stamp, position=q_final))
        test.spin_until(lambda: came_out(poses, final_stamp, q_final), START_TIMEOUT,
                        'the pose of the last good message', procs)

        by_stamp = {stamp_of(p): p for p in poses}
        for stamp in kept:
            assert came_out(poses, stamp, Q), stamp
        for what, msg, keep in cases:
            if not keep and what != 'repeated stamp':
                assert stamp_of(msg) not in by_stamp, what

        expected_drops = {
            'dropped /joint_states: missing joint(s) q6_wrist_deviation': '1',
            'dropped /joint_states: position is not finite': '1',
            'dropped /joint_states: velocity is not finite': '1',
            'dropped /joint_states: position has 5 values for 6 joint names': '1',
            'dropped /joint_states: repeated stamp': '1',
            'events /joint_states: stamp went back': '1',
        }

        def counted():
            status = latest_status(diagnostics, 'kinematics_node')
            return all(status.get(k) == v for k, v in expected_drops.items())

        test.spin_until(counted, 30, 'the drops on /diagnostics', procs)
        status = latest_status(diagnostics, 'kinematics_node')
        assert int(status['received /joint_states']) >= probes + len(cases) + 1
        assert int(status['published /arm/poses']) == int(status['received /joint_states']) - 5
    for proc in procs:
        assert proc.popen.poll() is None, f'{proc.name} died:\n{proc.log()}'
        assert proc.signal() == 0


def _random_joint_state(rng, stamp_ns):
    pool = [*JOINT_NAMES, 'elbow', '', 'q1_shoulder_about_x']
    count = int(rng.integers(0, 9))
    names = [pool[int(i)] for i in rng.integers(0, len(pool), count)]
    values = rng.choice([0.1, -3.0, 1e300, np.nan, np.inf, -np.inf, 0.0], size=count)
    msg = joint_state(stamp_ns, names=names, position=rng.normal(size=int(rng.integers(0, 9))),
                      velocity=values)
    if rng.random() < 0.3:  # sometimes a complete joint set in a random order
        order = rng.permutation(6)
        msg = joint_state(stamp_ns, names=[JOINT_NAMES[i] for i in order],
                          position=rng.uniform(-10, 10, 6), velocity=rng.normal(size=6))
    return msg


def _random_pose_array(rng, stamp_ns):
    msg = PoseArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    msg.header.frame_id = str(rng.choice(['world', '', 'map']))
    for _ in range(int(rng.integers(0, 7))):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = (
            float(v) for v in rng.choice([0.0, 1.0, np.nan, np.inf, -1e308], size=3))
        msg.poses.append(pose)
    return msg


def input_rules(msg):
    """(reason it is dropped, or None; q in q1..q6 order) by the input rules docs/nodes.md
    states: all six joints by name (any order, extra ones ignored), one value per name,
    finite; an empty velocity is unknown."""
    names = list(msg.name)
    if len(set(names)) != len(names):
        return 'repeated joint names', None
    missing = [n for n in JOINT_NAMES if n not in names]
    if missing:
        return f'missing joint(s) {", ".join(missing)}', None
    order = [names.index(n) for n in JOINT_NAMES]
    position, velocity = np.array(msg.position), np.array(msg.velocity)
    if position.size != len(names):
        return f'position has {position.size} values for {len(names)} joint names', None
    if not np.isfinite(position[order]).all():
        return 'position is not finite', None
    if velocity.size:
        if velocity.size != len(names):
            return f'velocity has {velocity.size} values for {len(names)} joint names', None
        if not np.isfinite(velocity[order]).all():
            return 'velocity is not finite', None
    return None, position[order]


#: Fuzzed messages per kind, sent in batches that the test lets the kinematics node finish
#: (its input queue holds 1000: more in flight would be dropped by DDS, not by the node).
FUZZ_MESSAGES, FUZZ_BATCH = 1500, 150


def test_fuzzed_inputs_leave_every_node_alive_and_correct(tmp_path, rng):
    env = ros_env(tmp_path)
    procs = start_chain(tmp_path, env)
    with TestNode(env, 'fuzzer') as test:
        states = test.publisher(JointState, '/joint_states')
        pose_publisher = test.publisher(PoseArray, '/arm/poses')
        poses = test.collect(PoseArray, '/arm/poses')
        diagnostics = test.collect(DiagnosticArray, '/diagnostics', depth=100)
        test.wait_matched(pose_publisher, 1, procs)  # metrics_node reads /arm/poses too
        probes = connect(test, states, poses, procs, first_stamp=BASE_NS - 1_000_000)
        drops, went_back, good = Counter(), 0, []
        last_valid = BASE_NS - 1_000_000 + (probes - 1) * 1000  # the last probe's stamp
        stamp = BASE_NS
        for sent in range(1, FUZZ_MESSAGES + 1):
            stamp += int(rng.choice([1_000_000, 0, -5_000_000, 3]))
            msg = _random_joint_state(rng, stamp)
            states.publish(msg)
            pose_publisher.publish(_random_pose_array(rng, stamp))
            reason, q = input_rules(msg)
            if reason is None:
                if stamp == last_valid:
                    reason = 'repeated stamp'
                else:
                    went_back += stamp < last_valid
                    good.append((stamp, q))
                last_valid = stamp
            if reason is not None:
                drops[f'dropped /joint_states: {reason}'] += 1
            if sent % FUZZ_BATCH == 0 and good:
                last_stamp, last_q = good[-1]
                test.spin_until(lambda: came_out(poses, last_stamp, last_q), START_TIMEOUT,
                                f'the pose of fuzzed message {sent}', procs)
        final_stamp = stamp + 10_000_000_000
        states.publish(joint_state(final_stamp))
        test.spin_until(lambda: came_out(poses, final_stamp, Q), START_TIMEOUT,
                        'the good message after fuzzing', procs)
        # Every good message between the bad ones came out as the FK of its joints.
        by_stamp = defaultdict(list)
        for pose_array in poses:
            by_stamp[stamp_of(pose_array)].append(pose_array)
        wrong = [s for s, q in good if not came_out(by_stamp[s], s, q)]
        assert not wrong, f'{len(wrong)} of {len(good)} good messages did not come out right'
        received = probes + FUZZ_MESSAGES + 1

        def all_counted():
            status = latest_status(diagnostics, 'kinematics_node')
            return (int(status.get('received /joint_states', 0)) == received
                    and latest_status(diagnostics, 'metrics_node'))

        test.spin_until(all_counted, 30, 'the counts of every fuzzed message', procs)
        status = latest_status(diagnostics, 'kinematics_node')
        counted = {k: int(v) for k, v in status.items() if k.startswith('dropped ')}
        assert counted == dict(drops)
        assert int(status.get('events /joint_states: stamp went back', 0)) == went_back
        assert int(status['published /arm/poses']) == probes + len(good) + 1
        print(f'fuzz: {len(good)} good, {sum(drops.values())} dropped, {went_back} went back')
    for proc in procs:
        assert proc.popen.poll() is None, f'{proc.name} died:\n{proc.log()}'
        assert proc.signal() == 0, proc.log()

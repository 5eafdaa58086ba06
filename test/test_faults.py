"""Faults with real node processes: signals at random points, a node killed and restarted,
bag directories that exist, cannot be written or are (nearly) full.

Random choices (where a signal lands) come from the ``rng`` fixture: a fresh seed each run,
printed, replayable with SWING_ARM_TEST_SEED. Nothing waits a fixed time: every wait is for
a condition (a count of messages seen, a file on disk) with a generous deadline.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from bag_checks import closed_split_count
from ros_processes import (BIN, START_TIMEOUT, SwingWatcher, TestNode, kill_leftovers, ros_env,
                           start, wait_for)
from swing_arm_ros.bag.reader import read_messages
from swing_arm_ros.messages import cdr, topics
from swing_arm_ros.model.arm.kinematics import JOINT_NAMES

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # every test here starts nodes: seconds each


def _chain(tmp_path, env, bag, *, playback_speed, metrics_params=()):
    metrics = start('metrics_node', tmp_path, env, f'bag_directory:={bag}', *metrics_params)
    kinematics = start('kinematics_node', tmp_path, env)
    trajectory = start('trajectory_node', tmp_path, env, 'wait_for_subscribers:=true',
                       'start_delay:=0.3', f'playback_speed:={playback_speed}')
    return metrics, kinematics, trajectory


def _assert_bag_holds_what_metrics_received(bag, metrics):
    stats = metrics.stats()
    counts = {topic: len(items) for topic, items in read_messages(bag).items()}
    assert counts == {**stats['received'], **stats['published'], **stats['written']}
    assert stats['recorded'] == counts
    return counts


@pytest.mark.parametrize('victim, sig', [('trajectory_node', signal.SIGTERM),
                                         ('kinematics_node', signal.SIGINT),
                                         ('metrics_node', signal.SIGINT)])
def test_signal_to_any_node_leaves_a_complete_bag(tmp_path, rng, victim, sig):
    env = ros_env(tmp_path)
    bag = tmp_path / 'bag'
    procs = _chain(tmp_path, env, bag, playback_speed=0.1)  # a 3.5 s swing of 101 samples
    by_name = {p.name: p for p in procs}
    from sensor_msgs.msg import JointState

    with TestNode(env, 'swing_watcher') as test:
        watcher = SwingWatcher(test)
        metrics = test.collect(JointState, topics.METRICS)
        at = int(rng.integers(1, 50))  # the signal lands at this sample
        watcher.wait_until(at, procs)
        # ... once the recorder has got that far too (it may lag the trajectory under load)
        stamp = cdr_stamp(watcher.points[-1])
        test.spin_until(lambda: metrics and cdr_stamp(metrics[-1]) >= stamp, START_TIMEOUT,
                        f'metrics of sample {at}', procs)
        by_name[victim].popen.send_signal(sig)
        # The trajectory next, at once: well before the swing's end, however long the
        # victim takes to stop on a loaded machine; then the rest.
        if victim != 'trajectory_node':
            by_name['trajectory_node'].popen.send_signal(signal.SIGINT)
        assert by_name[victim].wait() == 0, by_name[victim].log()
    for proc in procs:  # the trajectory has had its SIGINT (or the victim's signal)
        code = proc.wait() if proc.name == 'trajectory_node' else proc.signal(signal.SIGINT)
        assert code == 0, proc.log()
        assert 'Traceback' not in proc.log(), proc.log()
    counts = _assert_bag_holds_what_metrics_received(bag, by_name['metrics_node'])
    assert at <= counts[topics.JOINT_STATES] < 101


def cdr_stamp(message) -> int:
    """A live (rclpy) message's header stamp in nanoseconds."""
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def _joint_state(stamp_ns, q):
    from sensor_msgs.msg import JointState
    msg = JointState(name=list(JOINT_NAMES), position=[float(v) for v in q],
                     velocity=[0.0] * 6)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return msg


def _pose_array(stamp_ns):
    from geometry_msgs.msg import Pose, PoseArray
    msg = PoseArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    msg.header.frame_id = 'world'
    msg.poses = [Pose() for _ in range(4)]
    for k, pose in enumerate(msg.poses):
        pose.position.z = 1.7 - 0.3 * k
    return msg


#: How many times the SIGTERM test signals a busy recorder (each: one process, about 2 s).
SIGTERM_POINTS = 4


#: A node process (ros_adapter.run) whose rclpy signal handlers are taken away once it is up:
#: what is left to stop it is the node's own stop request. Its timer wakes the executor's
#: wait, as a message or a timer would in a node; it prints once it spins.
_BARE_HANDLER_NODE = """
import sys
from rclpy.node import Node
from rclpy.signals import uninstall_signal_handlers
from swing_arm_ros.nodes.ros_adapter import declare_executor, run


class Ticking:
    def __init__(self):
        uninstall_signal_handlers()
        self.node = Node('ticking')
        declare_executor(self.node)
        self.ticks = 0
        self.node.create_timer(0.05, self.tick)

    def tick(self):
        self.ticks += 1
        if self.ticks == 1:
            print('spinning', self.node.get_parameter('executor').value, flush=True)

    def finish(self):
        print('finished', flush=True)


sys.exit(run(lambda: [Ticking()], sys.argv, own_arguments=True))
"""


@pytest.mark.parametrize('executor', ['single', 'events'])
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_spin_even_when_rclpy_never_shuts_the_context_down(
        tmp_path, sig, executor):
    """rclpy's handler wakes the executor and shuts the context down from another thread;
    an executor that woke before that shutdown would wait again, for ever if nothing comes.
    The node's own handler ends the spin by itself: with rclpy's handlers gone, SIGINT and
    SIGTERM still end a spinning node, exit 0, its finish() run."""
    env = ros_env(tmp_path)
    node = subprocess.Popen([sys.executable, '-c', _BARE_HANDLER_NODE, '--ros-args', '-p',
                             f'executor:={executor}'], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert node.stdout.readline() == f'spinning {executor}\n', node.stderr.read()
        node.send_signal(sig)
        out, err = node.communicate(timeout=20.0)
    finally:
        if node.poll() is None:
            node.kill()
            node.wait()
    assert node.returncode == 0, err
    assert out == 'finished\n', (out, err)


@pytest.mark.xdist_group('timing')
def test_sigterm_at_many_points_exits_0_with_a_complete_bag(tmp_path, rng):
    """A user's SIGTERM can land anywhere: between executor iterations, inside a callback,
    while nothing happens. Each time the recorder exits 0, with no traceback and a complete
    bag holding exactly what it received. It is kept busy (the test floods it with joint
    states and poses of the same stamps, so that it also joins them and publishes metrics)
    for ``flood`` s and signalled at a random point in or after the flood."""
    from geometry_msgs.msg import PoseArray
    from sensor_msgs.msg import JointState

    q = np.deg2rad([40.0, -35, 20, -45, -40, -45])
    for point in range(SIGTERM_POINTS):
        run_dir = tmp_path / f'point_{point}'
        run_dir.mkdir()
        env = ros_env(run_dir)
        bag = run_dir / 'bag'
        metrics = start('metrics_node', run_dir, env, 'input:=joint_states',
                        f'bag_directory:={bag}')
        flood, delay = 1.0, float(rng.uniform(0.0, 1.3))
        with TestNode(env, 'flooder') as test:
            states = test.publisher(JointState, topics.JOINT_STATES)
            poses = test.publisher(PoseArray, topics.POSES)
            test.wait_matched(states, 1, metrics)
            test.wait_matched(poses, 1, metrics)
            # and started: these subscriptions match while it still makes the others and opens
            # the bag (a signal then ends it before it records anything, with no bag to close)
            test.spin_until(lambda: 'recording to' in metrics.log(), START_TIMEOUT,
                            'metrics_node recording', (metrics,))
            started = time.monotonic()
            stamp, sent, signalled = 1_800_000_000_000_000_000, 0, False
            while time.monotonic() - started < max(flood, delay):
                if not signalled and time.monotonic() - started >= delay:
                    metrics.popen.send_signal(signal.SIGTERM)
                    signalled = True
                if time.monotonic() - started < flood:
                    stamp += 1_000_000
                    states.publish(_joint_state(stamp, q))
                    poses.publish(_pose_array(stamp))
                    sent += 1
                test.executor.spin_once(timeout_sec=0)
            if not signalled:
                metrics.popen.send_signal(signal.SIGTERM)
        code = metrics.signal(signal.SIGTERM)  # waits for the exit (a second TERM is harmless)
        log = metrics.log()
        print(f'point {point}: SIGTERM at {delay:.3f} s of a {flood} s flood '
              f'({sent} samples sent): exit {code}')
        assert code == 0, log
        assert 'Traceback' not in log and 'bag closed' in log, log
        stats = metrics.stats()
        counts = {topic: len(items) for topic, items in read_messages(bag).items()}
        assert counts == {**stats['received'], **stats['published'], **stats['written']}, point
        assert stats['recorded'] == counts


def test_kinematics_killed_and_restarted_mid_swing_resumes_and_counts_the_gap(tmp_path):
    env = ros_env(tmp_path)
    bag = tmp_path / 'bag'
    # A 14 s swing: the restarted kinematics_node has the last 70 % of it (about 10 s) to
    # start and match metrics_node's subscriptions, which took over 5 s beside two busy
    # loops and two other workers' tests (no pose after the restart, no gap counted).
    metrics, kinematics, trajectory = _chain(tmp_path, env, bag, playback_speed=0.025,
                                             metrics_params=('end_timeout:=2.0',))
    with TestNode(env, 'diagnostics_watcher') as test:
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        diagnostics = test.collect(DiagnosticArray, '/diagnostics', depth=100)
        computed = test.collect(JointState, topics.METRICS)  # metrics_node had poses
        watcher = SwingWatcher(test)
        watcher.wait_until(20, (metrics, kinematics, trajectory))
        # Killed once metrics_node has had poses: on a loaded machine its subscription to them
        # can match a second after the swing starts (the first samples then have no pose
        # either, and are counted as a gap too).
        test.spin_until(lambda: len(computed) > 0, 30, 'poses reaching metrics_node',
                        (metrics, kinematics, trajectory))
        killed_at = watcher.sample()
        kinematics.popen.kill()
        kinematics.popen.wait()
        watcher.wait_until(30, (metrics, trajectory), timeout=30)  # 10 samples without it
        restarted = start('kinematics_node', tmp_path, env, name='kinematics_node_restarted')

        def gap_reported():
            for array in diagnostics:
                for status in array.status:
                    values = {kv.key: kv.value for kv in status.values}
                    if (status.hardware_id == 'metrics_node'
                            and int(values.get('gaps joint samples without poses', 0)) > 0):
                        return True
            return False

        test.spin_until(lambda: 'bag closed' in metrics.log(), START_TIMEOUT + 30,
                        'the end of the swing', (metrics, trajectory, restarted))
        test.spin_until(gap_reported, 30, 'the gap on /diagnostics')
    for proc in (metrics, restarted, trajectory):
        assert proc.signal() == 0, proc.log()
    stats = metrics.stats()
    msgs = read_messages(bag)
    pose_stamps = sorted(cdr.stamp_ns(m) for _, m in msgs[topics.POSES])
    sample_stamps = sorted(cdr.stamp_ns(m) for _, m in msgs[topics.JOINT_TRAJECTORY])
    assert len(sample_stamps) == 101
    missing = sorted(set(sample_stamps) - set(pose_stamps))
    assert 10 <= len(missing) < 101
    # Poses before the kill and after the restart: the pipeline resumed.
    assert pose_stamps[0] < sample_stamps[killed_at] and pose_stamps[-1] > missing[-1]
    assert any(stamp > sample_stamps[killed_at] for stamp in missing)  # the kill's gap
    assert stats['gaps']['joint samples without poses'] == len(missing)
    assert len(msgs[topics.METRICS]) == len(pose_stamps)


def _one_line_failure(tmp_path, env, *params):
    proc = start('metrics_node', tmp_path, env, *params)
    assert proc.popen.wait(timeout=START_TIMEOUT) == 2, proc.log()
    assert 'Traceback' not in proc.log()
    lines = [line for line in proc.log().splitlines() if line.strip()]
    assert len(lines) == 1, lines
    return lines[0]


def test_existing_bag_is_never_overwritten(tmp_path):
    env = ros_env(tmp_path)
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'precious.mcap').write_bytes(b'keep me')
    line = _one_line_failure(tmp_path, env, f'bag_directory:={bag}')
    assert line == (f'metrics_node: {bag} exists already; not overwriting it (give a new '
                    'directory in the parameter bag_directory, or leave it empty for '
                    'bags/swing_<date>_<time>)')
    assert (bag / 'precious.mcap').read_bytes() == b'keep me'
    assert sorted(p.name for p in bag.iterdir()) == ['precious.mcap']


def _mount_tmpfs(path, options):
    path.mkdir()
    subprocess.run(['mount', '-t', 'tmpfs', '-o', options, 'tmpfs', str(path)], check=True)


def test_unwritable_and_full_directories_fail_before_recording(tmp_path):
    env = ros_env(tmp_path)
    read_only = tmp_path / 'read_only'
    _mount_tmpfs(read_only, 'ro,size=1m')
    try:
        line = _one_line_failure(tmp_path, env, f'bag_directory:={read_only / "bag"}')
        assert line == f'metrics_node: cannot write a bag into {read_only}: permission denied'
    finally:
        subprocess.run(['umount', str(read_only)], check=True)
    small = tmp_path / 'small'
    _mount_tmpfs(small, 'size=1m')
    try:
        line = _one_line_failure(tmp_path, env, f'bag_directory:={small / "bag"}')
        assert line.startswith('metrics_node: only ') and 'MB free for the bag' in line
        assert not (small / 'bag').exists()
    finally:
        subprocess.run(['umount', str(small)], check=True)


def test_disk_filling_up_while_recording_stops_recording_with_one_clear_error(tmp_path):
    """A 64 KiB disk holds about two of the bag's 1 s split files of a swing played at 0.1x
    (3.5 s): the recorder's error comes during the swing, once, and the node goes on."""
    env = ros_env(tmp_path)
    tiny = tmp_path / 'tiny'
    _mount_tmpfs(tiny, 'size=64k')
    bag = tiny / 'bag'
    try:
        metrics, kinematics, trajectory = _chain(
            tmp_path, env, bag, playback_speed=0.1, metrics_params=('min_free_mb:=0.0',))
        procs = (metrics, kinematics, trajectory)

        def error_lines():
            return [line for line in metrics.log().splitlines() if line.startswith('[ERROR]')]

        wait_for(lambda: error_lines(), START_TIMEOUT + 30, 'the disk-full error', procs)
        assert 'swing ended' not in trajectory.log()  # the error came while recording
        wait_for(lambda: 'swing ended' in trajectory.log(), 60, 'the end of the swing', procs)
        for proc in procs:
            assert proc.signal() == 0, proc.log()
        (error,) = error_lines()  # one error, however many writes and closes failed after it
        assert error.startswith('[ERROR]') and f'recording to {bag} stopped after ' in error
        assert error.endswith('messages: No space left on device'), error
        assert 'Traceback' not in metrics.log()
        stats = metrics.stats()
        assert stats['events'] == {'recording failed: No space left on device': 1}
        # The node kept working: every sample and every pose after the error was used.
        assert stats['received'][topics.JOINT_TRAJECTORY] == 101
        assert stats['published'][topics.METRICS] == stats['received'][topics.POSES] > 0
    finally:
        kill_leftovers()
        subprocess.run(['umount', str(tiny)], check=True)


@pytest.mark.xdist_group('timing')
def test_sigkill_of_the_recorder_loses_at_most_the_last_second(tmp_path, rng):
    env = ros_env(tmp_path)
    bag = tmp_path / 'bag'
    metrics, kinematics, trajectory = _chain(tmp_path, env, bag, playback_speed=0.05)
    procs = (metrics, kinematics, trajectory)
    # Kill at a random point once closed files hold two seconds of the 7 s swing (14
    # samples a second; the latched startup messages may have filled files of their own).
    wait_for(lambda: closed_split_count(bag, topics.JOINT_STATES) >= 2 * 14, START_TIMEOUT + 10,
             'two seconds of samples in closed split files', procs)
    time.sleep(float(rng.uniform(0.0, 0.5)))  # a random point in the open file
    closed = closed_split_count(bag, topics.JOINT_STATES)  # safe on disk at the kill
    metrics.popen.kill()
    metrics.popen.wait()
    for proc in (kinematics, trajectory):
        assert proc.signal() == 0
    assert not (bag / 'metadata.yaml').exists()
    recover = subprocess.run([str(BIN / 'swing-arm'), 'recover', str(bag)], capture_output=True,
                             text=True, check=False)
    assert recover.returncode == 0, recover.stderr
    assert 'closed file(s)' in recover.stdout
    msgs = read_messages(bag)
    stamps = np.array(sorted(cdr.stamp_ns(m) for _, m in msgs[topics.JOINT_STATES]))
    period_ns = 0.0035 / 0.05 * 1e9
    # Nothing missing inside what was kept, and what was lost is at most the last second.
    np.testing.assert_allclose(np.diff(stamps), period_ns, rtol=0.5)
    # Every sample of the files closed before the kill was kept: what was lost is the open
    # file's (a split holds at most 1 s of log time, test_split_bag) and what came after.
    assert len(stamps) >= closed >= 2 * 14  # 14 samples a second
    print(f'SIGKILL: kept {len(stamps)} samples ({closed} in files closed before the kill)')
    for topic in (topics.POSES, topics.METRICS, topics.KNOTS):
        assert msgs[topic], topic
    again = subprocess.run([str(BIN / 'swing-arm'), 'recover', str(bag)], capture_output=True,
                           text=True, check=False)
    assert again.returncode == 2 and 'nothing to recover' in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1

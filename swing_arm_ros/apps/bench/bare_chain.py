"""The bare rclpy chain of ``swing-arm bench``: the pipeline's processes without the model.

Three roles, each its own process, with the pipeline's topics, message types, QoS, executor
and recording, but no maths. Two styles (parameter ``style``):

- ``typed`` (the baseline): nodes as one writes them with rclpy's message classes. The
  publisher fills a JointTrajectory and a JointState and publishes them (rclpy serializes),
  the relay takes typed messages (rclpy deserializes) and builds a PoseArray and a
  JointState, the recorder deserializes the two streams it pairs and publishes a JointState.
- ``raw`` (the floor): no (de)serialization at all; every message is a CDR template made
  once with :mod:`..messages`, with the sample's stamp patched in (bytes 4..11 of
  little-endian CDR: ``sec`` int32, ``nanosec`` uint32).

Roles:

- ``publisher`` (as trajectory_node): a timer at ``rate`` Hz publishes /swing/joint_trajectory
  and /joint_states stamped with the clock's now; /swing/knots once (latched). It waits for
  the chain to be connected (its /swing/joint_trajectory matched by the relay and the
  recorder, its /joint_states by the recorder), then ``start_delay`` s, and logs ``swing
  started``; after ``samples`` samples it publishes /swing/end and logs ``swing ended``, and
  stays up.
- ``relay`` (as kinematics_node): each /swing/joint_trajectory message gives one /arm/poses
  and one /arm/point_motion with its stamp, and every ``MarkerStyle.every``-th one an
  /arm/markers (a fixed MarkerArray of the real size). It subscribes to
  /swing/joint_trajectory only once each of its publishers has matched the recorder's
  subscription, so a publisher that sees the relay's subscription knows the whole chain is
  matched (a count in the graph would not say so: the graph can show an endpoint before DDS
  has matched it).
- ``recorder`` (as metrics_node): subscribes to the topics metrics_node records, writes every
  message's bytes as received to a new bag (with metrics_node's writer), and for each stamp
  seen on both /swing/joint_trajectory and /arm/poses publishes /swing/metrics and writes it
  to the bag.

The recorder's log times and the raw publisher's stamps are read from the node clock as
metrics_node and trajectory_node read them (:class:`~...nodes.ros_adapter.NodeTime`), so the
floor pays what the pipeline pays for a clock reading.

``python -m swing_arm_ros.apps.bench.bare_chain ROLE --ros-args -p style:=typed -p rate:=1000
-p executor:=events -p bag_directory:=DIR``. Each prints the nodes' one stats line on exit.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.utilities import remove_ros_args

from ...bag.split import SplitBagWriter, shorten_thread_switching
from ...messages import cdr, topics
from ...messages.markers import MarkerStyle, arm_markers
from ...messages.topics import TOPIC_BY_NAME
from ...model.arm.arm_model import ArmModel
from ...model.arm.kinematics import JOINT_NAMES
from ...model.costs.metrics import metric_names
from ...model.sampled_swing import POINT_MOTION_NAMES
from ...nodes.metrics_node import RECORDED_INPUTS
from ...nodes.ros_adapter import (NodeTime, create_raw_subscription, create_topic_publisher,
                                  declare_choice, declare_executor, message_class, print_stats,
                                  qos_profile, run)

_STAMP = struct.Struct('<iI')
_SAMPLE_TOPICS = (topics.JOINT_TRAJECTORY, topics.JOINT_STATES)
#: The publisher's sample topics and the subscriptions each has in the chain: the relay and
#: the recorder; the recorder.
_SUBSCRIBERS = {topics.JOINT_TRAJECTORY: 2, topics.JOINT_STATES: 1}
#: At most this many stamps wait for their other half in the recorder (as StampJoin).
_PENDING_CAPACITY = 1000


def _template(data: bytes) -> tuple[bytes, bytes]:
    """A message's CDR bytes around its stamp: (encapsulation header, the rest)."""
    return data[:4], data[12:]


def _stamp_bytes(stamp_ns: int) -> bytes:
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return _STAMP.pack(sec, nanosec)


def _declare_common(node: Node) -> str:
    """The parameters every role takes (``executor`` as the nodes declare it); the style."""
    declare_executor(node)
    return declare_choice(node, 'style', 'typed', STYLES,
                          "'typed' (rclpy message classes) or 'raw' (CDR templates)")


STYLES = ('typed', 'raw')
_Q = [0.70, -0.61, 0.35, -0.79, -0.70, -0.79]  # radians, about Table 2's first sample


def _typed_subscription(node: Node, topic: str, callback):
    spec = TOPIC_BY_NAME[topic]
    return node.create_subscription(message_class(spec.msgtype), topic, callback,
                                    qos_profile(spec))


class BarePublisher:
    """trajectory_node's timer and topics, publishing fixed joint values."""

    def __init__(self) -> None:
        self.node = node = Node('bare_publisher')
        self.time = NodeTime(node)
        self.rate = float(node.declare_parameter('rate', 1 / 0.0035).value)
        self.samples = int(node.declare_parameter('samples', 0, ParameterDescriptor(
            description='samples to publish, then /swing/end (0: until stopped)',
            read_only=True)).value)
        self.start_delay = float(node.declare_parameter('start_delay', 0.5).value)
        self.style = _declare_common(node)
        q = np.array(_Q)
        self._trajectory = _template(cdr.joint_trajectory(0, 0.1, q, q, q))
        self._joint_state = _template(cdr.joint_state(0, q, q))
        trajectory_class = message_class(TOPIC_BY_NAME[topics.JOINT_TRAJECTORY].msgtype)
        state_class = message_class(TOPIC_BY_NAME[topics.JOINT_STATES].msgtype)
        point_class = message_class('trajectory_msgs/msg/JointTrajectoryPoint')
        self._trajectory_msg = trajectory_class(joint_names=list(JOINT_NAMES), points=[
            point_class(positions=_Q, velocities=_Q, accelerations=_Q)])
        self._state_msg = state_class(name=list(JOINT_NAMES), position=_Q, velocity=_Q)
        self.publishers = {t: create_topic_publisher(node, t)
                           for t in (*_SAMPLE_TOPICS, topics.KNOTS, topics.END)}
        self.published = {t: 0 for t in self.publishers}
        knots = np.tile(q, (18, 1))
        self._publish(topics.KNOTS, cdr.knots(node.get_clock().now().nanoseconds,
                                              np.linspace(0, 0.35, 18), knots, knots,
                                              knots))
        self._timer = None
        self._waiter = node.create_timer(0.05, self._maybe_start)

    def _publish(self, topic: str, data) -> None:
        self.publishers[topic].publish(data)
        self.published[topic] += 1

    def _ready(self) -> bool:
        return all(self.publishers[t].get_subscription_count() >= count
                   for t, count in _SUBSCRIBERS.items())

    def _maybe_start(self) -> None:
        if not self._ready():
            return
        self._waiter.cancel()
        self.node.destroy_timer(self._waiter)
        self._waiter = self.node.create_timer(self.start_delay, self._start)

    def _start(self) -> None:
        self._waiter.cancel()
        self.node.destroy_timer(self._waiter)
        tick = self._tick_typed if self.style == 'typed' else self._tick_raw
        self._timer = self.node.create_timer(1.0 / self.rate, tick)
        self.node.get_logger().info('swing started')

    def _at_end(self) -> bool:
        """After ``samples`` samples: stop the timer, announce the end (as trajectory_node)."""
        if not self.samples or self.published[topics.JOINT_TRAJECTORY] < self.samples:
            return False
        self._timer.cancel()
        self.node.destroy_timer(self._timer)
        self._publish(topics.END, cdr.end_of_swing(self.samples))
        self.node.get_logger().info(f'swing ended after {self.samples} samples')
        return True

    def _tick_typed(self) -> None:
        if self._at_end():
            return
        stamp = self.node.get_clock().now().to_msg()
        self._trajectory_msg.header.stamp = stamp
        self._state_msg.header.stamp = stamp
        self._publish(topics.JOINT_TRAJECTORY, self._trajectory_msg)
        self._publish(topics.JOINT_STATES, self._state_msg)

    def _tick_raw(self) -> None:
        if self._at_end():
            return
        stamp = _stamp_bytes(self.time.now_ns())
        head, tail = self._trajectory
        self._publish(topics.JOINT_TRAJECTORY, head + stamp + tail)
        head, tail = self._joint_state
        self._publish(topics.JOINT_STATES, head + stamp + tail)

    def finish(self) -> None:
        print_stats(self.node.get_name(), published=self.published)


class BareRelay:
    """kinematics_node's topics: a sample in; a PoseArray, point motion (and markers) out."""

    def __init__(self) -> None:
        self.node = node = Node('bare_relay')
        self.style = _declare_common(node)
        self._poses = _template(cdr.pose_array(0, np.zeros((4, 3)), np.zeros((4, 4))))
        self._motion = _template(cdr.named_scalars(0, POINT_MOTION_NAMES, np.zeros(6)))
        style = MarkerStyle()
        self._markers_every = style.every
        points = np.array([[0, 0, 1.7], [0, 0, 1.42], [0, 0, 1.11], [0, 0, 0.55]])
        self._points = points.tolist()
        self._markers = arm_markers(0, points, np.array([0.0, 0.0, 0.0, 1.0]),
                                    np.repeat(points[3:], style.trail_length, axis=0), style)
        self._pose_classes = tuple(message_class(f'geometry_msgs/msg/{name}')
                                   for name in ('PoseArray', 'Pose', 'Point', 'Quaternion'))
        self._state_class = message_class('sensor_msgs/msg/JointState')
        self.publishers = {t: create_topic_publisher(node, t)
                           for t in (topics.POSES, topics.POINT_MOTION, topics.MARKERS)}
        self.published = {t: 0 for t in self.publishers}
        self.received = {topics.JOINT_TRAJECTORY: 0}
        self._subscription = None
        self._waiter = node.create_timer(0.02, self._maybe_subscribe)

    def _maybe_subscribe(self) -> None:
        """Subscribe to the samples once the recorder has matched every topic we publish."""
        if not all(p.get_subscription_count() > 0 for p in self.publishers.values()):
            return
        self._waiter.cancel()
        self.node.destroy_timer(self._waiter)
        if self.style == 'typed':
            self._subscription = _typed_subscription(self.node, topics.JOINT_TRAJECTORY,
                                                     self._on_typed)
        else:
            self._subscription = create_raw_subscription(self.node, topics.JOINT_TRAJECTORY,
                                                         self._on_raw)

    def _on_typed(self, message) -> None:
        pose_array, pose, point, quaternion = self._pose_classes
        header = message.header
        poses = pose_array(header=header, poses=[
            pose(position=point(x=x, y=y, z=z), orientation=quaternion(w=1.0))
            for x, y, z in self._points])
        motion = self._state_class(header=header, name=list(POINT_MOTION_NAMES),
                                   position=[0.0] * len(POINT_MOTION_NAMES))
        self._out(poses, motion)

    def _on_raw(self, data: bytes) -> None:
        stamp = data[4:12]
        head, tail = self._poses
        poses = head + stamp + tail
        head, tail = self._motion
        self._out(poses, head + stamp + tail)

    def _out(self, poses, motion) -> None:
        self.received[topics.JOINT_TRAJECTORY] += 1
        self.publishers[topics.POSES].publish(poses)
        self.publishers[topics.POINT_MOTION].publish(motion)
        self.published[topics.POSES] += 1
        self.published[topics.POINT_MOTION] += 1
        if (self.received[topics.JOINT_TRAJECTORY] - 1) % self._markers_every == 0:
            self.publishers[topics.MARKERS].publish(self._markers)
            self.published[topics.MARKERS] += 1

    def finish(self) -> None:
        print_stats(self.node.get_name(), published=self.published, received=self.received)


class BareRecorder:
    """metrics_node's subscriptions and bag, publishing a fixed /swing/metrics per sample."""

    def __init__(self) -> None:
        self.node = node = Node('bare_recorder')
        self.time = NodeTime(node)
        bag_directory = node.declare_parameter('bag_directory', '').value
        self.style = _declare_common(node)
        if not bag_directory:
            raise SystemExit('bare_recorder: bag_directory must be set')
        shorten_thread_switching()  # as metrics_node records
        self.bag = SplitBagWriter(Path(bag_directory)).open()
        self._names = list(metric_names(ArmModel()))
        self._metrics = _template(cdr.named_scalars(0, self._names,
                                                    np.zeros(len(self._names))))
        self._classes = {topic: message_class(TOPIC_BY_NAME[topic].msgtype)
                         for topic in (topics.JOINT_TRAJECTORY, topics.POSES, topics.METRICS)}
        self.metrics_publisher = create_topic_publisher(node, topics.METRICS)
        self.published = {topics.METRICS: 0}
        self.received = {topic: 0 for topic in RECORDED_INPUTS}
        self._pending: dict[Any, str] = {}
        self.unpaired_dropped = 0
        self._subscriptions = [create_raw_subscription(node, topic, self._receiver(topic))
                               for topic in RECORDED_INPUTS]

    def _now_ns(self) -> int:
        return self.time.now_ns()

    def _receiver(self, topic: str):
        paired = topic in (topics.JOINT_TRAJECTORY, topics.POSES)
        typed = self.style == 'typed'
        message_type = self._classes.get(topic)

        def receive(data: bytes) -> None:
            self.received[topic] += 1
            if not self.bag.closed:
                self.bag.write(topic, self._now_ns(), data)
            if paired:
                if typed:
                    header = deserialize_message(data, message_type).header
                    self._pair(topic, (header.stamp.sec, header.stamp.nanosec), header)
                else:
                    self._pair(topic, data[4:12], None)
        return receive

    def _pair(self, topic: str, key, header) -> None:
        other = self._pending.get(key)
        if other is None or other == topic:
            self._pending[key] = topic
            if len(self._pending) > _PENDING_CAPACITY:
                del self._pending[next(iter(self._pending))]
                self.unpaired_dropped += 1
            return
        del self._pending[key]
        if header is not None:
            data = serialize_message(self._classes[topics.METRICS](
                header=header, name=self._names, position=[0.0] * len(self._names)))
        else:
            head, tail = self._metrics
            data = head + key + tail
        self.metrics_publisher.publish(data)
        self.published[topics.METRICS] += 1
        if not self.bag.closed:
            self.bag.write(topics.METRICS, self._now_ns(), data)

    def finish(self) -> None:
        self.bag.close()
        print_stats(self.node.get_name(), published=self.published, received=self.received,
                    recorded=dict(self.bag.counts), bag=str(self.bag.path),
                    unpaired_dropped=self.unpaired_dropped)


ROLES = {'publisher': BarePublisher, 'relay': BareRelay, 'recorder': BareRecorder}


def main(args: list[str] | None = None) -> int:
    argv = sys.argv if args is None else args
    plain = remove_ros_args(argv)[1:]
    if len(plain) != 1 or plain[0] not in ROLES:
        print(f'usage: python -m swing_arm_ros.apps.bench.bare_chain {{{"|".join(ROLES)}}} '
              '[--ros-args -p name:=value ...]', file=sys.stderr)
        return 2
    role = ROLES[plain[0]]
    return run(lambda: [role()], argv, own_arguments=True)


if __name__ == '__main__':
    sys.exit(main())

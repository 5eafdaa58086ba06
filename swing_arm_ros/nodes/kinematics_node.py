"""kinematics_node: joint samples to the arm's joint points (eqs. 1-4) and their motion.

Reads /swing/joint_trajectory (q, dq/dt, d2q/dt2 of each sample; parameter
``input: joint_trajectory``, the default) or plain /joint_states (``input: joint_states``,
for sources that only have those, e.g. another robot's bag; point accelerations are then
NaN). Publishes /arm/poses and /arm/point_motion with the input's stamp.
"""

from __future__ import annotations

import sys

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from .. import messages, topics
from ..streaming import (InvalidSample, KinematicsStep, sample_from_joint_state,
                         sample_from_trajectory)
from .ros_adapter import (ArmParameters, DropCounter, create_raw_subscription,
                          create_topic_publisher, print_stats, run)

#: The inputs the node can read: topic and how to turn its message into a joint sample.
INPUTS = {
    'joint_trajectory': (topics.JOINT_TRAJECTORY, sample_from_trajectory),
    'joint_states': (topics.JOINT_STATES, sample_from_joint_state),
}


class KinematicsNode:
    """The ROS side of :class:`~swing_arm_ros.streaming.KinematicsStep`."""

    def __init__(self, *, node_name: str = 'kinematics_node') -> None:
        self.node = node = Node(node_name)
        source = node.declare_parameter('input', 'joint_trajectory', ParameterDescriptor(
            description="'joint_trajectory' (with accelerations) or 'joint_states'",
            read_only=True)).value
        node.declare_parameter('executor', 'single', ParameterDescriptor(
            description="'single' (SingleThreadedExecutor) or 'events' (EventsExecutor)",
            read_only=True))
        if source not in INPUTS:
            raise SystemExit(f'{node_name}: input must be one of {", ".join(INPUTS)}, '
                             f'got {source!r}')
        self.step = KinematicsStep(ArmParameters(
            node, ('upper_arm_length', 'lower_arm_length', 'hand_racket_length',
                   'shoulder_height'), on_change=self._arm_changed).arm)
        self.input_topic, self._to_sample = INPUTS[source]
        self.publishers = {t: create_topic_publisher(node, t)
                           for t in (topics.POSES, topics.POINT_MOTION)}
        self.published = {t: 0 for t in self.publishers}
        self.received = {self.input_topic: 0}
        self.drops = DropCounter(node)
        self._subscription = create_raw_subscription(node, self.input_topic, self._on_sample)

    def _arm_changed(self, arm) -> None:
        self.step.arm = arm
        self.node.get_logger().info(
            f'arm now l1={arm.upper_arm_length} l2={arm.lower_arm_length} '
            f'l3={arm.hand_racket_length} shoulder_height={arm.shoulder_height}')

    def _on_sample(self, data: bytes) -> None:
        self.received[self.input_topic] += 1
        try:
            sample = self._to_sample(messages.decode(self.input_topic, data))
        except InvalidSample as exc:
            self.drops.drop(self.input_topic, str(exc))
            return
        except Exception:  # noqa: BLE001 - undecodable bytes from a foreign publisher
            self.drops.drop(self.input_topic, 'cannot be decoded')
            return
        poses, motion = self.step(sample)
        self.publishers[topics.POSES].publish(poses)
        self.publishers[topics.POINT_MOTION].publish(motion)
        self.published[topics.POSES] += 1
        self.published[topics.POINT_MOTION] += 1

    def finish(self) -> None:
        print_stats(self.node.get_name(), published=self.published, received=self.received,
                    dropped=self.drops.counts)


def main(args: list[str] | None = None) -> int:
    return run(lambda: [KinematicsNode()], args)


if __name__ == '__main__':
    sys.exit(main())

"""The pipeline's topics: names, message types and QoS, shared by the nodes and the bag writers.

Per sample of the swing (all with the same header stamp, so any two can be joined):

===========================  ===================================  ============================
topic                        type                                 content
===========================  ===================================  ============================
/joint_states                sensor_msgs/msg/JointState           q1..q6 (rad), dq/dt (rad/s)
/swing/joint_trajectory      trajectory_msgs/msg/JointTrajectory  one point: q, dq/dt, d2q/dt2,
                                                                  time_from_start = swing time
/arm/poses                   geometry_msgs/msg/PoseArray          shoulder, elbow, wrist, racket
                                                                  centre in frame ``world``
/arm/point_motion            sensor_msgs/msg/JointState           named scalars: speeds (m/s)
                                                                  and accelerations (m/s^2)
/swing/metrics               sensor_msgs/msg/JointState           named scalars: eqs. 7-10
===========================  ===================================  ============================

"Named scalars" put one value per name in ``position`` (``velocity`` and ``effort`` empty):
PlotJuggler shows them as ``/swing/metrics/<name>/position`` and ``ros2 topic echo`` prints
names beside values, so every metric of a sample is one message yet plots by name.

Every ``every``-th sample (default 10): /arm/markers (visualization_msgs/msg/MarkerArray,
RViz markers of the arm and the racket's trail; see :mod:`swing_arm_ros.messages.markers`).

Latched (transient local, a late subscriber still gets them):
/swing/knots (trajectory_msgs/msg/JointTrajectory: the swing file's samples as points) and
/swing/end (std_msgs/msg/UInt32: the number of samples published, sent once when a
non-looping swing ends).

The arm as a robot (see :mod:`swing_arm_ros.model.arm.robot`): /robot_description
(std_msgs/msg/String, latched: the URDF, as robot_state_publisher offers it), /tf
(tf2_msgs/msg/TFMessage, per sample: the six revolute joints' transforms, stamped with the
sample's stamp) and /tf_static (latched: the fixed joints' transforms), with tf2_ros's QoS
for the latter (reliable, transient local, depth 1). There is no tf2_msgs wheel: without a
ROS install /tf and /tf_static exist in bags and in the Foxglove view, not over DDS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

JOINT_STATES = '/joint_states'
JOINT_TRAJECTORY = '/swing/joint_trajectory'
KNOTS = '/swing/knots'
END = '/swing/end'
POSES = '/arm/poses'
POINT_MOTION = '/arm/point_motion'
MARKERS = '/arm/markers'
METRICS = '/swing/metrics'
ROBOT_DESCRIPTION = '/robot_description'
TF = '/tf'
TF_STATIC = '/tf_static'

#: Frame of every pose: REP 103 world, z up, metres.
WORLD_FRAME = 'world'

#: Depth of the per-sample topics' keep-last history: a second of 1 kHz bursts without loss.
SAMPLE_DEPTH = 1000


@dataclass(frozen=True)
class TopicSpec:
    """A topic of the pipeline: name, ROS 2 message type, QoS (always reliable, keep last),
    and whether it carries one message per sample."""

    name: str
    msgtype: str
    depth: int
    latched: bool = False
    per_sample: bool = True


TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec(JOINT_STATES, 'sensor_msgs/msg/JointState', SAMPLE_DEPTH),
    TopicSpec(JOINT_TRAJECTORY, 'trajectory_msgs/msg/JointTrajectory', SAMPLE_DEPTH),
    TopicSpec(KNOTS, 'trajectory_msgs/msg/JointTrajectory', 1, latched=True, per_sample=False),
    TopicSpec(END, 'std_msgs/msg/UInt32', 1, latched=True, per_sample=False),
    TopicSpec(POSES, 'geometry_msgs/msg/PoseArray', SAMPLE_DEPTH),
    TopicSpec(POINT_MOTION, 'sensor_msgs/msg/JointState', SAMPLE_DEPTH),
    TopicSpec(MARKERS, 'visualization_msgs/msg/MarkerArray', 100, per_sample=False),
    TopicSpec(METRICS, 'sensor_msgs/msg/JointState', SAMPLE_DEPTH),
    TopicSpec(ROBOT_DESCRIPTION, 'std_msgs/msg/String', 1, latched=True, per_sample=False),
    TopicSpec(TF, 'tf2_msgs/msg/TFMessage', SAMPLE_DEPTH),
    TopicSpec(TF_STATIC, 'tf2_msgs/msg/TFMessage', 1, latched=True, per_sample=False),
)

TOPIC_BY_NAME = {spec.name: spec for spec in TOPICS}

#: Topics that carry one message per sample of the swing.
SAMPLE_TOPICS = tuple(spec.name for spec in TOPICS if spec.per_sample)


def namespaced(namespace: str, topic: str) -> str:
    """``topic`` (absolute, e.g. /joint_states) resolved in a ROS namespace ('/left',
    'left' or '/' for none): /left/joint_states."""
    prefix = namespace.strip('/')
    return f'/{prefix}{topic}' if prefix else topic


def find_namespace(topic_names: Iterable[str], needed: Iterable[str]) -> str | None:
    """The namespace under which every topic of ``needed`` appears in ``topic_names`` ('' for
    none), preferring the root; None when no namespace holds them all. Raises ValueError
    when several do (the caller has to be told which)."""
    names = set(topic_names)
    needed = tuple(needed)
    first = needed[0]
    candidates = sorted({name[:-len(first)] for name in names if name.endswith(first)
                         and (name == first or name[:-len(first)].startswith('/'))})
    complete = [c for c in candidates if all(c + topic in names for topic in needed)]
    if '' in complete:
        return ''
    if len(complete) > 1:
        raise ValueError('the swing topics appear under several namespaces: '
                         + ', '.join(complete))
    return complete[0] if complete else None

"""The arm as a robot on the wire: /robot_description, /tf and /tf_static as CDR bytes.

/tf holds, per sample, the revolute joints' parent-to-child transforms of
:func:`~swing_arm_ros.model.arm.robot.joint_transforms` (what robot_state_publisher would
publish from /joint_states and our URDF), stamped with the sample's stamp; /tf_static the
fixed joints' (shoulder height and base rotation, l1 to the elbow, l3 to the racket
centre). /robot_description is the URDF of :func:`~swing_arm_ros.model.arm.urdf.urdf_xml`.
No tf2_msgs needed: /tf_static and /robot_description are serialized with rosbags'
typestore like every other message here; /tf, one per sample, filled into a frame that
rosbags' serializer made (:mod:`.templates`; a few microseconds instead of rosbags' 70 for six
transforms; a test keeps its bytes equal to rosbags').
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..model.arm.arm_model import ArmModel
from ..model.arm.robot import JointFrames, joint_transforms, static_transforms
from ..model.arm.urdf import urdf_xml
from ..model.posture import posture_joint_transforms
from .cdr import TYPESTORE, header
from .templates import CdrTemplate, Slot

_T = TYPESTORE.types
_TFMessage = _T['tf2_msgs/msg/TFMessage']
_TransformStamped = _T['geometry_msgs/msg/TransformStamped']
_Transform = _T['geometry_msgs/msg/Transform']
_Vector3 = _T['geometry_msgs/msg/Vector3']
_Quaternion = _T['geometry_msgs/msg/Quaternion']
_String = _T['std_msgs/msg/String']


def tf_message_rosbags(stamp_ns: int, frames: JointFrames, row: int = 0) -> bytes:
    """:func:`tf_message` built by rosbags' typestore (the reference its bytes must equal)."""
    translations = frames.translations[row].tolist()
    quaternions = frames.quaternions[row].tolist()
    transforms = [
        _TransformStamped(header=header(stamp_ns, parent), child_frame_id=child,
                          transform=_Transform(translation=_Vector3(x=t[0], y=t[1], z=t[2]),
                                               rotation=_Quaternion(x=q[0], y=q[1], z=q[2],
                                                                    w=q[3])))
        for parent, child, t, q in zip(frames.parents, frames.children, translations,
                                       quaternions)]
    return bytes(TYPESTORE.serialize_cdr(_TFMessage(transforms=transforms),
                                         _TFMessage.__msgtype__))


def tf_message(stamp_ns: int, frames: JointFrames, row: int = 0) -> bytes:
    """A tf2_msgs/TFMessage of sample ``row`` of ``frames``, every transform stamped
    ``stamp_ns``: CDR little endian, byte for byte what rosbags writes for it."""
    translations = frames.translations[row].tolist()
    quaternions = frames.quaternions[row].tolist()
    return _tf_template(tuple(frames.parents), tuple(frames.children)).fill(
        divmod(int(stamp_ns), 1_000_000_000), *(t + q for t, q in zip(translations,
                                                                       quaternions)))


@functools.lru_cache(maxsize=16)
def _tf_template(parents: tuple[str, ...], children: tuple[str, ...]) -> CdrTemplate:
    """The frame of a TFMessage of these transforms (one stamp, seven doubles each)."""
    def build(stamp, *transforms):
        values = np.array(transforms, dtype=float).reshape(len(children), 7)
        frames = JointFrames(names=children, parents=parents, children=children,
                             translations=values[None, :, :3], quaternions=values[None, :, 3:])
        return tf_message_rosbags(stamp[0] * 1_000_000_000 + stamp[1], frames)
    return CdrTemplate(build, [Slot('iI', count=len(children))]
                       + [Slot('7d') for _ in children])


def robot_description(urdf: str) -> bytes:
    """/robot_description: the URDF text as a std_msgs/String."""
    return bytes(TYPESTORE.serialize_cdr(_String(data=urdf), _String.__msgtype__))


class RobotFrames:
    """The arm's /robot_description, /tf_static and per-sample /tf bytes.

    The nodes and ``swing-arm simulate`` share it, so a live bag's transforms equal a
    simulated one's; ``arm`` may be replaced when the arm's parameters change.
    """

    def __init__(self, arm: ArmModel) -> None:
        self.arm = arm

    def description(self) -> bytes:
        return robot_description(urdf_xml(self.arm))

    def static(self, stamp_ns: int) -> bytes:
        """/tf_static: the fixed joints, stamped ``stamp_ns``."""
        return tf_message(stamp_ns, static_transforms(self.arm))

    def sample(self, stamp_ns: int, positions: np.ndarray) -> bytes:
        """/tf of one sample: joint angles q1..q6 (rad), stamped with the sample's stamp."""
        parents, children, values = posture_joint_transforms(positions, self.arm)
        return _tf_template(parents, children).fill(divmod(int(stamp_ns), 1_000_000_000),
                                                    *values)

    def warm_up(self) -> None:
        """/tf_static and one /tf at the neutral posture, discarded: the templates and the
        arm's constants are built before a node's first sample."""
        self.static(0)
        self.sample(0, np.array(self.arm.neutral_posture_rad, dtype=float))

    def samples(self, stamps_ns: Any, positions: np.ndarray) -> list[bytes]:
        """/tf of N samples at once (positions (N, 6))."""
        frames = joint_transforms(positions, self.arm)
        return [tf_message(int(stamp), frames, row) for row, stamp in enumerate(stamps_ns)]

"""Forward kinematics of the arm's DH chain (eqs. 1-4, Table 1), vectorized over N postures.

The chain is Table 1: seven standard DH transforms (eq. 1, T = Rz(theta) Tz(d) Tx(a) Rx(alpha))
from the shoulder to the racket centre. Table 1's product gives the paper's closed forms
(eqs. 4b-4d) rotated about the vertical: (x, y, z)_paper = (y, -x, z)_Table1. We publish in the
paper's frame, so the first row's theta is -90 deg here (Table 1 prints 0), which is the same
as the Table 1 product followed by the base rotation Rz(-90 deg). In that frame z is vertical
(up), the shoulder is the origin of the chain and sits ``shoulder_height`` above the ground.

Joint points (indices into the point axis of every array here):
shoulder = origin (0), elbow = origin of frame 3 (1), wrist = frame 5 (2),
racket centre = frame 7 (3). A point's orientation is its DH frame's rotation; the shoulder
carries frame 2, the upper arm's frame after both shoulder joints (frames 0-2 share the
shoulder's origin and frame 0 never moves).

Velocities and accelerations of the points (Figure 8) are exact: the joints' spline derivatives
are propagated through the chain with the rigid-body recursion (omega_i = omega_{i-1} +
qdot_i z_{i-1}, v_i = v_{i-1} + omega_i x r_i, and its time derivative), which equals J(q) qdot
and J(q) qddot + Jdot(q, qdot) qdot, not a finite difference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm_model import ArmModel

#: Names of q1..q6 as they appear in sensor_msgs/JointState, in that order. Axes at the neutral
#: posture (arm hanging, q1 = 90 deg): q1 about the world x axis and q2 about -y at the
#: shoulder; q3 about -y at the elbow (flexion); q4 about the forearm's long axis; q5 about -y
#: and q6 about x at the wrist (q5, q6 measured on the wrist-to-racket line, as the paper says).
JOINT_NAMES = ('q1_shoulder_about_x', 'q2_shoulder_about_y', 'q3_elbow_flexion',
               'q4_forearm_rotation', 'q5_wrist_flexion', 'q6_wrist_deviation')

#: Names of the joint points, in the order of every point axis.
POINT_NAMES = ('shoulder', 'elbow', 'wrist', 'racket_centre')
#: Index of the DH frame each point reports (see the module docstring).
POINT_FRAMES = (2, 3, 5, 7)

#: Table 1, one row per transform: (joint index or None, theta offset deg, d, alpha deg, a).
#: d and a name a link length: 'l1', 'l2', 'l3' or 0. Row 0's theta is -90 (paper frame).
DH_TABLE = (
    (None, -90.0, 0, -90.0, 0),
    (0, 0.0, 0, 90.0, 0),
    (1, 0.0, 0, 0.0, 'l1'),
    (2, 90.0, 0, 90.0, 0),
    (3, 0.0, 'l2', -90.0, 0),
    (4, -90.0, 0, -90.0, 0),
    (5, 0.0, 0, 0.0, 'l3'),
)

#: Table 1 as printed (row 0 theta = 0), for checks against the paper's own table.
DH_TABLE_PRINTED = ((None, 0.0, 0, -90.0, 0),) + DH_TABLE[1:]


@dataclass(frozen=True)
class ArmKinematics:
    """The joint points of N postures, in the world frame (z up, metres).

    positions (N, 4, 3), rotations (N, 4, 3, 3) (columns are the frame's axes); velocities
    and accelerations (N, 4, 3) in m/s and m/s^2 when joint velocities were given.
    """

    positions: np.ndarray
    rotations: np.ndarray
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None

    @property
    def speeds(self) -> np.ndarray:
        """|v| of each point (N, 4), m/s."""
        return np.linalg.norm(self.velocities, axis=-1)

    @property
    def acceleration_magnitudes(self) -> np.ndarray:
        """|a| of each point (N, 4), m/s^2."""
        return np.linalg.norm(self.accelerations, axis=-1)

    def quaternions(self) -> np.ndarray:
        """Each point's orientation as a unit quaternion (N, 4, 4), (x, y, z, w) as ROS orders."""
        return rotation_to_quaternion(self.rotations)


def _exact_cos_sin(deg: float) -> tuple[float, float]:
    """cos and sin of a constant angle; exactly 0 or +-1 at multiples of 90 deg."""
    rad = np.deg2rad(deg)
    return float(np.round(np.cos(rad), 15)) + 0.0, float(np.round(np.sin(rad), 15)) + 0.0


def arm_kinematics(positions: np.ndarray, arm: ArmModel, *, velocities: np.ndarray | None = None,
                   accelerations: np.ndarray | None = None,
                   table: tuple = DH_TABLE) -> ArmKinematics:
    """Joint points of the arm for joint angles ``positions`` (N, 6) or (6,), radians (eqs. 1-4).

    With ``velocities`` (rad/s), also the points' velocities; with ``accelerations`` as well
    (rad/s^2), their accelerations. A (6,) input gives N = 1.
    """
    q = np.atleast_2d(np.asarray(positions, dtype=float))
    n = q.shape[0]
    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}
    with_vel = velocities is not None
    with_acc = with_vel and accelerations is not None
    if with_vel:
        qd = np.atleast_2d(np.asarray(velocities, dtype=float))
    if with_acc:
        qdd = np.atleast_2d(np.asarray(accelerations, dtype=float))

    # The frame as three column vectors (N, 3) and its origin; frame 0 is the world's axes.
    x = np.zeros((n, 3))
    y = np.zeros((n, 3))
    z = np.zeros((n, 3))
    x[:, 0] = y[:, 1] = z[:, 2] = 1.0
    p = np.zeros((n, 3))
    p[:, 2] = arm.shoulder_height
    if with_vel:
        omega = np.zeros((n, 3))
        v = np.zeros((n, 3))
    if with_acc:
        omega_dot = np.zeros((n, 3))
        acc = np.zeros((n, 3))

    frame_rot = [np.stack([x, y, z], axis=-1)]
    frame_pos = [p]
    frame_vel = [v] if with_vel else []
    frame_acc = [acc] if with_acc else []
    for joint, offset_deg, d_name, alpha_deg, a_name in table:
        d, a = lengths[d_name], lengths[a_name]
        ca, sa = _exact_cos_sin(alpha_deg)
        if joint is None:
            ct, st = _exact_cos_sin(offset_deg)
        else:
            theta = q[:, joint] + np.deg2rad(offset_deg)
            ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
        # T = Rz(theta) Tz(d) Tx(a) Rx(alpha) (eq. 1), applied to the column vectors.
        x_new = ct * x + st * y
        y_rz = ct * y - st * x
        r = a * x_new + d * z if (a or d) else None
        if joint is not None and with_vel:
            z_axis = z
            omega_prev = omega
            omega = omega + qd[:, joint, None] * z_axis
            if with_acc:
                omega_dot = (omega_dot + qdd[:, joint, None] * z_axis
                             + qd[:, joint, None] * np.cross(omega_prev, z_axis))
        if r is not None:
            p = p + r
            if with_vel:
                w_r = np.cross(omega, r)
                v = v + w_r
                if with_acc:
                    acc = acc + np.cross(omega_dot, r) + np.cross(omega, w_r)
        x, y, z = x_new, ca * y_rz + sa * z, ca * z - sa * y_rz
        frame_rot.append(np.stack([x, y, z], axis=-1))
        frame_pos.append(p)
        if with_vel:
            frame_vel.append(v)
        if with_acc:
            frame_acc.append(acc)

    origin_frames = (0, 3, 5, 7)
    return ArmKinematics(
        positions=np.stack([frame_pos[i] for i in origin_frames], axis=1),
        rotations=np.stack([frame_rot[i] for i in POINT_FRAMES], axis=1),
        velocities=np.stack([frame_vel[i] for i in origin_frames], axis=1) if with_vel else None,
        accelerations=(np.stack([frame_acc[i] for i in origin_frames], axis=1)
                       if with_acc else None),
    )


def rotation_to_quaternion(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4), (x, y, z, w) with w >= 0, of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    shape = rotations.shape[:-2]
    quat = Rotation.from_matrix(rotations.reshape(-1, 3, 3)).as_quat(canonical=True)
    return quat.reshape(*shape, 4)


def dh_transform(theta: float, d: float, alpha: float, a: float) -> np.ndarray:
    """Eq. 1: the 4x4 homogeneous DH transform for one row (angles in radians)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -ca * st, sa * st, a * ct],
                     [st, ca * ct, -sa * ct, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])

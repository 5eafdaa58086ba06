"""Rotation matrices to unit quaternions (Shepperd's method), in numpy and on Python floats.

Split from :mod:`.kinematics` (which re-exports :func:`rotation_to_quaternion`), whose chain
gives the matrices.
"""

from __future__ import annotations

import math

import numpy as np


def rotation_to_quaternion(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4), (x, y, z, w) with w >= 0, of rotation matrices (..., 3, 3).

    Shepperd's method, vectorized: from the largest of 4w^2, 4x^2, 4y^2, 4z^2 (read off the
    diagonal), the other components come from sums and differences of the off-diagonal
    terms, so no component is a square root of a small difference. The same quaternions as
    scipy's ``Rotation.from_matrix(...).as_quat(canonical=True)`` (to rounding), which it
    replaces: a few times faster, and no per-call overhead for the live nodes' N = 1.
    """
    r = np.asarray(rotations, dtype=float)
    shape = r.shape[:-2]
    # One contiguous copy of the nine entries, (9, M): every later step reads them in order.
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = np.ascontiguousarray(r.reshape(-1, 9).T)
    t_w, t_x, t_y, t_z = _shepperd_diagonals(r00, r11, r22)
    d_x, d_y, d_z = r21 - r12, r02 - r20, r10 - r01
    s_xy, s_xz, s_yz = r01 + r10, r02 + r20, r12 + r21
    # The branch: the largest t, the first of equals (as argmax), as one-hot float masks.
    in_w = (t_w >= t_x) & (t_w >= t_y) & (t_w >= t_z)
    rest = ~in_w
    in_x = rest & (t_x >= t_y) & (t_x >= t_z)
    rest &= ~in_x
    in_y = rest & (t_y >= t_z)
    m_w, m_x, m_y, m_z = (mask.astype(float) for mask in (in_w, in_x, in_y, rest & ~in_y))
    qx = m_w * d_x + m_x * t_x + m_y * s_xy + m_z * s_xz
    qy = m_w * d_y + m_x * s_xy + m_y * t_y + m_z * s_yz
    qz = m_w * d_z + m_x * s_xz + m_y * s_yz + m_z * t_z
    qw = m_w * t_w + m_x * d_x + m_y * d_y + m_z * d_z
    scale = 1.0 / np.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    # Canonical sign: w > 0, or for w = 0 the first non-zero of x, y, z positive.
    scale[(qw < 0) | ((qw == 0) & ((qx < 0) | ((qx == 0) & (
        (qy < 0) | ((qy == 0) & (qz < 0))))))] *= -1.0
    quat = np.empty((len(scale), 4))
    for column, component in enumerate((qx, qy, qz, qw)):
        quat[:, column] = component * scale
    return quat.reshape(*shape, 4)


def _shepperd_diagonals(r00, r11, r22):
    """4w^2, 4x^2, 4y^2, 4z^2 of a rotation from its diagonal (floats or arrays)."""
    diag_sum, diag_diff = r11 + r22, r11 - r22
    return ((1.0 + r00) + diag_sum, (1.0 + r00) - diag_sum, (1.0 - r00) + diag_diff,
            (1.0 - r00) - diag_diff)


def _quaternion_scalar(r00: float, r01: float, r02: float, r10: float, r11: float, r12: float,
                       r20: float, r21: float, r22: float) -> tuple[float, float, float, float]:
    """:func:`rotation_to_quaternion` of one matrix given as floats (row-major)."""
    t_w, t_x, t_y, t_z = _shepperd_diagonals(r00, r11, r22)
    if t_w >= t_x and t_w >= t_y and t_w >= t_z:
        qx, qy, qz, qw = r21 - r12, r02 - r20, r10 - r01, t_w
    elif t_x >= t_y and t_x >= t_z:
        qx, qy, qz, qw = t_x, r01 + r10, r02 + r20, r21 - r12
    elif t_y >= t_z:
        qx, qy, qz, qw = r01 + r10, t_y, r12 + r21, r02 - r20
    else:
        qx, qy, qz, qw = r02 + r20, r12 + r21, t_z, r10 - r01
    scale = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if qw < 0 or (qw == 0 and (qx < 0 or (qx == 0 and (qy < 0 or (qy == 0 and qz < 0))))):
        scale = -scale
    return (qx * scale, qy * scale, qz * scale, qw * scale)

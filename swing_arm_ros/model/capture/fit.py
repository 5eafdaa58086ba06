"""Inverse kinematics: per frame, q1..q6 whose arm puts the model's markers on the landmarks.

Each landmark is a point of the model's chain (:mod:`..kinematics`, Table 1) at a fixed
distance along one of its frames' axes (the distances are measured on the capture):

- lateral / medial epicondyle: the elbow (frame 3's origin) +- half the epicondyles' width
  along q3's axis z3 (at the neutral posture z3 points to the player's right, the lateral
  side of a right arm);
- radial / ulnar styloid: the wrist (frame 5's origin) +- half the styloids' width along q5's
  axis z5 (to the right at the neutral posture: the radius is lateral in the anatomical
  posture);
- the hand (2nd metacarpal head): the wrist + the hand's length along x7, the wrist-to-racket
  line;
- the racket centre: frame 7's origin; the racket tip: beyond it along x7.

The shoulder joint centre is the chain's origin by construction (:mod:`.frames`). Residuals
are the 3-D differences of model marker and landmark, metres, all weighted alike, so the fit
report's per-landmark residuals are millimetres of marker misplacement. The solver is scipy's
``least_squares`` (Levenberg-Marquardt, unbounded: the range of motion is reported, not
enforced) with the analytic Jacobian of those points (a revolute joint j with axis a_j at o_j
moves a point p downstream of it by a_j x (p - o_j) and turns a downstream axis u by a_j x u).
Each frame starts from the last two frames' extrapolation; the first frame, and any frame
that fits poorly from there and twice as badly as the frame before, also from a coarse grid
of postures, keeping the best.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..arm.arm_model import ArmModel
from ..arm.kinematics import arm_kinematics, chain_frames

#: role -> (origin frame, axis frame, axis column 0=x 2=z, distance key, sign).
MARKER_GEOMETRY = {
    'ELB': (3, 3, 2, 'elbow_half_width', 1.0),
    'MEL': (3, 3, 2, 'elbow_half_width', -1.0),
    'WRA': (5, 5, 2, 'wrist_half_width', 1.0),
    'WRB': (5, 5, 2, 'wrist_half_width', -1.0),
    'FIN': (5, 7, 0, 'hand_length', 1.0),
    'RKT_CENTRE': (7, 7, 0, None, 0.0),
    'RKT_TIP': (7, 7, 0, 'tip_length', 1.0),
}
#: Which of :func:`arm_kinematics`' (shoulder, 3, 5, 7) points/rotations carries a frame.
_POINT_OF_FRAME = {3: 1, 5: 2, 7: 3}


@dataclass(frozen=True)
class FrameFit:
    """The fit of F frames: ``angles`` (F, 6) rad; ``residuals`` {role: (F,) metres}."""

    angles: np.ndarray
    residuals: dict
    evaluations: int


class MarkerModel:
    """The model's markers for a set of roles and measured distances on one arm."""

    def __init__(self, arm: ArmModel, roles: list[str], distances: dict[str, float]) -> None:
        self.arm = arm
        self.roles = list(roles)
        self.geometry = [MARKER_GEOMETRY[r] for r in self.roles]
        self.coefficients = np.array([sign * distances[key] if key else 0.0
                                      for _, _, _, key, sign in self.geometry])
        self._origin_frames = np.array([g[0] for g in self.geometry])
        self._axis_frames = np.array([g[1] for g in self.geometry])
        self._axis_columns = np.array([g[2] for g in self.geometry])
        joints = np.arange(1, 7)
        # joint j acts on what follows its row: frames k > j
        self._moves_origin = (joints[None] < self._origin_frames[:, None]).astype(float)
        self._turns_axis = ((joints[None] < self._axis_frames[:, None])
                            * self.coefficients[:, None])

    def predict(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(K, 3) model markers of one posture and their Jacobian (K, 3, 6)."""
        frames, _, _ = chain_frames(np.asarray(q, dtype=float), self.arm)
        origins = np.array(frames.origins, dtype=float)   # (8, 3)
        axes = np.array(frames.axes, dtype=float)         # (8, 3 axes, 3)
        joint_axes, joint_origins = axes[1:7, 2], origins[1:7]
        base = origins[self._origin_frames]                             # (K, 3)
        along = axes[self._axis_frames, self._axis_columns]             # (K, 3)
        points = base + self.coefficients[:, None] * along
        # joint j (axis a_j at o_j) moves the origin by a_j x (origin - o_j), turns u by a_j x u
        jac = (self._moves_origin[:, :, None]
               * _cross(joint_axes[None], base[:, None] - joint_origins[None])
               + self._turns_axis[:, :, None] * _cross(joint_axes[None], along[:, None]))
        return points, jac.transpose(0, 2, 1)

    def predict_many(self, q: np.ndarray) -> np.ndarray:
        """(N, K, 3) model markers of N postures (vectorized, no Jacobian)."""
        kin = arm_kinematics(q, self.arm)
        out = np.empty((q.shape[0], len(self.roles), 3))
        for k, ((frame, axis_frame, column, _, _), c) in enumerate(
                zip(self.geometry, self.coefficients)):
            out[:, k] = (kin.positions[:, _POINT_OF_FRAME[frame]]
                         + c * kin.rotations[:, _POINT_OF_FRAME[axis_frame], :, column])
        return out


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (broadcast); np.cross costs more than the rest of a step."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _grid_seeds(model: MarkerModel, target: np.ndarray, count: int = 3) -> list[np.ndarray]:
    """The ``count`` best postures of a coarse grid (q1, q2 from the elbow, both branches)."""
    elbow = target[model.roles.index('ELB')] - np.array([0, 0, model.arm.shoulder_height])
    e = elbow / max(np.linalg.norm(elbow), 1e-9)
    q2 = np.arcsin(np.clip(e[0], -1, 1))
    q1 = np.arctan2(-e[2], -e[1])
    shoulders = [(q1, q2), (q1 + np.pi, np.pi - q2)]
    grid = np.deg2rad(np.array(list(itertools.product(
        np.linspace(-30, 180, 8), np.linspace(-180, 150, 12), np.linspace(-90, 90, 7),
        np.linspace(-60, 60, 5)))))
    seeds = np.concatenate([np.column_stack([np.full(len(grid), a), np.full(len(grid), b),
                                             grid]) for a, b in shoulders])
    cost = ((model.predict_many(seeds) - target) ** 2).sum(axis=(1, 2))
    return [seeds[i] for i in np.argsort(cost)[:count]]


def _solve(model: MarkerModel, target: np.ndarray, seed: np.ndarray):
    flat = target.reshape(-1)

    cache = {}

    def evaluate(q):
        key = q.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = model.predict(q)
        return cache[key]

    result = least_squares(lambda q: evaluate(q)[0].reshape(-1) - flat, seed,
                           jac=lambda q: evaluate(q)[1].reshape(-1, 6), method='lm',
                           xtol=1e-12, ftol=1e-12, gtol=1e-12)
    return result


def _wrap(q: np.ndarray) -> np.ndarray:
    return (q + np.pi) % (2 * np.pi) - np.pi


def fit_frames(model: MarkerModel, targets: np.ndarray, *, poor_m: float) -> FrameFit:
    """Fit every frame of ``targets`` (F, K, 3), model world, metres (module docstring)."""
    frames = targets.shape[0]
    angles = np.empty((frames, 6))
    errors = np.empty((frames, len(model.roles)))
    evaluations = 0
    for f in range(frames):
        target = targets[f]
        if f == 0:
            seeds = _grid_seeds(model, target)
        elif f == 1:
            seeds = [angles[0]]
        else:
            seeds = [2 * angles[f - 1] - angles[f - 2]]
        best = None
        # a frame much worse than the last (or the first frame, poor) looks wider once
        wider_above = poor_m if f == 0 else max(poor_m, 2.0 * previous_rms)
        for attempt in range(2):
            for seed in seeds:
                result = _solve(model, target, seed)
                evaluations += result.nfev
                if best is None or result.cost < best.cost:
                    best = result
            rms = float(np.sqrt(2 * best.cost / len(model.roles)))
            if rms <= wider_above or attempt:
                break
            seeds = _grid_seeds(model, target)
        previous_rms = rms
        q = best.x if f else _wrap(best.x)
        angles[f] = q
        points, _ = model.predict(q)
        errors[f] = np.linalg.norm(points - target, axis=1)
    return FrameFit(angles=angles, residuals={r: errors[:, k] for k, r in
                                              enumerate(model.roles)}, evaluations=evaluations)

"""Inertial parameters of the arm's three links: cited defaults and the checks on them.

Each link is a rigid body attached to its distal DH frame (:mod:`.kinematics`): the upper
arm to frame 3 (origin at the elbow), the lower arm to frame 5 (the wrist), the
hand-to-racket link to frame 7 (the racket centre). At the paper's neutral posture (arm
hanging, q1 = 90 deg, the rest 0) these frames' axes are, in the world frame (x forward,
y to the player's left, z up; see :mod:`.range_of_motion` for why):

===========  ================  =============  ====================
link         long axis         antero-post.   medio-lateral
===========  ================  =============  ====================
upper arm    x3 (to elbow)     y3             z3
lower arm    y5 (to elbow)     x5             z5
hand-racket  x7 (to racket)    z7 (palm)      y7
===========  ================  =============  ====================

Anthropometry, de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", J. Biomech. 29(9):1223-1230, Table 4 (males): radii of gyration about the
centre of mass as fractions of segment length, about the sagittal (antero-posterior),
transverse (medio-lateral) and longitudinal axes:

- upper arm (shoulder to elbow joint centre, 281.7 mm): 0.285, 0.269, 0.158;
- forearm (elbow to wrist joint centre, 268.9 mm): 0.276, 0.265, 0.121;
- hand (wrist joint centre to the 3rd metacarpale, 86.2 mm): 0.628, 0.513, 0.401.

(De Leva's "sagittal" and "transverse" columns are read as the axes of those names; the two
differ by a few per cent for the arm segments, so the other reading changes little.) The
radii are applied to the paper's masses (2.17 and 1.27 kg) and lengths (l1, l2); the hand's
to de Leva's own hand length, 0.0862 m (the paper gives none), with the paper's 0.48 kg.
The centres of mass stay the fractions :class:`~.arm_model.ArmModel` already used
(Winter's; de Leva's own are 0.5772 and 0.4574).

The racket (:data:`RACKET`): mass 0.35 kg (the paper's, for its Topspin 660 Powerlite, of
which no inertia is published); length 0.6858 m (27 in, the standard frame: K. Pope,
"Customizing your racquet, part 2", TennisOne); balance point 0.34 m from the butt (about
even balance, 13.5 in = 34.3 cm on a 27-in frame, Pope; the value behind the hand-racket
centre-of-mass fraction 0.329); swingweight 327 kg cm^2 about the axis 10 cm from the butt
(the Babolat RDC convention, racquetresearch.info "The parallel axis theorem"; the value of
Wilson's Pro Staff 90, a 357 g, 8 pt head-light frame, Tennis Warehouse forum
"Combining weight, balance and swingweight"); twistweight 14 kg cm^2 about the long axis
(mid-way between the "low, below 13" and "high, above 15 kg cm^2" classes of twistweight, the
polar moment H. Brody describes in "A new twist on the twistweight", Tennis Industry, 2005).
The racket is taken as flat, strings parallel to the palm (a forehand grip): its moment of
inertia about the axis normal to the strings is the sum of the other two (perpendicular-axis
theorem). The butt is 3.00 cm past the wrist (the paper), the hand's centre of mass 5 cm
(Winter's 0.506 of a 0.10 m wrist-to-knuckle hand). Hand and racket are combined about their
joint centre of mass by the parallel-axis theorem (:func:`hand_racket_inertia`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ArmModelError

#: de Leva (1996), Table 4, males: radii of gyration / segment length about the sagittal,
#: transverse and longitudinal axes, and the segment length (m) they refer to.
DE_LEVA_RADII = {
    'upper_arm': {'sagittal': 0.285, 'transverse': 0.269, 'longitudinal': 0.158,
                  'length': 0.2817},
    'forearm': {'sagittal': 0.276, 'transverse': 0.265, 'longitudinal': 0.121,
                'length': 0.2689},
    'hand': {'sagittal': 0.628, 'transverse': 0.513, 'longitudinal': 0.401, 'length': 0.0862},
}

#: Which axis of each link's DH frame (0 = x, 1 = y, 2 = z) is its sagittal (antero-posterior),
#: transverse (medio-lateral) and longitudinal axis, at the neutral posture (module table).
LINK_AXES = {
    'upper_arm': {'sagittal': 1, 'transverse': 2, 'longitudinal': 0},
    'forearm': {'sagittal': 0, 'transverse': 2, 'longitudinal': 1},
    'hand': {'sagittal': 2, 'transverse': 1, 'longitudinal': 0},
}

#: The paper's hand mass (kg) and the hand's centre of mass past the wrist (m, Winter).
HAND_MASS = 0.48
HAND_COM_FROM_WRIST = 0.05
#: The paper's distance from the wrist to the racket's butt, m.
BUTT_FROM_WRIST = 0.03


@dataclass(frozen=True)
class RacketModel:
    """A tennis racket's inertial data (SI: kg, m, kg m^2); see the module docstring."""

    mass: float = 0.35
    length: float = 0.6858
    balance_from_butt: float = 0.34
    swingweight: float = 327e-4  # kg m^2 about the axis swingweight_axis_from_butt away
    swingweight_axis_from_butt: float = 0.10
    twistweight: float = 14e-4  # kg m^2 about the long axis

    @property
    def transverse_inertia(self) -> float:
        """Moment of inertia about the in-plane axis through the centre of mass, kg m^2."""
        return self.swingweight - self.mass * (self.balance_from_butt
                                               - self.swingweight_axis_from_butt) ** 2

    @property
    def out_of_plane_inertia(self) -> float:
        """About the axis normal to the strings: transverse + twistweight (flat racket)."""
        return self.transverse_inertia + self.twistweight


RACKET = RacketModel()


def segment_inertia(mass: float, length: float, segment: str) -> np.ndarray:
    """A segment's 3x3 inertia about its centre of mass in its link frame, kg m^2: de Leva's
    radii (fractions of ``length``) about the axes :data:`LINK_AXES` names."""
    radii, axes = DE_LEVA_RADII[segment], LINK_AXES[segment]
    diagonal = np.zeros(3)
    for name, axis in axes.items():
        diagonal[axis] = mass * (radii[name] * length) ** 2
    return np.diag(diagonal)


def hand_racket_inertia(*, racket: RacketModel = RACKET, hand_mass: float = HAND_MASS,
                        hand_com: float = HAND_COM_FROM_WRIST,
                        butt: float = BUTT_FROM_WRIST) -> tuple[np.ndarray, float, float]:
    """The hand and the racket as one body: (3x3 inertia about their joint centre of mass in
    frame 7's axes, kg m^2; that centre's distance from the wrist, m; total mass, kg).

    The hand's inertia is de Leva's about its own centre; the racket's is diagonal in the
    frame (long axis x7, in-plane y7, normal z7); both centres lie on the wrist-to-racket
    line, so the parallel-axis terms m d^2 add to the two moments across it.
    """
    hand = segment_inertia(hand_mass, DE_LEVA_RADII['hand']['length'], 'hand')
    racket_com = butt + racket.balance_from_butt
    mass = hand_mass + racket.mass
    com = (hand_mass * hand_com + racket.mass * racket_com) / mass
    racket_inertia = np.diag([racket.twistweight, racket.transverse_inertia,
                              racket.out_of_plane_inertia])
    shift = np.diag([0.0, 1.0, 1.0])
    combined = (hand + hand_mass * (hand_com - com) ** 2 * shift
                + racket_inertia + racket.mass * (racket_com - com) ** 2 * shift)
    return combined, com, mass


def _as_tuple(matrix: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(v) for v in row) for row in np.asarray(matrix))


#: The defaults ArmModel carries (the paper's masses 2.17 and 1.27 kg, lengths 0.2804 and
#: 0.3069 m; hand 0.48 + racket 0.35 kg).
DEFAULT_UPPER_ARM_INERTIA = _as_tuple(segment_inertia(2.17, 0.2804, 'upper_arm'))
DEFAULT_LOWER_ARM_INERTIA = _as_tuple(segment_inertia(1.27, 0.3069, 'forearm'))
DEFAULT_HAND_RACKET_INERTIA = _as_tuple(hand_racket_inertia()[0])


def check_inertia(name: str, values: Any) -> tuple[tuple[float, float, float], ...]:
    """``values`` as a 3x3 tuple, after checking that it is a physical inertia about a centre
    of mass: finite, symmetric, positive definite, and its principal moments satisfy the
    triangle inequality (each at most the sum of the other two). ArmModelError otherwise."""
    rows = values.tolist() if isinstance(values, np.ndarray) else values
    if (isinstance(rows, (str, bytes)) or not hasattr(rows, '__len__') or len(rows) != 3
            or any(isinstance(r, (str, bytes)) or not hasattr(r, '__len__') or len(r) != 3
                   for r in rows)):
        raise ArmModelError(f'{name} must be a 3x3 matrix (three rows of three numbers, '
                            f'kg m^2), got {values!r}')
    numbers = []
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ArmModelError(f'{name}[{i}][{j}] must be a finite number, got {v!r}')
            numbers.append(float(v))
    matrix = np.array(numbers).reshape(3, 3)
    scale = float(np.abs(matrix).max())
    if scale == 0.0:
        raise ArmModelError(f'{name} must be positive definite, got all zeros')
    if np.abs(matrix - matrix.T).max() > 1e-12 * scale:
        raise ArmModelError(f'{name} must be symmetric, got {matrix.tolist()}')
    moments = np.linalg.eigvalsh(matrix)
    if moments[0] <= 1e-12 * scale:
        raise ArmModelError(f'{name} must be positive definite; its principal moments are '
                            f'{moments.tolist()}')
    if moments[2] > moments[0] + moments[1] + 1e-9 * scale:
        raise ArmModelError(f'{name} breaks the triangle inequality: principal moment '
                            f'{moments[2]:.6g} exceeds {moments[0]:.6g} + {moments[1]:.6g}')
    return _as_tuple(matrix)

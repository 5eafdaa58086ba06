"""Write test/reference/pinocchio_rnea.json: Pinocchio's RNEA of the arm, the peer of
swing_arm_ros.model.arm.dynamics, for test/test_dynamics.py.

Its answers are kept here with the script that made them (Pinocchio 4.1, PyPI ``pin``, in
requirements.txt): a model built by hand, apart from the URDF, whose own RNEA
test/test_urdf_dynamics.py checks against simulated bags. To make the file again:

    .venv/bin/python test/reference/make_pinocchio_rnea.py

The model is built from an ArmModel the way the bench builds its kinematics peer (one
revolute-z joint per DH row with a joint, the rest of eq. 1 as fixed placements), and each
link's inertia is attached to its joint at the placement of its own DH frame (3, 5, 7). Two
arms: the defaults, and one with full (non-diagonal) inertias and centre-of-mass offsets off
the links' lines. States: the shipped forehand every 0.0175 s, and random q, dq/dt, d2q/dt2.
Stored: the joint torques and the wrench the base applies at the shoulder (world axes,
moment about the shoulder point).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from swing_arm_ros.defaults import default_swing_path  # noqa: E402
from swing_arm_ros.model.arm.arm_model import ArmModel  # noqa: E402
from swing_arm_ros.model.arm.kinematics import DH_TABLE  # noqa: E402
from swing_arm_ros.model.swing.swing_file import load_swing  # noqa: E402
from swing_arm_ros.model.swing.trajectory import SplineTrajectory  # noqa: E402

OUT = Path(__file__).with_name('pinocchio_rnea.json')
#: The DH frame each link is attached to, by the row whose tail ends in that frame.
LINK_OF_ROW = {2: 0, 4: 1, 6: 2}


def pinocchio_arm(arm: ArmModel) -> tuple[pin.Model, int]:
    """The arm as a Pinocchio model (gravity -|g| z) and the index of the first joint."""
    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}

    def rz(deg: float) -> pin.SE3:
        return pin.SE3(pin.utils.rotate('z', np.deg2rad(deg)), np.zeros(3))

    def tail(d: float, a: float, alpha_deg: float) -> pin.SE3:  # Tz(d) Tx(a) Rx(alpha)
        return (pin.SE3(np.eye(3), np.array([a, 0.0, d]))
                * pin.SE3(pin.utils.rotate('x', np.deg2rad(alpha_deg)), np.zeros(3)))

    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -arm.gravity]), np.zeros(3))
    placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, arm.shoulder_height]))
    parent = 0
    first = None
    centres, inertias, masses = arm.link_centres_of_mass, arm.link_inertias, arm.segment_masses
    for row, (joint, offset, d_name, alpha, a_name) in enumerate(DH_TABLE):
        row_tail = tail(lengths[d_name], lengths[a_name], alpha)
        if joint is None:
            placement = placement * rz(offset) * row_tail
            continue
        parent = model.addJoint(parent, pin.JointModelRZ(), placement * rz(offset),
                                f'q{joint + 1}')
        first = parent if first is None else first
        placement = row_tail
        if row in LINK_OF_ROW:
            link = LINK_OF_ROW[row]
            body = pin.Inertia(float(masses[link]), np.array(centres[link], dtype=float),
                               np.array(inertias[link], dtype=float))
            model.appendBodyToJoint(parent, body, row_tail)
    return model, first


def rnea(arm: ArmModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict:
    model, first = pinocchio_arm(arm)
    data = model.createData()
    torques, forces, moments = [], [], []
    for qi, qdi, qddi in zip(q, qd, qdd):
        torques.append(pin.rnea(model, data, qi, qdi, qddi).copy())
        # data.f[first]: the spatial force the base transmits to the first joint's body, in
        # that joint's frame (origin at the shoulder); rnea leaves data.oMi alone, so the
        # frame's rotation comes from forwardKinematics (which leaves data.f alone).
        pin.forwardKinematics(model, data, qi)
        rotation = data.oMi[first].rotation
        forces.append(rotation @ data.f[first].linear)
        moments.append(rotation @ data.f[first].angular)
    return {'torques': np.array(torques).tolist(), 'shoulder_force': np.array(forces).tolist(),
            'shoulder_moment': np.array(moments).tolist()}


def full_inertia_arm(rng: np.random.Generator) -> ArmModel:
    """Default masses and lengths, random full inertias (rotated diagonals that satisfy the
    triangle inequality) and centre-of-mass offsets of a few centimetres."""
    changes = {}
    for name in ('upper_arm', 'lower_arm', 'hand_racket'):
        principal = np.sort(rng.uniform(0.004, 0.03, 3))
        principal[2] = min(principal[2], 0.9 * (principal[0] + principal[1]))
        rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        inertia = rotation @ np.diag(principal) @ rotation.T
        changes[f'{name}_inertia'] = ((inertia + inertia.T) / 2).tolist()
        changes[f'{name}_com_offset'] = rng.uniform(-0.03, 0.03, 3).tolist()
    return ArmModel().replace(**changes)


def main() -> int:
    rng = np.random.default_rng(12)
    trajectory = SplineTrajectory.from_swing(load_swing(default_swing_path()))
    times = np.arange(0.0, 0.35 + 1e-9, 0.0175)
    swing = trajectory.sample(times)
    count = 20
    states = {
        'q': np.concatenate([swing.positions, rng.uniform(-np.pi, np.pi, (count, 6))]),
        'qd': np.concatenate([swing.velocities, rng.uniform(-30, 30, (count, 6))]),
        'qdd': np.concatenate([swing.accelerations, rng.uniform(-2000, 2000, (count, 6))]),
    }
    cases = []
    for label, arm in (('default arm', ArmModel()), ('full inertias, offsets',
                                                      full_inertia_arm(rng))):
        cases.append({'label': label, 'arm': arm.to_mapping(),
                      **rnea(arm, states['q'], states['qd'], states['qdd'])})
    document = {'generated_by': 'test/reference/make_pinocchio_rnea.py',
                'pinocchio': pin.__version__, 'numpy': np.__version__,
                'states': {k: v.tolist() for k, v in states.items()}, 'cases': cases}
    OUT.write_text(json.dumps(document, indent=1) + '\n', encoding='utf-8')
    print(f'wrote {OUT} ({len(states["q"])} states x {len(cases)} arms)')
    return 0


if __name__ == '__main__':
    sys.exit(main())

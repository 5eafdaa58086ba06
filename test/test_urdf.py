"""The URDF (swing-arm urdf, urdf/swing_arm.urdf) against our DH chain, read by Pinocchio.

Pinocchio's URDF parser is urdfdom, the parser robot_state_publisher and RViz use: the file
must load there, and for 1,000 random postures its frame of every joint point (and of every
DH frame) must equal our forward kinematics (eqs. 1-4) and a product of eq. 1 matrices. Its
limits and inertials, as urdfdom reads them, are the numbers of the cited sources, typed in
here (the dynamics they imply: test_urdf_dynamics.py).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from conftest import REPO
from swing_arm_ros.model.arm.arm_model import ArmModel
from swing_arm_ros.model.arm.kinematics import (DH_TABLE, JOINT_NAMES, POINT_NAMES, arm_kinematics,
                                            dh_transform)
from swing_arm_ros.model.arm.robot import (DH_FRAME_LINKS, joint_transforms, robot_joints,
                                       rpy_matrix, static_transforms)
from swing_arm_ros.model.arm.urdf import JointLimit, LinkInertial, urdf_xml

SHIPPED = REPO / 'urdf' / 'swing_arm.urdf'
POSTURES = 1000


def _pin_configuration(model, q: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration vector of joint angles by /joint_states name (a continuous
    joint is (cos q, sin q) in Pinocchio, a revolute one q)."""
    config = pin.neutral(model)
    for joint_id in range(1, model.njoints):
        joint = model.joints[joint_id]
        angle = q[JOINT_NAMES.index(model.names[joint_id])]
        if joint.nq == 2:
            config[joint.idx_q:joint.idx_q + 2] = np.cos(angle), np.sin(angle)
        else:
            config[joint.idx_q] = angle
    return config


def _dh_product_frames(q: np.ndarray, arm: ArmModel) -> list[np.ndarray]:
    """World poses (4x4) of DH frames 1..7: Tz(shoulder height) times eq. 1's matrices."""
    lengths = {'l1': arm.upper_arm_length, 'l2': arm.lower_arm_length,
               'l3': arm.hand_racket_length, 0: 0.0}
    pose = np.eye(4)
    pose[2, 3] = arm.shoulder_height
    frames = []
    for joint, offset, d, alpha, a in DH_TABLE:
        theta = np.deg2rad(offset) + (0.0 if joint is None else q[joint])
        pose = pose @ dh_transform(theta, lengths[d], np.deg2rad(alpha), lengths[a])
        frames.append(pose)
    return frames


def test_shipped_urdf_is_the_generated_one():
    assert SHIPPED.read_text(encoding='utf-8') == urdf_xml(ArmModel()), (
        'regenerate it: .venv/bin/swing-arm urdf -o urdf/swing_arm.urdf')


def test_urdfdoms_own_check_urdf_parses_the_file():
    check_urdf = Path(sys.executable).with_name('check_urdf')  # urdfdom's, in the pin wheel
    run = subprocess.run([str(check_urdf), str(SHIPPED)], capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    assert 'Successfully Parsed XML' in run.stdout and 'racket_centre' in run.stdout


def test_urdfdom_reads_our_joints_by_their_joint_state_names():
    model = pin.buildModelFromXML(SHIPPED.read_text())
    assert list(model.names)[1:] == list(JOINT_NAMES)
    assert model.nv == 6
    links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
    assert links == ['world', 'shoulder_base', 'shoulder', 'upper_arm', 'elbow', 'forearm',
                     'wrist', 'hand', 'racket', 'racket_centre']


def test_pinocchio_frames_equal_our_dh_chain_for_1000_random_postures(arm):
    model = pin.buildModelFromXML(urdf_xml(arm))
    data = model.createData()
    rng = np.random.default_rng(11)
    postures = rng.uniform(-np.pi, np.pi, size=(POSTURES, 6))
    ours = arm_kinematics(postures, arm)
    point_ids = [model.getFrameId(name) for name in POINT_NAMES]
    dh_ids = {frame: model.getFrameId(name) for frame, name in DH_FRAME_LINKS.items()}
    worst_position = worst_rotation = 0.0
    for n, q in enumerate(postures):
        pin.framesForwardKinematics(model, data, _pin_configuration(model, q))
        for p, frame_id in enumerate(point_ids):
            placement = data.oMf[frame_id]
            worst_position = max(worst_position,
                                 np.abs(placement.translation - ours.positions[n, p]).max())
            worst_rotation = max(worst_rotation,
                                 np.abs(placement.rotation - ours.rotations[n, p]).max())
        for frame, pose in enumerate(_dh_product_frames(q, arm), start=1):
            placement = data.oMf[dh_ids[frame]]
            worst_position = max(worst_position, np.abs(placement.translation - pose[:3, 3]).max())
            worst_rotation = max(worst_rotation, np.abs(placement.rotation - pose[:3, :3]).max())
    # The claim (docs/urdf.md): 2e-15 (m, and rotation matrix entries); measured 6.7e-16 m
    # and 1.2e-15 on this seed.
    assert worst_position < 2e-15 and worst_rotation < 2e-15, (worst_position, worst_rotation)
    print(f'worst difference over {POSTURES} postures: position {worst_position:.1e} m, '
          f'rotation {worst_rotation:.1e}')


def _compose(frames, static, q_row: int = 0) -> dict[str, np.ndarray]:
    """World poses (4x4) of every link from parent-to-child transforms (ours, not Pinocchio's)."""
    from scipy.spatial.transform import Rotation

    edges = {}
    for source, row in ((static, 0), (frames, q_row)):
        for j, child in enumerate(source.children):
            pose = np.eye(4)
            pose[:3, :3] = Rotation.from_quat(source.quaternions[row, j]).as_matrix()
            pose[:3, 3] = source.translations[row, j]
            edges[child] = (source.parents[j], pose)
    world = {'world': np.eye(4)}
    while len(world) <= len(edges):
        for child, (parent, pose) in edges.items():
            if parent in world and child not in world:
                world[child] = world[parent] @ pose
    return world


def test_our_joint_transforms_compose_to_pinocchio_frames(arm):
    model = pin.buildModelFromXML(urdf_xml(arm))
    data = model.createData()
    postures = np.random.default_rng(7).uniform(-np.pi, np.pi, size=(50, 6))
    frames, static = joint_transforms(postures, arm), static_transforms(arm)
    single = joint_transforms(postures[3], arm)
    np.testing.assert_array_equal(single.quaternions[0], frames.quaternions[3])
    for n, q in enumerate(postures):
        pin.framesForwardKinematics(model, data, _pin_configuration(model, q))
        for link, pose in _compose(frames, static, n).items():
            placement = data.oMf[model.getFrameId(link)]
            np.testing.assert_allclose(pose[:3, 3], placement.translation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(pose[:3, :3], placement.rotation, rtol=0, atol=1e-12)


def test_rpy_matrix_is_urdfs_fixed_axis_convention():
    rpy = (0.3, -0.7, 1.1)
    expected = pin.rpy.rpyToMatrix(*rpy)
    np.testing.assert_allclose(rpy_matrix(rpy), expected, rtol=0, atol=1e-15)


def test_other_arm_lengths_move_the_fixed_origins():
    arm = ArmModel(upper_arm_length=0.3, hand_racket_length=0.6, shoulder_height=1.5)
    joints = {j.name: j for j in robot_joints(arm)}
    assert joints['upper_arm_to_elbow'].xyz == (0.3, 0.0, 0.0)
    assert joints['racket_to_racket_centre'].xyz == (0.6, 0.0, 0.0)
    assert joints['world_to_shoulder_base'].xyz == (0.0, 0.0, 1.5)
    assert joints['q4_forearm_rotation'].xyz == (0.0, 0.0, 0.3069)


#: The range of motion in DH degrees, q1..q6: the AAOS normal ranges (Norkin and White,
#: Table A.1; shoulder adduction 40 deg) mapped onto the DH angles (docs/dynamics.md's
#: range-of-motion table).
RANGES_DEG = np.array([[-90, 130], [-60, 180], [0, 150], [-170, -10], [-70, 80], [-20, 30]])
#: Human maxima (docs/urdf.md): torques in N m (adduction 48.0; flexion 89.9; elbow varus
#: 67.6, Elliott et al. 2003; supination 16.2; wrist flexion 12.2 and radial deviation 11.0,
#: Delp et al. 1996) and angular speeds in deg/s (Fleisig et al. 2003: shoulder internal
#: rotation 2420, elbow extension 1510, wrist flexion 1950).
EFFORT_NM = [48.0, 89.9, 67.6, 16.2, 12.2, 11.0]
VELOCITY_DEG_S = [2420, 2420, 1510, 2420, 1950, 1950]


def _hand_racket_by_hand():
    """The hand (0.48 kg, de Leva's radii 0.401, 0.513, 0.628 of his 0.0862 m hand on x7, y7,
    z7, its centre 0.05 m past the wrist) and the racket (0.35 kg, centre 0.03 + 0.34 m past
    the wrist; twistweight 14 kg cm^2 about x7, swingweight 327 kg cm^2 about the axis 0.10 m
    from the butt, so 327e-4 - 0.35 (0.24)^2 about y7 through its centre, and that plus the
    twistweight about z7), combined about their joint centre of mass: (inertia, centre)."""
    centre = (0.48 * 0.05 + 0.35 * 0.37) / 0.83
    hand = 0.48 * (0.0862 * np.array([0.401, 0.513, 0.628])) ** 2
    in_plane = 327e-4 - 0.35 * 0.24 ** 2
    racket = np.array([14e-4, in_plane, in_plane + 14e-4])
    across = 0.48 * (0.05 - centre) ** 2 + 0.35 * (0.37 - centre) ** 2
    return np.diag(hand + racket + np.array([0.0, across, across])), centre


def test_joints_are_revolute_with_the_range_of_motion_and_human_maxima():
    model = pin.buildModelFromUrdf(str(SHIPPED))
    assert [model.joints[i].nq for i in range(1, model.njoints)] == [1] * 6
    np.testing.assert_allclose(model.lowerPositionLimit, np.deg2rad(RANGES_DEG[:, 0]),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(model.upperPositionLimit, np.deg2rad(RANGES_DEG[:, 1]),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(model.effortLimit, EFFORT_NM, rtol=1e-15, atol=0)
    np.testing.assert_allclose(model.velocityLimit, np.deg2rad(VELOCITY_DEG_S), rtol=1e-15,
                               atol=0)
    text = SHIPPED.read_text()
    assert text.count('<limit ') == 6 and text.count('Delp et al. 1996') == 2
    assert 'stands in' in text  # the borrowed maxima say so beside their <limit>


def test_inertials_are_the_three_bodies_of_the_dynamics_on_their_joints():
    """urdfdom lumps a link on a fixed joint into its parent: the upper arm (on elbow, DH
    frame 3) moves with q2, the lower arm (on wrist, frame 5) with q4, the hand and racket (on
    racket_centre, frame 7) with q6; centres of mass 0.436 l1 past the shoulder, 0.430 l2
    from the elbow (frame 5 sits at the wrist, y5 towards the elbow) and 0.329 l3 past the
    wrist (Winter's fractions, the hand and racket combined)."""
    model = pin.buildModelFromUrdf(str(SHIPPED))
    body = {name: model.inertias[model.getJointId(name)] for name in JOINT_NAMES}
    assert [body[name].mass for name in JOINT_NAMES] == [0.0, 2.17, 0.0, 1.27, 0.0, 0.83]
    l1, l2, l3 = 0.2804, 0.3069, 0.5620
    upper = body['q2_shoulder_about_y']
    np.testing.assert_allclose(upper.lever, [0.436 * l1, 0.0, 0.0], rtol=1e-15, atol=1e-17)
    np.testing.assert_allclose(upper.inertia, np.diag(
        2.17 * (l1 * np.array([0.158, 0.285, 0.269])) ** 2), rtol=1e-14, atol=1e-18)
    lower = body['q4_forearm_rotation']
    np.testing.assert_allclose(lower.lever, [0.0, (1 - 0.430) * l2, 0.0], rtol=1e-15,
                               atol=1e-17)
    np.testing.assert_allclose(lower.inertia, np.diag(
        1.27 * (l2 * np.array([0.276, 0.121, 0.265])) ** 2), rtol=1e-14, atol=1e-18)
    hand_racket = body['q6_wrist_deviation']
    inertia, _ = _hand_racket_by_hand()
    np.testing.assert_allclose(hand_racket.lever, [0.329 * l3, 0.0, 0.0], rtol=1e-15,
                               atol=1e-17)
    np.testing.assert_allclose(hand_racket.inertia, inertia, rtol=1e-14, atol=1e-18)


def test_no_limits_writes_continuous_joints_and_keeps_the_inertials(tmp_path, capsys):
    from swing_arm_ros.apps.cli import main

    out = tmp_path / 'continuous.urdf'
    assert main(['urdf', '--no-limits', '-o', str(out)]) == 0
    model = pin.buildModelFromUrdf(str(out))
    assert [model.joints[i].nq for i in range(1, model.njoints)] == [2] * 6  # cos, sin
    assert '<limit' not in out.read_text() and out.read_text().count('<inertial>') == 3
    shipped = pin.buildModelFromUrdf(str(SHIPPED))
    for joint_id in range(1, model.njoints):
        assert model.inertias[joint_id] == shipped.inertias[joint_id]


def test_extra_limits_and_inertials_reach_urdfdom():
    limits = {'q3_elbow_flexion': JointLimit(lower=-0.1, upper=2.6, effort=80.0, velocity=30.0)}
    inertials = {'forearm': LinkInertial(mass=1.27, com=(0.0, 0.0, 0.132), ixx=0.0076,
                                         iyy=0.0076, izz=0.0012)}
    text = urdf_xml(limits=False, extra_limits=limits, extra_inertials=inertials)
    model = pin.buildModelFromXML(text)
    elbow = model.joints[model.getJointId('q3_elbow_flexion')]
    assert elbow.nq == 1  # revolute with limits, the others continuous (nq 2)
    assert model.lowerPositionLimit[elbow.idx_q] == -0.1
    assert model.upperPositionLimit[elbow.idx_q] == 2.6
    assert model.effortLimit[elbow.idx_v] == 80.0 and model.velocityLimit[elbow.idx_v] == 30.0
    assert sum(model.joints[i].nq for i in range(1, model.njoints)) == 11
    # Pinocchio puts a link's inertia on the joint that moves it: the forearm is q3's child.
    assert model.inertias[model.getJointId('q3_elbow_flexion')].mass == pytest.approx(1.27)
    with pytest.raises(ValueError, match='no such joint or link: elbow_joint'):
        urdf_xml(extra_limits={'elbow_joint': limits['q3_elbow_flexion']})


def _swing_arm(*args):
    return subprocess.run([sys.executable, '-m', 'swing_arm_ros.apps.cli', *map(str, args)],
                          capture_output=True, text=True, timeout=60, check=False, cwd=REPO)


def test_swing_arm_urdf_writes_stdout_a_file_and_another_arm(tmp_path):
    run = _swing_arm('urdf')  # the one run as a process: stdout of the real command
    assert run.returncode == 0 and run.stdout == SHIPPED.read_text()
    from swing_arm_ros.apps.cli import main

    arm_yaml = tmp_path / 'arm.yaml'
    arm_yaml.write_text('upper_arm_length: 0.31\nshoulder_height: 1.8\n')
    out = tmp_path / 'arm.urdf'
    assert main(['urdf', '--arm', str(arm_yaml), '-o', str(out)]) == 0
    assert out.read_text() == urdf_xml(ArmModel(upper_arm_length=0.31, shoulder_height=1.8))
    assert '<origin xyz="0.31 0.0 0.0"' in out.read_text()
    assert '<origin xyz="0.0 0.0 1.8"' in out.read_text()


@pytest.mark.parametrize('option, name, where', [
    ('--arm', 'missing.yaml', 'missing.yaml'),
    ('-o', 'no_such_dir/arm.urdf', 'no_such_dir'),
])
def test_swing_arm_urdf_bad_input_is_one_line_exit_2(tmp_path, capsys, option, name, where):
    from swing_arm_ros.apps.cli import main

    assert main(['urdf', option, str(tmp_path / name)]) == 2
    out, err = capsys.readouterr()
    assert out == ''
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('swing-arm: error: ') and where in lines[0]
    assert not list(tmp_path.iterdir())

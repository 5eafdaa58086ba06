"""/arm/markers: valid for RViz (frame, non-zero scales, unit quaternions) and Figure 7's content."""

from __future__ import annotations

import numpy as np
import pytest

from swing_arm_ros.messages import cdr
from swing_arm_ros.messages.markers import MarkerStyle, arm_markers
from swing_arm_ros.model.sampled_swing import sample_swing
from swing_arm_ros.model.swing.trajectory import SplineTrajectory, sample_times


@pytest.fixture(scope='module')
def swing(forehand, arm):
    return sample_swing(SplineTrajectory.from_swing(forehand), arm, sample_times(0, 0.35, 0.0035))


def _decode(data):
    return cdr.decode('', data, 'visualization_msgs/msg/MarkerArray')


def test_markers_are_valid_for_rviz(swing):
    kin = swing.kinematics
    quat = kin.quaternions()
    style = MarkerStyle()
    i = 60
    trail = kin.positions[i - 9:i + 1, 3]
    markers = _decode(arm_markers(123, kin.positions[i], quat[i, 3], trail, style)).markers
    assert [m.id for m in markers] == [0, 1, 2, 3]
    assert [m.type for m in markers] == [4, 7, 3, 4]  # line strip, sphere list, cylinder, strip
    for m in markers:
        assert m.header.frame_id == 'world' and cdr.stamp_ns(m) == 123
        o = m.pose.orientation
        assert np.hypot(np.hypot(o.x, o.y), np.hypot(o.z, o.w)) == pytest.approx(1.0, abs=1e-12)
        assert m.scale.x > 0 and m.color.a > 0
        if m.type in (2, 3, 7):  # sphere, cylinder and sphere list need all three scales
            assert m.scale.y > 0 and m.scale.z > 0
    links, joints, racket, trail_marker = markers
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in links.points], kin.positions[i])
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in joints.points], kin.positions[i, :3])
    centre = racket.pose.position
    np.testing.assert_allclose([centre.x, centre.y, centre.z], kin.positions[i, 3])
    o = racket.pose.orientation
    np.testing.assert_allclose([o.x, o.y, o.z, o.w], quat[i, 3])
    np.testing.assert_allclose([[p.x, p.y, p.z] for p in trail_marker.points], trail)
    alphas = [c.a for c in trail_marker.colors]
    assert len(alphas) == len(trail) and alphas[0] == 0.0 and alphas[-1] == 1.0
    assert np.all(np.diff(alphas) > 0)


def test_racket_head_is_flat_and_along_the_handle(swing):
    # The cylinder's x axis (its long axis) is frame 7's x, the wrist -> racket centre line.
    kin = swing.kinematics
    i = 30
    handle = kin.positions[i, 3] - kin.positions[i, 2]
    x_axis = kin.rotations[i, 3][:, 0]
    np.testing.assert_allclose(x_axis, handle / np.linalg.norm(handle), atol=1e-12)
    style = MarkerStyle()
    assert style.racket_head_thickness < style.racket_head_width < style.racket_head_length


@pytest.mark.parametrize('change, message', [
    ({'link_color': (1.0, 0.0, 0.0)}, 'link_color must be four values'),
    ({'trail_color': (1.0, 0.0, 0.0, 2.0)}, 'in [0, 1]'),
    ({'joint_diameter': 0.0}, 'joint_diameter must be positive'),
    ({'every': 0}, 'every must be at least 1'),
])
def test_bad_styles_are_rejected(change, message):
    with pytest.raises(ValueError, match=message.replace('[', r'\[').replace(']', r'\]')):
        MarkerStyle(**change).validated()

"""kinematics_node as robot_state_publisher offers the robot: /robot_description latched and its
``robot_description`` parameter, both following the arm's parameters (real node processes):
for an arm file, the text ``swing-arm urdf --arm`` writes for it."""

from __future__ import annotations

import pytest

from ros_processes import TestNode, ros_env, start, wait_for
from swing_arm_ros.messages import topics
from swing_arm_ros.apps.cli import main
from swing_arm_ros.model.arm.arm_model import load_arm_model
from swing_arm_ros.model.arm.urdf import urdf_xml

pytestmark = pytest.mark.ros

#: An arm file with its own ranges, masses and an inertia: all of them reach the URDF.
ARM_FILE = """\
upper_arm_mass: 2.5
lower_arm_inertia: [[0.0096, 0.0004, 0.0], [0.0004, 0.0018, 0.0], [0.0, 0.0, 0.0092]]
joint_limits_deg: [[20, 100], [-10, 150], [10, 120], [-150, -40], [-40, 50], [-10, 20]]
"""


def test_robot_description_is_latched_a_parameter_and_follows_the_arm(tmp_path):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_msgs.msg import String

    env = ros_env(tmp_path)
    arm_file, urdf_file = tmp_path / 'arm.yaml', tmp_path / 'arm.urdf'
    arm_file.write_text(ARM_FILE)
    assert main(['urdf', '--arm', str(arm_file), '-o', str(urdf_file)]) == 0
    command_urdf = urdf_file.read_text(encoding='utf-8')
    assert '<limit lower="0.3490658503988659" upper="1.7453292519943295"' in command_urdf
    kinematics = start('kinematics_node', tmp_path, env, f'arm_file:={arm_file}')
    wait_for(lambda: 'tf2_msgs is not installed' in kinematics.log(), 30, 'the /tf notice',
             (kinematics,))
    with TestNode(env, 'description_tester') as test:
        # Subscribed after the node published: transient local still delivers it.
        descriptions = test.collect(String, topics.ROBOT_DESCRIPTION, depth=1, latched=True)
        test.spin_until(lambda: descriptions, 20, 'the latched /robot_description',
                        (kinematics,))
        assert descriptions[0].data == command_urdf
        client = AsyncParameterClient(test.node, 'kinematics_node')
        assert client.wait_for_services(timeout_sec=20.0)

        def call(request):
            return test.call(request, 'the parameter service', (kinematics,))

        value = call(lambda: client.get_parameters(['robot_description'])).values[0].string_value
        assert value == command_urdf
        refused = call(lambda: client.set_parameters([Parameter('robot_description',
                                                                value='<x/>')]))
        assert not refused.results[0].successful
        assert 'follows the arm parameters' in refused.results[0].reason
        changed = call(lambda: client.set_parameters([Parameter('upper_arm_length', value=0.31),
                                                      Parameter('shoulder_height', value=1.8)]))
        assert all(r.successful for r in changed.results)
        expected = urdf_xml(load_arm_model(arm_file).replace(upper_arm_length=0.31,
                                                             shoulder_height=1.8))
        test.spin_until(lambda: descriptions[-1].data == expected, 20,
                        'the new /robot_description', (kinematics,))
        value = call(lambda: client.get_parameters(['robot_description'])).values[0].string_value
        assert value == expected
    assert kinematics.signal() == 0
    assert kinematics.log().count('tf2_msgs is not installed') == 1
    assert kinematics.stats()['published'][topics.ROBOT_DESCRIPTION] >= 2


def test_a_given_robot_description_is_refused_in_one_line(tmp_path):
    env = ros_env(tmp_path)
    proc = start('kinematics_node', tmp_path, env, 'robot_description:=<robot/>')
    assert proc.popen.wait(timeout=30) == 2
    lines = [line for line in proc.log().splitlines() if line.strip()]
    assert 'Traceback' not in proc.log()
    assert lines[-1] == ('kinematics_node: robot_description is generated from the arm '
                         'parameters (swing-arm urdf); set those instead')

"""Start trajectory_node, kinematics_node and metrics_node with config/swing_arm.yaml.

    ros2 launch swing_arm_ros swing_arm.launch.py [swing_file:=/path/swing.csv]
        [playback_speed:=0.1] [loop:=true] [params_file:=/path/params.yaml]
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    share = get_package_share_directory('swing_arm_ros')
    params_file = LaunchConfiguration('params_file')
    trajectory_overrides = {
        'swing_file': LaunchConfiguration('swing_file'),
        'playback_speed': LaunchConfiguration('playback_speed'),
        'loop': LaunchConfiguration('loop'),
        'wait_for_subscribers': True,
        'start_delay': 0.5,
    }
    return LaunchDescription([
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(share, 'config', 'swing_arm.yaml')),
        DeclareLaunchArgument('swing_file',
                              default_value=os.path.join(share, 'data', 'federer_forehand.csv')),
        DeclareLaunchArgument('playback_speed', default_value='1.0'),
        DeclareLaunchArgument('loop', default_value='false'),
        Node(package='swing_arm_ros', executable='metrics_node', parameters=[params_file],
             output='screen'),
        Node(package='swing_arm_ros', executable='kinematics_node', parameters=[params_file],
             output='screen'),
        Node(package='swing_arm_ros', executable='trajectory_node',
             parameters=[params_file, trajectory_overrides], output='screen'),
    ])

"""The rclpy nodes: thin adapters between ROS topics and the model (no maths here).

This file imports nothing from rclpy, so tools that only watch node processes can use it.
"""

#: Prefix of the one stdout line each node prints when it stops (read by swing-arm pipeline).
STATS_PREFIX = 'swing_arm_ros.stats '

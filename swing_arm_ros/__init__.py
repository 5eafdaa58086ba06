"""swing_arm_ros: a recorded human swing as a live, inspectable ROS 2 arm-state stream.

The model (everything outside :mod:`swing_arm_ros.nodes`) is a pure numpy/scipy library that
works on N samples at once; the nodes are thin rclpy adapters around it. The model follows
Oh, Lewis, Yousuf and Kim, "Simulation of a tennis player's swing-arm motion"; equation and
table numbers in docstrings are the paper's.
"""

__version__ = '0.1.0'

"""The model layer: the paper's mathematics, pure numpy/scipy, N samples at once.

In sub-packages by concept, each importing only those before it in this list:

- :mod:`.swing`: the swing and its splines (swing files, the not-a-knot spline, the spline
  trajectory and its basis, the play schedule of a live swing);
- :mod:`.arm`: the arm and its dynamics (its parameters, inertias and range of motion, the DH
  chain of eqs. 1-4, the inverse dynamics, the arm as a robot and its URDF);
- :mod:`.costs`: eq. 7's stress, eqs. 8-9's energy and the dynamics' numbers per sample, and
  eq. 10's costs over a swing;
- :mod:`.optimization`: the least-cost swing under constraints;
- :mod:`.capture`: motion captures (C3D, TRC) fitted to the chain.

At the top: :mod:`.posture` (one sample of all of it for the live nodes, in C or on Python
floats), :mod:`.sampled_swing` and :mod:`.summary` (a whole sampled swing and its numbers),
:mod:`.yaml_file`. It may import numpy, scipy, PyYAML and :mod:`swing_arm_ros.errors` /
:mod:`swing_arm_ros.defaults` only: no rclpy, no rosbags, no message or bag code, so the same
code serves a live node (N = 1) and a whole swing offline.
"""

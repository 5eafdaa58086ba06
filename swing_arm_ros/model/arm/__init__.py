"""The arm and its dynamics: its parameters (:mod:`.arm_model`, with the links' inertias from
:mod:`.inertia`, the range of motion from :mod:`.range_of_motion` and the joints' cited
maxima from :mod:`.joint_maxima`), the DH chain of eqs. 1-4 (:mod:`.kinematics`, over
:mod:`.vectors` and :mod:`.quaternions`), the inverse dynamics (:mod:`.dynamics`) and the
arm as a robot (:mod:`.robot`: links, joints and their transforms; :mod:`.urdf`: its URDF).
Imports nothing of the swing.
"""

# Parameters of the swing_arm_ros nodes, for `--ros-args --params-file config/swing_arm.yaml`
# (or launch/swing_arm.launch.py). Units: seconds, metres, kilograms.
/**:
  ros__parameters:
    # The arm (Oh et al.): link lengths, shoulder height; used by kinematics and metrics.
    upper_arm_length: 0.2804
    lower_arm_length: 0.3069
    hand_racket_length: 0.5620
    shoulder_height: 1.70

trajectory_node:
  ros__parameters:
    sample_period: 0.0035     # s of swing time between samples (the paper's 100 marks)
    playback_speed: 1.0       # 0.1 plays the 0.35 s swing in 3.5 s
    loop: false
    start_delay: 0.0
    wait_for_subscribers: false

kinematics_node:
  ros__parameters:
    input: joint_trajectory   # or joint_states (no accelerations)

metrics_node:
  ros__parameters:
    input: joint_trajectory
    upper_arm_mass: 2.17
    lower_arm_mass: 1.27
    hand_racket_mass: 0.83
    upper_arm_com_fraction: 0.436
    lower_arm_com_fraction: 0.430
    hand_racket_com_fraction: 0.329
    record: true
    bag_directory: ''         # empty: bags/swing_<date>_<time>
    exit_at_end: false
    end_timeout: 5.0

# The thesis's robot with the real-robot joint limits of 5.2.3.2 instead of the servo range.
# Default robot: the thesis's mobile manipulator (thesis section 4.1, Fig. 4.1: an AX-18 arm on
# an iRobot Create base).  The thesis prints no dimensions: the arm's DH table is DQ Robotics'
# Ax18ManipulatorRobot (dqrobotics.robots), the base's numbers are an iRobot Create's.  SI units,
# radians.
# Dotted names match the controller node's ROS parameters (robot.arm.dh_a, ...).  ROS parameters
# cannot nest arrays, so the DH table is one array per column, one entry per joint.
robot:
  arm:
    # AX-18 5-DOF arm as modelled by DQ Robotics (Ax18ManipulatorRobot), standard DH, revolute.
    joint_names: [arm_joint_1, arm_joint_2, arm_joint_3, arm_joint_4, arm_joint_5]
    dh_theta: [0.0, 0.0, -1.5707963267948966, -1.5707963267948966, -1.5707963267948966]
    dh_d: [0.167, 0.0, 0.0, 0.1225, 0.0]
    dh_a: [0.0, 0.159, 0.02225, 0.0, 0.170]
    dh_alpha: [-1.5707963267948966, 0.0, -1.5707963267948966, -1.5707963267948966, 0.0]
    # The real robot's limits of thesis 5.2.3.2 (protect the weak servos of joints 2 and 3).
    joint_position_min: [-3.141592653589793, -2.356194490192345, 0.7853981633974483, -1.5707963267948966, -1.5707963267948966]
    joint_position_max: [3.141592653589793, -1.1780972450961724, 1.5707963267948966, 1.5707963267948966, 2.356194490192345]
    joint_velocity_max: [3.0, 3.0, 3.0, 3.0, 3.0]          # rad/s
    joint_acceleration_max: [10.0, 10.0, 10.0, 10.0, 10.0] # rad/s^2, as robot.yaml
  base:
    wheel_radius: 0.036                                    # m (iRobot Create class)
    half_wheel_separation: 0.13                            # m, b of (4.25)
    wheel_speed_max: 13.9                                  # rad/s, 0.5 m/s at the rim
    wheel_acceleration_max: 25.0                           # rad/s^2, as robot.yaml
    # Look-ahead distance d of (4.22), used only by base_mapping: thesis_remap.
    # docs/nonholonomic_mapping.md gives the measured choice.
    lookahead_distance: 0.1                                # m
    wheel_joint_names: [right_wheel_joint, left_wheel_joint]
    mount_translation: [0.10, 0.0, 0.08]                   # arm base in the base frame, m
    mount_rotation: [1.0, 0.0, 0.0, 0.0]                   # w, x, y, z
    fixed: false                                           # true: arm only (thesis 5.2.3.1)
  effector:
    translation: [0.0, 0.0, 0.0]                           # tool offset after the last DH frame
    rotation: [1.0, 0.0, 0.0, 0.0]

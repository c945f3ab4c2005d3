# The default robot (config/robot.yaml, a DH table) read from its own URDF, which the package
# generates from that table (urdf/whole_body_robot.urdf).  Both give the same kinematics to
# rounding (test_descriptions.py).
robot:
  description: ../../urdf/whole_body_robot.urdf
  base_link: base_link
  tip_link: end_effector
  arm:
    joint_names: [arm_joint_1, arm_joint_2, arm_joint_3, arm_joint_4, arm_joint_5]
    joint_acceleration_max: [10.0, 10.0, 10.0, 10.0, 10.0]
  base:
    wheel_joint_names: [right_wheel_joint, left_wheel_joint]
    wheel_speed_max: 13.9
    wheel_acceleration_max: 25.0
    lookahead_distance: 0.1

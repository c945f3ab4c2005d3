# A Stretch-like robot from its MJCF (stretch_like.xml, our own description): lift, telescoping
# arm (both prismatic) and a three-joint wrist are controlled.  The position limits and the
# wheels' radius and separation come from the file; MJCF has no velocity limits, so they are
# here (m/s for the lift and the arm, rad/s for the wrist).  docs/robots.md.
robot:
  description: stretch_like.xml
  base_link: base_link
  tip_link: link_grasp_center
  arm:
    joint_names: [joint_lift, joint_arm, joint_wrist_yaw, joint_wrist_pitch, joint_wrist_roll]
    joint_velocity_max: [0.15, 0.15, 1.5, 1.5, 1.5]
    joint_acceleration_max: [0.5, 0.5, 5.0, 5.0, 5.0]
  base:
    wheel_joint_names: [joint_right_wheel, joint_left_wheel]
    wheel_speed_max: 6.0
    wheel_acceleration_max: 12.0

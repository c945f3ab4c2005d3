# A TIAGo-like robot from its URDF (tiago_like.urdf, our own description): the prismatic torso
# lift and the seven arm joints are controlled (8 joints), the head is not on the chain.  The
# joints' position and velocity limits and the wheels' radius and separation come from the
# URDF; what a URDF cannot give is here.  docs/robots.md.
robot:
  description: tiago_like.urdf          # .urdf or MJCF .xml, relative to this file
  base_link: base_link
  tip_link: arm_tool_link
  arm:
    joint_names: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint,
                  arm_5_joint, arm_6_joint, arm_7_joint]
    # m/s^2 for the torso, rad/s^2 for the arm (a URDF has no acceleration limits)
    joint_acceleration_max: [0.5, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
  base:
    wheel_joint_names: [wheel_right_joint, wheel_left_joint]
    wheel_speed_max: 5.0                # rad/s: 0.49 m/s at the rim
    wheel_acceleration_max: 10.0

# The controller on a ros2_control robot (ROS 2 Jazzy): a diff_drive_controller drives the
# base, a JointGroupVelocityController the arm.  docs/ros2_control.md says what each line is
# for and which topics to remap; the example robot is the package's tiago_like (a URDF):
# replace the robot.* lines with your robot's.
#
#   controller --ros-args --params-file config/ros2_control.yaml \
#     -r cmd_vel:=/diff_drive_controller/cmd_vel \
#     -r arm_joint_velocities:=/arm_velocity_controller/commands \
#     -r base_pose:=/tracker/pose
/**/controller:
  ros__parameters:
    # The robot, from its URDF (a path, relative to where the node starts, or the URDF text
    # itself, as /robot_description carries it).
    robot.description: config/robots/tiago_like.urdf
    robot.base_link: base_link
    robot.tip_link: arm_tool_link
    # The arm's joints base to tip: the JointGroupVelocityController's `joints`, in this order
    # (its ~/commands is one Float64MultiArray in that order).
    robot.arm.joint_names: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint,
                            arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
    robot.arm.joint_acceleration_max: [0.5, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
    # The wheels [right, left]: the diff_drive_controller's right/left_wheel_names.  Radius
    # and separation come from the URDF; give robot.base.wheel_radius and
    # robot.base.half_wheel_separation if the diff_drive_controller's differ.
    robot.base.wheel_joint_names: [wheel_right_joint, wheel_left_joint]
    robot.base.wheel_speed_max: 5.0
    robot.base.wheel_acceleration_max: 10.0
    # The base command as TwistStamped, what Jazzy's diff_drive_controller takes on ~/cmd_vel
    # (wheel_velocities is still published; nothing needs to listen to it).
    publish_cmd_vel: true
    # The base pose: a tracker's PoseStamped (base_pose), or the diff_drive_controller's
    # odometry (base_pose_source: odom, remap odom:=/diff_drive_controller/odom): it drifts
    # by centimetres over metres (docs/physics.md), so the arm's precision needs a tracker.
    base_pose_source: base_pose
    # The watchdog a JointGroupVelocityController lacks (it holds its last command for ever):
    # a base pose or joint_states older than this halts the robot with zero commands.
    timeouts.base_pose: 0.5
    timeouts.joint_states: 0.5

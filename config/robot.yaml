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
    # The AX-18 servo's own range, +-150 degrees.  The real robot's tighter limits of thesis
    # 5.2.3.2 are in robot_thesis_real_limits.yaml.
    joint_position_min: [-2.6179938779914944, -2.6179938779914944, -2.6179938779914944,
                         -2.6179938779914944, -2.6179938779914944]
    joint_position_max: [2.6179938779914944, 2.6179938779914944, 2.6179938779914944,
                         2.6179938779914944, 2.6179938779914944]
    joint_velocity_max: [3.0, 3.0, 3.0, 3.0, 3.0]          # rad/s
    # rad/s^2, enforced on every command (controller.limit_acceleration).  The AX-18 has no
    # acceleration profile of its own; 10 rad/s^2 reaches the 3 rad/s limit in 0.3 s and is
    # five times the planned references' 2 rad/s^2 (docs/acceleration_limits.md).
    joint_acceleration_max: [10.0, 10.0, 10.0, 10.0, 10.0]
  base:
    wheel_radius: 0.036                                    # m (iRobot Create class)
    half_wheel_separation: 0.13                            # m, b of (4.25)
    wheel_speed_max: 13.9                                  # rad/s, 0.5 m/s at the rim
    # rad/s^2 of each wheel (0.9 m/s^2 at the rim, the top speed in 0.56 s).  Planned references
    # use at most 80 % of it (0.6 m/s^2 needs 16.7 rad/s^2, 3 rad/s^2 of turning 10.8); far
    # below the grip of rubber wheels (mu g, about 5 m/s^2).  docs/acceleration_limits.md.
    wheel_acceleration_max: 25.0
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
  # The collision model for obstacle distances (controller.solver: qp, docs/constraints.md): the
  # base a vertical cylinder (an iRobot Create's), the links capsules between the joint frames,
  # the tool a sphere; the arm keeps clear of the floor (and, if set, of its own base).
  collision:
    base_radius: 0.17                                      # m
    base_height: 0.1                                       # m
    link_radius: 0.03                                      # m
    link_radii: []                                         # m, one per capsule (n + 1); []: link_radius
    tool_radius: 0.03                                      # m
    self_collision: false                                  # true: the arm keeps clear of the base
    floor: true                                            # the arm keeps clear of the floor

# The schema of the robot.* and controller.* parameters: one entry per parameter, from which
# come the configuration dataclasses' defaults and validation (whole_body_control/config.py),
# the nodes' ROS parameter declarations (descriptions, ranges, read-only), every node's --help,
# config/controller.yaml and docs/parameters.md (both generated:
# `python -m whole_body_control.tools.parameters --write`).  In the spirit of ros2_controllers'
# generate_parameter_library.
#
# Per entry: type (bool, int, double, string, double_array, string_array), description, and as
# they apply: default (controller.*: the robot.* defaults are the default robot,
# config/robot.yaml), unit, range [low, high] (either may be null; low_open: low itself is not
# allowed; allow_inf: inf is allowed), choices, read_only, note (a comment placed before the
# entry in the generated file), law (the one law it applies to).
controller:
  law:
    type: string
    default: nonlinear
    choices: [nonlinear, linear]
    description: "nonlinear (thesis 4.14-4.27) | linear (classic, 4.46)"
  period:
    type: double
    default: 0.01
    unit: s
    range: [0.0, 1.0]
    low_open: true
    description: "control period T of (4.18); the node ticks at 1 / period"
  kv:
    law: nonlinear
    type: double
    default: 2.0
    unit: 1/s
    range: [0.0, 100.0]
    low_open: true
    description: "damping of the twist generator"
    note: >-
      Nonlinear law (4.14, 4.39, 4.44).  With the body-frame log kp = k̄p/2, so the linearised
      error obeys y'' + kv y' + (k̄p/4) y = 0: kv = sqrt(k̄p) is critical damping, both poles at
      -kv/2.  kv 2, k̄p 4 (poles at -1/s) hold a moving goal to < 2e-5 from 15 s on; kv 1, k̄p 1
      (-0.5/s) left 2e-3 (docs/reaching_and_tracking.md).  The thesis's comparison gains (kv
      0.5, k̄p 0.6) are in config/scenarios/thesis_comparison.yaml.
  kp_bar:
    law: nonlinear
    type: double
    default: 4.0
    unit: 1/s^2
    range: [0.0, 100.0]
    low_open: true
    description: "stiffness k̄p of the Lyapunov function (4.29)"
  kp_adaptive:
    law: nonlinear
    type: bool
    default: true
    description: "kp = k̄p A1/A2 (4.39), k̄p where A2 = 0 (4.44); false: kp = k̄p"
  kp_min_ratio:
    law: nonlinear
    type: double
    default: 0.05
    range: [0.0, null]
    low_open: true
    description: "lower bound of kp / k̄p: A1/A2 changes sign with the spatial log"
  kp_max_ratio:
    law: nonlinear
    type: double
    default: 5.0
    range: [0.0, null]
    low_open: true
    description: "upper bound of kp / k̄p (at least kp_min_ratio)"
  error_log:
    type: string
    default: body
    choices: [body, spatial]
    description: "body (3.8, default) | spatial (3.13, the thesis's literal log)"
  tracking_feedforward:
    type: bool
    default: true
    description: "use the goal's twist and its rate when the goal moves (4.14), and the linear
      law's vec8(x_d_dot) term"
  limit_acceleration:
    type: bool
    default: true
    description: "every command within robot.*.acceleration_max of the last one
      (docs/acceleration_limits.md); halts still send zero at once"
  reference:
    type: string
    default: planned
    choices: [planned, direct]
    description: "planned (whole-body IK, a base path of turns and straight drives, Ruckig
      timing, tracked with feed-forward) | direct (regulate straight to the goal, as the thesis)"
    note: >-
      Reference (docs/reaching_and_tracking.md): planned | direct.  planned: whole-body inverse
      kinematics for a final configuration near the start's arm posture, a base path of turns
      in place and straight drives (forwards or backwards), timed by Ruckig within the limits
      below, tracked with feed-forward, then plain regulation at the goal.  direct: regulate
      straight to the goal, as the thesis does (its chapter-5 scenarios use it).
  plan_linear_speed:
    type: double
    default: 0.35
    unit: m/s
    range: [0.0, null]
    low_open: true
    description: "the plan's base speed (the default wheel limit allows 0.5: 30% left for
      feedback)"
  plan_angular_speed:
    type: double
    default: 1.5
    unit: rad/s
    range: [0.0, null]
    low_open: true
    description: "the plan's turning speed (the default wheel limit allows 3.8)"
  plan_linear_acceleration:
    type: double
    default: 0.6
    unit: m/s^2
    range: [0.0, null]
    low_open: true
    description: "the plan's base acceleration"
  plan_angular_acceleration:
    type: double
    default: 3.0
    unit: rad/s^2
    range: [0.0, null]
    low_open: true
    description: "the plan's turning acceleration"
  plan_joint_speed:
    type: double
    default: 0.8
    unit: rad/s
    range: [0.0, null]
    low_open: true
    description: "the plan's speed of every arm joint"
  plan_joint_acceleration:
    type: double
    default: 2.0
    unit: rad/s^2
    range: [0.0, null]
    low_open: true
    description: "the plan's acceleration of every arm joint"
  plan_jerk_time:
    type: double
    default: 0.2
    unit: s
    range: [0.0, null]
    low_open: true
    description: "each acceleration of a plan ramps up in this time (jerk = a / t)"
  plan_tracking_gain:
    type: double
    default: 2.0
    unit: 1/s
    range: [0.0, null]
    description: "null-space pull towards the plan's configuration"
  plan_max_reverse:
    type: double
    default: 0.6
    unit: m
    range: [0.0, null]
    description: "longest drive planned backwards (a longer one turns round: reversing, the
      base's heading is unstable under an end-effector task, docs/reaching_and_tracking.md)"
  plan_replan_time:
    type: double
    default: 3.0
    unit: s
    range: [0.0, null]
    description: "once a plan has ended, an error above 1e-3 that has not fallen by a tenth
      for this long plans again from where the robot is (at most 3 times per goal; 0: never):
      a nonholonomic base left off its plan (by slip, servo lag, or the arm's limits) cannot
      close a lateral error by feedback (docs/physics.md)"
  linear_gain:
    law: linear
    type: double
    default: 0.5
    unit: 1/s
    range: [0.0, 100.0]
    low_open: true
    description: "K = linear_gain * I of the linear law (4.46), the thesis's K = 0.5 I"
    note: "Linear law (4.46)."
  damping:
    type: double
    default: 0.02
    range: [0.0, 1.0]
    description: "largest damping factor, reached at a singularity"
    note: "Whole-body solve (4.19): singularity-robust damped pseudoinverse (Chiaverini 1997)."
  singular_region:
    type: double
    default: 0.02
    range: [0.0, null]
    description: "damping starts when the smallest task singular value drops below"
  base_mapping:
    type: string
    default: auto
    choices: [auto, nonholonomic_jacobian, thesis_remap]
    description: "auto (thesis_remap regulating a fixed goal, nonholonomic_jacobian tracking a
      plan or a moving goal) | nonholonomic_jacobian ((J Γ)† in [v, w, theta_dot]) |
      thesis_remap (J†, then F of 4.26, 4.27)"
    note: >-
      How the nonholonomic base is handled (docs/nonholonomic_mapping.md): thesis_remap: J† in
      holonomic coordinates, then F = blkdiag(D C^-1 B, I) (4.26, 4.27); nonholonomic_jacobian:
      (J Γ)† directly in [v, w, theta_dot]; auto: thesis_remap for direct regulation of a fixed
      goal, nonholonomic_jacobian while a plan or a moving goal is tracked (its feed-forward is
      then realised exactly).
  twist_source:
    type: string
    default: commanded
    choices: [executed, commanded]
    description: "q_dot_wb of (4.17) for thesis_remap: commanded (the holonomic command u of
      4.19) | executed (the feasible rates F u actually sent; diverges for lateral goals, kept
      to measure)"
  base_weight:
    type: double
    default: 1.0
    range: [0.0, null]
    low_open: true
    description: "nonholonomic_jacobian: > 1 makes base motion cheaper than the arm"
  lookahead_weighting:
    type: bool
    default: false
    description: "nonholonomic_jacobian: weight w by the look-ahead distance d"
  joint_centering_gain:
    type: double
    default: 0.0
    unit: rad/s
    range: [0.0, null]
    description: "null-space pull towards mid-range (0: off, as the thesis)"
  clamping:
    type: string
    default: modified
    choices: [modified, original, none]
    description: "joint limits: modified Jacobian clamping (4.47) | original (2.3, Colomé &
      Torras) | none"
  limit_tolerance:
    type: double
    default: 1.0e-6
    unit: rad
    range: [0.0, null]
    description: "a joint this close to a limit counts as at the limit"
  limit_lookahead:
    type: bool
    default: true
    description: "modified: also once this tick's command would reach the limit (it stops short
      instead of passing it by a tick; the thesis's 5.2.3.1 scenario sets false, (4.47) as
      printed)"
  solver:
    type: string
    default: pseudoinverse
    choices: [pseudoinverse, qp]
    description: "pseudoinverse (the damped solve with clamping and scaling above) | qp (the same
      task as a quadratic program: joint limits, speed and acceleration limits as inequalities,
      daqp; clamping is then not used; docs/constraints.md)"
    note: >-
      The whole-body solve: the damped pseudoinverse with Jacobian clamping and scaling to the
      limits (the thesis), or the same damped task as a quadratic program whose inequalities
      keep every joint inside its limits (vector-field inequalities at limit_gain) and every
      command within the speed and acceleration limits (docs/constraints.md).
  limit_gain:
    type: double
    default: 3.0
    unit: 1/s
    range: [0.0, null]
    low_open: true
    description: "qp: a joint approaches a limit at most this many times its distance per
      second (-eta (q - q_min) <= q_dot <= eta (q_max - q)); at most a_max / u_max of the joints
      keeps it consistent with the acceleration limit"
  safety_distance:
    type: double
    default: 0.05
    unit: m
    range: [0.0, null]
    description: "qp: the least distance kept between the robot's collision model and an
      obstacle (scenario obstacles:, docs/constraints.md)"
  obstacle_gain:
    type: double
    default: 2.0
    unit: 1/s
    range: [0.0, null]
    low_open: true
    description: "qp: the robot approaches an obstacle at most this many times its distance
      beyond the safety distance per second (-eta_d (d - d_safe) <= d_dot)"
  obstacle_influence:
    type: double
    default: 0.3
    unit: m
    range: [0.0, null]
    description: "qp: pairs of robot part and obstacle closer than this enter the program"
robot:
  description:
    type: string
    default: ""
    read_only: true
    description: "the robot's description instead of a DH table: a .urdf or MJCF .xml file, or
      URDF text (what /robot_description holds); empty: the DH table (docs/robots.md)"
  base_link:
    type: string
    default: ""
    read_only: true
    description: "with a description: the base's link (empty: the URDF's root link, MJCF's
      base_link body)"
  tip_link:
    type: string
    default: ""
    read_only: true
    description: "with a description: the link (MJCF: body) the end effector sits on"
  arm.joint_names:
    type: string_array
    read_only: true
    description: "the arm's joints, base to tip (joint_states names)"
  arm.dh_theta:
    type: double_array
    unit: rad
    read_only: true
    description: "standard DH: joint angle offsets, one per joint"
  arm.dh_d:
    type: double_array
    unit: m
    read_only: true
    description: "standard DH: offsets along z"
  arm.dh_a:
    type: double_array
    unit: m
    read_only: true
    description: "standard DH: link lengths along x"
  arm.dh_alpha:
    type: double_array
    unit: rad
    read_only: true
    description: "standard DH: link twists about x"
  arm.joint_position_min:
    type: double_array
    unit: rad
    read_only: true
    description: "lower joint limits"
  arm.joint_position_max:
    type: double_array
    unit: rad
    read_only: true
    description: "upper joint limits (each above its lower limit)"
  arm.joint_velocity_max:
    type: double_array
    unit: rad/s
    read_only: true
    description: "joint speed limits (> 0)"
  arm.joint_acceleration_max:
    type: double_array
    unit: rad/s^2
    read_only: true
    description: "joint acceleration limits (> 0; inf: none), enforced with
      controller.limit_acceleration"
  base.wheel_radius:
    type: double
    unit: m
    range: [0.0, null]
    low_open: true
    read_only: true
    description: "wheel radius r"
  base.half_wheel_separation:
    type: double
    unit: m
    range: [0.0, null]
    low_open: true
    read_only: true
    description: "half the distance between the wheels, b of (4.25)"
  base.wheel_speed_max:
    type: double
    unit: rad/s
    range: [0.0, null]
    low_open: true
    read_only: true
    description: "wheel speed limit"
  base.wheel_acceleration_max:
    type: double
    unit: rad/s^2
    range: [0.0, null]
    low_open: true
    allow_inf: true
    read_only: true
    description: "wheel acceleration limit (inf: none)"
  base.lookahead_distance:
    type: double
    unit: m
    range: [0.0, null]
    low_open: true
    read_only: true
    description: "look-ahead distance d of (4.22), used only by base_mapping: thesis_remap"
  base.wheel_joint_names:
    type: string_array
    read_only: true
    description: "[right, left] wheel joints (joint_states names)"
  base.mount_translation:
    type: double_array
    unit: m
    read_only: true
    description: "the arm's base in the base frame [x, y, z]"
  base.mount_rotation:
    type: double_array
    read_only: true
    description: "the arm's base orientation in the base frame, a unit quaternion [w, x, y, z]"
  base.fixed:
    type: bool
    read_only: true
    description: "true: the base does not move (arm only, thesis 5.2.3.1)"
  effector.translation:
    type: double_array
    unit: m
    read_only: true
    description: "tool offset after the last DH frame [x, y, z]"
  effector.rotation:
    type: double_array
    read_only: true
    description: "tool orientation after the last DH frame, a unit quaternion [w, x, y, z]"
  collision.base_radius:
    type: double
    default: 0.17
    unit: m
    range: [0.0, null]
    read_only: true
    description: "the base as a vertical cylinder for obstacle distances (solver: qp): its
      radius (default: an iRobot Create's)"
  collision.base_height:
    type: double
    default: 0.1
    unit: m
    range: [0.0, null]
    read_only: true
    description: "that cylinder's height above the floor"
  collision.link_radius:
    type: double
    default: 0.03
    unit: m
    range: [0.0, null]
    read_only: true
    description: "the arm's links as capsules between consecutive joint frames: their radius
      (where link_radii and the description's collision geometry give none)"
  collision.link_radii:
    type: double_array
    default: []
    unit: m
    read_only: true
    description: "per capsule (n + 1: from each joint's frame to the next, the last to the
      tool point) its radius, in place of link_radius; empty: from the description's URDF
      collision geometry (boxes, cylinders, spheres of the links each joint moves) where it
      has it, else link_radius"
  collision.tool_radius:
    type: double
    default: 0.03
    unit: m
    range: [0.0, null]
    read_only: true
    description: "the tool as a sphere at the end effector: its radius"
  collision.self_collision:
    type: bool
    default: false
    read_only: true
    description: "with solver qp: the arm's links (all but the one from the mount) and the
      tool keep the safety distance from the base's cylinder (off by default: plans do not
      avoid it yet, and the thesis's motions pass the upper arm within it)"
  collision.floor:
    type: bool
    default: true
    read_only: true
    description: "with solver qp: the arm's links and the tool keep the safety distance from
      the floor (the plane z = 0)"

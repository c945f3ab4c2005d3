# Control-law parameters (whole_body_control.config.ControllerConfig), generated from
# config/parameters.yaml by `python -m whole_body_control.tools.parameters --write`:
# edit the schema, not this file.  Dotted names match the controller node's ROS
# parameters (controller.kv, ...).  SI units, radians.
controller:
  law: nonlinear                  # nonlinear (thesis 4.14-4.27) | linear (classic, 4.46)
  period: 0.01                    # s, control period T of (4.18); the node ticks at 1 / period
  # Nonlinear law (4.14, 4.39, 4.44). With the body-frame log kp = k̄p/2, so the linearised error
  # obeys y'' + kv y' + (k̄p/4) y = 0: kv = sqrt(k̄p) is critical damping, both poles at -kv/2. kv
  # 2, k̄p 4 (poles at -1/s) hold a moving goal to < 2e-5 from 15 s on; kv 1, k̄p 1 (-0.5/s) left
  # 2e-3 (docs/reaching_and_tracking.md). The thesis's comparison gains (kv 0.5, k̄p 0.6) are in
  # config/scenarios/thesis_comparison.yaml.
  kv: 2.0                         # 1/s, damping of the twist generator
  kp_bar: 4.0                     # 1/s^2, stiffness k̄p of the Lyapunov function (4.29)
  kp_adaptive: true               # kp = k̄p A1/A2 (4.39), k̄p where A2 = 0 (4.44); false: kp = k̄p
  kp_min_ratio: 0.05              # lower bound of kp / k̄p: A1/A2 changes sign with the spatial
                                  # log
  kp_max_ratio: 5.0               # upper bound of kp / k̄p (at least kp_min_ratio)
  error_log: body                 # body (3.8, default) | spatial (3.13, the thesis's literal log)
  tracking_feedforward: true      # use the goal's twist and its rate when the goal moves (4.14),
                                  # and the linear law's vec8(x_d_dot) term
  limit_acceleration: true        # every command within robot.*.acceleration_max of the last one
                                  # (docs/acceleration_limits.md); halts still send zero at once
  # Reference (docs/reaching_and_tracking.md): planned | direct. planned: whole-body inverse
  # kinematics for a final configuration near the start's arm posture, a base path of turns in
  # place and straight drives (forwards or backwards), timed by Ruckig within the limits below,
  # tracked with feed-forward, then plain regulation at the goal. direct: regulate straight to the
  # goal, as the thesis does (its chapter-5 scenarios use it).
  reference: planned              # planned (whole-body IK, a base path of turns and straight
                                  # drives, Ruckig timing, tracked with feed-forward) | direct
                                  # (regulate straight to the goal, as the thesis)
  plan_linear_speed: 0.35         # m/s, the plan's base speed (the default wheel limit allows 0.5:
                                  # 30% left for feedback)
  plan_angular_speed: 1.5         # rad/s, the plan's turning speed (the default wheel limit allows
                                  # 3.8)
  plan_linear_acceleration: 0.6   # m/s^2, the plan's base acceleration
  plan_angular_acceleration: 3.0  # rad/s^2, the plan's turning acceleration
  plan_joint_speed: 0.8           # rad/s, the plan's speed of every arm joint
  plan_joint_acceleration: 2.0    # rad/s^2, the plan's acceleration of every arm joint
  plan_jerk_time: 0.2             # s, each acceleration of a plan ramps up in this time (jerk = a
                                  # / t)
  plan_tracking_gain: 2.0         # 1/s, null-space pull towards the plan's configuration
  plan_max_reverse: 0.6           # m, longest drive planned backwards (a longer one turns round:
                                  # reversing, the base's heading is unstable under an end-effector
                                  # task, docs/reaching_and_tracking.md)
  plan_replan_time: 3.0           # s, once a plan has ended, an error above 1e-3 that has not
                                  # fallen by a tenth for this long plans again from where the
                                  # robot is (at most 3 times per goal; 0: never): a nonholonomic
                                  # base left off its plan (by slip, servo lag, or the arm's
                                  # limits) cannot close a lateral error by feedback
                                  # (docs/physics.md)
  # Linear law (4.46).
  linear_gain: 0.5                # 1/s, K = linear_gain * I of the linear law (4.46), the thesis's
                                  # K = 0.5 I
  # Whole-body solve (4.19): singularity-robust damped pseudoinverse (Chiaverini 1997).
  damping: 0.02                   # largest damping factor, reached at a singularity
  singular_region: 0.02           # damping starts when the smallest task singular value drops
                                  # below
  # How the nonholonomic base is handled (docs/nonholonomic_mapping.md): thesis_remap: J† in
  # holonomic coordinates, then F = blkdiag(D C^-1 B, I) (4.26, 4.27); nonholonomic_jacobian: (J
  # Γ)† directly in [v, w, theta_dot]; auto: thesis_remap for direct regulation of a fixed goal,
  # nonholonomic_jacobian while a plan or a moving goal is tracked (its feed-forward is then
  # realised exactly).
  base_mapping: auto              # auto (thesis_remap regulating a fixed goal,
                                  # nonholonomic_jacobian tracking a plan or a moving goal) |
                                  # nonholonomic_jacobian ((J Γ)† in [v, w, theta_dot]) |
                                  # thesis_remap (J†, then F of 4.26, 4.27)
  twist_source: commanded         # q_dot_wb of (4.17) for thesis_remap: commanded (the holonomic
                                  # command u of 4.19) | executed (the feasible rates F u actually
                                  # sent; diverges for lateral goals, kept to measure)
  base_weight: 1.0                # nonholonomic_jacobian: > 1 makes base motion cheaper than the
                                  # arm
  lookahead_weighting: false      # nonholonomic_jacobian: weight w by the look-ahead distance d
  joint_centering_gain: 0.0       # rad/s, null-space pull towards mid-range (0: off, as the
                                  # thesis)
  clamping: modified              # joint limits: modified Jacobian clamping (4.47) | original
                                  # (2.3, Colomé & Torras) | none
  limit_tolerance: 1.0e-06        # rad, a joint this close to a limit counts as at the limit
  limit_lookahead: true           # modified: also once this tick's command would reach the limit
                                  # (it stops short instead of passing it by a tick; the thesis's
                                  # 5.2.3.1 scenario sets false, (4.47) as printed)
  # The whole-body solve: the damped pseudoinverse with Jacobian clamping and scaling to the limits
  # (the thesis), or the same damped task as a quadratic program whose inequalities keep every
  # joint inside its limits (vector-field inequalities at limit_gain) and every command within the
  # speed and acceleration limits (docs/constraints.md).
  solver: pseudoinverse           # pseudoinverse (the damped solve with clamping and scaling
                                  # above) | qp (the same task as a quadratic program: joint
                                  # limits, speed and acceleration limits as inequalities, daqp;
                                  # clamping is then not used; docs/constraints.md)
  limit_gain: 3.0                 # 1/s, qp: a joint approaches a limit at most this many times its
                                  # distance per second (-eta (q - q_min) <= q_dot <= eta (q_max -
                                  # q)); at most a_max / u_max of the joints keeps it consistent
                                  # with the acceleration limit
  safety_distance: 0.05           # m, qp: the least distance kept between the robot's collision
                                  # model and an obstacle (scenario obstacles:,
                                  # docs/constraints.md)
  obstacle_gain: 2.0              # 1/s, qp: the robot approaches an obstacle at most this many
                                  # times its distance beyond the safety distance per second
                                  # (-eta_d (d - d_safe) <= d_dot)
  obstacle_influence: 0.3         # m, qp: pairs of robot part and obstacle closer than this enter
                                  # the program

# Control-law parameters (whole_body_control.config.ControllerConfig).  Dotted names match the
# controller node's ROS parameters (controller.kv, ...).  SI units, radians.
controller:
  law: nonlinear              # nonlinear (thesis 4.14-4.27) | linear (classic, 4.46)
  period: 0.01                # s, control period T of (4.18); the node ticks at 1 / period
  # Nonlinear law (4.14, 4.39, 4.44).  With the body-frame log kp = k̄p/2, so the linearised
  # error obeys y'' + kv y' + (k̄p/4) y = 0: kv = sqrt(k̄p) is critical damping.  The thesis's
  # comparison gains (kv 0.5, k̄p 0.6) are in config/scenarios/thesis_comparison.yaml.
  kv: 1.0                     # 1/s, damping of the twist generator
  kp_bar: 1.0                 # stiffness k̄p of the Lyapunov function (4.29)
  kp_adaptive: true           # kp = k̄p A1/A2 (4.39), k̄p where A2 = 0 (4.44); false: kp = k̄p
  kp_min_ratio: 0.05          # bounds of kp / k̄p: A1/A2 changes sign with the spatial log
  kp_max_ratio: 5.0
  error_log: body             # body (3.8, default) | spatial (3.13, the thesis's literal log)
  tracking_feedforward: true  # use the goal's twist and its rate when the goal moves (4.14)
  # Linear law (4.46): K = linear_gain * I, the thesis's K = 0.5 I.
  linear_gain: 0.5            # 1/s
  # Whole-body solve (4.19): singularity-robust damped pseudoinverse (Chiaverini 1997).
  damping: 0.02               # largest damping factor, reached at a singularity
  singular_region: 0.02       # damping starts when the smallest task singular value drops below
  # How the nonholonomic base is handled (docs/nonholonomic_mapping.md):
  #   thesis_remap: J† in holonomic coordinates, then F = blkdiag(D C^-1 B, I) (4.26, 4.27)
  #   nonholonomic_jacobian: (J Γ)† directly in [v, w, theta_dot]
  base_mapping: thesis_remap
  # q_dot_wb of (4.17) for thesis_remap: commanded (the holonomic command u of 4.19, default) |
  # executed (the feasible rates F u actually sent; diverges for lateral goals, kept to measure).
  twist_source: commanded
  base_weight: 1.0            # nonholonomic_jacobian: > 1 makes base motion cheaper than the arm
  lookahead_weighting: false  # nonholonomic_jacobian: weight w by the look-ahead distance d
  joint_centering_gain: 0.0   # rad/s, null-space pull towards mid-range (0: off, as the thesis)
  # Joint limits: modified Jacobian clamping (4.47) | original (2.3, Colomé & Torras) | none.
  clamping: modified
  limit_tolerance: 1.0e-6     # rad: a joint this close to a limit counts as at the limit

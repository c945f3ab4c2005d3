# Thesis 5.2.3.1: joint limits, arm only (base fixed), limits ±π/2 on every joint, kv = 2,
# k̄p = 3.  Start feasible; the goal is infeasible within the limits (the arm must settle at the
# least-squares nearest pose); then the goal switches back to the start, which the modified
# clamping (4.47) reaches and the original (2.3) does not, its blocked joint staying blocked.
# The thesis's printed x0 is not reachable by the default arm within these limits, so the start is
# a feasible configuration of ours and the goal is the thesis's x_d (nd normalised; p_d is in the
# arm's base frame, so the mount offset [0.10, 0, 0.08] is added).  The first phase ends when the
# arm has settled (||u_f|| < 1e-3 rad/s for 200 ticks), the second on the thesis's criterion.
name: thesis_clamping
description: Modified (4.47) vs original (2.3) Jacobian clamping, arm only, limits ±π/2
robot: robot.yaml
robot.base.fixed: true
robot.arm.joint_position_min: [-1.5707963267948966, -1.5707963267948966, -1.5707963267948966,
                               -1.5707963267948966, -1.5707963267948966]
robot.arm.joint_position_max: [1.5707963267948966, 1.5707963267948966, 1.5707963267948966,
                               1.5707963267948966, 1.5707963267948966]
start: [0.0, 0.0, 0.0, 0.27, -0.87, -0.22, 0.9, 0.53]
phases:
  - label: infeasible goal
    goal: {translation: [0.18, 0.07, 0.41], rotation_axis: [0.61, -0.11, -0.78],
           rotation_half_angle: -4.39822971502571}
    stop: {threshold: 1.0e-3, hold_ticks: 200, measure: command}
    max_time: 30.0
  - label: back to start
    goal: {configuration: [0.0, 0.0, 0.0, 0.27, -0.87, -0.22, 0.9, 0.53]}
    stop: {threshold: 1.0e-5, hold_ticks: 200}
    max_time: 40.0
# The thesis regulates straight to the goal (no planned reference): chapter 5.2.3.1 as printed.
# As the thesis: straight to the goal, no acceleration limit (chapter 5 as printed).
controller: {reference: direct, limit_acceleration: false, limit_lookahead: false}
runs:
  - {name: modified, controller: {law: nonlinear, kv: 2.0, kp_bar: 3.0, clamping: modified}}
  - {name: original, controller: {law: nonlinear, kv: 2.0, kp_bar: 3.0, clamping: original}}

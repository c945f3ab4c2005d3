# Thesis 5.2.2: the nonlinear law against the classic linear one, gains tuned for similar
# convergence.  Both start from the default configuration and regulate to one goal 1.2 m away,
# ahead and to the left (the thesis placed robot and basket arbitrarily; it gives no poses).
name: thesis_comparison
description: Nonlinear (kv 0.5, kp_bar 0.6, adaptive kp) vs linear (K = 0.5 I), Table 5.1
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - label: goal
    goal: {configuration: [0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]}
    stop: {threshold: 1.0e-4, hold_ticks: 50}     # the thesis's simulation criterion
    max_time: 60.0
# The thesis regulates straight to the goal (no planned reference): chapter 5.2.2 as printed.
# As the thesis: straight to the goal, no acceleration limit (chapter 5 as printed).
controller: {reference: direct, limit_acceleration: false}
runs:
  - name: nonlinear
    controller: {law: nonlinear, kv: 0.5, kp_bar: 0.6, kp_adaptive: true}
  - name: linear
    controller: {law: linear, linear_gain: 0.5}
thesis:
  # Table 5.1 and the "around 650 iterations" of 5.2.2 (real robot, stop at ||1 - x~|| < 0.04).
  nonlinear: {effort: 4.8729, ticks: 650}
  linear: {effort: 9.2067, ticks: 650}
  effort_ratio: 0.5293

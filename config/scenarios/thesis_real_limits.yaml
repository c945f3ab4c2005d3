# Thesis 5.2.3.2: the whole body with the real robot's joint limits.  On the real robot the
# servos of joints 2 and 3 were too weak for some postures, so their range was limited to
# q_max = [pi, -3pi/8, pi/2, pi/2, 3pi/4], q_min = [-pi, -3pi/4, pi/4, -pi/2, -pi/2]
# (robot_thesis_real_limits.yaml), and the modified clamping (4.47) kept them there; without
# it "the motor from the third joint stopped working".  Here the robot as built is the default
# one, whose servos turn +-150 degrees; the controller is configured with the real limits.  The
# goal is reachable within them (it is the pose of a configuration inside them), but the way
# there without clamping takes joints 2 and 3 out of them.  The gains are those of 5.2.3.1;
# the thesis gives no poses for this test.
name: thesis_real_limits
description: Thesis 5.2.3.2, whole body with the real robot's limits, without and with clamping
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, -1.5, 1.2, 0.4, 0.3]
phases:
  - label: goal within the real limits
    goal: {configuration: [0.943, 0.327, 0.386, 2.441, -1.85, 1.239, -1.446, 1.057]}
    stop: {threshold: 1.0e-4, hold_ticks: 50}
    max_time: 40.0
# As the thesis: straight to the goal, no acceleration limit (chapter 5 as printed).
controller: {reference: direct, limit_acceleration: false}
runs:
  - name: without_clamping
    robot: robot_thesis_real_limits.yaml
    controller: {law: nonlinear, kv: 2.0, kp_bar: 3.0, clamping: none}
  - name: with_clamping
    robot: robot_thesis_real_limits.yaml
    controller: {law: nonlinear, kv: 2.0, kp_bar: 3.0, clamping: modified}
  # Beyond the thesis: the limits as inequalities of a QP solve (docs/constraints.md).
  - name: with_qp
    robot: robot_thesis_real_limits.yaml
    controller: {law: nonlinear, kv: 2.0, kp_bar: 3.0, solver: qp}

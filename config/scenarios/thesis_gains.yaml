# Thesis 5.2.1: effect of the nonlinear law's gains.  First k̄p = 0.6 with kv = 1, 2, 3 (Fig. 5.2),
# then kv = 2 with k̄p = 0.6, 1.4, 2 (Fig. 5.3).  Same start and goal as thesis_comparison.
name: thesis_gains
description: Nonlinear gain sweeps of Figs. 5.2 and 5.3
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - label: goal
    goal: {configuration: [0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]}
    stop: {threshold: 1.0e-4, hold_ticks: 50}
    max_time: 120.0
# The thesis regulates straight to the goal (no planned reference): chapter 5.2.1 as printed.
# As the thesis: straight to the goal, no acceleration limit (chapter 5 as printed).
controller: {reference: direct, limit_acceleration: false}
runs:
  - {name: kv1_kp0.6, controller: {law: nonlinear, kv: 1.0, kp_bar: 0.6}}
  - {name: kv2_kp0.6, controller: {law: nonlinear, kv: 2.0, kp_bar: 0.6}}
  - {name: kv3_kp0.6, controller: {law: nonlinear, kv: 3.0, kp_bar: 0.6}}
  - {name: kv2_kp1.4, controller: {law: nonlinear, kv: 2.0, kp_bar: 1.4}}
  - {name: kv2_kp2, controller: {law: nonlinear, kv: 2.0, kp_bar: 2.0}}

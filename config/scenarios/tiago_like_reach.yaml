# Issue 22: a robot from its URDF (config/robots/tiago_like.yaml: a prismatic torso lift and a
# 7-DOF arm) reaching two goals, one behind and one beside, with both laws and the default
# planned references.  Runs in pure simulation (`simulate`) and across processes
# (`experiment`): the same figures, and the bags verify.  docs/robots.md.
name: tiago_like_reach
description: TIAGo-like URDF robot (8 controlled joints, one prismatic), goals behind and beside
robot: robots/tiago_like.yaml
start: [0.0, 0.0, 0.0, 0.175, 1.375, -0.24, -0.98, -0.985, 0.0, 0.0, 0.0]
phases:
  - label: behind
    goal: {configuration: [-0.8, 0.3, 0.4, 0.3, 1.2, -0.4, -0.8, -1.2, 0.3, 0.2, -0.3]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 30.0
  - label: beside
    goal: {configuration: [-0.5, 1.2, 1.2, 0.1, 1.6, 0.0, -1.2, -0.7, -0.4, 0.3, 0.5]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 30.0
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}

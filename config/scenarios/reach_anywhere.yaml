# Issue 11: goals the thesis's direct regulation reaches slowly or not at all -- behind the
# robot, beside it, facing the other way -- one after the other (each sent once the last is
# reached).  The default controller plans a whole-body reference a differential drive can follow
# (reference: planned, docs/reaching_and_tracking.md); the direct run shows the difference.
name: reach_anywhere
description: Goals behind, beside and heading-reversed; planned (both laws) vs direct regulation
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - label: behind
    goal: {configuration: [-0.7, 0.15, 0.3, 0.2, 0.3, -1.6, -1.2, 1.1]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 30.0
  - label: beside
    goal: {configuration: [-0.6, 1.0, 0.1, -0.2, 0.0, -1.4, -1.4, 1.2]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 30.0
  - label: heading reversed
    goal: {configuration: [0.4, 1.3, -3.0, 0.1, 0.2, -1.5, -1.2, 1.3]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 30.0
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}
  - {name: nonlinear_direct, controller: {law: nonlinear, reference: direct}}

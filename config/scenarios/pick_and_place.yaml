# The thesis's test scenario (Fig. 5.1): reach the cube, then the basket.  The second goal is
# sent when the controller reports converged on the first (real-robot criterion, 0.04).
name: pick_and_place
description: Goal sequence, cube then basket, default controller
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - label: cube
    goal: {configuration: [0.8, 0.2, 0.2, 0.1, 0.3, -1.2, -1.4, 1.2]}
    stop: {threshold: 0.04, hold_ticks: 1}
    max_time: 60.0
  - label: basket
    goal: {configuration: [1.2, 1.1, 1.4, -0.2, 0.0, -1.6, -1.2, 1.4]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 60.0
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}

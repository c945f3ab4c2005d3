# Issue 23: the QP solve among obstacles (docs/constraints.md).  A pillar 0.8 m ahead with a goal
# behind it: the plan drives around the pillar.  Then a table 0.2 m high further on, a goal
# above its top: the plan stops the base short of the table and the arm reaches over it (a
# higher table puts its top out of this small arm's reach: bench/constraints.py).  Then a
# goal inside the table: refused at once, the robot holds still.  Every part of the robot keeps
# the safety distance (0.05 m) from every obstacle on the way.  simulate runs it in pure
# simulation; experiment across processes (the controller node takes the obstacles as its
# obstacles_file).
name: around_obstacles
description: Around a pillar, over a table, a goal inside the table refused (the QP solve)
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.3, -1.2, -1.0, 1.0]
obstacles:
  - {type: cylinder, center: [0.8, 0.0], radius: 0.15, label: pillar}
  - {type: box, center: [2.35, 0.0, 0.1], size: [0.6, 0.8, 0.2], yaw: 0.0, label: table}
phases:
  - label: behind the pillar
    goal: {position: [1.46, -0.02, 0.36], orientation: [1.0, 0.0, 0.0, 0.0]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 20.0
  - label: above the table
    goal: {position: [2.15, 0.0, 0.32], orientation: [1.0, 0.0, 0.0, 0.0]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 20.0
  - label: inside the table (refused)
    goal: {position: [2.35, 0.0, 0.1], orientation: [1.0, 0.0, 0.0, 0.0]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 3.0
controller: {solver: qp, safety_distance: 0.05}
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}

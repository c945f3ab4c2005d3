# Issue 11: a goal that moves.  It starts at the robot's end-effector pose carried 0.3 m ahead
# and sets off along a line, or around a circle of radius 0.5 m with its orientation turning
# with the tangent (a rigid rotation: feasible for the whole robot with the arm still), at
# 0.15 m/s (the circle at 0.3 rad/s).  Both laws track it with feed-forward; the goal's twist
# comes with it (goal_publisher publishes goal_twist).  No stop criterion: 30 s of tracking.
name: moving_goal
description: Tracking a goal moving on a line and on a circle (0.15 m/s, 0.3 rad/s), both laws
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - label: moving
    goal: {configuration: [0.3, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]}
    motion: {kind: line, speed: 0.15, direction: 0.0}
    stop: null
    max_time: 30.0
runs:
  - {name: nonlinear_line, controller: {law: nonlinear}}
  - {name: linear_line, controller: {law: linear}}
  - name: nonlinear_circle
    controller: {law: nonlinear}
    motion: {kind: circle, speed: 0.15, direction: 0.0, radius: 0.5}
  - name: linear_circle
    controller: {law: linear}
    motion: {kind: circle, speed: 0.15, direction: 0.0, radius: 0.5}

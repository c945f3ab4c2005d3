# Issue 11 item 4: sensing like the thesis's robot.  Its base pose came from a ceiling Kinect:
# here 30 Hz, 50 ms late, 5 mm / 0.01 rad of noise, while the controller runs at 100 Hz, and
# the controller carries each measurement to the tick with the commands it sent since
# (latency_compensation; `compensation: false` turns it off).  The goal of moving_goal.yaml: the
# start's end-effector pose carried 0.3 m ahead, moving on a circle (0.15 m/s, 0.3 rad/s) or a
# line.  Meaningful in pure simulation (`simulate`) and with `experiment --clock realtime` (in
# lockstep the robot publishes exact poses).  docs/reaching_and_tracking.md has the table with
# and without compensation.
name: tracker_sensing
description: Moving goal with the base pose at 30 Hz, 50 ms late, noisy (latency compensated)
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
sensing: {rate: 30.0, latency: 0.05, position_std: 0.005, heading_std: 0.01, seed: 3,
          compensation: true}
phases:
  - label: moving
    goal: {configuration: [0.3, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]}
    motion: {kind: circle, speed: 0.15, direction: 0.0, radius: 0.5}
    stop: null
    max_time: 30.0
runs:
  - {name: nonlinear_circle, controller: {law: nonlinear}}
  - {name: linear_circle, controller: {law: linear}}
  - name: nonlinear_line
    controller: {law: nonlinear}
    motion: {kind: line, speed: 0.15, direction: 0.0}
  - name: linear_line
    controller: {law: linear}
    motion: {kind: line, speed: 0.15, direction: 0.0}

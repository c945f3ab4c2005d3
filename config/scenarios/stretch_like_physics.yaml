# Issue 22 item 2: the Stretch-like MJCF robot (config/robots/stretch_like.yaml) in MuJoCo
# physics -- inertia, velocity servos on the wheels and joints, wheel-floor friction, a caster
# -- driven by both laws with the same settings as on the kinematic plant, to a goal ahead.
# `simulate stretch_like_physics.yaml`; docs/robots.md (a goal beside the robot is not reached
# in physics yet: there).
name: stretch_like_physics
description: Stretch-like MJCF robot in MuJoCo physics, a goal ahead
robot: robots/stretch_like.yaml
plant: {type: mujoco}                   # model: the robot's MJCF (or plant.model: FILE)
start: [0.0, 0.0, 0.0, 0.5, 0.25, 1.125, -0.505, 0.0]
phases:
  - label: ahead
    goal: {configuration: [0.9, 0.3, 0.3, 0.7, 0.35, 1.0, -0.3, 0.2]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 40.0
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}

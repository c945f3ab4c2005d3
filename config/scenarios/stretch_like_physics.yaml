# Issue 22: the Stretch-like MJCF robot (config/robots/stretch_like.yaml) in MuJoCo physics --
# inertia, velocity servos on the wheels and joints, wheel-floor friction, a caster -- driven
# by both laws with the kinematic plant's settings (the defaults; plan_replan_time, on by
# default, plans again when the error stalls after a plan: physics needs it, docs/physics.md),
# to a goal ahead and then one beside the robot.  `simulate stretch_like_physics.yaml --animate out/`
# draws docs/physics_stretch_like.gif.
name: stretch_like_physics
description: Stretch-like MJCF robot in MuJoCo physics, a goal ahead, then one beside it
robot: robots/stretch_like.yaml
plant: {type: mujoco}                   # model: the robot's MJCF (or plant.model: FILE)
start: [0.0, 0.0, 0.0, 0.5, 0.25, 1.125, -0.505, 0.0]
phases:
  - label: ahead
    goal: {configuration: [0.9, 0.3, 0.3, 0.7, 0.35, 1.0, -0.3, 0.2]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 40.0
  - label: beside
    goal: {configuration: [0.0, 1.3, 1.2, 0.6, 0.3, 1.0, -0.3, 0.2]}
    stop: {threshold: 1.0e-3, hold_ticks: 50}
    max_time: 40.0
runs:
  - {name: nonlinear, controller: {law: nonlinear}}
  - {name: linear, controller: {law: linear}}

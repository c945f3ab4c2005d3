"""``python bench/physics.py [--goals N]``: what MuJoCo physics does to the controller, the
tables of docs/physics.md (issue 22 item 3).

    servo ...      the default robot's wheel servos: stiffness, P or PI, a force range, the
                   acceleration limits on and off, a planned and a direct (thesis)
                   reference; seconds to converge, the peak wheel torque and how long the
                   servos sat at their range
    slip ...       per robot, the first N any-heading goals (seed 2026): how far wheel odometry
                   ends from the true pose (m, rad), per metre driven
    run-away ...   a stiff wheel servo (kv 200) under MuJoCo's explicit Euler integrator against
                   the plant's implicit-fast one, with and without a force range and the
                   acceleration limits
    tracking ...   per robot, a line and a circle at 0.05 and 0.15 m/s from 0.3 m ahead (the
                   goals of docs/reaching_and_tracking.md): the largest error from 15 s to 30 s,
                   on the kinematic plant and in physics
    odom ...       the same goals with the controller seeing the base through odometry
                   (base_pose_source: odom) instead of the truth (a tracker): the true error
                   where it stopped

The seeded 50-goal sets are `study --plant mujoco` (docs/physics.md has the commands).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from whole_body_control import ControllerConfig, WholeBody, load_robot_config
from whole_body_control.config import default_config_dir
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.mujoco_plant import WHEEL_INTEGRAL, WHEEL_SERVO_GAIN, MujocoPlant
from whole_body_control.sim.runner import run_closed_loop
from whole_body_control.sim.scenarios import goal_set, rest_configuration

ROBOTS = {"default (DH)": None, "tiago_like": "tiago_like.yaml",
          "stretch_like": "stretch_like.yaml"}


def _model(file: str | None) -> WholeBody:
    return WholeBody(load_robot_config(None if file is None else
                                       default_config_dir() / "robots" / file))


def servo_table() -> list[str]:
    """The default robot to its first seeded goal ahead, on wheel servos of each kind."""
    model = _model(None)
    start = rest_configuration(model)
    goal = model.fkm(goal_set(model, start, "ahead", 1, seed=2026)[0])
    rows = ["| wheel servo | integral [1/s] | force range [N m] | reference | acceleration limits "
            "| converged [s] | peak wheel torque [N m] | at the force range [% of the physics "
            "steps] |", "|---|---|---|---|---|---|---|---|"]
    for gain, force in ((WHEEL_SERVO_GAIN, None), (200.0, None), (200.0, 1.0)):
        for integral in (0.0, WHEEL_INTEGRAL):
            for reference in ("direct", "planned"):
                for limits in (False, True):
                    config = ControllerConfig(reference=reference, limit_acceleration=limits)
                    plant = MujocoPlant(model, start, wheel_gain=gain, force_limit=force,
                                        track_forces=True, wheel_integral=integral)
                    traj = run_closed_loop(make_controller(model, config), plant, goal,
                                           max_time=30.0)
                    done = traj.converged_tick
                    at_range = 100 * plant.steps_at_force_range / plant.steps
                    rows.append(
                        f"| kv {gain:g} | {integral:g} | "
                        f"{'none' if force is None else f'{force:g}'} | "
                        f"{reference} | {'on' if limits else 'off'} | "
                        f"{'not in 30' if done is None else f'{done * 0.01:.2f}'} | "
                        f"{plant.peak_force[:2].max():.2f} | "
                        f"{'—' if force is None else f'{at_range:.1f}'} |")
    return rows


def runaway_table() -> list[str]:
    """The run-away of a stiff wheel servo: kv 200 on the default robot's wheels with MuJoCo's
    explicit Euler integrator (the plant uses implicit-fast), with and without a force range and
    the acceleration limits, a direct (the first command jumps) and a planned reference."""
    import mujoco

    model = _model(None)
    start = rest_configuration(model)
    goal = model.fkm(goal_set(model, start, "ahead", 1, seed=2026)[0])
    # MuJoCo's warning (a simulation that diverged) is counted below, not written to a
    # MUJOCO_LOG.TXT in the working directory.
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _message: None)
    rows = ["| integrator | force range [N m] | reference | acceleration limits | converged [s] "
            "| peak wheel torque [N m] | diverged (MuJoCo reset it) [times] |",
            "|---|---|---|---|---|---|---|"]
    for integrator in ("implicitfast", "Euler"):
        for force in (None, 1.0):
            for reference in ("direct", "planned"):
                for limits in (False, True):
                    plant = MujocoPlant(model, start, wheel_gain=200.0, force_limit=force,
                                        track_forces=True)
                    if integrator == "Euler":
                        plant.mj_model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
                    config = ControllerConfig(reference=reference, limit_acceleration=limits)
                    traj = run_closed_loop(make_controller(model, config), plant, goal,
                                           max_time=30.0)
                    done = traj.converged_tick
                    # MuJoCo resets a simulation that diverged, and counts it in a warning
                    bad = plant.data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
                    rows.append(
                        f"| {integrator} | {'none' if force is None else f'{force:g}'} | "
                        f"{reference} | {'on' if limits else 'off'} | "
                        f"{'not in 30' if done is None else f'{done * 0.01:.2f}'} | "
                        f"{plant.peak_force[:2].max():.3g} | {bad.number} |")
    mujoco.set_mju_user_warning(previous)
    return rows


def _drive(model: WholeBody, start: np.ndarray, goal: np.ndarray, odometry: bool
           ) -> tuple[MujocoPlant, float, float]:
    """One run; the plant, the true final error and the metres the base drove."""
    plant = MujocoPlant(model, start)
    traj = run_closed_loop(make_controller(model, ControllerConfig()), plant,
                           model.fkm(goal), max_time=60.0, odometry=odometry)
    q = np.asarray(traj.q)
    driven = float(np.sum(np.hypot(np.diff(q[:, 0]), np.diff(q[:, 1]))))
    true_error = dq.error_norm(dq.pose_error(model.fkm(plant.q), model.fkm(goal)))
    return plant, true_error, driven


def slip_tables(count: int) -> list[str]:
    slip = ["| robot | goals | driven [m] (median) | odometry off at the end [m] median / max "
            "| per metre driven [%] (median) | heading off [rad] median / max |",
            "|---|---|---|---|---|---|"]
    odom = ["| robot | base pose from | reached (true ‖1−x̃‖ < 1e-3) | true final error median "
            "/ max |", "|---|---|---|---|"]
    for name, file in ROBOTS.items():
        model = _model(file)
        start = rest_configuration(model)
        goals = goal_set(model, start, "any-heading", count, seed=2026)
        off, heading, driven_m, per_m = [], [], [], []
        errors: dict[bool, list[float]] = {False: [], True: []}
        for goal in goals:
            for odometry in (False, True):
                plant, error, driven = _drive(model, start, goal, odometry)
                errors[odometry].append(error)
                if not odometry:
                    d = plant.odometry_pose - plant.q[:3]
                    off.append(float(np.hypot(d[0], d[1])))
                    heading.append(abs(float(np.arctan2(np.sin(d[2]), np.cos(d[2])))))
                    driven_m.append(driven)
                    per_m.append(100 * off[-1] / max(driven, 1e-9))
        slip.append(f"| {name} | {count} | {np.median(driven_m):.2f} | "
                    f"{np.median(off):.3f} / {np.max(off):.3f} | {np.median(per_m):.1f} | "
                    f"{np.median(heading):.3f} / {np.max(heading):.3f} |")
        for odometry, source in ((False, "the truth (a tracker)"), (True, "wheel odometry")):
            e = np.array(errors[odometry])
            odom.append(f"| {name} | {source} | {np.mean(e < 1e-3):.0%} | "
                        f"{np.median(e):.1e} / {np.max(e):.1e} |")
    return [*slip, "", *odom]


#: (kind, speed m/s, direction rad, radius m): docs/reaching_and_tracking.md's moving goals
MOTIONS = (("line", 0.05, 0.0, 0.0), ("line", 0.15, 0.0, 0.0), ("circle", 0.05, 0.0, 1.0),
           ("circle", 0.15, 0.0, 0.5))


def tracking_table() -> list[str]:
    from whole_body_control.tools.study import Case, run_case

    rows = ["| robot | goal | law | kinematic plant | MuJoCo physics |", "|---|---|---|---|---|"]
    for name, file in ROBOTS.items():
        model = _model(file)
        start = tuple(rest_configuration(model).tolist())
        for motion in MOTIONS:
            kind, speed, _, radius = motion
            goal = f"{kind} {speed:g} m/s" + (f", r {radius:g} m" if kind == "circle" else "")
            for law in ("nonlinear", "linear"):
                config = ControllerConfig(law=law)
                worst = [run_case(Case(goal=None, motion=motion, controller=config,
                                       robot=model.config, start=start, plant=plant)
                                  )["max_error_after_15s"]
                         for plant in ("kinematic", "mujoco")]
                rows.append(f"| {name} | {goal} | {law} | {worst[0]:.1e} | {worst[1]:.1e} |")
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="physics", description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=10, help="goals per robot (default 10)")
    args = parser.parse_args(argv)
    print("\n".join(servo_table()))
    print()
    print("\n".join(runaway_table()))
    print()
    print("\n".join(tracking_table()))
    print()
    print("\n".join(slip_tables(args.goals)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

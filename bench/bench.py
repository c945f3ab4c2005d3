"""``make bench``: timing figures, one line each (medians over repeated runs in one process).

    control_step_us nonlinear=<median> linear=<median>     this package, default robot
    control_step_us_clamped nonlinear=.. linear=..         the same, a joint clamped at its limit
                                                           and the command saturated
    control_step_kernels=numba <version> | python          how its kernels ran (see jit.py)
    control_step_us_plain_python nonlinear=.. linear=..    the same without numba (WBC_JIT=0)
    dqrobotics_step_us nonlinear=<median> linear=<median>  the same step written with DQ Robotics
    step_ratio_vs_dqrobotics nonlinear=<x> linear=<x>      ours / DQ Robotics (target <= 0.25)
    step_ratio_clamped_vs_dqrobotics nonlinear=.. linear=..  the clamped step / DQ Robotics'
    control_step_us_qp nonlinear=.. linear=.. at_limits ..  solver: qp (daqp), free and at limits
    step_ratio_qp_vs_pseudoinverse nonlinear=.. linear=..   the QP step / the pseudoinverse's
    dqrobotics_qp_step_us=<median>                         DQ Robotics' DQ_ClassicQPController
                                                           (quadprog) with the same bounds
    step_ratio_qp_vs_dqrobotics_qp nonlinear=.. linear=..  ours / that (issue 23's target <= 0.5)
    control_step_us_qp_no_floor nonlinear=.. linear=.. ratio_vs_dqrobotics_qp ..
                                                           ours with that program's rows (no floor)
    control_step_us_qp_obstacles nonlinear=.. linear=..    the QP step beside a box and a pillar
    compiled_tick_us nonlinear=.. linear=.. qp ..          a tick of the compiled closed loop
                                                           (batch.simulate: law, solve, plant,
                                                           summary), pseudoinverse and QP
    tick_ratio_compiled_qp_vs_dqrobotics_qp nonlinear=..   its QP tick / DQ Robotics' QP step
    takeover_plan_ms checked=.. timed=..                   a plan taking over a moving one among
                                                           two obstacles: its samples checked
                                                           (a late answer, in the tick) or the
                                                           worker's timing taken (on time)
    lockstep_ticks_per_s=<median>                          experiment across processes
    rclpy_roundtrip_us p50=<n> p99=<n>                     publish -> echo process -> receive
    lockstep_tick_over_roundtrip=<x>                       a lockstep tick / that round trip
    replay_msgs_per_s=<median> replay_speedup=<x>          replay of a reference bag, no waits
    study_runs_per_s=<n> sequential_runs_per_s=<n>         a 1000-goal study of the default law
                                                           (compiled, all cores) vs the single-run
                                                           runner, one run after another
    study_direct_runs_per_s=.. sequential_direct_..=..     the same regulating straight to the
                                                           goal (no plan, so no IK): 200 goals
    realtime ...                                           see bench/realtime_jitter.py
    recorder_throughput ...                                see bench/recorder_throughput.py
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from dqrobotics import DQ, haminus8, hamiplus8, log
from dqrobotics.robot_modeling import DQ_HolonomicBase
from dqrobotics.robots import Ax18ManipulatorRobot

from whole_body_control.config import load_controller_config
from whole_body_control.control import Reference, make_controller
from whole_body_control.jit import JIT_ENABLED
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.tools import children

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
from oracle import remap  # the tests' oracle: the baseline's (4.26) as printed
from roundtrip import measure as roundtrip_us  # bench/roundtrip.py, next to this file

Q = np.array([0.1, 0.2, 0.3, 0.0, 0.1, -1.5, -1.3, 1.3])
#: The first joint at its upper limit, the goal beyond it and 1.2 m away: that joint's column is
#: clamped (4.47) and the command saturated on every tick.
Q_CLAMPED = Q.copy()
Q_CLAMPED[3] = 2.6179938779914944


def numba_version() -> str:
    import numba

    return numba.__version__


def median_us(fn, n=3000) -> float:
    for _ in range(200):
        fn()
    ts = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        fn()
        ts[i] = time.perf_counter() - t0
    return float(np.median(ts) * 1e6)


def plant_tick_us(n: int = 2000) -> tuple[float, float]:
    """Median cost of one 10 ms control tick of the Stretch-like MJCF robot (config/robots/):
    in MuJoCo physics (5 steps of 2 ms) and on the kinematic plant."""
    from whole_body_control import KinematicPlant, WholeBody, load_robot_config
    from whole_body_control.config import default_config_dir
    from whole_body_control.sim.mujoco_plant import MujocoPlant
    from whole_body_control.sim.scenarios import rest_configuration

    model = WholeBody(load_robot_config(default_config_dir() / "robots" / "stretch_like.yaml"))
    q0 = rest_configuration(model)
    u = np.array([1.0, 1.2, 0.01, 0.0, 0.0, 0.0, 0.0])
    out = []
    for plant in (MujocoPlant(model, q0), KinematicPlant(model, q0)):
        out.append(median_us(lambda p=plant: p.step(u, 0.01), n))
    return out[0], out[1]


class DqrStep:
    """The same control step (FK, Jacobian, error, law, damped pseudoinverse, remap, clamping,
    saturation) on DQ Robotics objects: the baseline of the performance target."""

    def __init__(self, model: WholeBody, law: str) -> None:
        self.base = DQ_HolonomicBase()
        self.arm = Ax18ManipulatorRobot.kinematics()
        self.mount = DQ(model.x_b_m)
        self.model, self.law = model, law
        self.cfg = load_controller_config()
        self.q_dot = np.zeros(8)
        self.u_max = np.concatenate((np.full(2, model.config.base.wheel_speed_max),
                                     model.joint_velocity_max))

    def step(self, q: np.ndarray, x_d: DQ) -> np.ndarray:
        x_h = self.base.fkm(q[:3])
        x_m = self.mount * self.arm.fkm(q[3:])
        x = x_h * x_m
        J = np.hstack((haminus8(x_m) @ self.base.pose_jacobian(q[:3]),
                       hamiplus8(x_h * self.mount) @ self.arm.pose_jacobian(q[3:])))
        if self.law == "nonlinear":
            err = x_d.conj() * x
            if err.q[0] < 0:
                err = -1.0 * err
            xi = 2.0 * (x.conj() * DQ(J @ self.q_dot))
            L = log(err)
            Lv, xv = L.vec8(), xi.vec8()
            A2 = Lv @ xv
            kp = self.cfg.kp_bar * 0.5 if abs(A2) > 1e-12 else self.cfg.kp_bar
            U = -kp * L - self.cfg.kv * xi
            b = (0.5 * (x * (self.cfg.period * U + xi))).vec8()
            A = J
        else:
            err = x.conj() * x_d
            if err.q[0] < 0:
                x_d, err = -1.0 * x_d, -1.0 * err
            A = haminus8(x_d) @ np.diag([1, -1, -1, -1, 1, -1, -1, -1.0]) @ J
            b = self.cfg.linear_gain * (DQ([1.0]) - err).vec8()
        U_, s, Vt = np.linalg.svd(A, full_matrices=False)
        inv = np.divide(s, s * s, out=np.zeros_like(s), where=s > 1e-10)
        u = Vt.T @ (inv * (U_.T @ b))
        blocked = ((q[3:] >= self.model.q_max) & (u[3:] > 0)) | ((q[3:] <= self.model.q_min)
                                                                & (u[3:] < 0))
        if blocked.any():
            u[3:][blocked] = 0.0
        u_f = np.concatenate((remap(self.model.base, float(q[2])) @ u[:3], u[3:]))
        scale = min(1.0, 1.0 / max(1e-300, float(np.max(np.abs(u_f) / self.u_max))))
        self.q_dot = u * scale
        return u_f * scale


def lockstep_rate(repeats: int = 3) -> float:
    rates = []
    for i in range(repeats):
        out = Path(tempfile.mkdtemp(prefix="wbc_bench_")) / f"r{i}"
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "61"))
        children.run([sys.executable, "-m", "whole_body_control.tools.experiment",
                      "thesis_comparison.yaml", "--runs", "linear", "--output", str(out)],
                     env=env, timeout=600)
        report = json.loads((out / "metrics.json").read_text())
        rates.append(report["thesis_comparison"]["linear"]["ticks_per_wall_second"])
    return float(np.median(rates))


def replay_rate(repeats: int = 5) -> tuple[float, float]:
    """Messages per second ``replay`` publishes from bags/thesis_comparison/nonlinear at an
    unbounded rate, and how many times faster than recorded that is (medians)."""
    import rclpy

    from whole_body_control.nodes import replay
    from whole_body_control.records.bag_io import read_metadata

    bag = Path(__file__).resolve().parents[1] / "bags" / "thesis_comparison" / "nonlinear"
    duration = read_metadata(bag)["duration_ns"] * 1e-9
    args, _ = replay._parse([str(bag), "--rate", "1e9"])
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    node = rclpy.create_node("bench_replay")
    rates, speedups = [], []
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            sent = replay.play(node, bag, args)
            wall = time.perf_counter() - t0
            rates.append(sent / wall)
            speedups.append(duration / wall)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return float(np.median(rates)), float(np.median(speedups))


def our_step_us(clamped: bool = False, solver: str = "pseudoinverse",
                obstacles: np.ndarray | None = None, floor: bool = True) -> dict[str, float]:
    """Median step of each law (compiled kernels unless ``WBC_JIT=0``); with ``clamped`` at
    :data:`Q_CLAMPED`, checked to clamp and saturate (the pseudoinverse's solve); ``floor``
    False: the default robot without its floor rows (``robot.collision.floor``)."""
    import dataclasses

    from whole_body_control.config import load_robot_config

    robot = load_robot_config()
    model = WholeBody(robot if floor else dataclasses.replace(
        robot, collision=dataclasses.replace(robot.collision, floor=False)))
    q = Q_CLAMPED if clamped else Q
    goal = model.fkm(q + np.array([1.0, 0.5, 0.4, 0.5, 0.0, 0.0, 0.0, 0.0]) if clamped
                     else Q + 0.2)
    out = {}
    for law in ("nonlinear", "linear"):
        config = load_controller_config().replace(law=law, solver=solver)
        ctrl = make_controller(model, config)
        if obstacles is not None:
            ctrl.obstacles = obstacles
        ref = Reference(goal)
        if obstacles is not None and not ctrl.step(q, ref).clearance > config.safety_distance:
            raise RuntimeError(f"{law}: the robot starts inside an obstacle's safety distance")
        out[law] = median_us(lambda c=ctrl, r=ref, q=q: c.step(q, r))
        if clamped and solver == "pseudoinverse":
            res = ctrl.step(q, ref)
            if not (res.clamped.any() and res.saturation_scale < 1.0):
                raise RuntimeError(f"{law}: the clamped step did not clamp and saturate")
    return out


def qp_obstacle_step_us() -> dict[str, float]:
    """Median QP step of each law at :data:`Q` with a box and a pillar near the robot (within
    their influence, outside the safety distance: a feasible program), and the floor
    (``robot.collision.floor``, issue 23), and how many obstacle rows the program has there."""
    from whole_body_control.model.collision import FLOOR_ROW, distance_rows_t, obstacle_rows

    model = WholeBody.from_yaml()
    obstacles = obstacle_rows([
        {"type": "box", "center": [0.75, 0.0, 0.1], "size": [0.3, 0.6, 0.2]},
        {"type": "cylinder", "center": [0.2, 0.6], "radius": 0.1}])
    influence = load_controller_config().obstacle_influence
    out = our_step_us(solver="qp", obstacles=obstacles)
    out["rows"] = float(len(distance_rows_t(Q, model.kinematics, model.collision, np.vstack(
        (obstacles, FLOOR_ROW[None, :])), influence)[0]))
    return out


def compiled_tick_us(solver: str = "pseudoinverse", repeats: int = 5) -> dict[str, float]:
    """Median cost of one tick of the compiled closed loop (``batch.simulate``: the law's tick,
    the solve, the kinematic plant and the run's summary, no Python between ticks) from
    :data:`Q` towards the goal of :func:`our_step_us`, regulated directly (no plan to make
    before the loop): the difference of a 21 s and a 1 s run, over 2000 ticks."""
    from whole_body_control.sim.batch import simulate

    model = WholeBody.from_yaml()
    goal = model.fkm(Q + 0.2)
    out = {}
    for law in ("nonlinear", "linear"):
        config = load_controller_config().replace(law=law, solver=solver, reference="direct")
        simulate(model, config, Q, goal, max_time=0.1, stop=None)  # compiled or loaded now
        per_tick = []
        for _ in range(repeats):
            spans = []
            for seconds in (1.0, 21.0):
                t0 = time.perf_counter()
                simulate(model, config, Q, goal, max_time=seconds, stop=None)
                spans.append(time.perf_counter() - t0)
            per_tick.append((spans[1] - spans[0]) / 2000 * 1e6)
        out[law] = float(np.median(per_tick))
    return out


def takeover_plan_ms(repeats: int = 7) -> tuple[float, float]:
    """Median ms of making, in the tick, the plan that takes over a moving one among two
    obstacles (a pillar and a box), from the followed plan's state 40 % along: its samples
    checked among them (an answer that came late), and given the worker's timing (on time:
    ``planning.references.BACKGROUND_LEAD``)."""
    from whole_body_control.model.collision import obstacle_rows
    from whole_body_control.planning.ik import solve_ik
    from whole_body_control.planning.plan import plan_from_ik, plan_whole_body

    model = WholeBody.from_yaml()
    config = load_controller_config().replace(solver="qp")
    obstacles = obstacle_rows([{"type": "cylinder", "center": [0.8, 0.0], "radius": 0.15},
                               {"type": "box", "center": [0.5, 0.9, 0.35],
                                "size": [0.4, 0.4, 0.7]}])
    q = model.rest_configuration()
    first = plan_whole_body(model, q, model.fkm(q + np.array([1.5, 0.2, 0.3, 0.3, 0.2, -0.2,
                                                              0.1, 0.0])), config,
                            obstacles=obstacles)
    state = first.state(0.4 * first.duration)
    goal = model.fkm(q + np.array([1.2, 1.4, 1.2, 0.2, -0.3, 0.3, 0.2, 0.0]))
    ik = solve_ik(model, goal, state.q[3:], obstacles=obstacles,
                  clearance=config.safety_distance + 0.02)
    timing = plan_from_ik(model, state, ik, config, obstacles).timing
    checked, timed = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        plan_from_ik(model, state, ik, config, obstacles)
        t1 = time.perf_counter()
        plan_from_ik(model, state, ik, config, obstacles, timing)
        checked.append(t1 - t0)
        timed.append(time.perf_counter() - t1)
    return float(np.median(checked) * 1e3), float(np.median(timed) * 1e3)


def dqrobotics_qp_step_us() -> float:
    """Median step of DQ Robotics' classic QP controller (``DQ_ClassicQPController``, its
    solver quadprog) towards the same goal from :data:`Q`, with the same bounds as our program:
    the speed limits and the joints' vector-field limits.  Its whole body is
    ``DQ_HolonomicBase`` and the AX-18: its QP controllers take no differential-drive base
    (issue 23), so its program has one variable more and no nonholonomic map."""
    import quadprog
    from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
    from dqrobotics.robot_modeling import DQ_WholeBody
    from dqrobotics.solvers import DQ_QuadraticProgrammingSolver

    class Quadprog(DQ_QuadraticProgrammingSolver):
        """``min 1/2 u'Hu + f'u`` subject to ``A u <= b``, by quadprog."""

        def __init__(self) -> None:
            DQ_QuadraticProgrammingSolver.__init__(self)

        def solve_quadratic_program(self, H, f, A, b, Aeq, beq):  # DQ Robotics' names
            return quadprog.solve_qp(H, -f, -A.T, -b, 0)[0]

    model = WholeBody.from_yaml()
    cfg = load_controller_config()
    body = DQ_WholeBody(DQ_HolonomicBase())
    body.add(Ax18ManipulatorRobot.kinematics())
    solver = Quadprog()  # kept referenced: the controller holds only the C++ side
    ctrl = DQ_ClassicQPController(body, solver)
    ctrl.set_control_objective(ControlObjective.Pose)
    ctrl.set_gain(cfg.linear_gain)
    ctrl.set_damping(cfg.damping)
    base = model.config.base
    v_max = base.wheel_speed_max * base.wheel_radius  # the base's speed and turning rate
    base_max = np.array([v_max, v_max, v_max / base.half_wheel_separation])
    hi = np.concatenate((base_max, np.minimum(
        model.joint_velocity_max, cfg.limit_gain * (model.q_max - Q[3:]))))
    lo = np.concatenate((-base_max, np.maximum(
        -model.joint_velocity_max, -cfg.limit_gain * (Q[3:] - model.q_min))))
    ctrl.set_inequality_constraint(np.vstack((np.eye(8), -np.eye(8))),
                                   np.concatenate((hi, -lo)))
    goal = dq.vec8(model.fkm(Q + 0.2))
    return median_us(lambda: ctrl.compute_setpoint_control_signal(Q, goal))


def main() -> int:
    if "--step-only" in sys.argv:
        ours = our_step_us()
        print(f"{ours['nonlinear']:.1f} {ours['linear']:.1f}")
        return 0
    model = WholeBody.from_yaml()
    goal = model.fkm(Q + 0.2)
    ours, theirs = our_step_us(), {}
    for law in ("nonlinear", "linear"):
        base = DqrStep(model, law)
        x_d = DQ(dq.vec8(goal))
        theirs[law] = median_us(lambda b=base, g=x_d: b.step(Q, g))
    print(f"control_step_us nonlinear={ours['nonlinear']:.1f} linear={ours['linear']:.1f}")
    print(f"control_step_kernels={'numba ' + numba_version() if JIT_ENABLED else 'python'}")
    # The same source without numba (WBC_JIT=0), in a child process of this run.
    plain = children.run([sys.executable, __file__, "--step-only"],
                         env=dict(os.environ, WBC_JIT="0"), timeout=600).split()
    print(f"control_step_us_plain_python nonlinear={plain[0]} linear={plain[1]}")
    print(f"dqrobotics_step_us nonlinear={theirs['nonlinear']:.1f} "
          f"linear={theirs['linear']:.1f}")
    print(f"step_ratio_vs_dqrobotics nonlinear={ours['nonlinear'] / theirs['nonlinear']:.2f} "
          f"linear={ours['linear'] / theirs['linear']:.2f}")
    clamped = our_step_us(clamped=True)
    print(f"control_step_us_clamped nonlinear={clamped['nonlinear']:.1f} "
          f"linear={clamped['linear']:.1f}")
    print(f"step_ratio_clamped_vs_dqrobotics "
          f"nonlinear={clamped['nonlinear'] / theirs['nonlinear']:.2f} "
          f"linear={clamped['linear'] / theirs['linear']:.2f}")
    # Issue 23: the same steps solved as a QP (daqp), free and at the limits.
    qp, qp_clamped = our_step_us(solver="qp"), our_step_us(clamped=True, solver="qp")
    print(f"control_step_us_qp nonlinear={qp['nonlinear']:.1f} linear={qp['linear']:.1f} "
          f"at_limits nonlinear={qp_clamped['nonlinear']:.1f} "
          f"linear={qp_clamped['linear']:.1f}")
    print(f"step_ratio_qp_vs_pseudoinverse nonlinear={qp['nonlinear'] / ours['nonlinear']:.2f} "
          f"linear={qp['linear'] / ours['linear']:.2f}")
    dqr_qp = dqrobotics_qp_step_us()
    print(f"dqrobotics_qp_step_us={dqr_qp:.1f}")
    print(f"step_ratio_qp_vs_dqrobotics_qp nonlinear={qp['nonlinear'] / dqr_qp:.2f} "
          f"linear={qp['linear'] / dqr_qp:.2f}")
    # The rows DQ Robotics' program has (speeds and the joints' field): no floor rows.
    same = our_step_us(solver="qp", floor=False)
    print(f"control_step_us_qp_no_floor nonlinear={same['nonlinear']:.1f} "
          f"linear={same['linear']:.1f} ratio_vs_dqrobotics_qp "
          f"nonlinear={same['nonlinear'] / dqr_qp:.2f} linear={same['linear'] / dqr_qp:.2f}")
    near = qp_obstacle_step_us()
    print(f"control_step_us_qp_obstacles nonlinear={near['nonlinear']:.1f} "
          f"linear={near['linear']:.1f} (rows={near['rows']:.0f}: a box, a pillar, the floor)")
    compiled, compiled_qp = compiled_tick_us(), compiled_tick_us(solver="qp")
    print(f"compiled_tick_us nonlinear={compiled['nonlinear']:.1f} "
          f"linear={compiled['linear']:.1f} qp nonlinear={compiled_qp['nonlinear']:.1f} "
          f"linear={compiled_qp['linear']:.1f}")
    print(f"tick_ratio_compiled_qp_vs_dqrobotics_qp "
          f"nonlinear={compiled_qp['nonlinear'] / dqr_qp:.2f} "
          f"linear={compiled_qp['linear'] / dqr_qp:.2f}")
    checked, timed = takeover_plan_ms()
    print(f"takeover_plan_ms checked={checked:.1f} timed={timed:.2f}")
    mujoco_us, kinematic_us = plant_tick_us()
    print(f"mujoco_tick_us={mujoco_us:.1f} kinematic_plant_tick_us={kinematic_us:.1f} "
          f"(one 10 ms control tick of the Stretch-like robot)")
    ticks_per_s = lockstep_rate()
    print(f"lockstep_ticks_per_s={ticks_per_s:.0f}")
    p50, p99 = roundtrip_us(3000)
    print(f"rclpy_roundtrip_us p50={p50:.0f} p99={p99:.0f}")
    print(f"lockstep_tick_over_roundtrip={1e6 / ticks_per_s / p50:.1f}")
    rate, speedup = replay_rate()
    print(f"replay_msgs_per_s={rate:.0f} replay_speedup={speedup:.0f}")
    seconds, megabytes, simulated = animation_cost()
    print(f"animation_s={seconds:.1f} animation_mb={megabytes:.2f} "
          f"animated_run_s={simulated:.1f}")
    pool, sequential, seconds = study_rates()
    print(f"study_runs_per_s={pool:.1f} sequential_runs_per_s={sequential:.2f} "
          f"study_speedup={pool / sequential:.1f} study_1000_goals_s={seconds:.1f} "
          f"study_workers={os.cpu_count()}")
    pool, sequential, _ = study_rates(200, 20, reference="direct")
    print(f"study_direct_runs_per_s={pool:.1f} sequential_direct_runs_per_s={sequential:.2f} "
          f"study_direct_speedup={pool / sequential:.1f}")
    return 0


def study_rates(goals: int = 1000, sequential_goals: int = 40, **settings) -> tuple[
        float, float, float]:
    """Closed-loop runs per second of the default law (with ``settings`` changed) on seeded
    any-heading goals: a study of ``goals`` (compiled runs on a pool over all cores) and the
    single-run runner (``run_closed_loop``, one run after another in this process) on the first
    ``sequential_goals`` of them; and the study's seconds."""
    from whole_body_control.config import load_robot_config
    from whole_body_control.tools.study import (
        cases_for,
        fixed_goal_sets,
        grid_cells,
        run_case,
        run_case_stepwise,
        run_cases,
    )

    robot = load_robot_config()
    cases = cases_for(fixed_goal_sets(["any-heading"], goals, 2026, robot), grid_cells([], {}),
                      load_controller_config().replace(**settings), robot)
    run_case(cases[0])  # kernels compiled or loaded before either clock starts
    run_case_stepwise(cases[0])
    t0 = time.perf_counter()
    run_cases(cases)
    seconds = time.perf_counter() - t0
    t0 = time.perf_counter()
    for case in cases[:sequential_goals]:
        run_case_stepwise(case)
    return len(cases) / seconds, sequential_goals / (time.perf_counter() - t0), seconds


def animation_cost(repeats: int = 3) -> tuple[float, float, float]:
    """Median seconds to render the GIF of thesis_comparison's nonlinear run (29 s simulated,
    the 240-frame cap), its size in MB, and the run's simulated seconds."""
    from whole_body_control.report.animation import animate_run
    from whole_body_control.sim.scenarios import load_scenario, run_scenario

    scenario = load_scenario("thesis_comparison.yaml")
    traj = run_scenario(scenario, runs=["nonlinear"])[0].trajectory
    out = Path(tempfile.mkdtemp(prefix="wbc_anim_")) / "run.gif"
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        animate_run(traj, scenario.model(), out, "bench")
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out.stat().st_size / 1e6, len(traj.t) * traj.period


if __name__ == "__main__":
    sys.exit(main())

"""Acceleration limits (issue 13): every command within limit x period of the one before.

Checked on the pure runner and across processes, from rest and after a halt, for both laws;
the nonlinear law's generator state is what was sent (no wind-up); the thesis's scenarios keep
running without the limit; the default law converges as before on the goal sets.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracle import remap

from whole_body_control.config import load_controller_config, load_robot_config
from whole_body_control.control import Reference, make_controller
from whole_body_control.control.limits import limit_acceleration_t
from whole_body_control.model import WholeBody
from whole_body_control.planning import ReferenceGenerator
from whole_body_control.records.bag_io import read_messages
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.scenarios import goal_set, load_scenario

Q_START = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])
TOL = 1e-9


def steps_within(u: np.ndarray, a_max: np.ndarray, period: float) -> float:
    """The largest ``|du_i| / (a_max_i T)`` over a command sequence that starts at rest."""
    rest = np.vstack((np.zeros((1, u.shape[1])), u))
    return float((np.abs(np.diff(rest, axis=0)) / (a_max * period)).max())


@pytest.mark.slow
def test_limit_acceleration_keeps_the_direction_where_it_can():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        n = 7
        prev = rng.normal(scale=3.0, size=n)
        u = prev + rng.normal(scale=rng.choice([0.05, 1.0, 5.0]), size=n)
        if rng.random() < 0.2:
            u = rng.random() * prev  # the same direction, slower
        du = rng.uniform(0.05, 0.5, size=n)
        out, s, kept = limit_acceleration_t(u, prev, du)
        assert np.all(np.abs(out - prev) <= du + TOL)
        assert 0.0 <= s <= 1.0
        if np.all(np.abs(u - prev) <= du):
            assert s == 1.0
            assert np.array_equal(out, u)
        elif kept:
            np.testing.assert_allclose(out, s * u, atol=1e-12)  # direction (and curvature)
            # ... and the largest such s: a little more breaks a limit
            assert np.any(np.abs(min(1.0, s + 1e-6) * u - prev) > du) or s == 1.0
        else:
            np.testing.assert_allclose(out, prev + s * (u - prev), atol=1e-12)
            # no scaling of u could have met the limits
            grid = np.linspace(0.0, 1.0, 2001)
            assert not any(np.all(np.abs(g * u - prev) <= du - 1e-9) for g in grid)


def _limits(model: WholeBody) -> np.ndarray:
    return np.concatenate((np.full(2, model.config.base.wheel_acceleration_max),
                           model.config.arm.joint_acceleration_max))


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
@pytest.mark.parametrize("reference", ["direct", "planned"])
def test_every_command_is_within_the_limits_from_rest_and_after_a_halt(law, reference):
    """Pure runner, a goal 1.1 m ahead-left (thesis_comparison's): the linear law's first
    command would be 15.5 rad/s from rest; a halt mid-run (zero sent, the law reset, as the node
    does) and its release ramp up again from zero."""
    model = WholeBody(load_robot_config())
    cfg = load_controller_config().replace(law=law, reference=reference)
    goal = load_scenario("thesis_comparison.yaml").phases[0].goal
    ctrl = make_controller(model, cfg)
    gen = ReferenceGenerator(model, cfg)
    gen.set_goal(goal, 0.0)
    plant = KinematicPlant(model, Q_START)
    sent, after_halt = [], []
    halt_at, resume_at = 300, 350
    for k in range(700):
        t = k * cfg.period
        if halt_at <= k < resume_at:
            u = np.zeros(model.dof - 1)  # halted: zero at once, not rate-limited
            if k == halt_at:
                ctrl.reset()
                gen.reset()
        else:
            res = ctrl.step(plant.q, gen.reference(plant.q, t), t)
            u = res.u_f
            if law == "nonlinear":
                # No wind-up: the generator's state (4.17) maps exactly to what was sent.
                q_dot = ctrl._q_dot_prev
                np.testing.assert_allclose(remap(model.base, float(plant.q[2])) @ q_dot[:3],
                                           u[:2], atol=1e-9)
                np.testing.assert_allclose(q_dot[3:], u[2:], atol=1e-12)
        (sent if k < halt_at else after_halt).append(u.copy())
        plant.step(u, cfg.period)
    a_max = _limits(model)
    assert steps_within(np.array(sent), a_max, cfg.period) <= 1.0 + TOL
    assert steps_within(np.array(after_halt[resume_at - halt_at:]), a_max,
                        cfg.period) <= 1.0 + TOL
    if law == "linear" and reference == "direct":
        # The limit binds: the wheels ramp at their limit instead of jumping to 13.9 rad/s.
        np.testing.assert_allclose(np.abs(sent[0][:2]).max(),
                                   model.config.base.wheel_acceleration_max * cfg.period,
                                   rtol=1e-12)
        assert np.abs(np.array(sent)[:, :2]).max() > 10.0  # it still gets going


def test_the_limit_binds_on_the_linear_law_without_a_halt_and_direction_kept():
    """A tight limit: ticks where the direction was kept send a scaled command (curvature of
    the base kept); the others move towards it by a common fraction."""
    robot = load_robot_config()
    robot = dataclasses.replace(robot, base=dataclasses.replace(
        robot.base, wheel_acceleration_max=3.0))
    model = WholeBody(robot)
    cfg = load_controller_config().replace(law="linear", reference="direct")
    unlimited = make_controller(model, cfg.replace(limit_acceleration=False))
    limited = make_controller(model, cfg)
    goal = Reference(load_scenario("thesis_comparison.yaml").phases[0].goal)
    plant = KinematicPlant(model, Q_START)
    kinds = set()
    for k in range(200):
        free = unlimited.step(plant.q, goal, k * cfg.period).u_f
        res = limited.step(plant.q, goal, k * cfg.period)
        s, kept = limited.solver.acceleration_scale, limited.solver.acceleration_kept
        if s < 1.0 and kept:
            np.testing.assert_allclose(res.u_f, s * free, atol=1e-9)
            kinds.add("kept")
        elif s < 1.0:
            kinds.add("towards")
        plant.step(res.u_f, cfg.period)
    assert "kept" in kinds


def test_thesis_scenarios_run_without_the_limit():
    for name in ("thesis_comparison.yaml", "thesis_gains.yaml", "thesis_clamping.yaml"):
        assert all(not r.controller.limit_acceleration for r in load_scenario(name).runs)
    assert load_controller_config().limit_acceleration  # the default limits


def _convergence(args) -> float:
    limit, q = args
    model = WholeBody(load_robot_config())
    cfg = load_controller_config().replace(limit_acceleration=limit)
    from whole_body_control.sim.runner import Phase, StopCriterion, run_closed_loop

    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                           [Phase(model.fkm(q), StopCriterion(1e-4, 50), max_time=30.0)])
    return math.nan if traj.converged_tick is None else float(traj.converged_tick)


@pytest.mark.slow
def test_the_default_law_converges_as_before_on_the_goal_sets():
    """Median ticks to converge with the limit within 10 % of without, every goal reached."""
    from concurrent.futures import ProcessPoolExecutor

    model = WholeBody(load_robot_config())
    goals = [q for i, kind in enumerate(("ahead", "any-heading", "behind"))
             for q in goal_set(model, Q_START, kind, 6, seed=2026 + i)]
    with ProcessPoolExecutor() as pool:
        on = list(pool.map(_convergence, [(True, q) for q in goals]))
        off = list(pool.map(_convergence, [(False, q) for q in goals]))
    assert not any(math.isnan(v) for v in on + off)
    assert abs(np.median(on) / np.median(off) - 1.0) <= 0.10


def test_commands_across_processes_are_within_the_limits(tmp_path, ros_domain):
    """The linear law from rest across processes: the recorded commands ramp at the limit."""
    scenario = tmp_path / "ramp.yaml"
    scenario.write_text(
        (Path(load_scenario("thesis_comparison.yaml").path).read_text())
        .replace("limit_acceleration: false", "limit_acceleration: true")
        .replace("name: thesis_comparison", "name: ramp"))
    subprocess.run([sys.executable, "-m", "whole_body_control.tools.experiment", str(scenario),
                    "--runs", "linear", "--max-time", "2", "--no-report", "--output",
                    str(tmp_path / "out")], check=True, timeout=300, capture_output=True)
    bag = tmp_path / "out" / "ramp" / "linear"
    wheels = [np.asarray(m.data) for t, _s, m in read_messages(bag, ["wheel_velocities"])]
    arms = [np.asarray(m.data) for t, _s, m in read_messages(bag, ["arm_joint_velocities"])]
    u = np.hstack((np.array(wheels), np.array(arms)))[:200]
    model = WholeBody(load_robot_config())
    assert steps_within(u, _limits(model), 0.01) <= 1.0 + TOL
    assert np.abs(u[0, :2]).max() == pytest.approx(0.25, rel=1e-9)  # 25 rad/s² x 0.01 s
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())["ramp"]["linear"]
    assert metrics["peak_wheel_acceleration"] == pytest.approx(25.0, rel=1e-6)

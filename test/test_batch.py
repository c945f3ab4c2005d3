"""The compiled closed loop (issue 15, ``batch.simulate``): run for run the single-run runner's
trajectory, with bounded memory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from whole_body_control.config import load_controller_config, load_robot_config
from whole_body_control.control import Reference, make_controller
from whole_body_control.control.solver import input_limits
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.batch import simulate
from whole_body_control.sim.metrics import SUMMARY, metrics
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import Phase, StopCriterion, run_closed_loop
from whole_body_control.sim.scenarios import load_scenario
from whole_body_control.tools.study import Q_START, fixed_goal_sets


def seeded_sample():
    """``(name, model, config, start, goal, stop, max_time)``: seeded goals around the robot for
    both laws, planned and direct, the thesis's clamping scenario for both clamping modes, and
    a moving goal."""
    robot = load_robot_config()
    model = WholeBody(robot)
    base = load_controller_config()
    start = np.array(Q_START)
    stop = StopCriterion(1e-3, 50)
    runs = []
    goals = fixed_goal_sets(["any-heading", "behind"], 2, 11, robot)
    for law in ("nonlinear", "linear"):
        for changes in ({}, {"reference": "direct", "limit_acceleration": False}):
            cfg = base.replace(law=law, **changes)
            for i, (_, goal) in enumerate(goals):
                runs.append((f"{law}-{changes.get('reference', 'planned')}-{i}", model, cfg,
                             start, np.array(goal["goal"]), stop, 12.0))
    for law in ("nonlinear", "linear"):  # direct with the acceleration limit: it binds
        runs.append((f"{law}-direct-limited", model, base.replace(law=law, reference="direct"),
                     start, np.array(goals[0][1]["goal"]), stop, 12.0))
    clamping = load_scenario("thesis_clamping.yaml")
    phase = clamping.phases[0]
    for run in clamping.runs:
        runs.append((f"clamping-{run.name}", clamping.model(), run.controller, clamping.start,
                     phase.goal, phase.stop, 6.0))
    x0 = model.fkm(start + np.array([0.3, -0.2, 0.4, 0.2, 0.1, 0.2, -0.1, 0.3]))
    v = np.array([0.05, 0.02, 0.0])

    def moving(t: float) -> Reference:
        x = dq.dual_quaternion_from_translation_rotation(dq.translation(x0) + v * t, x0[:4])
        return Reference(x, twist=dq.ad(dq.conj(x), np.array([0, 0, 0, 0, 0, *v])))

    runs.append(("moving", model, base, start, moving, None, 8.0))
    return runs


@pytest.fixture(scope="module")
def both_ways():
    out = []
    for name, model, cfg, start, goal, stop, max_time in seeded_sample():
        law, plant = make_controller(model, cfg), KinematicPlant(model, start)
        if callable(goal):
            traj = run_closed_loop(law, plant, [Phase(goal, stop, max_time)])
        else:  # a fixed goal as run_closed_loop takes it (checked and normalised, as simulate)
            traj = run_closed_loop(law, plant, goal, max_time=max_time, stop=stop)
        run = simulate(model, cfg, start, goal, max_time=max_time, stop=stop, trace_every=1)
        out.append((name, cfg, traj, run))
    return out


def test_a_compiled_run_is_the_single_run_runners_trajectory_tick_for_tick(both_ways):
    for name, _, traj, run in both_ways:
        a = traj.arrays()
        assert run.converged_tick == traj.converged_tick, name
        assert len(run.trace["t"]) == len(a["t"]), name
        for key in ("t", "q", "u_f", "error_norm", "goal_error"):
            np.testing.assert_allclose(run.trace[key], a[key], rtol=0, atol=1e-12,
                                       err_msg=f"{name}: {key}")


def test_the_sample_covers_clamped_saturated_and_acceleration_limited_ticks(both_ways):
    """Without these the equality above would not cover the solver's harder branches."""
    a_max = input_limits(WholeBody.from_yaml())[1]

    def at_acceleration_limit(traj, cfg):
        u = np.vstack((np.zeros((1, len(a_max))), traj.u_f))
        return cfg.limit_acceleration and (np.abs(np.diff(u, axis=0)) / cfg.period
                                           >= 0.999 * a_max).any()

    clamped = {n for n, _, t, _ in both_ways if np.asarray(t.clamped).any()}
    saturated = {n for n, _, t, _ in both_ways if min(t.scale) < 1.0}
    limited = {n for n, cfg, t, _ in both_ways if at_acceleration_limit(t, cfg)}
    converged = {n for n, _, t, _ in both_ways if t.converged_tick is not None}
    assert {"clamping-modified", "clamping-original"} <= clamped
    assert saturated
    assert limited
    assert converged
    assert any(n.endswith("planned-0") for n in converged)


def figures_by_numpy(traj) -> dict[str, float]:
    """The run summary's figures straight from the recorded arrays (numpy, not the kernel)."""
    u, q, e = np.asarray(traj.u_f), np.asarray(traj.q), np.asarray(traj.goal_error)
    T = traj.period
    jump = np.abs(np.diff(np.vstack((np.zeros((1, u.shape[1])), u)), axis=0)) / T
    arm = q[:, 3:]
    late = e[round(15.0 / T):]
    return {"ticks": float(len(u)), "effort": float(np.sqrt((u * u).sum() * T)),
            "peak_command": float(np.linalg.norm(u, axis=1).max()),
            "peak_wheel_speed": float(np.abs(u[:, :2]).max()),
            "peak_joint_speed": float(np.abs(u[:, 2:]).max()),
            "peak_wheel_acceleration": float(jump[:, :2].max()),
            "peak_joint_acceleration": float(jump[:, 2:].max()),
            "peak_acceleration": float(jump.max()), "final_error": float(e[-1]),
            "max_error_after_15s": float(late.max()) if len(late) else math.nan,
            "limit_excess": float(max(0.0, (arm - traj.q_max).max(), (traj.q_min - arm).max())),
            "finite": float(np.isfinite(u).all())}


def test_the_compiled_runs_summary_and_metrics_are_the_trajectorys_figures(both_ways):
    """One summary: the compiled loop's, and metrics() on the recorded run, under the same
    names, equal the figures computed from the arrays with numpy."""
    assert set(figures_by_numpy(both_ways[0][2])) == set(SUMMARY)
    for name, _, traj, run in both_ways:
        m = metrics(traj)
        for key, value in figures_by_numpy(traj).items():
            for got in (run.summary[key], m[key]):
                assert got == pytest.approx(value, rel=1e-12, abs=1e-15, nan_ok=True), \
                    f"{name}: {key}"


def test_a_decimated_trace_keeps_every_kth_tick_and_a_summary_none():
    model = WholeBody.from_yaml()
    cfg = load_controller_config().replace(reference="direct")
    start = np.array(Q_START)
    goal = model.fkm(start + 0.2)
    full = simulate(model, cfg, start, goal, max_time=3.0, stop=None, trace_every=1)
    every = simulate(model, cfg, start, goal, max_time=3.0, stop=None, trace_every=7)
    bare = simulate(model, cfg, start, goal, max_time=3.0, stop=None)
    assert len(full.trace["t"]) == 300
    assert len(every.trace["t"]) == math.ceil(300 / 7)
    for key in ("t", "q", "u_f", "error_norm"):
        np.testing.assert_array_equal(every.trace[key], full.trace[key][::7])
    assert bare.trace is None
    np.testing.assert_equal(bare.summary, full.summary)  # NaN counts equal

"""The controller node's parts, without ROS: mode and status, goal sequence, input freshness,
lockstep gate (whole_body_control.nodes.supervision, nodes.lockstep)."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from whole_body_control import Reference, StopCriterion, WholeBody, make_controller
from whole_body_control.config import load_controller_config
from whole_body_control.nodes.lockstep import LockstepGate
from whole_body_control.nodes.supervision import GoalSequence, InputFreshness, ModeStatus

Q = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])


def test_the_parts_import_no_ros():
    package = Path(__file__).resolve().parents[1] / "whole_body_control" / "nodes"
    for name in ("supervision.py", "lockstep.py", "timing.py"):
        tree = ast.parse((package / name).read_text())
        roots = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                 for a in n.names}
        roots |= {n.module.split(".")[0] for n in ast.walk(tree)
                  if isinstance(n, ast.ImportFrom) and n.module}
        assert not roots & {"rclpy", "std_msgs", "geometry_msgs", "diagnostic_msgs"}, name


def test_status_is_sent_on_a_change_at_once_and_otherwise_at_its_period():
    status = ModeStatus(status_period=0.1)
    assert status.due(0.0)  # the first
    assert not status.due(0.05)
    assert status.due(0.1)
    assert status.set("moving")
    assert status.due(0.12)  # a change of mode: at once
    assert not status.set("moving")  # no change
    assert not status.due(0.15)
    status.reject("goal_pose", "NaN", now=5.0)
    assert status.due(0.16)  # a rejection: at once
    assert status.rejected == {"goal_pose": 1}
    assert status.last_rejection == "goal_pose: NaN"
    assert status.due(0.3)
    assert status.due(0.2)  # the clock went back (a replay restarted): sent


def test_status_level_warns_while_inputs_are_rejected_and_errors_when_halted():
    status = ModeStatus(status_period=0.1)
    assert status.level(0.0) == 1  # waiting
    status.set("moving")
    assert status.level(0.0) == 0
    status.reject("base_pose", "tilted", now=10.0)
    assert status.level(10.5) == 1
    assert status.level(11.5) == 0
    status.set("halted", "stale joint_states")
    assert status.level(20.0) == 2
    assert status.message == "halted: stale joint_states"
    with pytest.raises(ValueError, match="unknown mode"):
        status.set("dancing")


def test_status_values_name_the_clamped_joints():
    model = WholeBody.from_yaml()
    law = make_controller(model, load_controller_config())
    res = law.step(Q, Reference(model.fkm(Q + 0.1)))
    res.clamped = np.array([False, True, False, False, True])
    status = ModeStatus(0.1)
    values = status.values("nonlinear", 7, model.config.arm.joint_names, res)
    names = model.config.arm.joint_names
    assert values["clamped"] == f"{names[1]},{names[4]}"
    assert values["ticks"] == "7"
    assert float(values["error_norm"]) == pytest.approx(res.error_norm, rel=1e-8)
    assert "error_norm" not in status.values("nonlinear", 7, names, None)


def converged_after(goals: GoalSequence, res, final=True, ticks=100) -> int | None:
    for k in range(ticks):
        if goals.update(res, final):
            return k + 1
    return None


def test_a_goal_sequence_counts_new_goals_and_uses_each_goals_criterion():
    model = WholeBody.from_yaml()
    law = make_controller(model, load_controller_config())
    goal = model.fkm(Q)
    res = law.step(Q, Reference(goal))  # error 0: every tick meets any threshold
    goals = GoalSequence([StopCriterion(1e-3, 3), StopCriterion(1e-3, 5)],
                         hold_when_converged=True)
    assert goals.offer(goal)
    assert not goals.offer(-goal)  # the same pose, the other sign
    assert goals.count == 1
    assert converged_after(goals, res) == 3
    assert goals.holding
    assert goals.offer(model.fkm(Q + 0.1))
    assert not goals.holding  # a new goal: moving again
    assert converged_after(goals, res) == 5  # the second goal's criterion
    assert goals.offer(model.fkm(Q + 0.2))
    assert goals.stop.hold_ticks == 5  # the last entry repeats


def test_a_goal_does_not_converge_while_a_plan_leads_there():
    model = WholeBody.from_yaml()
    res = make_controller(model, load_controller_config()).step(Q, Reference(model.fkm(Q)))
    goals = GoalSequence([StopCriterion(1e-3, 2)])
    goals.offer(model.fkm(Q))
    assert converged_after(goals, res, final=False) is None
    assert not goals.holding  # hold_when_converged is off


def test_input_freshness_reports_missing_then_stale_inputs():
    inputs = InputFreshness({"base_pose": 0.5, "joint_states": 0.0})
    assert inputs.missing() == ["base_pose", "joint_states"]
    inputs.mark("joint_states", 1.0)
    assert inputs.missing() == ["base_pose"]
    inputs.mark("base_pose", 1.0)
    assert inputs.missing() == []
    assert inputs.stale(1.4) is None
    assert inputs.stale(1.6) == "base_pose"
    assert inputs.stale(100.0, ["joint_states"]) is None  # timeout 0: never stale


def test_the_lockstep_gate_waits_for_its_subscribers_once():
    gate = LockstepGate.from_entries(["wheel_velocities=1", "", "status=2"])
    assert gate.wait_subscribers == {"wheel_velocities": 1, "status": 2}
    counts = {"wheel_velocities": 1, "status": 1}
    assert not gate.subscribed(counts.get)
    counts["status"] = 2
    assert gate.subscribed(counts.get)
    counts["status"] = 0  # a subscriber left after the run started: no stall mid-run
    assert gate.subscribed(counts.get)
    assert LockstepGate.from_entries([""]).subscribed(lambda topic: 0)


def test_progress_watch_says_stuck_once_the_error_stops_falling():
    """Issue 24 item 1: a goal the robot stalls short of (it backed off and stopped at 0.042)
    was reported as ``moving`` for ever."""
    from whole_body_control.nodes.supervision import ProgressWatch

    watch = ProgressWatch(period=5.0)
    # While the plan runs nothing is judged, however flat the error.
    assert all(watch.update(t, 0.5, final=False) == "" for t in np.arange(0.0, 20.0, 0.5))
    # Falling by a tenth every 4 s: never stuck.
    assert all(watch.update(20.0 + t, 0.5 * 0.85 ** (t / 4.0), final=True) == ""
               for t in np.arange(0.0, 40.0, 0.5))
    # Flat from 60 s on (0.042, as in the issue): stuck 5 s later, with the same words after.
    said = [(t, watch.update(t, 0.042, final=True)) for t in np.arange(60.0, 70.0, 0.5)]
    first = next(t for t, reason in said if reason)
    assert first == 65.0
    assert {reason for t, reason in said if t >= first} == {
        "stuck: the error has not fallen by 10% in 5 s"}
    watch.restart()  # a new goal
    assert watch.update(71.0, 0.042, final=True) == ""
    assert ProgressWatch(period=0.0).update(100.0, 1.0, final=True) == ""  # turned off


def test_a_refused_goal_holds_until_another_goal_comes():
    model = WholeBody.from_yaml()
    goals = GoalSequence([StopCriterion(1e-4, 50)])
    first, second = model.fkm(Q), model.fkm(Q + 0.1)
    goals.offer(first)
    assert not goals.holding
    goals.refuse()
    assert goals.holding
    goals.offer(first)  # the same pose again: still refused
    assert goals.holding
    goals.offer(second)
    assert not goals.holding

"""Planned references and moving goals (planning.py), checked against independent references:
finite differences, the nonholonomic constraint, the configured limits and the goal itself."""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
from conftest import Q_START

from whole_body_control.config import load_controller_config
from whole_body_control.control import Reference, make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.planning import (
    GoalMotion,
    ReferenceGenerator,
    base_pieces,
    body_twist,
    plan_whole_body,
    solve_ik,
)
from whole_body_control.planning.plan import WholeBodyPlan
from whole_body_control.planning.references import BACKGROUND_LEAD
from whole_body_control.planning.timing import plan_accelerations
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import Phase, StopCriterion, run_closed_loop
from whole_body_control.sim.scenarios import goal_set


@pytest.fixture(scope="module")
def goals(model):
    return (goal_set(model, Q_START, "any-heading", 6, seed=5)
            + goal_set(model, Q_START, "behind", 4, seed=6))


def test_ik_reaches_the_goal_inside_the_limits_near_the_posture(model, goals):
    margin = 0.05 * (model.q_max - model.q_min)
    for q_goal in goals:
        x_goal = model.fkm(q_goal)
        ik = solve_ik(model, x_goal, Q_START[3:])
        assert dq.error_norm(dq.pose_error(model.fkm(ik.q), x_goal)) < 1e-9
        assert ik.error < 1e-9
        assert np.all(ik.q[3:] >= model.q_min + margin - 1e-12)
        assert np.all(ik.q[3:] <= model.q_max - margin + 1e-12)
        # Near the posture asked for: no farther than the goal's own configuration is.
        assert np.linalg.norm(ik.q[3:] - Q_START[3:]) <= np.linalg.norm(q_goal[3:] - Q_START[3:])


def test_base_path_turns_drives_and_turns_forwards_or_backwards():
    # Straight ahead: one drive, forwards.
    pieces = base_pieces([0, 0, 0], [1.0, 0, 0])
    assert [(p.kind, p.amount) for p in pieces] == [("drive", 1.0)]
    # Straight behind, same heading: backwards, no turn at all...
    pieces = base_pieces([0, 0, 0], [-0.5, 0, 0])
    assert [(p.kind, round(p.amount, 12)) for p in pieces] == [("drive", -0.5)]
    # ... unless the reverse drive would be longer than allowed: turn round, drive, turn back.
    pieces = base_pieces([0, 0, 0], [-0.5, 0, 0], max_reverse=0.3)
    assert [p.kind for p in pieces] == ["turn", "drive", "turn"]
    assert pieces[1].amount == pytest.approx(0.5)
    assert abs(pieces[0].amount) == pytest.approx(math.pi)
    # Sideways: a quarter turn, a drive, a quarter turn back.
    pieces = base_pieces([0, 0, 0], [0, 0.8, 0])
    assert [p.kind for p in pieces] == ["turn", "drive", "turn"]
    assert abs(pieces[0].amount) == pytest.approx(math.pi / 2)
    assert pieces[0].amount + pieces[2].amount == pytest.approx(0.0)
    # Nearly in place: only the turn, the arm takes up the rest.
    assert [p.kind for p in base_pieces([0, 0, 0], [0.005, 0, 2.0])] == ["turn"]


def test_plan_is_feasible_within_its_limits_and_ends_at_the_goal(model, goals):
    cfg = load_controller_config()
    T = 0.005
    for q_goal in goals:
        x_goal = model.fkm(q_goal)
        plan = plan_whole_body(model, Q_START, x_goal, cfg)
        times = np.arange(0.0, plan.duration + 0.5, T)
        samples = [plan.sample(s) for s in times]
        q = np.array([s[0] for s in samples])
        q_dot = np.array([s[1] for s in samples])
        u = np.array([s[2] for s in samples])
        np.testing.assert_allclose(q[0], Q_START, atol=1e-12)
        assert dq.error_norm(dq.pose_error(model.fkm(q[-1]), x_goal)) < 1e-9
        # The nonholonomic constraint: no lateral velocity of the base, ever.
        lateral = -np.sin(q[:, 2]) * q_dot[:, 0] + np.cos(q[:, 2]) * q_dot[:, 1]
        assert np.abs(lateral).max() < 1e-12
        # The rates are the derivative of the path (finite differences) ...
        fd = np.gradient(q, T, axis=0)
        assert np.abs(fd[1:-1] - q_dot[1:-1]).max() < 0.02
        # ... and stay within the limits, speed and acceleration alike.
        assert np.abs(u[:, 0]).max() <= cfg.plan_linear_speed + 1e-9
        assert np.abs(u[:, 1]).max() <= cfg.plan_angular_speed + 1e-9
        assert np.abs(u[:, 2:]).max() <= cfg.plan_joint_speed + 1e-9
        acc = np.diff(u, axis=0) / T
        assert np.abs(acc[:, 0]).max() <= cfg.plan_linear_acceleration * 1.01
        assert np.abs(acc[:, 1]).max() <= cfg.plan_angular_acceleration * 1.01
        assert np.abs(acc[:, 2:]).max() <= cfg.plan_joint_acceleration * 1.01
        # At rest at both ends.
        assert np.abs(u[0]).max() < 1e-12
        assert np.abs(u[-1]).max() < 1e-12


def _seam(old, s_take, new, T=0.005):
    """Samples (q, q_dot, u) every ``T`` s of ``old`` up to ``s_take``, then of ``new``."""
    before = np.arange(0.0, s_take, T)
    after = np.arange(0.0, new.duration + 0.3, T)
    rows = [old.sample(s) for s in before] + [new.sample(s) for s in after]
    return tuple(np.array([r[i] for r in rows]) for i in range(3))


def test_a_plan_taken_over_at_speed_goes_on_smoothly_within_the_limits(model, goals):
    """Issue 25 item 1: a new goal while a plan is followed is planned from that plan's motion:
    the reference goes on in pose, twist and rates at the seam (no jump to rest), the
    accelerations across it stay within the plan's limits (finite differences of the rates),
    the base stays nonholonomic, and the new plan ends at its goal, at rest."""
    cfg = load_controller_config()
    T = 0.005
    for i in range(5):
        old = plan_whole_body(model, Q_START, model.fkm(goals[i]), cfg)
        x_goal = model.fkm(goals[i + 1])
        for frac in (0.25, 0.5, 0.75):
            s_take = round(frac * old.duration / T) * T
            state = old.state(s_take)
            new = plan_whole_body(model, state, x_goal, cfg)
            was, now = old.reference(s_take), new.reference(0.0)
            for field in ("x_ref", "twist", "u_ref", "q_ref"):
                np.testing.assert_allclose(getattr(now, field), getattr(was, field), atol=1e-12)
            np.testing.assert_allclose(now.twist_rate, was.twist_rate, atol=5e-3)
            q, q_dot, u = _seam(old, s_take, new, T)
            lateral = -np.sin(q[:, 2]) * q_dot[:, 0] + np.cos(q[:, 2]) * q_dot[:, 1]
            assert np.abs(lateral).max() < 1e-12
            assert np.abs(np.diff(q, axis=0)).max() < 0.02  # no jump of the configuration
            acc = np.diff(u, axis=0) / T
            assert np.abs(acc[:, 0]).max() <= cfg.plan_linear_acceleration * 1.01
            assert np.abs(acc[:, 1]).max() <= cfg.plan_angular_acceleration * 1.01
            assert np.abs(acc[:, 2:]).max() <= cfg.plan_joint_acceleration * 1.01
            assert np.abs(u[:, 0]).max() <= cfg.plan_linear_speed + 1e-9
            assert np.abs(u[:, 2:]).max() <= cfg.plan_joint_speed + 1e-9
            assert dq.error_norm(dq.pose_error(model.fkm(q[-1]), x_goal)) < 1e-9
            assert np.abs(u[-1]).max() < 1e-12


def test_a_plan_state_has_the_rates_and_accelerations_of_its_samples(model, goals):
    """``state(s)``, what a new plan starts from: its rates are the samples' and its rates of
    change their central differences."""
    plan = plan_whole_body(model, Q_START, model.fkm(goals[2]), load_controller_config())
    h = 1e-6
    for s in np.linspace(0.1, plan.duration - 0.1, 23):
        state = plan.state(s)
        q, _, u = plan.sample(s)
        np.testing.assert_array_equal(state.q, q)
        np.testing.assert_array_equal(state.u, u)
        fd = (plan.sample(s + h)[2] - plan.sample(s - h)[2]) / (2 * h)
        np.testing.assert_allclose(state.u_dot, fd, atol=2e-4)


def test_a_drive_goes_on_into_a_goal_ahead_and_brakes_for_one_behind(model):
    """The base under way: a goal farther along its drive is one drive from where it is, timed
    from its speed (it never stops on the way); a goal behind it first brakes along the drive
    as hard as the plan allows, then plans on from where it stopped."""
    cfg = load_controller_config()
    arm = Q_START[3:]
    old = WholeBodyPlan(model, Q_START, np.array([1.5, 0.0, 0.0, *arm]), cfg)
    assert [p.kind for p in old.pieces] == ["drive"]
    s_take = 0.5 * old.duration
    state = old.state(s_take)
    v = state.u[0]
    assert v > 0.1
    ahead = WholeBodyPlan(model, state, np.array([3.0, 0.0, 0.0, *arm]), cfg)
    assert [(p.kind, round(p.amount, 9)) for p in ahead.pieces] == [
        ("drive", round(3.0 - state.q[0], 9))]
    speeds = np.array([ahead.sample(s)[2][0] for s in np.arange(0.0, ahead.duration - 0.3,
                                                                  0.01)])
    assert speeds.min() > 0.01  # no stop on the way
    behind = WholeBodyPlan(model, state, np.array([0.0, 0.0, 0.0, *arm]), cfg)
    brake = behind.pieces[0]
    assert brake.kind == "drive"
    assert brake.amount > 0.0
    # Braking from v at the plan's acceleration a (and its jerk) takes at least v^2 / 2a.
    a = plan_accelerations(model, cfg)[0]
    assert v * v / (2 * a) <= brake.amount <= v * v / (2 * a) + v * cfg.plan_jerk_time
    assert behind.pieces[1].amount < 0.0 or behind.pieces[1].kind == "turn"
    q_end = behind.sample(behind.duration)[0]
    np.testing.assert_allclose(q_end[:2], [0.0, 0.0], atol=1e-9)


def test_plan_twist_and_rate_match_finite_differences(model, goals):
    plan = plan_whole_body(model, Q_START, model.fkm(goals[0]), load_controller_config())
    h = 1e-5
    for s in np.linspace(0.2, plan.duration - 0.2, 17):
        ref = plan.reference(s)
        x_dot = (plan.reference(s + h).x_ref - plan.reference(s - h).x_ref) / (2 * h)
        np.testing.assert_allclose(2 * dq.mult(dq.conj(ref.x_ref), x_dot), ref.twist, atol=1e-8)
        rate = (plan.reference(s + h).twist - plan.reference(s - h).twist) / (2 * h)
        # The plan differentiates with a 1e-4 s step: kinks of the jerk-limited profile show.
        np.testing.assert_allclose(rate, ref.twist_rate, atol=1e-3)
        np.testing.assert_allclose(body_twist(model, *plan.sample(s)[:2]), ref.twist, atol=1e-15)


def test_twist_motion_integrates_a_constant_body_twist(rng):
    for _ in range(20):
        xi = np.concatenate(([0.0], rng.normal(size=3), [0.0], rng.normal(size=3)))
        x0 = dq.normalize(rng.normal(size=8))
        # Integrate dx/dt = 1/2 x xi with small RK4 steps: the reference.
        x, n, t = x0.copy(), 2000, 0.7
        h = t / n
        f = lambda x, xi=xi: 0.5 * dq.mult(x, xi)  # noqa: E731
        for _ in range(n):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        np.testing.assert_allclose(dq.mult(x0, dq.twist_motion(xi, t)), x, atol=1e-10)


def test_generator_direct_mode_is_the_goal_itself(model, goals):
    cfg = load_controller_config().replace(reference="direct")
    gen = ReferenceGenerator(model, cfg)
    x_goal = model.fkm(goals[0])
    gen.set_goal(x_goal, 0.0)
    ref = gen.reference(Q_START, 0.0)
    assert ref.final
    assert not ref.moving
    assert ref.u_ref is None
    np.testing.assert_array_equal(ref.x_ref, x_goal)
    assert gen.plans == 0


def test_generator_plans_once_per_goal_and_again_after_a_halt(model, goals):
    gen = ReferenceGenerator(model, load_controller_config())
    x_goal = model.fkm(goals[1])
    gen.set_goal(x_goal, 0.0)
    first = gen.reference(Q_START, 0.0)
    assert not first.final
    assert gen.plans == 1
    assert not gen.set_goal(-x_goal, 0.5)  # the same pose, other sign: not a new goal
    gen.reference(Q_START, 0.5)
    assert gen.plans == 1
    gen.reset()
    q = Q_START + 0.01
    ref = gen.reference(q, 1.0)
    assert gen.plans == 2
    np.testing.assert_allclose(ref.x_ref, model.fkm(q), atol=1e-12)  # planned from where it is
    end = gen.reference(q, 1.0 + gen.plan.duration)
    assert end.final
    np.testing.assert_array_equal(end.x_ref, x_goal)


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
@pytest.mark.parametrize(("kind", "speed", "radius"), [("line", 0.15, 0.5), ("circle", 0.05, 1.0),
                                                 ("circle", 0.15, 0.5), ("circle", 0.15, -0.5)])
def test_moving_goal_is_tracked_to_1e3_from_15_s(model, law, kind, speed, radius):
    """Issue 11: the start pose carried 0.3 m ahead, then a line or a circle (0.3 rad/s)."""
    x0 = model.fkm(Q_START)
    start = dq.mult(dq.dual_quaternion_from_translation_rotation(np.array([0.3, 0.0, 0.0]),
                                                                 np.array([1.0, 0, 0, 0])), x0)
    motion = GoalMotion(kind, start, speed, 0.0, radius)
    cfg = load_controller_config().replace(law=law)
    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                           [Phase(motion.reference, stop=None, max_time=30.0)])
    e = np.asarray(traj.error_norm)
    assert e[1500:].max() < 1e-3, f"largest error from 15 s on: {e[1500:].max():.2e}"
    assert np.isfinite(np.asarray(traj.u_f)).all()
    assert max(np.abs(np.asarray(traj.u_f)[:, :2]).max(), 0.0) <= 13.9 + 1e-9


def test_moving_goal_twist_matches_finite_differences():
    x0 = dq.dual_quaternion_from_translation_rotation(np.array([0.5, 0.2, 0.3]),
                                                      dq.rotation_quaternion(0.4, np.array(
                                                          [0.0, 0.0, 1.0])))
    for kind in ("line", "circle"):
        motion = GoalMotion(kind, x0, 0.1, direction=0.7, radius=0.6)
        h = 1e-6
        for t in (0.0, 3.0, 11.0):
            ref = motion.reference(t)
            x_dot = (motion.reference(t + h).x_ref - motion.reference(t - h).x_ref) / (2 * h)
            np.testing.assert_allclose(2 * dq.mult(dq.conj(ref.x_ref), x_dot), ref.twist,
                                       atol=1e-8)
            p = dq.translation(ref.x_ref)
            speed = np.linalg.norm((dq.translation(motion.reference(t + h).x_ref) - p) / h)
            assert speed == pytest.approx(0.1, rel=1e-4)
    # The figure eight differentiates its own pose: the twist agrees with a finer difference.
    eight = GoalMotion("figure_eight", x0, 0.1, direction=0.7, radius=0.6)
    for t in (0.0, 3.0, 11.0):
        ref = eight.reference(t)
        x_dot = (eight.pose(t + 1e-6) - eight.pose(t - 1e-6)) / 2e-6
        np.testing.assert_allclose(2 * dq.mult(dq.conj(ref.x_ref), x_dot), ref.twist, atol=1e-8)
    circle = GoalMotion("circle", x0, 0.1, direction=0.7, radius=0.6)
    # A full turn comes back to the start.
    period = 2 * math.pi * 0.6 / 0.1
    assert dq.error_norm(dq.pose_error(circle.reference(period).x_ref, x0)) < 1e-9


def test_linear_feedforward_removes_the_lag_behind_a_moving_goal(model):
    x0 = model.fkm(Q_START)
    motion = GoalMotion("line", x0, 0.1)
    lags = {}
    for ff in (True, False):
        cfg = load_controller_config().replace(law="linear", tracking_feedforward=ff)
        traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                               [Phase(motion.reference, stop=None, max_time=15.0)])
        lags[ff] = float(np.mean(traj.error_norm[-200:]))
    # Without it the law lags by v / K in steady state (0.1 / 0.5 = 0.2 m: ~0.1 in the norm).
    assert lags[False] > 0.05
    assert lags[True] < 1e-5


def test_planned_run_converges_where_direct_regulation_crawls(model):
    """A goal behind the robot, facing the other way: the thesis's direct regulation is still
    far from it after 20 s, the plan gets there in well under 15 s."""
    q_goal = np.array([-0.7, 0.1, math.pi - 0.2, 0.2, 0.3, -1.6, -1.2, 1.1])
    x_goal = model.fkm(q_goal)
    stop = StopCriterion(1e-3, 50)
    planned = run_closed_loop(make_controller(model, load_controller_config()),
                              KinematicPlant(model, Q_START), x_goal, max_time=20.0, stop=stop)
    direct = run_closed_loop(
        make_controller(model, load_controller_config().replace(reference="direct")),
        KinematicPlant(model, Q_START), x_goal, max_time=20.0, stop=stop)
    assert planned.converged_tick is not None
    assert planned.converged_tick < 1500
    assert direct.converged_tick is None
    assert len(planned.planned_base_paths) == 1
    np.testing.assert_allclose(planned.planned_base_paths[0][-1][:2], planned.q[-1][:2],
                               atol=0.01)


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_a_goal_further_along_the_drive_is_driven_on_to_without_stopping(model, law):
    """Issue 25: a new goal while moving was planned from rest, so the reference dropped to
    zero speed while the robot drove.  Closed loop: a goal 2 m ahead, then after 2.5 s (mid
    drive) one 3.5 m ahead on the same line; the base keeps driving through the switch (its
    speed stays within 5 % of what it had for the next second), and reaches the second
    goal."""
    cfg = load_controller_config().replace(law=law)
    arm = Q_START[3:]
    first = model.fkm(np.array([2.0, 0.0, 0.0, *arm]))
    second = model.fkm(np.array([3.5, 0.0, 0.0, *arm]))
    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                           [Phase(first, stop=None, max_time=2.5),
                            Phase(second, stop=StopCriterion(1e-3, 50), max_time=20.0)])
    q = np.array(traj.q)
    speed = np.hypot(*np.diff(q[:, :2], axis=0).T) / traj.period
    switch = round(2.5 / traj.period)
    at_switch = speed[switch - 1]
    assert at_switch > 0.2
    # (planned from rest, the speed fell to 25 % of it with the nonlinear law, 82 % linear)
    assert speed[switch:switch + 100].min() > 0.95 * at_switch
    assert traj.converged_tick is not None
    assert len(traj.planned_base_paths) == 2


def test_reference_fields_default_to_a_fixed_goal(model):
    ref = Reference(model.fkm(Q_START))
    assert ref.final
    assert not ref.moving
    assert ref.q_ref is None
    assert ref.u_ref is None


def test_goal_twist_estimator_tells_motion_from_noise_and_jumps(model):
    from whole_body_control.planning import GoalTwistEstimator

    rng = np.random.default_rng(3)
    x0 = model.fkm(Q_START)
    est = GoalTwistEstimator()

    def at(p):
        return dq.mult(dq.dual_quaternion_from_translation_rotation(
            np.asarray(p, float), np.array([1.0, 0, 0, 0])), x0)

    # A fixed goal seen by a noisy 30 Hz tracker (1 mm): not moving.
    flags = [est.update(at(rng.normal(0.0, 0.001, 3)), k / 30.0) for k in range(90)]
    assert all(f is None for f in flags[30:])
    # The next goal of a sequence, 0.5 m away: a jump, not a motion.
    assert est.update(at([0.5, 0.0, 0.0]), 3.0 + 1 / 30) is None
    # A goal gliding at 0.1 m/s along y: moving, its speed within 10 %.
    est.reset()
    for k in range(60):
        twist = est.update(at([0.0, 0.1 * k / 30.0, 0.0]), k / 30.0)
    assert twist is not None
    linear, angular = dq.velocity_from_body_twist(at([0.0, 0.2, 0.0]), twist)
    assert linear == pytest.approx([0.0, 0.1, 0.0], abs=0.01)
    assert np.linalg.norm(angular) < 1e-9


def test_goal_twist_estimator_keeps_a_bounded_fit_at_motion_capture_rates(model):
    """Issue 25 item 2: a goal at 1 kHz made the estimator fit 500 samples per message (the
    loop fell to 0.4 Hz).  It keeps at most SAMPLES_PER_WINDOW (25) per window; a 1 kHz
    stream of a gliding goal gives the speed a 30 Hz one does, a fixed one (1 mm noise) stays
    fixed, and a jump still starts a new goal."""
    from whole_body_control.planning import GoalTwistEstimator

    rng = np.random.default_rng(4)
    x0 = model.fkm(Q_START)

    def at(p):
        return dq.mult(dq.dual_quaternion_from_translation_rotation(
            np.asarray(p, float), np.array([1.0, 0, 0, 0])), x0)

    est = GoalTwistEstimator()
    for k in range(3000):  # 3 s at 1 kHz, gliding at 0.1 m/s along x
        twist = est.update(at([0.1 * k / 1000.0, 0.0, 0.0]), k / 1000.0)
        assert est.sample_count <= GoalTwistEstimator.SAMPLES_PER_WINDOW + 1
    assert twist is not None
    linear, _angular = dq.velocity_from_body_twist(at([0.3, 0.0, 0.0]), twist)
    assert linear == pytest.approx([0.1, 0.0, 0.0], abs=0.005)
    est.reset()
    flags = [est.update(at(rng.normal(0.0, 0.001, 3)), k / 1000.0) for k in range(2000)]
    assert all(f is None for f in flags[500:])
    assert est.update(at([0.5, 0.0, 0.0]), 2.05) is None  # the next goal: a jump
    assert est.sample_count == 1


def test_sampled_motion_interpolates_its_samples(model):
    from whole_body_control.planning import SampledMotion

    circle = GoalMotion("circle", model.fkm(Q_START), 0.1, 0.0, 0.5)
    times = np.linspace(0.0, 10.0, 201)
    sampled = SampledMotion(times, np.array([circle.pose(t) for t in times]))
    for t in (0.0, 1.234, 5.0, 9.99):
        assert dq.error_norm(dq.pose_error(sampled.pose(t), circle.pose(t))) < 1e-4
        np.testing.assert_allclose(sampled.reference(t).twist, circle.reference(t).twist,
                                   atol=0.02)
    # Past the last sample it stays there.
    np.testing.assert_allclose(sampled.pose(20.0), sampled.pose(10.0))
    with pytest.raises(ValueError, match="increase"):
        SampledMotion(times[::-1], np.array([circle.pose(t) for t in times]))


def test_goal_publisher_reads_its_motions(model, tmp_path):
    from whole_body_control.config import ConfigError
    from whole_body_control.nodes.goal_publisher import load_goals, motion_of

    x0 = model.fkm(Q_START)
    p, r = dq.pose_from_dual_quaternion(x0)
    rows = [f"{t},{p[0] + 0.1 * t},{p[1]},{p[2]},{r[0]},{r[1]},{r[2]},{r[3]}"
            for t in (0.0, 1.0, 2.0)]
    (tmp_path / "path.csv").write_text("# t, x, y, z, qw, qx, qy, qz\n" + "\n".join(rows))
    goals = tmp_path / "goals.yaml"
    goals.write_text("goals:\n  - {configuration: [0, 0, 0, 0, 0.1, -1.5, -1.3, 1.3]}\n"
                     "moving: {kind: file, file: path.csv}\n")
    found, moving, _ = load_goals(goals, model)
    motion = motion_of(moving, found[-1], goals.parent)
    np.testing.assert_allclose(dq.translation(motion.pose(1.5)) - p, [0.15, 0.0, 0.0],
                               atol=1e-12)
    for kind in ("line", "circle", "figure_eight"):
        goals.write_text("goals:\n  - {position: [1, 0, 0.3], orientation: [1, 0, 0, 0]}\n"
                         f"moving: {{kind: {kind}, speed: 0.1, radius: 0.4}}\n")
        found, moving, _ = load_goals(goals, model)
        assert isinstance(motion_of(moving, found[-1]), GoalMotion)
    goals.write_text("goals:\n  - {position: [1, 0, 0.3], orientation: [1, 0, 0, 0]}\n"
                     "moving: {kind: spiral}\n")
    with pytest.raises(ConfigError, match=r"moving\.kind must be one of line, circle"):
        load_goals(goals, model)


def test_a_goals_file_with_a_misspelt_key_names_what_it_needs(model, tmp_path):
    """Issue 24 item 4: ``postion:`` printed a bare ``'position'``."""
    from whole_body_control.config import ConfigError
    from whole_body_control.nodes.goal_publisher import load_goals

    path = tmp_path / "goals.yaml"
    path.write_text("goals:\n  - {postion: [1.0, 0.5, 0.3], orientation: [1, 0, 0, 0]}\n")
    with pytest.raises(ConfigError, match=r"goals\[0\] needs configuration, or position and "
                                          r"orientation; it has 'postion', 'orientation'"):
        load_goals(path, model)


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_an_unreachable_goal_stops_the_robot_at_the_nearest_pose(model, law):
    """Issue 24 item 1: goal_pose (1.0, 0.5, 10.0) drove the robot for over 40 s, wheels up to
    12.4 rad/s, a full turn of the base.  Now the plan's end -- the nearest pose within the joint
    limits -- is what the robot regulates to: it stops there, and the generator says how near
    that is (the node reports it)."""
    from whole_body_control.planning import ReferenceGenerator
    from whole_body_control.planning.references import UNREACHABLE_ERROR

    x_goal = dq.dual_quaternion_from_translation_rotation(np.array([1.0, 0.5, 10.0]),
                                                          np.array([1.0, 0.0, 0.0, 0.0]))
    config = load_controller_config().replace(law=law)
    generator = ReferenceGenerator(model, config)
    generator.set_goal(x_goal, 0.0)
    generator.reference(Q_START, 0.0)
    assert generator.unreachable is not None
    assert generator.unreachable > 0.5  # 9.6 m too high, whatever the arm does
    traj = run_closed_loop(make_controller(model, config), KinematicPlant(model, Q_START),
                           x_goal, max_time=40.0)
    u = np.asarray(traj.u_f)
    q = np.asarray(traj.q)
    # It settles at the nearest pose (the stop criterion holds there, 1e-4 for 50 ticks) in
    # about 11 s, its commands fading (1.2e-3 rad/s at the end; 9.7 at their peak): not
    # driving on for ever.
    assert traj.converged_tick is not None
    assert len(u) < 1500
    assert np.abs(u[-1]).max() < 1e-2
    assert abs(q[-1, 2] - Q_START[2]) < math.pi  # no full turn of the base
    # Where it stopped is the plan's end, the nearest pose the inverse kinematics found.
    x_end = model.fkm(q[-1])
    assert dq.error_norm(dq.pose_error(x_end, x_goal)) == pytest.approx(generator.unreachable,
                                                                        rel=1e-3)
    # A reachable goal is not flagged.
    generator.set_goal(model.fkm(Q_START + 0.1), 1.0)
    generator.reference(Q_START, 1.0)
    assert generator.unreachable is None
    assert UNREACHABLE_ERROR == 1e-3


def _answer(gen, q, t, period=0.01, limit=60.0):
    """Tick ``gen`` (background) at ``q`` every ``period`` until its plan comes; the references
    of the ticks while it was made."""
    import time

    waited = []
    deadline = time.monotonic() + limit
    while True:
        ref = gen.reference(q, t)
        if not gen.planning:
            return waited, ref, t
        waited.append(ref)
        assert time.monotonic() < deadline, "no plan from the worker"
        time.sleep(0.01)  # (period 0: the clock stands still while the worker plans)
        t += period


def test_a_background_plan_is_the_plan_made_in_the_tick_and_nothing_waits_for_it(model, goals):
    """Issue 25 item 1: in real time the plan is made in a worker process while the ticks go
    on.  Until it comes, the tick's reference holds the pose the robot was at (never counted as
    the goal); then it is the same plan the tick would have made itself (same end configuration
    and timing), started at the tick it came; a second goal while the first plan is followed
    keeps that plan's reference until the new one comes."""
    cfg = load_controller_config()
    gen = ReferenceGenerator(model, cfg, background=True)
    try:
        x_goal = model.fkm(goals[1])
        gen.set_goal(x_goal, 0.0)
        waited, first, t = _answer(gen, Q_START, 0.0)
        # The worker starts with the generator and warms up: the first plan waits for it.
        assert waited
        for ref in waited:
            assert not ref.final
            np.testing.assert_allclose(ref.x_ref, model.fkm(Q_START), atol=1e-12)
            np.testing.assert_array_equal(ref.q_ref, Q_START)
            np.testing.assert_array_equal(ref.u_ref, 0.0)
        assert gen.holding_still is False
        here = plan_whole_body(model, Q_START, x_goal, cfg)
        np.testing.assert_allclose(gen.plan.q_goal, here.q_goal, atol=1e-12)
        assert gen.plan.duration == pytest.approx(here.duration, abs=1e-12)
        np.testing.assert_allclose(first.x_ref, here.reference(0.0).x_ref, atol=1e-12)
        # A new goal half-way: the first plan goes on until the second takes over, from
        # where the first is BACKGROUND_LEAD later (the worker plans from there).  The test's
        # clock stands still while the worker plans, so its plan is there in time.
        t_mid = t + 0.5 * gen.plan.duration
        old = gen.plan
        gen.set_goal(model.fkm(goals[2]), t_mid)
        q_mid = old.sample(t_mid - t)[0]
        meanwhile = gen.reference(q_mid, t_mid)
        assert gen.planning
        np.testing.assert_allclose(meanwhile.x_ref, old.reference(t_mid - t).x_ref, atol=1e-12)
        _answer(gen, q_mid, t_mid, period=0.0)
        assert gen.plan is old  # it waits for its instant
        t_over = t_mid + BACKGROUND_LEAD
        before = gen.reference(q_mid, t_over - 0.01)
        assert gen.plan is old
        np.testing.assert_allclose(before.x_ref, old.reference(t_over - 0.01 - t).x_ref,
                                   atol=1e-12)
        ref = gen.reference(q_mid, t_over + 1e-9)
        assert gen.plan is not old
        # Issue 25 item 1: taken up at speed, where the first plan is at that instant (the
        # robot still driving), not from rest where it was when the goal came.
        was = old.reference(t_over - t)
        assert np.linalg.norm(was.u_ref[:2]) > 0.05
        np.testing.assert_allclose(gen.plan.q_start, old.sample(t_over - t)[0], atol=1e-9)
        np.testing.assert_allclose(ref.x_ref, was.x_ref, atol=1e-8)
        np.testing.assert_allclose(ref.twist, was.twist, atol=1e-7)
        np.testing.assert_allclose(ref.u_ref, was.u_ref, atol=1e-7)
        assert gen.plans == 2
    finally:
        gen.close()


def test_a_new_goal_among_obstacles_is_checked_by_the_worker_not_in_the_tick(model, goals,
                                                                               monkeypatch):
    """Among obstacles a plan's samples are checked against them (5-10 ms for two
    obstacles, up to a whole tick).  A goal that comes while a plan is followed is planned by the
    worker from BACKGROUND_LEAD ahead along it, so the tick takes the worker's timing and
    checks nothing again; only an answer that comes after that instant (a busy machine) is
    made again in the tick, from where the followed plan is then."""
    from whole_body_control.model.collision import obstacle_rows
    from whole_body_control.planning import references

    timings = []
    real = references.plan_from_ik

    def spy(model, start, ik, config, obstacles=None, timing=None):
        timings.append(timing)
        return real(model, start, ik, config, obstacles, timing)

    monkeypatch.setattr(references, "plan_from_ik", spy)
    cfg = load_controller_config().replace(solver="qp")
    gen = ReferenceGenerator(model, cfg, background=True)
    gen.obstacles = obstacle_rows([{"type": "cylinder", "center": [-2.0, -2.0], "radius": 0.2}])
    try:
        gen.set_goal(model.fkm(goals[1]), 0.0)
        _, _, t = _answer(gen, Q_START, 0.0, period=0.0)
        assert timings[-1] is not None  # from rest: the worker's timing
        for late, goal in ((False, goals[2]), (True, goals[3])):
            old, t0 = gen.plan, t
            t_mid = t0 + 0.3 * old.duration
            q_mid = old.sample(t_mid - t0)[0]
            gen.set_goal(model.fkm(goal), t_mid)
            # late: the test's clock runs 2 s a tick while the worker plans
            _, _, t_answer = _answer(gen, q_mid, t_mid, period=2.0 if late else 0.0)
            if late:
                assert gen.plan is not old  # taken up at the tick it came, planned there
                assert timings[-1] is None
                s = t_answer - t0
                expected = old.sample(s)[0] if s < old.duration else q_mid
                np.testing.assert_allclose(gen.plan.q_start, expected, atol=1e-9)
            else:
                assert gen.plan is old
                assert timings[-1] is not None  # the worker's: nothing checked in the tick
                gen.reference(q_mid, t_mid + BACKGROUND_LEAD + 1e-9)
                assert gen.plan is not old
                np.testing.assert_allclose(gen.plan.q_start,
                                           old.sample(t_mid + BACKGROUND_LEAD - t0)[0],
                                           atol=1e-9)
            t = t_answer if late else t_mid + BACKGROUND_LEAD
    finally:
        gen.close()


def test_the_old_goal_again_while_a_new_plan_waits_to_take_over_is_planned(model, goals):
    """Goal A is followed, goal B's plan waits for its instant, then A comes again (within a
    tracker's noise of A): B's plan takes over at its instant and A is planned next, not
    dropped as a goal the plan already reaches."""
    cfg = load_controller_config()
    gen = ReferenceGenerator(model, cfg, background=True)
    try:
        x_a = model.fkm(goals[1])
        gen.set_goal(x_a, 0.0)
        _, _, t = _answer(gen, Q_START, 0.0, period=0.0)
        first = gen.plan
        t_mid = t + 0.3 * first.duration
        q_mid = first.sample(t_mid - t)[0]
        gen.set_goal(model.fkm(goals[2]), t_mid)
        _answer(gen, q_mid, t_mid, period=0.0)
        assert gen.plan is first  # B's plan waits for its instant
        x_a2 = dq.mult(x_a, dq.dual_quaternion_from_translation_rotation(
            np.array([0.002, 0.0, 0.0]), np.array([1.0, 0.0, 0.0, 0.0])))
        assert gen.set_goal(x_a2, t_mid + 0.01)
        t_over = t_mid + BACKGROUND_LEAD + 1e-9
        gen.reference(q_mid, t_over)
        assert gen.plan is not first  # B's plan took over ...
        assert gen.planning  # ... and A is asked for at once
        _answer(gen, q_mid, t_over, period=0.0)
        gen.reference(q_mid, t_over + BACKGROUND_LEAD + 1e-9)  # A's plan takes over from B's
        np.testing.assert_allclose(gen.planned_goal, x_a2, atol=1e-12)
    finally:
        gen.close()


def test_a_robot_stopped_while_its_new_plan_is_made_starts_it_from_rest(model, goals):
    """The node sent zero (a stop) after a goal's plan was asked for from the motion of the
    plan followed, or after it came and waits to take over: the new plan starts at rest where
    the robot is, not from where the followed plan would have been."""
    cfg = load_controller_config()
    gen = ReferenceGenerator(model, cfg, background=True)
    try:
        gen.set_goal(model.fkm(goals[1]), 0.0)
        _, _, t = _answer(gen, Q_START, 0.0, period=0.0)
        for answered_first in (False, True):
            old, t0 = gen.plan, t
            t_mid = t0 + 0.3 * old.duration
            q_mid = old.sample(t_mid - t0)[0]
            gen.set_goal(model.fkm(goals[2 if answered_first else 3]), t_mid)
            gen.reference(q_mid, t_mid)  # asked for from BACKGROUND_LEAD ahead
            assert gen.planning
            if answered_first:
                _answer(gen, q_mid, t_mid, period=0.0)
                assert gen.plan is old  # waits to take over
            gen.stopped()
            _, ref, t = _answer(gen, q_mid, t_mid + 0.01, period=0.0)
            assert gen.plan is not old
            np.testing.assert_allclose(gen.plan.q_start, q_mid, atol=1e-12)
            np.testing.assert_allclose(ref.u_ref, 0.0, atol=1e-12)
            gen.reference(q_mid, t + 0.01)  # followed from there on
            t += 0.01
    finally:
        gen.close()


def test_a_goal_that_comes_while_a_plan_is_followed_is_planned_from_its_motion(model, goals):
    """Lockstep and the runners plan in the tick: a new goal half-way through a plan continues
    its reference at speed; after ``stopped()`` (the node sent zero: a goal refused) the next
    plan starts from rest where the robot is."""
    cfg = load_controller_config()
    gen = ReferenceGenerator(model, cfg)
    gen.set_goal(model.fkm(goals[0]), 0.0)
    gen.reference(Q_START, 0.0)
    first = gen.plan
    t_mid = round(0.5 * first.duration, 2)
    was = first.reference(t_mid)
    q_mid = first.sample(t_mid)[0]
    assert np.linalg.norm(was.u_ref[:2]) > 0.05
    gen.set_goal(model.fkm(goals[1]), t_mid)
    now = gen.reference(q_mid, t_mid)
    assert gen.plans == 2
    for field in ("x_ref", "twist", "u_ref"):
        np.testing.assert_allclose(getattr(now, field), getattr(was, field), atol=1e-12)
    gen.stopped()
    q_late = gen.plan.sample(1.0)[0]
    gen.set_goal(model.fkm(goals[2]), t_mid + 1.0)
    rest = gen.reference(q_late, t_mid + 1.0)
    np.testing.assert_allclose(gen.plan.q_start, q_late, atol=1e-12)
    np.testing.assert_allclose(rest.u_ref, 0.0, atol=1e-12)


def test_the_planner_worker_yields_to_the_loop(model):
    """The worker process runs below its node: ``SCHED_BATCH`` (its waking up for a job does
    not preempt the node, which took 1-3.6 ms in the send otherwise) and ``nice`` 10 more."""
    from whole_body_control.planning.worker import NICENESS

    gen = ReferenceGenerator(model, load_controller_config(), background=True)
    try:
        worker = gen._worker
        deadline = time.monotonic() + 60.0
        while not worker.ready and time.monotonic() < deadline:
            worker.poll()
            time.sleep(0.01)
        assert worker.ready
        pid = worker._process.pid
        assert os.sched_getscheduler(pid) == os.SCHED_BATCH
        assert os.getpriority(os.PRIO_PROCESS, pid) >= os.getpriority(
            os.PRIO_PROCESS, 0) + min(NICENESS, 19 - os.getpriority(os.PRIO_PROCESS, 0))
    finally:
        gen.close()


def test_a_busy_machine_stretches_a_plan_without_refusing_it(model, goals):
    """The budget counts the planner's CPU time, not the wall clock: on a machine too busy to
    give the worker time (here it is stopped, SIGSTOP, for 1.5 s while it plans) a plan that
    needs little CPU still comes and is followed, with a budget of 1 s.  (On the wall clock
    a loaded CI machine refused goals: the worker, nice 10 beside busy processes, got a few per
    cent of a core.)  Ten times the budget on the wall clock still ends it: with 0.1 s the
    stopped plan is given up."""
    import contextlib
    import signal

    cfg = load_controller_config()
    for budget, refused in ((1.0, False), (0.1, True)):
        gen = ReferenceGenerator(model, cfg, background=True, budget=budget)
        try:
            gen.set_goal(model.fkm(goals[0]), 0.0)
            _answer(gen, Q_START, 0.0)  # the worker started and warmed up
            assert gen.refused is None
            gen.set_goal(model.fkm(goals[3]), 10.0)
            gen.reference(Q_START, 10.0)  # the job is sent
            pid = gen._worker._process.pid
            os.kill(pid, signal.SIGSTOP)
            try:
                time.sleep(1.5)
                gen.reference(Q_START, 11.5)
            finally:
                with contextlib.suppress(ProcessLookupError):  # (given up: killed)
                    os.kill(pid, signal.SIGCONT)
            _answer(gen, Q_START, 11.5)
            if refused:
                assert "planning budget (0.1 s), 10 times over on the wall clock" in gen.refused
            else:
                assert gen.refused is None
                assert gen.plans == 2
        finally:
            gen.close()


def test_a_background_plan_over_its_budget_is_given_up_and_the_goal_refused(model, goals):
    """Issue 25 item 3: a plan that takes longer than the budget is abandoned (its worker
    killed and started again), the goal refused with the reason, the reference holding still;
    the next goal is planned again."""
    cfg = load_controller_config()
    gen = ReferenceGenerator(model, cfg, background=True)
    try:
        gen.set_goal(model.fkm(goals[0]), 0.0)
        _answer(gen, Q_START, 0.0)
        gen.budget = 1e-4  # no inverse kinematics is this fast
        gen.set_goal(model.fkm(goals[3]), 10.0)
        _waited, ref, _t = _answer(gen, Q_START, 10.0)
        assert gen.refused is not None
        assert "planning budget" in gen.refused
        assert gen.holding_still
        assert not ref.final
        np.testing.assert_allclose(ref.x_ref, model.fkm(Q_START), atol=1e-12)
        assert gen.plans == 1
        gen.budget = 0.0
        gen.set_goal(model.fkm(goals[4]), 20.0)
        assert gen.refused is None
        _answer(gen, Q_START, 20.0)
        assert gen.plans == 2
        assert gen.refused is None
    finally:
        gen.close()


def test_display_paths_are_the_plan_sampled(model, goals):
    """The paths a node publishes are the plan's own samples (vectorised: the same numbers)."""
    plan = plan_whole_body(model, Q_START, model.fkm(goals[1]), load_controller_config())
    step = plan.display_step
    times = np.append(np.arange(0.0, plan.duration, step), plan.duration)
    assert len(times) <= 41
    np.testing.assert_array_equal(plan.base_path(step),
                                  [plan.sample(s)[0][:3] for s in times])
    np.testing.assert_allclose(plan.end_effector_path(step),
                               [model.fkm(plan.sample(s)[0]) for s in times], atol=1e-15)


def _stretch_like():
    from whole_body_control import WholeBody, load_robot_config
    from whole_body_control.config import default_config_dir

    return WholeBody(load_robot_config(default_config_dir() / "robots" / "stretch_like.yaml"))


@pytest.mark.parametrize(("kind", "radius"), [("line", 0.0), ("circle", 0.5), ("circle", -1.0)])
def test_the_following_posture_moves_rigidly_with_the_goal_and_the_base_along_its_heading(
        kind, radius):
    """The posture the laws are pulled to while a goal moves (planning/following.py): checked
    against the goal's own motion, not the formulas that made it.  Carried along for 2 s with
    the arm still, its end effector is where the goal is then (to 1e-9), and its base point
    moves along its heading (finite differences of the carried base)."""
    from whole_body_control.planning.following import FollowingPosture

    model = _stretch_like()
    q0 = model.rest_configuration()
    motion = GoalMotion(kind, dq.mult(dq.dual_quaternion_from_translation_rotation(
        np.array([0.3, 0.0, 0.0]), np.array([1.0, 0, 0, 0])), model.fkm(q0)), 0.15, 0.4,
        radius or 0.5)
    posture = FollowingPosture(model)
    refs = [posture.attach(motion.reference(k * 0.01), q0, k * 0.01) for k in range(400)]
    ref = refs[-1]
    q, u = ref.q_ref, ref.u_ref
    t = 399 * 0.01
    assert np.all(q[3:] >= model.q_min)
    assert np.all(q[3:] <= model.q_max)
    assert dq.error_norm(dq.pose_error(model.fkm(q), motion.pose(t))) < 1e-9
    np.testing.assert_array_equal(u[2:], 0.0)  # the arm still
    # The base a little later: the arm as it is, the base where the goal's motion carries the
    # whole robot (the rigid transform from the goal's pose now to its pose then).
    h = 1e-4
    base_now = dq.dual_quaternion_from_translation_rotation(np.array([q[0], q[1], 0.0]),
                                                            np.array([1.0, 0, 0, 0]))

    def base_at(s: float) -> np.ndarray:
        carry = dq.mult(motion.pose(s), dq.conj(motion.pose(t)))
        return dq.translation(dq.mult(carry, base_now))[:2]

    velocity = (base_at(t + h) - base_at(t - h)) / (2 * h)
    heading = np.array([math.cos(q[2]), math.sin(q[2])])
    sideways = np.array([-heading[1], heading[0]])
    assert abs(velocity @ sideways) < 1e-6, velocity
    assert velocity @ heading == pytest.approx(u[0], abs=1e-6)
    assert u[1] == pytest.approx(0.0 if kind == "line" else 0.15 / radius, abs=1e-9)
    # Fixed goals and a goal climbing (not a planar motion) are left as they are.
    assert posture.attach(Reference(model.fkm(q0)), q0, 0.0).q_ref is None
    up = Reference(model.fkm(q0), np.array([0, 0, 0, 0, 0, 0, 0, 0.1]))
    assert FollowingPosture(model).attach(up, q0, 0.0).q_ref is None


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_a_stretch_like_robot_tracks_a_line_without_its_heading_drifting(law):
    """Issue 22: the Stretch-like robot's arm reaches sideways.  Tracking a line at 0.15 m/s, the
    nonlinear law's minimum-norm redundancy let its heading drift until the telescoping arm met
    its 0.5 m limit (0.9 from 15 s on); pulled to the rigid-following posture it stays below
    1e-3, and the telescoping arm near where it started."""
    model = _stretch_like()
    q0 = model.rest_configuration()
    start = dq.mult(dq.dual_quaternion_from_translation_rotation(np.array([0.3, 0.0, 0.0]),
                                                                 np.array([1.0, 0, 0, 0])),
                    model.fkm(q0))
    motion = GoalMotion("line", start, 0.15)
    cfg = load_controller_config().replace(law=law)
    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, q0),
                           [Phase(motion.reference, stop=None, max_time=30.0)])
    e = np.asarray(traj.error_norm)
    assert e[1500:].max() < 1e-3, f"largest error from 15 s on: {e[1500:].max():.2e}"
    arm = np.asarray(traj.q)[:, 4]
    assert np.abs(arm - q0[4]).max() < 0.1, (arm.min(), arm.max())

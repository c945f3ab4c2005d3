"""Chapter 5 reproduced in pure simulation: comparison (5.2.2), gains (5.2.1), clamping (5.2.3.1).

The numbers these tests check are printed by ``simulate`` and quoted in docs/results.md.
"""

from __future__ import annotations

import numpy as np
import pytest

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.scenarios import load_scenario, run_scenario

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def comparison():
    results = run_scenario(load_scenario("thesis_comparison.yaml"))
    return {r.name: r for r in results}


@pytest.fixture(scope="module")
def gains():
    return {r.name: r.metrics for r in run_scenario(load_scenario("thesis_gains.yaml"))}


@pytest.fixture(scope="module")
def clamping():
    scenario = load_scenario("thesis_clamping.yaml")
    return scenario, {r.name: r for r in run_scenario(scenario)}


def test_both_laws_converge_without_exceeding_limits(comparison):
    for r in comparison.values():
        assert r.metrics["converged"] == 1.0, r.name
        assert r.metrics["final_error"] < 1e-4
        assert r.metrics["limit_excess"] <= 1e-9
        assert np.all(np.isfinite(np.asarray(r.trajectory.u_f)))


def test_nonlinear_needs_less_effort_and_starts_gently(comparison):
    n, lin = comparison["nonlinear"].metrics, comparison["linear"].metrics
    # Measured 0.77 (thesis 0.53); docs/results.md derives why the linearised loops give
    # sqrt(kp_bar / (4 kv K)) = 0.77 for the thesis's gains.
    assert n["effort"] < 0.8 * lin["effort"]
    assert n["peak_command_first_second"] < 0.5 * lin["peak_command_first_second"]
    assert n["smoothness"] < lin["smoothness"]
    # The linear law jumps at t = 0, the nonlinear one starts from rest.
    u_n = np.linalg.norm(np.asarray(comparison["nonlinear"].trajectory.u_f[0]))
    u_l = np.linalg.norm(np.asarray(comparison["linear"].trajectory.u_f[0]))
    assert u_n < 0.05 * u_l


def test_similar_convergence_to_the_real_robot_criterion(comparison):
    """Ticks to ||1 - x~|| < 0.04 (the thesis's real-robot stop) within 25 % of each other."""
    n = comparison["nonlinear"].metrics["ticks_to_real_criterion"]
    lin = comparison["linear"].metrics["ticks_to_real_criterion"]
    assert abs(n - lin) <= 0.25 * lin, (n, lin)


def test_gain_trends_of_figs_5_2_and_5_3(gains):
    kv = [gains[f"kv{k}_kp0.6"] for k in (1, 2, 3)]
    kp = [gains[f"kv2_kp{k}"] for k in ("0.6", "1.4", "2")]
    # Higher kv: less overshoot, slower.
    assert kv[0]["overshoot"] > kv[1]["overshoot"] > kv[2]["overshoot"]
    t = [m["ticks_to_real_criterion"] for m in kv]
    assert t[0] < t[1] < t[2]
    # Higher kp_bar: faster, more abrupt (peak command, smoothness) and more overshoot.
    t = [m["ticks_to_real_criterion"] for m in kp]
    assert t[0] > t[1] > t[2]
    assert kp[0]["peak_command_first_second"] < kp[1]["peak_command_first_second"] \
        < kp[2]["peak_command_first_second"]
    assert kp[0]["smoothness"] < kp[1]["smoothness"] < kp[2]["smoothness"]
    assert kp[0]["overshoot"] < kp[1]["overshoot"] < kp[2]["overshoot"]


def constrained_nearest(model, q, x_goal, q_min, q_max, iterations=3000):
    """An independent reference: projected gradient descent on ||vec8(1 - x~)||^2 over the arm
    joints within their limits, from ``q``; returns the error norm it reaches."""

    def f(arm):
        qq = np.concatenate((q[:3], arm))
        return dq.error_norm(dq.pose_error(model.fkm(qq), x_goal)) ** 2

    arm = q[3:].copy()
    step = 0.5
    cost = f(arm)
    for _ in range(iterations):
        g = np.array([(f(arm + 1e-7 * e) - f(arm - 1e-7 * e)) / 2e-7 for e in np.eye(arm.size)])
        trial = np.clip(arm - step * g, q_min, q_max)
        c = f(trial)
        if c < cost:
            arm, cost, step = trial, c, step * 1.2
        else:
            step *= 0.5
            if step < 1e-12:
                break
    return np.sqrt(cost)


def test_clamping_keeps_limits_and_settles_at_the_constrained_nearest_pose(clamping):
    scenario, runs = clamping
    model = scenario.model()
    for name, r in runs.items():
        q = np.asarray(r.trajectory.q)
        # The limits as the thesis gives them (5.2.3.1): +-pi/2 on every joint.
        np.testing.assert_allclose(model.q_max, np.pi / 2)
        np.testing.assert_allclose(model.q_min, -np.pi / 2)
        # The plant clips positions at the limits, so the positions cannot show a violation: the
        # commands do.  Wherever a joint is at a limit, its command never points further out.
        q_arm, u_arm = q[:, 3:], np.asarray(r.trajectory.u_f)[:, 2:]
        at_max, at_min = q_arm >= model.q_max - 1e-9, q_arm <= model.q_min + 1e-9
        assert at_max.any() or at_min.any(), f"{name}: no joint reached a limit"
        assert u_arm[at_max].max(initial=0.0) <= 1e-12, name
        assert u_arm[at_min].min(initial=0.0) >= -1e-12, name
        assert np.all(q_arm <= model.q_max + 1e-12)
        assert np.all(q_arm >= model.q_min - 1e-12)
        np.testing.assert_allclose(q[:, :3], 0.0, atol=0)  # the base stays put
        phase = np.asarray(r.trajectory.phase)
        end_first = int(np.nonzero(phase == 0)[0][-1])
        residual = r.trajectory.error_norm[end_first]
        assert residual > 0.01, "the first goal must be infeasible within the limits"
        best = constrained_nearest(model, q[end_first], scenario.phases[0].goal, model.q_min,
                                   model.q_max)
        # Settled where the least-squares distance is within 2 % of the constrained minimum.
        assert residual <= 1.02 * best, (name, residual, best)


def test_modified_clamping_gets_back_while_the_original_stays_blocked(clamping):
    _scenario, runs = clamping
    modified, original = runs["modified"], runs["original"]
    assert modified.trajectory.phase_converged[1] is not None
    assert modified.metrics["final_error"] < 1e-4
    assert original.trajectory.phase_converged[1] is None
    assert original.metrics["final_error"] > 1e-2
    # The original's blocked joints never move again once blocked.
    clamped = np.asarray(original.trajectory.clamped)
    q = np.asarray(original.trajectory.q)
    for j in range(clamped.shape[1]):
        hits = np.nonzero(clamped[:, j])[0]
        if len(hits):
            assert np.ptp(q[hits[0]:, 3 + j]) < 1e-9
            assert clamped[hits[0]:, j].all()


def test_real_robot_limits_hold_with_the_clamping_and_break_without(tmp_path):
    """Thesis 5.2.3.2 on the whole body: the controller has the real robot's limits, the robot
    the servos' wider range.  With the modified clamping (and its look-ahead) no joint leaves
    the real limits and the goal is reached; without it joints 2 and 3 leave them.  The QP
    solve keeps them too, with commands a tenth as abrupt."""
    from whole_body_control.config import load_robot_config

    scenario = load_scenario("thesis_real_limits.yaml")
    real = load_robot_config(scenario.path.parent.parent / "robot_thesis_real_limits.yaml")
    q_min, q_max = np.array(real.arm.joint_position_min), np.array(real.arm.joint_position_max)
    # The limits as the thesis prints them.
    np.testing.assert_allclose(q_max, [np.pi, -3 * np.pi / 8, np.pi / 2, np.pi / 2,
                                       3 * np.pi / 4])
    np.testing.assert_allclose(q_min, [-np.pi, -3 * np.pi / 4, np.pi / 4, -np.pi / 2,
                                       -np.pi / 2])
    assert np.all(scenario.start[3:] >= q_min)
    assert np.all(scenario.start[3:] <= q_max)
    assert scenario.robot.arm.joint_position_max[1] > q_max[1]  # the hardware allows more
    runs = {r.name: r for r in run_scenario(scenario)}
    for r in runs.values():
        assert r.metrics["converged"] == 1.0, r.name
        assert r.metrics["final_error"] < 1e-4, r.name
    beyond = {name: np.maximum(np.asarray(r.trajectory.q)[:, 3:] - q_max,
                               q_min - np.asarray(r.trajectory.q)[:, 3:]).max(axis=0)
              for name, r in runs.items()}
    assert np.all(beyond["with_clamping"] <= 1e-9), beyond["with_clamping"]
    # Issue 23: the limits as the QP's inequalities hold them as well, without clamping's jumps
    # (934 rad/s^2 at its peak, thesis 5.2.3.2, against 32 measured for the QP).
    assert np.all(beyond["with_qp"] <= 1e-9), beyond["with_qp"]
    assert (runs["with_qp"].metrics["peak_acceleration"]
            < 0.1 * runs["with_clamping"].metrics["peak_acceleration"])
    assert beyond["without_clamping"][1] > 0.5
    assert beyond["without_clamping"][2] > 0.5
    # the metric the tables show is measured against the controller's (real) limits
    assert runs["with_clamping"].metrics["limit_excess"] <= 1e-9
    assert runs["without_clamping"].metrics["limit_excess"] == pytest.approx(
        beyond["without_clamping"].max())

"""Properties of the control laws, the solver, clamping and saturation."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import Q_START, random_pose, random_pure
from oracle import gamma, remap, wheel_matrix

from whole_body_control.config import CLAMPING_MODES, ControllerConfig, load_controller_config
from whole_body_control.control import LinearController, NonlinearController, Reference
from whole_body_control.control.limits import blocked_joints_t, saturation_scale_t
from whole_body_control.control.nonlinear import adaptive_kp_terms
from whole_body_control.control.solver import damped_pinv_solve_t, input_limits
from whole_body_control.model import dual_quaternion as dq


def flow_rate_of_log(log, x_err, twist, h=1e-6):
    """d/dt log(x~) along dx~/dt = 1/2 x~ xi~, by central differences on the exact flow."""
    step = dq.dq_exp_body(0.5 * h * twist)  # exp of a body twist for a short time
    back = dq.dq_exp_body(-0.5 * h * twist)
    return (log(dq.mult(x_err, step)) - log(dq.mult(x_err, back))) / (2 * h)


@pytest.mark.parametrize(("error_log", "log"), [("spatial", dq.dq_log), ("body", dq.dq_log_body)])
def test_adaptive_gain_terms_match_finite_differences(rng, error_log, log):
    for _ in range(100):
        x_err = dq.shortest(random_pose(rng, 0.5))
        twist = random_pure(rng)
        L = log(x_err)
        rate = flow_rate_of_log(log, x_err, twist)
        A1_fd = L[1:4] @ rate[1:4] + L[5:8] @ rate[5:8]
        A1, A2 = adaptive_kp_terms(L, twist, x_err, error_log)
        assert A1 == pytest.approx(A1_fd, rel=1e-5, abs=1e-8)
        assert A2 == pytest.approx(L[1:4] @ twist[1:4] + L[5:8] @ twist[5:8], rel=1e-12)


def test_body_log_makes_the_adaptive_gain_half_kp_bar(model, rng):
    cfg = load_controller_config().replace(error_log="body")
    law = NonlinearController(model, cfg)
    for _ in range(20):
        x_err = dq.shortest(random_pose(rng, 0.5))
        kp = law.gain(dq.dq_log_body(x_err), random_pure(rng), x_err)
        assert kp == pytest.approx(0.5 * cfg.kp_bar)


def test_adaptive_gain_is_bounded_and_kp_bar_where_a2_vanishes(model, rng):
    cfg = load_controller_config().replace(error_log="spatial", kp_min_ratio=0.1, kp_max_ratio=3)
    law = NonlinearController(model, cfg)
    for _ in range(200):
        x_err = dq.shortest(random_pose(rng, 1.0))
        kp = law.gain(dq.dq_log(x_err), random_pure(rng), x_err)
        assert 0.1 * cfg.kp_bar <= kp <= 3 * cfg.kp_bar
    assert law.gain(dq.dq_log(x_err), np.zeros(8), x_err) == cfg.kp_bar  # (4.44)


def damped_pinv_solve(A, b, damping, singular_region, secondary=None):
    z = np.zeros(A.shape[1]) if secondary is None else np.asarray(secondary, dtype=float)
    return damped_pinv_solve_t(np.ascontiguousarray(A, dtype=float),
                               np.ascontiguousarray(b, dtype=float), damping, singular_region,
                               z, secondary is not None)


def blocked_joints(q, u, q_min, q_max, mode, tol):
    return blocked_joints_t(q, u, q_min, q_max, CLAMPING_MODES.index(mode), tol)


def test_damped_solve_is_exact_away_from_singularities_and_bounded_at_them(rng):
    A = rng.normal(size=(8, 7))
    b = A @ rng.normal(size=7)
    u, sigma = damped_pinv_solve(A, b, 0.02, 0.02)
    assert sigma > 0.02
    np.testing.assert_allclose(A @ u, b, atol=1e-10)
    # A rank-deficient task: the damped solution stays bounded (1 / (2 lambda) at worst).
    S = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 1e-9, 0, 0])[:, :7]
    u, sigma = damped_pinv_solve(S, np.ones(8), 0.02, 0.02)
    assert sigma < 1e-8
    assert np.abs(u).max() <= 1.0 / (2 * 0.02) + 1e-9


def test_null_space_motion_does_not_disturb_the_task(rng):
    A = rng.normal(size=(8, 7))
    A[6:] = 0.0  # rank 6, like J_wb
    b = A @ rng.normal(size=7)
    u0, _ = damped_pinv_solve(A, b, 0.02, 0.02)
    u1, _ = damped_pinv_solve(A, b, 0.02, 0.02, secondary=rng.normal(size=7))
    np.testing.assert_allclose(A @ u1, A @ u0, atol=1e-10)
    assert np.abs(u1 - u0).max() > 1e-3


def test_modified_clamping_unblocks_a_joint_pulled_back():
    q_min, q_max = -np.ones(3), np.ones(3)
    q = np.array([1.0, -1.0, 0.0])
    pushing_out = np.array([0.5, -0.5, 0.5])
    pulling_in = -pushing_out
    np.testing.assert_array_equal(blocked_joints(q, pushing_out, q_min, q_max, "modified", 1e-9),
                                  [True, True, False])
    np.testing.assert_array_equal(blocked_joints(q, pulling_in, q_min, q_max, "modified", 1e-9),
                                  [False, False, False])
    # (2.3): blocked whatever the command.
    np.testing.assert_array_equal(blocked_joints(q, pulling_in, q_min, q_max, "original", 1e-9),
                                  [True, True, False])
    assert not any(blocked_joints(q, pushing_out, q_min, q_max, "none", 1e-9))


def test_saturation_scale_keeps_the_direction():
    u = np.array([20.0, 10.0, 1.0, -4.0])
    u_max = np.array([13.9, 13.9, 3.0, 3.0])
    s = saturation_scale_t(u, u_max)
    assert np.all(np.abs(s * u) <= u_max + 1e-12)
    assert np.isclose(np.max(np.abs(s * u) / u_max), 1.0)
    assert saturation_scale_t(0.5 * u_max, u_max) == 1.0


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_at_the_goal_at_rest_the_command_is_zero(model, law):
    cfg = load_controller_config().replace(law=law)
    ctrl = NonlinearController(model, cfg) if law == "nonlinear" else LinearController(model, cfg)
    res = ctrl.step(Q_START, Reference(model.fkm(Q_START)))
    assert res.error_norm < 1e-12
    np.testing.assert_allclose(res.u_f, 0.0, atol=1e-12)


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
@pytest.mark.parametrize("mapping", ["thesis_remap", "nonholonomic_jacobian"])
def test_commands_respect_the_speed_limits_and_goal_sign_does_not_matter(model, rng, law,
                                                                          mapping):
    cfg = load_controller_config().replace(law=law, base_mapping=mapping)
    make = NonlinearController if law == "nonlinear" else LinearController
    limits = np.concatenate((np.full(2, model.config.base.wheel_speed_max),
                             model.joint_velocity_max))
    for _ in range(20):
        goal = random_pose(rng, 2.0)
        a, b = make(model, cfg), make(model, cfg)
        for _ in range(5):
            ra = a.step(Q_START, Reference(goal))
            rb = b.step(Q_START, Reference(-goal))
            assert np.all(np.isfinite(ra.u_f))
            assert np.all(np.abs(ra.u_f) <= limits * (1 + 1e-12))
            np.testing.assert_allclose(ra.u_f, rb.u_f, atol=1e-12)


@pytest.mark.parametrize("mapping", ["nonholonomic_jacobian", "thesis_remap"])
def test_nonholonomic_jacobian_commands_what_the_base_can_do(model, rng, mapping):
    """With the nonholonomic Jacobian the holonomic rates the law commands satisfy the rolling
    constraint (4.20), no sideways motion, and are what the robot does when its wheels turn as
    sent; the thesis's remap commands holonomic rates the base cannot follow and fixes them
    afterwards (4.26)."""
    from whole_body_control.sim.plant import KinematicPlant

    cfg = ControllerConfig(base_mapping=mapping, limit_acceleration=False)
    law = NonlinearController(model, cfg)
    q = Q_START.copy()
    q[2] = 0.7
    sideways, off = [], []
    for _ in range(20):
        goal = random_pose(rng, 1.0)
        law.reset()
        for _ in range(3):
            res = law.step(q, Reference(goal))
        phi = q[2]
        sideways.append(abs(-np.sin(phi) * res.q_dot[0] + np.cos(phi) * res.q_dot[1]))
        plant = KinematicPlant(model, q)
        dt = 1e-7
        plant.step(res.u_f, dt)
        off.append(np.max(np.abs((plant.q - q) / dt - res.q_dot)))
    if mapping == "nonholonomic_jacobian":
        assert max(sideways) < 1e-12
        assert max(off) < 1e-5
    else:
        assert max(sideways) > 1e-3
        assert max(off) > 1e-3


def test_tracking_feedforward_reduces_the_lag_behind_a_moving_goal(model):
    """A goal gliding at 3 cm/s: with xi_d and its rate (4.14) the lag is far smaller."""
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import Phase, run_closed_loop

    x0 = model.fkm(Q_START)
    v = np.array([0.03, 0.01, 0.0])
    # Body twist of a goal translating at v in the world: xi^b = Ad(x*) (eps v) for pure motion.
    world_twist = np.array([0, 0, 0, 0, 0, *v])

    def goal(t):
        x = dq.dual_quaternion_from_translation_rotation(dq.translation(x0) + v * t, x0[:4])
        return Reference(x, twist=dq.ad(dq.conj(x), world_twist))

    lags = {}
    for mapping in ("nonholonomic_jacobian", "thesis_remap"):
        for feedforward in (True, False):
            cfg = load_controller_config().replace(tracking_feedforward=feedforward,
                                                   base_mapping=mapping)
            traj = run_closed_loop(NonlinearController(model, cfg),
                                   KinematicPlant(model, Q_START),
                                   [Phase(goal, stop=None, max_time=20.0)])
            lags[mapping, feedforward] = float(np.mean(traj.error_norm[-200:]))
    # Measured: 2e-4 vs 7e-2 with the exact nonholonomic Jacobian; the look-ahead remap only
    # approximates the twist it is given, so it lags more (1.6e-2 vs 6.9e-2).
    assert lags["nonholonomic_jacobian", True] < 1e-3
    assert lags["nonholonomic_jacobian", True] < 0.1 * lags["nonholonomic_jacobian", False]
    assert lags["thesis_remap", True] < 0.5 * lags["thesis_remap", False]


@pytest.mark.parametrize("option", [{"base_weight": 3.0}, {"lookahead_weighting": True},
                                    {"joint_centering_gain": 1.0}])
def test_redundancy_options_change_the_split_but_not_the_task(model, rng, option):
    """Weights and the null-space pull choose among solutions with the same end-effector twist."""
    base = ControllerConfig(law="linear", base_mapping="nonholonomic_jacobian", damping=0.0,
                            limit_acceleration=False)
    q = Q_START + np.array([0, 0, 0, 0.3, 0.2, 0.1, -0.2, 0.1])
    goal = Reference(random_pose(rng, 0.3))
    a = LinearController(model, base).step(q, goal)
    b = LinearController(model, base.replace(**option)).step(q, goal)
    J = model.pose_jacobian(q)
    np.testing.assert_allclose(J @ a.q_dot, J @ b.q_dot, atol=1e-9)
    assert np.abs(a.u_f - b.u_f).max() > 1e-4


def svd_damped_pinv(A, b, damping, region):
    """Independent oracle: the damped pseudoinverse from numpy's SVD, as (4.19) states it."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    sigma = s[min(6, s.size) - 1]
    lam2 = damping**2 * (1 - (sigma / region) ** 2) if sigma < region else 0.0
    inv = np.where(s > 1e-7, s / (s * s + lam2), 0.0)
    return Vt.T @ (inv * (U.T @ b)), sigma


@pytest.mark.parametrize("shape", [(6, 8), (6, 5), (8, 8), (6, 6)])
def test_gram_solver_matches_the_svd_oracle(rng, shape):
    for scale in (1.0, 0.03, 0.01, 0.001):  # outside, at the edge of, and inside the region
        A = rng.normal(size=shape)
        U, s, Vt = np.linalg.svd(A, full_matrices=False)
        s[min(6, s.size) - 1] *= scale
        A = (U * s) @ Vt
        b = rng.normal(size=shape[0])
        u, sigma = damped_pinv_solve(A, b, 0.02, 0.02)
        u_ref, sigma_ref = svd_damped_pinv(A, b, 0.02, 0.02)
        # Squaring: sigma from the Gram matrix is good to ~eps sigma_max^2 / sigma.
        assert sigma == pytest.approx(sigma_ref, abs=1e-10)
        np.testing.assert_allclose(u, u_ref, atol=1e-8 * max(1.0, np.abs(u_ref).max()))


@pytest.mark.parametrize("mapping", ["thesis_remap", "nonholonomic_jacobian"])
@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_six_row_task_equals_the_eight_row_task_of_the_thesis(model, rng, law, mapping):
    """The laws solve (4.19) / (4.46) in tangent coordinates; the 8-row vec8 system solved by SVD
    must give the same command (the rows span the same space, with the same metric): remapped
    by (4.26), or solved for the base's body speeds through G = blkdiag(Gamma, I) (4.21)."""
    # One tick's solve, not the acceleration limit (tested on its own below).
    cfg = load_controller_config().replace(law=law, clamping="none", damping=0.0,
                                           limit_acceleration=False, base_mapping=mapping)
    for _ in range(10):
        q = Q_START + rng.normal(scale=0.3, size=Q_START.shape)
        x_d = model.fkm(q + rng.normal(scale=0.3, size=q.shape))
        ctrl = NonlinearController(model, cfg) if law == "nonlinear" else LinearController(
            model, cfg)
        q_dot_prev = rng.normal(scale=0.1, size=q.shape)
        if law == "nonlinear":
            ctrl._q_dot_prev = q_dot_prev.copy()
        res = ctrl.step(q, Reference(x_d))
        J = model.pose_jacobian(q)
        x = model.fkm(q)
        if law == "nonlinear":
            # (4.17)-(4.19) in vec8, spelled out from the thesis
            xi = 2 * dq.mult(dq.conj(x), J @ q_dot_prev)
            x_err = dq.pose_error(x, x_d)
            # (4.39) with the body-frame log: A1 = A2 / 2 (checked against finite differences by
            # test_adaptive_gain_terms_match_finite_differences), so kp = kp_bar / 2.
            U = -0.5 * cfg.kp_bar * dq.dq_log_body(x_err) - cfg.kv * xi
            A, b = J, 0.5 * dq.mult(x, cfg.period * U + xi)
        else:
            err = dq.mult(dq.conj(x), x_d)
            xd = -x_d if err[0] < 0 else x_d
            err = dq.mult(dq.conj(x), xd)
            A, b = dq.haminus8(xd) @ dq.C8 @ J, cfg.linear_gain * (dq.IDENTITY - err)
        if mapping == "thesis_remap":
            u_ref, _ = svd_damped_pinv(A, b, 0.0, cfg.singular_region)
            wheels = remap(model.base, float(q[2])) @ u_ref[:3]
        else:
            G = np.zeros((q.size, q.size - 1))
            G[:3, :2] = gamma(float(q[2]))
            G[3:, 2:] = np.eye(q.size - 3)
            u_ref, _ = svd_damped_pinv(A @ G, b, 0.0, cfg.singular_region)
            wheels = wheel_matrix(model.base) @ u_ref[:2]
            u_ref = np.concatenate(([0.0], u_ref))  # the arm's rates from index 3, as above
        u_f_ref = np.concatenate((wheels, u_ref[3:]))
        u_f_ref *= saturation_scale_t(u_f_ref, input_limits(model)[0])
        np.testing.assert_allclose(res.u_f, u_f_ref, atol=1e-9)

"""FK and pose Jacobians against central finite differences and against DQ Robotics."""

from __future__ import annotations

import numpy as np
import pytest
from dqrobotics import DQ, haminus8, hamiplus8
from dqrobotics.robot_modeling import DQ_HolonomicBase, DQ_SerialManipulatorDH
from dqrobotics.robots import Ax18ManipulatorRobot
from oracle import base_pose_jacobian, gamma, remap

from whole_body_control.config import load_robot_config
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq

N = 50


def random_q(rng, model):
    return np.concatenate((rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1),
                           rng.uniform(model.q_min, model.q_max)))


def central_difference(f, q, h=1e-6):
    return np.column_stack([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(q.size)])


def test_default_robot_is_the_dq_robotics_ax18(model):
    ref = Ax18ManipulatorRobot.kinematics()
    np.testing.assert_allclose(model.arm.theta, ref.get_thetas(), atol=1e-15)
    np.testing.assert_allclose(model.arm.d, ref.get_ds(), atol=1e-15)
    np.testing.assert_allclose(model.arm.a, ref.get_as(), atol=1e-15)
    np.testing.assert_allclose(model.arm.alpha, ref.get_alphas(), atol=1e-15)


def test_arm_fkm_matches_dq_robotics(model, rng):
    ref = Ax18ManipulatorRobot.kinematics()
    for _ in range(N):
        q = rng.uniform(model.q_min, model.q_max)
        x = model.arm.fkm(q)
        x_ref = ref.fkm(q).vec8()
        sign = 1.0 if x @ x_ref > 0 else -1.0
        assert np.max(np.abs(x - sign * x_ref)) < 1e-9


def test_whole_body_matches_dq_robotics_composition(model, rng):
    """x_wb = x_h x_mount x_arm and (4.7), rebuilt from DQ Robotics' base and arm."""
    base = DQ_HolonomicBase()
    arm = Ax18ManipulatorRobot.kinematics()
    mount = DQ(model.x_b_m)
    for _ in range(N):
        q = random_q(rng, model)
        x_h, x_m = base.fkm(q[:3]), mount * arm.fkm(q[3:])
        x_ref = (x_h * x_m).vec8()
        J_ref = np.hstack((haminus8(x_m) @ base.pose_jacobian(q[:3]),
                           hamiplus8(x_h * mount) @ arm.pose_jacobian(q[3:])))
        x, J = model.fkm(q), model.pose_jacobian(q)
        sign = 1.0 if x @ x_ref > 0 else -1.0
        assert np.max(np.abs(x - sign * x_ref)) < 1e-9
        assert np.max(np.abs(J - sign * J_ref)) < 1e-9
        np.testing.assert_allclose(model.state(q).x, x, atol=1e-15)


def test_jacobians_match_central_finite_differences(model, rng):
    for _ in range(N):
        q = random_q(rng, model)
        J_fd = central_difference(model.fkm, q)
        assert np.max(np.abs(model.pose_jacobian(q) - J_fd)) < 1e-9
        J_base_fd = central_difference(model.base.fkm, q[:3])
        assert np.max(np.abs(base_pose_jacobian(q[:3]) - J_base_fd)) < 1e-9


def test_any_dh_arm_works(rng):
    """A 3-DOF arm with a tool offset: the model is not tied to the default 5-DOF arm."""
    import dataclasses

    cfg = load_robot_config()
    arm = dataclasses.replace(
        cfg.arm, joint_names=("a", "b", "c"), dh_theta=(0.1, -0.2, 0.3), dh_d=(0.2, 0.0, 0.05),
        dh_a=(0.1, 0.3, 0.2), dh_alpha=(np.pi / 2, 0.0, -np.pi / 3),
        joint_position_min=(-2.0,) * 3, joint_position_max=(2.0,) * 3,
        joint_velocity_max=(1.0,) * 3, joint_acceleration_max=(5.0,) * 3)
    cfg = dataclasses.replace(cfg, arm=arm, effector_translation=(0.0, 0.0, 0.05))
    model = WholeBody(cfg)
    ref = DQ_SerialManipulatorDH(np.array([arm.dh_theta, arm.dh_d, arm.dh_a, arm.dh_alpha,
                                           [0.0, 0.0, 0.0]]))
    for _ in range(N):
        q = random_q(rng, model)
        assert model.pose_jacobian(q).shape == (8, 6)
        assert np.max(np.abs(model.pose_jacobian(q) - central_difference(model.fkm, q))) < 1e-9
        x_arm = model.arm.fkm(q[3:])
        x_ref = ref.fkm(q[3:]).vec8()
        assert min(np.abs(x_arm - x_ref).max(), np.abs(x_arm + x_ref).max()) < 1e-9


def test_configuration_is_validated(model):
    with pytest.raises(ValueError, match=r"shape \(8,\), got \(7,\)"):
        model.check_q(np.zeros(7))
    with pytest.raises(ValueError, match="non-finite"):
        model.check_q(np.full(8, np.nan))


def test_unicycle_mapping_is_consistent(model):
    """Wheel speeds -> (v, w) -> holonomic rates agree with the remap F on feasible motions."""
    base = model.base
    for phi in np.linspace(-3, 3, 7):
        v, w = 0.3, -0.4
        wheels = base.wheel_speeds(v, w)
        np.testing.assert_allclose(base.body_speeds(*wheels), [v, w], atol=1e-12)
        q_dot = gamma(phi) @ np.array([v, w])
        # A feasible holonomic motion is remapped to the wheel speeds that produce it (4.26).
        np.testing.assert_allclose(base.wheel_speeds(*base.remap_body_speeds(phi, *q_dot)),
                                   wheels, atol=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(20):
        # Any holonomic rates: the look-ahead point moves as asked, (4.26) as printed.
        phi, q_dot = rng.uniform(-np.pi, np.pi), rng.normal(size=3)
        np.testing.assert_allclose(base.wheel_speeds(*base.remap_body_speeds(phi, *q_dot)),
                                   remap(base, phi) @ q_dot, atol=1e-12)
    assert dq.is_unit(model.fkm(np.zeros(8)))


def test_the_angle_wrap_is_ieee_remainder_to_the_bit(rng):
    """One angle wrap for the planner, the solver and the goal sets: math.remainder's value,
    compiled (numba has no remainder), ties to the even multiple included."""
    import math

    from whole_body_control.model.base import wrap_angle

    ties = [k * math.pi for k in range(-7, 8)]
    for a in [*rng.uniform(-40.0, 40.0, 20000), *rng.uniform(-1e5, 1e5, 2000), *ties, -0.0]:
        assert wrap_angle(a) == math.remainder(a, math.tau), a

"""Algebra identities of whole_body_control.model.dual_quaternion on seeded random samples
(3.1-3.16), cross-checked against DQ Robotics where it is not defective."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import random_pose, random_pure
from dqrobotics import DQ
from dqrobotics import cross as dqr_cross
from dqrobotics import dot as dqr_dot
from dqrobotics import exp as dqr_exp
from dqrobotics import haminus8 as dqr_haminus8
from dqrobotics import hamiplus8 as dqr_hamiplus8
from dqrobotics import log as dqr_log

from whole_body_control.model import dual_quaternion as dq

N = 200


def test_product_matches_dq_robotics(rng):
    for _ in range(N):
        a, b = rng.normal(size=8), rng.normal(size=8)
        np.testing.assert_allclose(dq.mult(a, b), (DQ(a) * DQ(b)).vec8(), atol=1e-12)


def test_hamilton_operators_reproduce_the_product(rng):
    for _ in range(N):
        a, b = rng.normal(size=8), rng.normal(size=8)
        np.testing.assert_allclose(dq.hamiplus8(a) @ b, dq.mult(a, b), atol=1e-12)
        np.testing.assert_allclose(dq.haminus8(b) @ a, dq.mult(a, b), atol=1e-12)
        np.testing.assert_allclose(dq.hamiplus8(a), dqr_hamiplus8(DQ(a)), atol=1e-12)
        np.testing.assert_allclose(dq.haminus8(a), dqr_haminus8(DQ(a)), atol=1e-12)


def test_unit_dual_quaternions_have_unit_norm_and_inverse_conjugate(rng):
    for _ in range(N):
        x = random_pose(rng)
        assert dq.is_unit(x, 1e-12)
        np.testing.assert_allclose(dq.norm(x), dq.IDENTITY, atol=1e-12)
        np.testing.assert_allclose(dq.mult(x, dq.conj(x)), dq.IDENTITY, atol=1e-12)
        np.testing.assert_allclose(dq.C8 @ x, dq.conj(x), atol=0)


def test_normalize_projects_onto_unit_dual_quaternions(rng):
    for _ in range(N):
        y = dq.normalize(rng.normal(size=8))
        assert dq.is_unit(y, 1e-12)
        x = random_pose(rng)
        np.testing.assert_allclose(dq.normalize(3.0 * x), x, atol=1e-12)


def test_exp_inverts_log_and_log_matches_dq_robotics(rng):
    for _ in range(N):
        x = dq.shortest(random_pose(rng))
        np.testing.assert_allclose(dq.dq_exp(dq.dq_log(x)), x, atol=1e-12)
        np.testing.assert_allclose(dq.dq_exp_body(dq.dq_log_body(x)), x, atol=1e-12)
        # DQ Robotics takes the long way for negative real parts; compare on the short side.
        np.testing.assert_allclose(dq.dq_log(x), dqr_log(DQ(x)).vec8(), atol=1e-12)
        y = dq.dq_log(x)
        np.testing.assert_allclose(dq.dq_exp(y), dqr_exp(DQ(y)).vec8(), atol=1e-12)


def test_log_is_finite_and_accurate_at_and_near_identity():
    np.testing.assert_array_equal(dq.dq_log(dq.IDENTITY), np.zeros(8))
    np.testing.assert_array_equal(dq.dq_exp(np.zeros(8)), dq.IDENTITY)
    for angle in (1e-3, 1e-6, 1e-9, 1e-12, 1e-15):
        x = dq.dual_quaternion_from_translation_rotation(
            np.array([angle, 0.0, 0.0]), dq.rotation_quaternion(angle, np.array([0, 0, 1.0])))
        y = dq.dq_log(x)
        assert np.all(np.isfinite(y))
        np.testing.assert_allclose(y[3], 0.5 * angle, rtol=1e-9)
        np.testing.assert_allclose(y[5], 0.5 * angle, rtol=1e-9)
        np.testing.assert_allclose(dq.dq_exp(y), x, atol=1e-15)


def test_error_takes_the_short_way_and_is_sign_invariant(rng):
    for _ in range(N):
        x, x_ref = random_pose(rng), random_pose(rng)
        e = dq.pose_error(x, x_ref)
        assert e[0] >= 0.0
        np.testing.assert_allclose(dq.pose_error(-x, x_ref), e, atol=1e-12)
        np.testing.assert_allclose(dq.pose_error(x, -x_ref), e, atol=1e-12)
        np.testing.assert_allclose(dq.dq_log(-x), dq.dq_log(x), atol=1e-12)
        assert dq.error_norm(e) == pytest.approx(dq.error_norm(-e))
    # A 350 degree rotation is a 10 degree one (DQ Robotics' log says 3.05 rad).
    x = dq.dual_quaternion_from_translation_rotation(
        np.zeros(3), dq.rotation_quaternion(math.radians(350), np.array([0, 0, 1.0])))
    assert 2.0 * np.linalg.norm(dq.dq_log(x)[1:4]) == pytest.approx(math.radians(10))


def test_cross_and_dot_of_pure_quaternions(rng):
    for _ in range(N):
        a, b = random_pure(rng), random_pure(rng)
        np.testing.assert_allclose(dq.cross(a, b)[1:4], np.cross(a[1:4], b[1:4]), atol=1e-12)
        assert dq.dot(a, b)[0] == pytest.approx(a[1:4] @ b[1:4])
        np.testing.assert_allclose(dq.cross(a, b), dqr_cross(DQ(a), DQ(b)).vec8(), atol=1e-12)
        np.testing.assert_allclose(dq.dot(a, b), dqr_dot(DQ(a), DQ(b)).vec8(), atol=1e-12)


def test_pose_conversion_round_trip(rng):
    for _ in range(N):
        p = rng.uniform(-2, 2, 3)
        r = rng.normal(size=4)
        r /= np.linalg.norm(r)
        x = dq.dual_quaternion_from_pose(p, r)
        p2, r2 = dq.pose_from_dual_quaternion(x)
        np.testing.assert_allclose(p2, p, atol=1e-12)
        np.testing.assert_allclose(r2, r if r[0] >= 0 else -r, atol=1e-12)
        np.testing.assert_allclose(dq.translation(x), p, atol=1e-12)
        np.testing.assert_allclose(dq.inverse_vec8(dq.vec8(x)), x, atol=0)


def test_adjoint_rotates_twists(rng):
    x = random_pose(rng)
    w = random_pure(rng)
    np.testing.assert_allclose(dq.ad(x, w), dq.mult(dq.mult(x, w), dq.conj(x)), atol=1e-12)
    np.testing.assert_allclose(dq.ad(dq.conj(x), dq.ad(x, w)), w, atol=1e-12)


@pytest.mark.parametrize(("bad", "message"), [
    (([0, 0, 0], [0, 0, 0, 0]), "norm 0"),
    (([0, 0, 0], [1.0, 0, 0, 0.1]), "not within"),
    (([math.nan, 0, 0], [1.0, 0, 0, 0]), "non-finite"),
    (([0, 0], [1.0, 0, 0, 0]), "expected position"),
])
def test_bad_poses_are_rejected_with_a_reason(bad, message):
    with pytest.raises(dq.DualQuaternionError, match=message):
        dq.dual_quaternion_from_pose(np.array(bad[0]), np.array(bad[1]))


def test_checks_name_the_actual_shape():
    with pytest.raises(dq.DualQuaternionError, match=r"shape \(8,\), got \(7,\)"):
        dq.check_dual_quaternion(np.zeros(7))
    with pytest.raises(dq.DualQuaternionError, match="not a unit"):
        dq.check_unit_dual_quaternion(np.ones(8))


def test_tangent_factor_gives_an_orthonormal_basis_of_the_tangent_space(rng):
    pure = [1, 2, 3, 5, 6, 7]
    for _ in range(50):
        y = random_pose(rng, 2.0)
        W = dq.haminus8(y)[:, pure]  # vec8(xi y) = W xi
        R = dq.tangent_factor(y.tolist())
        np.testing.assert_allclose(W.T @ W, R.T @ R, atol=1e-12)
        E = W @ np.linalg.inv(R)
        np.testing.assert_allclose(E.T @ E, np.eye(6), atol=1e-12)
        v = rng.normal(size=8)
        coords = dq.tangent_coordinates_t(tuple(y.tolist()), tuple(v.tolist()))
        np.testing.assert_allclose(coords, E.T @ v, atol=1e-12)


def test_twist_adjoint_matrix_matches_the_product(rng):
    pure = [1, 2, 3, 5, 6, 7]
    for _ in range(50):
        x, xi = random_pose(rng, 2.0), random_pure(rng)
        np.testing.assert_allclose(dq.twist_adjoint(x.tolist()) @ xi[pure], dq.ad(x, xi)[pure],
                                   atol=1e-12)

"""Whole-body inverse kinematics: the configuration a plan ends at (step 1 of
:func:`~whole_body_control.planning.plan.plan_whole_body`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from whole_body_control.jit import jit
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import distance_rows_t
from whole_body_control.model.whole_body import WholeBody, body_twist_jacobian, whole_body_state_t

__all__ = ["LIMIT_MARGIN", "OBSTACLE_MARGIN", "IKResult", "solve_ik"]

#: Fraction of each joint's range kept free at both ends by the inverse kinematics.
LIMIT_MARGIN = 0.05

#: Gauss-Newton steps that finish the inverse kinematics (the pull halves the distance to the
#: posture's solution each step: 40 steps leave 1e-12 of it).
_IK_ITERATIONS = 44
# Residual evaluations of each continuation stage's trust-region solve: 30 leave the result
# within 1e-10 rad of what 100 give on 180 seeded goals, in half the time (the Gauss-Newton
# steps after them finish the solve either way); 10 put one of those goals on another branch.
_IK_EVALUATIONS = 30


#: m kept beyond the safety distance by a configuration the inverse kinematics moves clear of
#: obstacles (the plan's end, which the robot then approaches at the safety distance's edge).
OBSTACLE_MARGIN = 0.02
# Weight of a distance short of the clearance against the pose error (m against its log).
_OBSTACLE_WEIGHT = 10.0
# ||vec8(1 - x~)|| of a solution that reaches its goal (the solves end near 1e-8 or far above).
_EXACT = 1e-6
# Random postures screened, and the best of them solved from, when the obstacles block the
# branch nearest the posture.
_SEEDS = 300
_SEED_TRIES = 8


@dataclass(frozen=True)
class IKResult:
    """A configuration ``q`` (3 + n,) for a goal, the pose error ``||vec8(1 - x~)||`` left, and
    the least distance of the robot to an obstacle there (m; inf: no obstacles)."""

    q: np.ndarray
    error: float
    clearance: float = math.inf
    #: the pose error before the configuration was moved clear of obstacles (``error`` where
    #: it was not moved): a goal obstacles keep out of reach misses by ``error`` but not by this
    free_error: float = math.nan


def _base_for_arm(model: WholeBody, x_goal: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """The planar base pose ``[x, y, phi]`` that puts the end effector nearest ``x_goal`` with
    the arm at ``arm``: the goal times the inverse of the arm's pose in the base frame,
    projected on the plane (its heading from the rotated x axis)."""
    x_b_e = model.fkm(np.concatenate((np.zeros(3), arm)))
    x_w_b = dq.mult(x_goal, dq.conj(x_b_e))
    p = dq.translation(x_w_b)
    r = dq.rotation(x_w_b)
    w, a, b, c = r
    heading = math.atan2(2.0 * (w * c + a * b), 1.0 - 2.0 * (b * b + c * c))
    return np.array([p[0], p[1], heading])


@jit
def _ik_residual_t(q: np.ndarray, weight: float, arm0: np.ndarray,
                   x_goal_conj: tuple[float, ...], kin: tuple) -> np.ndarray:
    """The IK's residual (6 + n,): the body log of ``x_goal* fkm(q)`` (rotation, translation)
    and ``weight`` times the arm's distance from the posture ``arm0``."""
    x, _ = whole_body_state_t(q, kin)
    y = dq.dq_log_body_t(dq.mult_t(x_goal_conj, x))
    n = q.shape[0] - 3
    r = np.empty(6 + n)
    r[0], r[1], r[2], r[3], r[4], r[5] = y[1], y[2], y[3], y[5], y[6], y[7]
    for j in range(n):
        r[6 + j] = weight * (q[3 + j] - arm0[j])
    return r


@jit
def _ik_jacobian_t(q: np.ndarray, weight: float, arm0: np.ndarray,
                   x_goal_conj: tuple[float, ...], kin: tuple) -> np.ndarray:
    """The Jacobian (6 + n, 3 + n) of :func:`_ik_residual_t` by forward differences, with
    scipy's step for them (``sqrt(eps) max(1, |q_j|)``)."""
    r = _ik_residual_t(q, weight, arm0, x_goal_conj, kin)
    J = np.empty((r.shape[0], q.shape[0]))
    h = math.sqrt(2.220446049250313e-16)
    for j in range(q.shape[0]):
        step = h * max(1.0, abs(q[j]))
        qj = q.copy()
        qj[j] += step
        step = qj[j] - q[j]  # the step actually taken
        J[:, j] = (_ik_residual_t(qj, weight, arm0, x_goal_conj, kin)
                   - r) / step
    return J


def solve_ik(model: WholeBody, x_goal: np.ndarray, posture: npt.ArrayLike, *,
             posture_weight: float = 0.05, obstacles: np.ndarray | None = None,
             clearance: float = 0.0, search: bool = True) -> IKResult:
    """A whole-body configuration for the end-effector pose ``x_goal`` (8,), the arm near
    ``posture`` (n,) and inside its limits less :data:`LIMIT_MARGIN`.

    Bounded least squares (scipy's trust-region reflective method) on the pose error plus
    ``posture_weight`` times the arm's distance from ``posture``, which picks among the
    2-dimensional family of solutions one near the posture; solved again with a weight ten and a
    hundred times lighter, each from the last solution, then finished by least-norm
    Gauss-Newton steps with the posture pulled in the null space (below), so the pose error goes
    to zero without leaving that branch.  The base starts where the posture puts the end
    effector on the goal (:func:`_base_for_arm`).

    With ``obstacles`` (:func:`~whole_body_control.model.collision.obstacle_rows`), a solution
    closer than ``clearance`` to one is moved clear of it (:func:`_clear_of_obstacles`).  Where
    that misses the goal, or ends nearer an obstacle than the safety distance (``clearance``
    less :data:`OBSTACLE_MARGIN`), though the goal is reached without the obstacles, the solve
    starts again from other postures (:func:`_seed_postures`; with ``search``) and takes the
    first clear solution: the branch nearest the posture may be the one the obstacles block.
    """
    from scipy.optimize import least_squares

    # A joint without limits (continuous) has no margin.
    span = model.q_max - model.q_min
    margin = LIMIT_MARGIN * np.where(np.isfinite(span), span, 0.0)
    lo = np.concatenate((np.full(3, -np.inf), model.q_min + margin))
    hi = np.concatenate((np.full(3, np.inf), model.q_max - margin))
    arm0 = np.clip(np.asarray(posture, dtype=float), lo[3:], hi[3:])
    x_goal_conj = tuple(dq.conj(x_goal).tolist())
    q = np.concatenate((_base_for_arm(model, x_goal, arm0), arm0))
    # Continuation: each solve starts from the last, with a lighter pull towards the posture,
    # so the pose error vanishes while the arm stays on the branch nearest the posture.
    for weight in (posture_weight, 0.1 * posture_weight, 0.01 * posture_weight):
        args = (weight, arm0, x_goal_conj, model.kinematics)
        # Only the gradient or the evaluation budget ends a solve (relative steps and costs
        # stall near a zero cost); the Gauss-Newton steps below finish it either way.
        q = least_squares(_ik_residual_t, q, jac=_ik_jacobian_t, bounds=(lo, hi),
                          method="trf", xtol=None, ftol=None, gtol=1e-15,
                          max_nfev=_IK_EVALUATIONS, args=args).x
    # Then Gauss-Newton steps of least norm on the pose error (the residual is half the body
    # twist of the error to first order), the posture pulled in the null space, joints at a
    # bound held there: a contraction onto the solution nearest the posture, so the result
    # depends continuously on the goal.  (The trust-region solves stop where rounding leaves
    # them, up to 1e-3 apart for the same pose written with the other sign; a solve on the pose
    # error alone would wander along the 2-dimensional family of solutions.)
    for i in range(_IK_ITERATIONS):
        r = _ik_residual_t(q, 0.0, arm0, x_goal_conj, model.kinematics)[:6]  # the pose error
        free = (q > lo + 1e-12) & (q < hi - 1e-12)
        J = body_twist_jacobian(model, q)[:, free]
        J_pinv = np.linalg.pinv(J)
        pull = np.zeros(int(free.sum()))
        if i < _IK_ITERATIONS - 4:  # the last steps on the pose error alone
            pull = -0.5 * np.where(np.arange(len(q))[free] >= 3,
                                   q[free] - np.concatenate((np.zeros(3), arm0))[free], 0.0)
        step = -2.0 * J_pinv @ r + pull - J_pinv @ (J @ pull)
        q = q.copy()
        q[free] += step
        q = np.clip(q, lo, hi)
    least = math.inf
    free_error = dq.error_norm(dq.pose_error(model.fkm(q), x_goal))
    if obstacles is not None and len(obstacles):
        q, least = _clear_of_obstacles(model, q, arm0, x_goal_conj, (lo, hi), obstacles,
                                       clearance)
    result = IKResult(q, dq.error_norm(dq.pose_error(model.fkm(q), x_goal)), least, free_error)
    if search and not _clear_solution(result, clearance) and free_error <= _EXACT:
        # The branch nearest the posture is blocked: other branches, then that branch at the
        # safety distance itself (a goal within the margin of an obstacle), before the goal
        # counts as one no clear configuration reaches.
        tries = [(seed, clearance) for seed in _seed_postures(model, x_goal, lo[3:], hi[3:])]
        tries.append((arm0, clearance - OBSTACLE_MARGIN))
        for seed, keep in tries:
            found = solve_ik(model, x_goal, seed, posture_weight=posture_weight,
                             obstacles=obstacles, clearance=keep, search=False)
            if _clear_solution(found, clearance):
                return IKResult(found.q, found.error, found.clearance, free_error)
    return result


def _clear_solution(result: IKResult, clearance: float) -> bool:
    """Whether ``result`` reaches its goal and keeps the safety distance (``clearance`` less
    :data:`OBSTACLE_MARGIN`) from every obstacle."""
    return result.error <= _EXACT and result.clearance >= clearance - OBSTACLE_MARGIN


def _seed_postures(model: WholeBody, x_goal: np.ndarray, lo: np.ndarray, hi: np.ndarray
                   ) -> list[np.ndarray]:
    """Arm postures to start the inverse kinematics from on other branches: of
    :data:`_SEEDS` seeded random ones within ``lo`` .. ``hi``, the :data:`_SEED_TRIES` whose
    base placement (:func:`_base_for_arm`) misses ``x_goal`` least."""
    arms = np.random.default_rng(0).uniform(lo, hi, (_SEEDS, len(lo)))
    misses = [dq.error_norm(dq.pose_error(model.fkm(np.concatenate(
        (_base_for_arm(model, x_goal, arm), arm))), x_goal)) for arm in arms]
    return [arms[i] for i in np.argsort(misses)[:_SEED_TRIES]]


def _least_distances(model: WholeBody, q: np.ndarray, obstacles: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Per obstacle, the robot's least distance to it (k,) and that distance's Jacobian
    (k, 3 + n) (inf and zero where no part's distance can change)."""
    d = np.full(len(obstacles), math.inf)
    J = np.zeros((len(obstacles), model.dof))
    for o in range(len(obstacles)):
        D, Jo, _, _ = distance_rows_t(q, model.kinematics, model.collision, obstacles[o:o + 1],
                                   math.inf)
        if len(D):
            i = int(np.argmin(D))
            d[o], J[o] = D[i], Jo[i]
    return d, J


def _clear_of_obstacles(model: WholeBody, q: np.ndarray, arm0: np.ndarray,
                        x_goal_conj: tuple[float, ...], bounds: tuple[np.ndarray, np.ndarray],
                        obstacles: np.ndarray, clearance: float) -> tuple[np.ndarray, float]:
    """``(q, least)``: the inverse kinematics' ``q`` moved until every obstacle is at least
    ``clearance`` away, the pose error kept as small as that allows (bounded least squares on
    the pose error and the distances short of the clearance), and the least distance there."""
    from scipy.optimize import least_squares

    d, _ = _least_distances(model, q, obstacles)
    if d.min() >= clearance:
        return q, float(d.min())
    # least_squares asks for the residual and the Jacobian at the same point: one evaluation
    last: list = [None, None]

    def distances(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if last[0] is None or not np.array_equal(last[0], x):
            last[0], last[1] = x.copy(), _least_distances(model, x, obstacles)
        return last[1]

    def residual(x: np.ndarray) -> np.ndarray:
        dist, _ = distances(x)
        pose = _ik_residual_t(x, 0.0, arm0, x_goal_conj, model.kinematics)[:6]
        return np.concatenate((pose, _OBSTACLE_WEIGHT * np.minimum(dist - clearance, 0.0)))

    def jacobian(x: np.ndarray) -> np.ndarray:
        dist, Jd = distances(x)
        pose = _ik_jacobian_t(x, 0.0, arm0, x_goal_conj, model.kinematics)[:6]
        short = (dist < clearance)[:, None]
        return np.vstack((pose, _OBSTACLE_WEIGHT * np.where(short, Jd, 0.0)))

    q = least_squares(residual, q, jac=jacobian, bounds=bounds, method="trf",
                      max_nfev=200).x
    d, _ = _least_distances(model, q, obstacles)
    return q, float(d.min())

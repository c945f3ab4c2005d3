"""The whole-body solve: a law's task solved for the robot's feasible, clamped, saturated inputs.

A law turns the current configuration and the reference into a task-space equation
``A(q) q_dot = b`` in holonomic coordinates (``q_dot = [x_dot, y_dot, phi_dot, theta_dot]``),
8 rows in vec8 whose columns span the 6-dimensional tangent space of a unit dual quaternion.  It
hands the solver the same equation in orthonormal coordinates of that space, ``M q_dot = c`` with
``M = E^T A`` (6, 3 + n) and ``c = E^T b`` (6,) (:func:`~whole_body_control.model.dual_quaternion.
tangent_factor`): same solutions, same singular values, a third of the work.
:func:`whole_body_solve_t` then solves it for the robot's feasible inputs
``u_f = [w_right, w_left, theta_dot_1..n]`` (rad/s):

* ``base_mapping = "nonholonomic_jacobian"``: substitute ``q_dot = G(phi) [v, w, theta_dot]`` with
  ``G = blkdiag(Gamma(phi), I)`` (4.21) and solve ``(A G)^dagger b`` directly for the base's body
  speeds, so every command is feasible by construction (docs/nonholonomic_mapping.md);
* ``base_mapping = "thesis_remap"``: solve ``A^dagger b`` in holonomic coordinates and remap the
  base part with ``F = blkdiag(D C^-1 B, I)`` (4.26, 4.27), as the thesis does;
* ``base_mapping = "auto"`` (default): the thesis's remap for direct regulation of a fixed goal,
  the nonholonomic Jacobian while a moving or planned reference is tracked (its feed-forward
  twist is then realised exactly, docs/reaching_and_tracking.md).

A planned reference also carries the plan's configuration ``q_ref`` and its feasible rates
``u_ref = [v, w, theta_dot]``: they enter as the null-space motion ``z`` (``u = J^dagger b +
(I - J^dagger J) z``), so on the plan the command is the plan's own rates and the base follows
the planned path instead of the minimum-norm split between base and arm.

Joint limits clamp Jacobian columns (4.47 or 2.3) and the result is scaled as a whole to the wheel
and joint speed limits.

The damped least squares (4.19, with clamping 4.47, 2.3) are singularity-robust (Chiaverini, 1997,
the reference the thesis gives for its damped pseudoinverse): ``lambda^2 = damping^2 (1 - (sigma /
singular_region)^2)`` while the smallest task singular value ``sigma`` is inside the singular
region, and zero outside it.  A constant damping would act, through (4.17), as extra viscous
friction on the nonlinear law's twist generator in every poorly conditioned direction: with
``lambda = 0.01`` and ``sigma = 0.04`` the generated twist loses 6 % per tick along that direction
and the last millimetres take minutes (docs/nonholonomic_mapping.md, "damping").
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from whole_body_control.config import BASE_MAPPINGS, CLAMPING_MODES, ControllerConfig
from whole_body_control.control.limits import (
    MODIFIED,
    ORIGINAL,
    blocked_joints_t,
    limit_acceleration_t,
    saturation_scale_t,
)
from whole_body_control.jit import jit, pack
from whole_body_control.model.base import (
    body_speeds_t,
    remap_body_speeds_t,
    wheel_speeds_t,
    wrap_angle_t,
)
from whole_body_control.model.whole_body import WholeBody

__all__ = ["TASK_DIM", "SolveResult", "SolverSettings", "WholeBodySolver",
           "clamped_damped_solve_t", "damped_pinv_solve_t", "damping_t",
           "feasible_to_holonomic_t", "input_limits", "nonholonomic_t", "task_sigma_t",
           "whole_body_solve_t"]

#: Dimension of the pose task: unit dual quaternions are a 6-dimensional manifold in R^8.
TASK_DIM = 6
# Singular values below this are exact null directions (redundancy, non-tangent rows).
_NULL = 1e-10
# Eigenvalues of a Gram matrix below this fraction of the largest are rounding noise.
_GRAM_EPS = 1e-13


@jit
def task_sigma_t(w: np.ndarray) -> float:
    """The smallest task singular value from the ascending eigenvalues ``w`` of a task's Gram
    matrix: the smallest of the first ``min(6, len(w))`` singular values (further ones are null
    directions of a redundant robot)."""
    nw = w.shape[0]
    n_task = min(TASK_DIM, nw)
    w_task = w[nw - n_task] if n_task else 0.0
    return math.sqrt(w_task) if w_task > 0.0 else 0.0


@jit
def damping_t(sigma: float, damping: float, singular_region: float) -> float:
    """``lambda^2`` of the singularity-robust damping (module doc) for the smallest task
    singular value ``sigma``: ``damping^2 (1 - (sigma / singular_region)^2)`` inside the
    singular region, zero outside."""
    if sigma < singular_region:
        return damping * damping * (1.0 - (sigma / singular_region) ** 2)
    return 0.0


@jit
def damped_pinv_solve_t(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                        secondary: np.ndarray, use_secondary: bool) -> tuple[np.ndarray, float]:
    """``(A^dagger b + (I - A^dagger A) z, sigma_min)``, the damped pseudoinverse of (4.19).

    ``A`` (k, m), ``b`` (k,).  ``z`` (``secondary``, shape (m,), read only with ``use_secondary``)
    is a motion wanted in the task's null space (joint-limit avoidance); it changes nothing the
    task can see.  ``sigma_min`` is the smallest of the first ``min(6, k, m)`` singular values of
    ``A``, the task's own conditioning; further ones are null directions of a redundant robot.

    Computed on the smaller Gram matrix (``A A^T`` for the 6-row tasks the laws build, see
    :func:`~whole_body_control.model.dual_quaternion.tangent_factor`): its eigenvalues give the
    singular values and, when none is null, ``u = A^T (A A^T + lambda^2 I)^-1 b`` is one 6 x 6
    solve.  That is a third of an SVD's time.  Squaring loses half the digits of the smallest
    singular values, so directions with ``sigma < ~3e-7 sigma_max`` count as null (exact rank loss,
    handled by an eigen-decomposition); inside the singular region (``sigma < 0.02`` by default)
    the damping keeps the solution bounded anyway.

    LAPACK's symmetric eigen-solver and LU solve, as numpy's.
    """
    k, m = A.shape
    rows = k <= m
    G = A @ A.T if rows else A.T @ A
    w = np.linalg.eigvalsh(G)  # ascending
    nw = w.shape[0]
    sigma = task_sigma_t(w)
    lam2 = damping_t(sigma, damping, singular_region)
    null = max(_NULL * _NULL, _GRAM_EPS * w[nw - 1]) if nw else 0.0
    if rows and nw and w[0] > null:
        # Full row rank: the regularised normal equations, no null directions to drop.
        if lam2 > 0.0:
            G = G + lam2 * np.eye(k)
        u = A.T @ np.linalg.solve(G, b)
        if use_secondary:
            u += secondary - A.T @ np.linalg.solve(G, A @ secondary)
        return u, sigma
    wv, V = np.linalg.eigh(G)
    inv = np.zeros_like(wv)
    for i in range(wv.shape[0]):
        if wv[i] > null:
            inv[i] = 1.0 / (wv[i] + lam2)
    if rows:
        # u = A^T V diag(1 / (s^2 + lam2)) V^T b over the non-null directions
        u = A.T @ (V @ (inv * (V.T @ b)))
        if use_secondary:
            u += secondary - A.T @ (V @ (inv * (V.T @ (A @ secondary))))
    else:
        u = V @ (inv * (V.T @ (A.T @ b)))
        if use_secondary:
            u += secondary - V @ ((wv * inv) * (V.T @ secondary))
    return u, sigma


@jit
def clamped_damped_solve_t(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                           active: np.ndarray, secondary: np.ndarray, use_secondary: bool
                           ) -> tuple[np.ndarray, float]:
    """``H (A H)^dagger b`` (+ null-space ``z``) with ``H = diag(active)`` (``active``: bool (m,)).

    Blocked inputs get exactly zero, in the task and in the null-space motion.
    """
    m = A.shape[1]
    n_active = 0
    for j in range(m):
        if active[j]:
            n_active += 1
    if n_active == m:
        return damped_pinv_solve_t(A, b, damping, singular_region, secondary, use_secondary)
    u = np.zeros(m)
    if n_active == 0:
        return u, 0.0
    cols = np.empty(n_active, dtype=np.int64)
    i = 0
    for j in range(m):
        if active[j]:
            cols[i] = j
            i += 1
    Aa = np.empty((A.shape[0], n_active))
    za = np.empty(n_active)
    for i in range(n_active):
        Aa[:, i] = A[:, cols[i]]
        za[i] = secondary[cols[i]]
    ua, sigma = damped_pinv_solve_t(Aa, b, damping, singular_region, za, use_secondary)
    for i in range(n_active):
        u[cols[i]] = ua[i]
    return u, sigma

# The kernels take the base mapping as its index in config.BASE_MAPPINGS.
_AUTO, _NONHOLONOMIC = BASE_MAPPINGS.index("auto"), BASE_MAPPINGS.index("nonholonomic_jacobian")


def input_limits(model: WholeBody) -> tuple[np.ndarray, np.ndarray]:
    """``(u_max, a_max)``: the speed (rad/s) and acceleration (rad/s^2) limits of each entry of
    ``u_f = [w_right, w_left, theta_dot...]``."""
    base, arm = model.config.base, model.config.arm
    return (np.concatenate((np.full(2, base.wheel_speed_max), model.joint_velocity_max)),
            np.concatenate((np.full(2, base.wheel_acceleration_max),
                            np.asarray(arm.joint_acceleration_max, dtype=float))))


class SolverSettings(NamedTuple):
    """What :func:`whole_body_solve_t` takes of a controller configuration and its robot (as a
    record: :attr:`WholeBodySolver.settings` is these fields :func:`~whole_body_control.jit.
    pack`-ed, the kernels read ``settings[0]``)."""

    damping: float
    singular_region: float
    base_weight: float
    #: the rotation column's weight in the nonholonomic Jacobian: 1 / d with
    #: ``lookahead_weighting``, else 1
    w_rot: float
    #: indices in ``config.BASE_MAPPINGS`` and ``config.CLAMPING_MODES``
    base_mapping: int
    clamping: int
    limit_tolerance: float
    limit_lookahead: bool
    period: float
    joint_centering_gain: float
    plan_tracking_gain: float
    limit_acceleration: bool
    base_fixed: bool
    wheel_radius: float
    half_wheel_separation: float
    lookahead_distance: float
    #: the arm's joint limits (n,) as the controller has them, and the largest joint speed
    q_min: np.ndarray
    q_max: np.ndarray
    joint_speed_max: float
    #: speed limits of ``u_f`` (2 + n,) and their change per tick (acceleration limit x period)
    u_max: np.ndarray
    du_max: np.ndarray
    #: ``solver: qp``: the joint limits' vector-field gain eta (1/s)
    limit_gain: float

    @classmethod
    def of(cls, model: WholeBody, config: ControllerConfig) -> SolverSettings:
        """The settings of ``config`` on ``model``."""
        base = model.config.base
        u_max, a_max = input_limits(model)
        w_rot = 1.0 / base.lookahead_distance if config.lookahead_weighting else 1.0
        return cls(float(config.damping), float(config.singular_region),
                   float(config.base_weight), w_rot, BASE_MAPPINGS.index(config.base_mapping),
                   CLAMPING_MODES.index(config.clamping), float(config.limit_tolerance),
                   bool(config.limit_lookahead), float(config.period),
                   float(config.joint_centering_gain), float(config.plan_tracking_gain),
                   bool(config.limit_acceleration), bool(base.fixed), float(base.wheel_radius),
                   float(base.half_wheel_separation), float(base.lookahead_distance),
                   model.q_min.copy(), model.q_max.copy(),
                   float(np.max(model.joint_velocity_max)), u_max, a_max * config.period,
                   float(config.limit_gain))


class SolveResult(NamedTuple):
    """What :func:`whole_body_solve_t` returns (compiled callers read it by name)."""

    #: the command sent: ``[w_right, w_left, theta_dot...]`` (2 + n,), rad/s
    u_f: np.ndarray
    #: the holonomic command before remapping (the thesis's ``u`` of 4.19), or where the base
    #: mapping or the acceleration limit left none, the rates ``u_f`` produces (3 + n,)
    q_dot: np.ndarray
    #: the arm joints whose columns were clamped (n,)
    clamped: np.ndarray
    #: the speed limit's scale (1: not saturated)
    scale: float
    #: the smallest task singular value of the (clamped) system that was solved
    sigma: float
    #: the acceleration limit's fraction of the change kept, and whether the command's
    #: direction was (:func:`~whole_body_control.control.limits.limit_acceleration_t`)
    acceleration_scale: float
    acceleration_kept: bool


@jit
def nonholonomic_t(mapping: int, moving: bool, planned: bool) -> bool:
    """Whether the task is solved with the nonholonomic Jacobian (module doc): ``auto`` does
    while a moving or planned reference is tracked."""
    if mapping == _AUTO:
        return moving or planned
    return mapping == _NONHOLONOMIC


@jit
def feasible_to_holonomic_t(u_f: np.ndarray, phi: float, r: float, b: float) -> np.ndarray:
    """Holonomic rates ``q_dot`` (3 + n,) that wheel speeds and joint rates ``u_f`` produce."""
    v, w = body_speeds_t(u_f[0], u_f[1], r, b)
    q_dot = np.empty(u_f.shape[0] + 1)
    q_dot[0], q_dot[1], q_dot[2] = v * math.cos(phi), v * math.sin(phi), w
    q_dot[3:] = u_f[2:]
    return q_dot


@jit
def _plan_motion_t(qs: np.ndarray, q_ref: np.ndarray, u_ref: np.ndarray, nb: int,
                   st: SolverSettings) -> np.ndarray:
    """The null-space motion that follows a planned reference (solver coordinates).

    The plan's feasible rates plus a pull towards its configuration at
    ``plan_tracking_gain``: a unicycle tracking law for the base (Kanayama et al. 1990) and a
    proportional one for the arm.  Only its null-space part acts: the task is untouched.
    """
    k = st.plan_tracking_gain
    x, y, phi = qs[0], qs[1], qs[2]
    n = qs.shape[0] - 3
    c, s = math.cos(phi), math.sin(phi)
    dx, dy = q_ref[0] - x, q_ref[1] - y
    ex, ey = c * dx + s * dy, c * dy - s * dx
    ephi = wrap_angle_t(q_ref[2] - phi)
    v_r, w_r = u_ref[0], u_ref[1]
    v = v_r * math.cos(ephi) + k * ex
    w = w_r + k * math.sin(ephi) + k * k * v_r * ey
    z = np.empty(nb + n)
    for j in range(n):
        z[nb + j] = u_ref[2 + j] + k * (q_ref[3 + j] - qs[3 + j])
    if nb == 2:
        z[0], z[1] = v / st.base_weight, w / (st.base_weight * st.w_rot)
    else:
        z[0], z[1], z[2] = v * c, v * s, w
    return z


@jit
def _clamped_solve_t(Am: np.ndarray, b: np.ndarray, nb: int, clamped: np.ndarray,
                     z: np.ndarray, use_z: bool, st: SolverSettings) -> tuple[np.ndarray, float]:
    """The damped solve with clamped arm columns (and a fixed base's) zeroed (4.47, 2.3)."""
    if not st.base_fixed and not clamped.any():
        return damped_pinv_solve_t(Am, b, st.damping, st.singular_region, z, use_z)
    active = np.empty(nb + clamped.shape[0], dtype=np.bool_)
    active[:nb] = not st.base_fixed
    for j in range(clamped.shape[0]):
        active[nb + j] = not clamped[j]
    return clamped_damped_solve_t(Am, b, st.damping, st.singular_region, active, z, use_z)


@jit
def _near_limit_t(q_arm: np.ndarray, st: SolverSettings) -> bool:
    """Whether any arm joint is near a limit (else nothing can clamp): a cheap pre-check.

    Twice the tolerance, so that rounding in ``hi - q`` versus ``hi - tol`` cannot miss a joint
    :func:`blocked_joints_t` would block; that function decides exactly.
    """
    tol = 2.0 * st.limit_tolerance
    if st.limit_lookahead:
        tol += st.joint_speed_max * st.period  # a tick at the fastest speed
    for j in range(q_arm.shape[0]):
        if st.q_max[j] - q_arm[j] <= tol or q_arm[j] - st.q_min[j] <= tol:
            return True
    return False


@jit
def _modified_clamping_t(Am: np.ndarray, b: np.ndarray, nb: int, q_arm: np.ndarray,
                         u: np.ndarray, sigma: float, clamped: np.ndarray, z: np.ndarray,
                         use_z: bool, st: SolverSettings
                         ) -> tuple[np.ndarray, float, np.ndarray]:
    """(4.47): block the joints at a limit that ``u`` pushes further out and solve again.

    (4.47) tests the sign of the unclamped command; re-solving can push another joint into
    its limit, so this repeats until the blocked set stops growing (at most n times).  With
    ``limit_lookahead`` a joint counts as at its limit once this tick's command would take it
    there: it stops short of the limit instead of passing it by up to a tick.
    """
    n = q_arm.shape[0]
    for _ in range(n):
        u_arm = u[nb:]
        q_test = q_arm + u_arm * st.period if st.limit_lookahead else q_arm
        blocked = blocked_joints_t(q_test, u_arm, st.q_min, st.q_max, MODIFIED,
                                   st.limit_tolerance)
        grew = False
        for j in range(n):
            if blocked[j] and not clamped[j]:
                grew = True
        if not grew:
            break
        clamped = blocked | clamped
        u, sigma = _clamped_solve_t(Am, b, nb, clamped, z, use_z, st)
    return u, sigma, clamped


@jit
def whole_body_solve_t(A: np.ndarray, b: np.ndarray, qs: np.ndarray, moving: bool,
                       planned: bool, q_ref: np.ndarray, u_ref: np.ndarray,
                       u_prev: np.ndarray, st: SolverSettings):
    """The task ``A q_dot = b`` solved for feasible, clamped, saturated robot inputs.

    ``A`` (6, 3 + n) and ``b`` (6,): a law's task in tangent coordinates (module doc); ``qs``
    (3 + n,) the configuration; ``moving`` / ``planned``: the reference's kind (the base mapping
    ``auto`` and the null-space plan motion read them), ``q_ref`` (3 + n,) and ``u_ref`` (2 + n,)
    a planned reference's configuration and feasible rates; ``u_prev`` (2 + n,) the last command
    sent (the acceleration limit's origin).

    Returns a :class:`SolveResult`.
    """
    n = qs.shape[0] - 3
    phi = qs[2]
    q_arm = qs[3:]
    nonholonomic = nonholonomic_t(st.base_mapping, moving, planned)
    Am = _nonholonomic_task_t(A, phi, st) if nonholonomic else A
    nb = 2 if nonholonomic else 3
    if st.clamping == ORIGINAL:
        clamped = blocked_joints_t(q_arm, q_arm, st.q_min, st.q_max, ORIGINAL,
                                   st.limit_tolerance)
    else:
        clamped = np.zeros(n, dtype=np.bool_)
    z = _centering_t(q_arm, nb, st)
    use_z = st.joint_centering_gain > 0.0
    if planned:
        z = z + _plan_motion_t(qs, q_ref, u_ref, nb, st)
        use_z = True
    u, sigma = _clamped_solve_t(Am, b, nb, clamped, z, use_z, st)
    if st.clamping == MODIFIED and _near_limit_t(q_arm, st):
        u, sigma, clamped = _modified_clamping_t(Am, b, nb, q_arm, u, sigma, clamped, z, use_z,
                                                 st)
    if nonholonomic:
        v, w = u[0] * st.base_weight, u[1] * st.base_weight * st.w_rot
    else:
        v, w = remap_body_speeds_t(phi, u[0], u[1], u[2], st.lookahead_distance)  # (4.26)
    u_f = np.empty(2 + n)
    u_f[0], u_f[1] = wheel_speeds_t(v, w, st.wheel_radius, st.half_wheel_separation)
    u_f[2:] = u[nb:]
    u_f, q_dot, have_cmd, scale, acc_scale, acc_kept = _limited_t(u_f, u, not nonholonomic,
                                                                   u_prev, st)
    if not have_cmd:
        q_dot = feasible_to_holonomic_t(u_f, phi, st.wheel_radius, st.half_wheel_separation)
    return SolveResult(u_f, q_dot, clamped, scale, sigma, acc_scale, acc_kept)


@jit
def _nonholonomic_task_t(A: np.ndarray, phi: float, st: SolverSettings) -> np.ndarray:
    """``A G`` with ``G = blkdiag(Gamma(phi), I)`` (4.21): columns for ``v, w, theta_dot``,
    weighted by ``base_weight`` (and ``w_rot``)."""
    n = A.shape[1] - 3
    Am = np.empty((A.shape[0], 2 + n))
    c, s = math.cos(phi), math.sin(phi)
    for r in range(A.shape[0]):
        Am[r, 0] = (A[r, 0] * c + A[r, 1] * s) * st.base_weight
        Am[r, 1] = A[r, 2] * st.base_weight * st.w_rot
        for j in range(n):
            Am[r, 2 + j] = A[r, 3 + j]
    return Am


@jit
def _centering_t(q_arm: np.ndarray, nb: int, st: SolverSettings) -> np.ndarray:
    """The null-space motion towards mid-range (Liegeois-style gradient) at
    ``joint_centering_gain``, zero when that is 0 (solver coordinates)."""
    z = np.zeros(nb + q_arm.shape[0])
    if st.joint_centering_gain > 0.0:
        for j in range(q_arm.shape[0]):
            mid = 0.5 * (st.q_max[j] + st.q_min[j])
            half = 0.5 * (st.q_max[j] - st.q_min[j])
            z[nb + j] = -st.joint_centering_gain * (q_arm[j] - mid) / half
    return z


@jit
def _limited_t(u_f: np.ndarray, q_dot: np.ndarray, have_cmd: bool, u_prev: np.ndarray,
               st: SolverSettings) -> tuple[np.ndarray, np.ndarray, bool, float, float, bool]:
    """``u_f`` within the speed limits (direction kept) and, with ``limit_acceleration``, within
    the acceleration limits of the last command ``u_prev``; the holonomic command ``q_dot``
    scaled alike.  Returns ``(u_f, q_dot, have_cmd, scale, acceleration_scale, kept)``;
    ``have_cmd`` is False where ``q_dot`` no longer describes what is sent."""
    scale = saturation_scale_t(u_f, st.u_max)
    if scale < 1.0:
        u_f = scale * u_f
        q_dot = scale * q_dot
    acc_scale, acc_kept = 1.0, True
    if st.limit_acceleration:
        u_f, acc_scale, acc_kept = limit_acceleration_t(u_f, u_prev, st.du_max)
        if have_cmd and acc_scale < 1.0:
            # The generator's state is what was sent (no wind-up): the scaled command, or
            # where the direction could not be kept, the rates the sent command produces.
            if acc_kept:
                q_dot = acc_scale * q_dot
            else:
                have_cmd = False
    return u_f, q_dot, have_cmd, scale, acc_scale, acc_kept


class WholeBodySolver:
    """What a law's tick kernel needs of the solver between ticks: its settings packed for
    :func:`whole_body_solve_t`, the last command sent and the last acceleration limit."""

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self._n = model.n_arm
        self.config = config
        #: The last command sent (zero: at rest).
        self.u_prev = np.zeros(2 + self._n)
        #: The last tick's acceleration limit: the fraction kept, and whether the command's
        #: direction was (limits.limit_acceleration).
        self.acceleration_scale, self.acceleration_kept = 1.0, True

    @property
    def config(self) -> ControllerConfig:
        """The controller settings the solver runs with (set between ticks)."""
        return self._config

    @config.setter
    def config(self, config: ControllerConfig) -> None:
        self._config = config
        #: :class:`SolverSettings` packed for the kernels (``settings[0]`` is the record).
        self.settings = pack(SolverSettings.of(self.model, config))

    def reset(self) -> None:
        """The robot is at rest: the next command's change is counted from zero."""
        self.u_prev = np.zeros(2 + self._n)

    def continue_from(self, other: WholeBodySolver) -> None:
        """Count the next command's change from ``other``'s last one (a law swapped at runtime)."""
        self.u_prev = other.u_prev.copy()

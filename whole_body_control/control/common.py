"""What both control laws share: the reference, the step result, input mapping, limits.

A law turns the current configuration and the reference into a task-space equation
``A(q) q_dot = b`` in holonomic coordinates (``q_dot = [x_dot, y_dot, phi_dot, theta_dot]``),
8 rows in vec8 whose columns span the 6-dimensional tangent space of a unit dual quaternion.  It
hands the solver the same equation in orthonormal coordinates of that space, ``M q_dot = c`` with
``M = E^T A`` (6, 3 + n) and ``c = E^T b`` (6,) (:func:`~whole_body_control.dual_quaternion.
tangent_factor`): same solutions, same singular values, a third of the work.
:class:`WholeBodySolver` then solves it for the robot's feasible inputs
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from operator import sub

import numpy as np

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ControllerConfig
from whole_body_control.control.limits import (
    blocked_joints,
    limit_acceleration,
    saturation_scale,
)
from whole_body_control.control.solver import clamped_damped_solve, damped_pinv_solve
from whole_body_control.kinematics.whole_body import WholeBody, WholeBodyState

__all__ = ["ZERO_TWIST", "ControlLaw", "Reference", "StepResult", "WholeBodySolver"]

ZERO_TWIST = np.zeros(8)
ZERO_TWIST.setflags(write=False)


@dataclass(frozen=True)
class Reference:
    """Desired end-effector pose ``x_ref`` (8,) and, for tracking, its body twist and its rate.

    ``twist`` is ``xi_d^b`` with ``dx_ref/dt = 1/2 x_ref xi_d^b`` (3.12) and ``twist_rate``
    its time derivative, both pure dual quaternions (8,); zero for regulation.
    """

    x_ref: np.ndarray
    twist: np.ndarray = field(default_factory=lambda: ZERO_TWIST)
    twist_rate: np.ndarray = field(default_factory=lambda: ZERO_TWIST)
    #: A planned reference's configuration (3 + n,) and feasible rates ``[v, w, theta_dot]``
    #: (2 + n,) at this instant (:mod:`whole_body_control.planning`); None otherwise.
    q_ref: np.ndarray | None = None
    u_ref: np.ndarray | None = None
    #: False while a plan leads to the goal: the error to this reference is then a tracking
    #: error, and no stop criterion counts it as convergence.
    final: bool = True
    #: True when the reference moves (a twist or twist rate is set); computed, not passed.
    moving: bool = field(init=False, default=False)
    #: ``x_ref``, its conjugate, ``twist`` and ``twist_rate`` as plain-float 8-tuples for the
    #: laws' kernels (computed once per goal).
    x_ref_t: tuple[float, ...] = field(init=False, default=(), repr=False)
    x_ref_conj_t: tuple[float, ...] = field(init=False, default=(), repr=False)
    twist_t: tuple[float, ...] = field(init=False, default=(), repr=False)
    twist_rate_t: tuple[float, ...] = field(init=False, default=(), repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "moving", bool(self.twist.any() or self.twist_rate.any()))
        object.__setattr__(self, "x_ref_t", tuple(np.asarray(self.x_ref, float).tolist()))
        object.__setattr__(self, "x_ref_conj_t", dq.conj_t(self.x_ref_t))
        object.__setattr__(self, "twist_t", tuple(np.asarray(self.twist, float).tolist()))
        object.__setattr__(self, "twist_rate_t",
                           tuple(np.asarray(self.twist_rate, float).tolist()))


@dataclass(slots=True)
class StepResult:
    """Everything one control tick produced, for the robot and for the status topic.

    Units: ``wheel_speeds`` [w_right, w_left] rad/s; ``arm_rates`` rad/s; ``base_twist``
    [v (m/s), w (rad/s)]; ``u_f`` the concatenation ``[wheel_speeds, arm_rates]``.
    """

    u_f: np.ndarray
    wheel_speeds: np.ndarray
    arm_rates: np.ndarray
    base_twist: np.ndarray
    q_dot: np.ndarray
    x: np.ndarray
    x_err: np.ndarray
    error_norm: float
    saturation_scale: float
    clamped: np.ndarray
    kp: float = float("nan")
    V: float = float("nan")
    V_xi: float = float("nan")
    V_log: float = float("nan")
    sigma: float = float("nan")
    t: float = 0.0


class WholeBodySolver:
    """Solves a law's task equation for feasible, clamped, saturated robot inputs."""

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self.config = config
        n = model.n_arm
        self.u_max = np.concatenate(
            (np.full(2, model.config.base.wheel_speed_max), model.joint_velocity_max))
        self._n = n
        self._base_fixed = model.config.base.fixed
        self._u_max_t = self.u_max.tolist()
        #: rad/s^2 of each entry of u_f; the last command sent (zero: at rest).
        self.a_max = np.concatenate((np.full(2, model.config.base.wheel_acceleration_max),
                                     np.asarray(model.config.arm.joint_acceleration_max)))
        self._u_prev = [0.0] * (2 + n)
        #: The last tick's acceleration limit: the fraction kept, and whether the command's
        #: direction was (limits.limit_acceleration).
        self.acceleration_scale, self.acceleration_kept = 1.0, True
        self._none_clamped = [False] * n
        self._none_clamped_arr = np.zeros(n, dtype=bool)
        self._none_clamped_arr.setflags(write=False)
        self._q_min, self._q_max = model.q_min.tolist(), model.q_max.tolist()
        self._joint_speed_max = float(np.max(model.joint_velocity_max))
        self._du_max: tuple[float, list[float]] | None = None  # (period, a_max * period)
        self._q_mid = 0.5 * (model.q_max + model.q_min)
        self._q_half_range = 0.5 * (model.q_max - model.q_min)

    def reset(self) -> None:
        """The robot is at rest: the next command's change is counted from zero."""
        self._u_prev = [0.0] * (2 + self._n)

    def continue_from(self, other: WholeBodySolver) -> None:
        """Count the next command's change from ``other``'s last one (a law swapped at runtime)."""
        self._u_prev = list(other._u_prev)

    # ------------------------------------------------------------------ mappings
    def feasible_to_holonomic(self, u_f: np.ndarray, phi: float) -> np.ndarray:
        """Holonomic rates ``q_dot`` (3 + n,) that wheel speeds and joint rates ``u_f`` produce."""
        v, w = self.model.base.body_speeds(*u_f[:2].tolist())
        q_dot = np.empty(3 + self._n)
        q_dot[0], q_dot[1], q_dot[2] = v * math.cos(phi), v * math.sin(phi), w
        q_dot[3:] = u_f[2:]
        return q_dot

    def nonholonomic(self, reference: Reference | None) -> bool:
        """Whether the task is solved with the nonholonomic Jacobian for ``reference``."""
        mapping = self.config.base_mapping
        if mapping == "auto":
            return reference is not None and (reference.moving or reference.u_ref is not None)
        return mapping == "nonholonomic_jacobian"

    def _plan_motion(self, reference: Reference, state: WholeBodyState, nb: int,
                     w_rot: float) -> np.ndarray:
        """The null-space motion that follows a planned reference (solver coordinates).

        The plan's feasible rates plus a pull towards its configuration at
        ``plan_tracking_gain``: a unicycle tracking law for the base (Kanayama et al. 1990) and a
        proportional one for the arm.  Only its null-space part acts: the task is untouched.
        """
        assert reference.u_ref is not None
        assert reference.q_ref is not None
        k = self.config.plan_tracking_gain
        x, y, phi = state.qs[0], state.qs[1], state.qs[2]
        q_ref, u_ref = reference.q_ref, reference.u_ref
        c, s = math.cos(phi), math.sin(phi)
        dx, dy = float(q_ref[0]) - x, float(q_ref[1]) - y
        ex, ey = c * dx + s * dy, c * dy - s * dx
        ephi = math.remainder(float(q_ref[2]) - phi, math.tau)
        v_r, w_r = float(u_ref[0]), float(u_ref[1])
        v = v_r * math.cos(ephi) + k * ex
        w = w_r + k * math.sin(ephi) + k * k * v_r * ey
        z = np.empty(nb + self._n)
        z[nb:] = u_ref[2:] + k * (q_ref[3:] - state.q[3:])
        if nb == 2:
            bw = self.config.base_weight
            z[0], z[1] = v / bw, w / (bw * w_rot)
        else:
            z[0], z[1], z[2] = v * c, v * s, w
        return z

    def solve(self, A: np.ndarray, b: np.ndarray, state: WholeBodyState,
              reference: Reference | None = None) -> tuple[
            np.ndarray, np.ndarray, np.ndarray, float, float]:
        """``(u_f, q_dot_command, clamped, scale, sigma)`` for the task ``A q_dot = b``.

        ``A`` (6, 3 + n) and ``b`` (6,): the law's task in tangent coordinates (module doc);
        ``reference`` decides the base mapping (``auto``) and, when planned, the null-space motion.

        ``q_dot_command`` is the holonomic command before remapping (the thesis's ``u`` of 4.19);
        for the nonholonomic Jacobian it equals the executed rates.  ``sigma`` is the smallest task
        singular value of the (clamped) system that was solved.
        """
        cfg, model, n = self.config, self.model, self._n
        q = state.q
        q_arm = state.qs[3:]
        phi = state.qs[2]
        nonholonomic = self.nonholonomic(reference)
        w_rot = 1.0
        if nonholonomic:
            if cfg.lookahead_weighting:
                w_rot = 1.0 / model.config.base.lookahead_distance
            # (A G) with G = blkdiag(Gamma(phi), I): columns for v, w, theta_dot.
            Am = np.empty((A.shape[0], 2 + n))
            Am[:, 0] = (A[:, 0] * math.cos(phi) + A[:, 1] * math.sin(phi)) * cfg.base_weight
            Am[:, 1] = A[:, 2] * cfg.base_weight * w_rot
            Am[:, 2:] = A[:, 3:]
            nb = 2
        else:
            Am = A
            nb = 3
        clamped = self._none_clamped
        if cfg.clamping == "original":
            clamped = blocked_joints(q_arm, None, self._q_min, self._q_max, "original",
                                     cfg.limit_tolerance)
        z = None
        if cfg.joint_centering_gain > 0.0:
            # Liegeois-style gradient towards mid-range, projected into the null space.
            z = np.zeros(nb + n)
            z[nb:] = -cfg.joint_centering_gain * (q[3:] - self._q_mid) / self._q_half_range
        if reference is not None and reference.u_ref is not None:
            plan = self._plan_motion(reference, state, nb, w_rot)
            z = plan if z is None else z + plan
        u, sigma = self._clamped_solve(Am, b, nb, clamped, z)
        if cfg.clamping == "modified" and self._near_limit(q_arm):
            u, sigma, clamped = self._modified_clamping(Am, b, nb, q_arm, u, sigma, clamped, z)
        base = model.base
        if nonholonomic:
            v, w = u[0] * cfg.base_weight, u[1] * cfg.base_weight * w_rot
            q_dot_cmd = None
        else:
            v, w = base.remap_body_speeds(phi, u[0], u[1], u[2])  # (4.26)
            q_dot_cmd = u
        u_f, q_dot_cmd, scale = self._limited(list(base.wheel_speeds(v, w)) + u[nb:],
                                              q_dot_cmd)
        u_f_arr = np.array(u_f)
        clamped_arr = self._none_clamped_arr if clamped is self._none_clamped else \
            np.array(clamped)
        if q_dot_cmd is None:
            return u_f_arr, self.feasible_to_holonomic(u_f_arr, phi), clamped_arr, scale, sigma
        return u_f_arr, np.array(q_dot_cmd), clamped_arr, scale, sigma

    def _modified_clamping(self, Am: np.ndarray, b: np.ndarray, nb: int, q_arm: list[float],
                           u: list[float], sigma: float, clamped: list[bool],
                           z: np.ndarray | None) -> tuple[list[float], float, list[bool]]:
        """(4.47): block the joints at a limit that ``u`` pushes further out and solve again.

        (4.47) tests the sign of the unclamped command; re-solving can push another joint into
        its limit, so this repeats until the blocked set stops growing (at most n times).  With
        ``limit_lookahead`` a joint counts as at its limit once this tick's command would take it
        there: it stops short of the limit instead of passing it by up to a tick.
        """
        cfg = self.config
        for _ in range(self._n):
            q_test = ([qi + ui * cfg.period for qi, ui in zip(q_arm, u[nb:], strict=True)]
                      if cfg.limit_lookahead else q_arm)
            blocked = blocked_joints(q_test, u[nb:], self._q_min, self._q_max, "modified",
                                     cfg.limit_tolerance)
            if not any(bj and not c for bj, c in zip(blocked, clamped, strict=True)):
                break
            clamped = [bj or c for bj, c in zip(blocked, clamped, strict=True)]
            u, sigma = self._clamped_solve(Am, b, nb, clamped, z)
        return u, sigma, clamped

    def _limited(self, u_f: list[float], q_dot_cmd: list[float] | None
                 ) -> tuple[list[float], list[float] | None, float]:
        """``(u_f, q_dot_cmd, scale)`` within the speed limits (direction kept) and, with
        ``limit_acceleration``, within the acceleration limits of the last command sent."""
        cfg = self.config
        scale = saturation_scale(u_f, self._u_max_t)
        if scale < 1.0:
            u_f = [scale * v for v in u_f]
            if q_dot_cmd is not None:
                q_dot_cmd = [scale * v for v in q_dot_cmd]
        self.acceleration_scale, self.acceleration_kept = 1.0, True
        if cfg.limit_acceleration:
            if self._du_max is None or self._du_max[0] != cfg.period:
                self._du_max = (cfg.period, (self.a_max * cfg.period).tolist())
            u_f, s, kept = limit_acceleration(u_f, self._u_prev, self._du_max[1])
            self.acceleration_scale, self.acceleration_kept = s, kept
            if q_dot_cmd is not None and s < 1.0:
                # The generator's state is what was sent (no wind-up): the scaled command, or
                # where the direction could not be kept, the rates the sent command produces.
                q_dot_cmd = [s * v for v in q_dot_cmd] if kept else None
        self._u_prev = u_f
        return u_f, q_dot_cmd, scale

    def _near_limit(self, q_arm: list[float]) -> bool:
        """Whether any arm joint is near a limit (else nothing can clamp): a cheap pre-check.

        Twice the tolerance, so that rounding in ``hi - q`` versus ``hi - tol`` cannot miss a joint
        :func:`blocked_joints` would block; that function decides exactly.
        """
        tol = 2.0 * self.config.limit_tolerance
        if self.config.limit_lookahead:
            tol += self._joint_speed_max * self.config.period  # a tick at the fastest speed
        return min(map(sub, self._q_max, q_arm)) <= tol or min(map(sub, q_arm, self._q_min)) <= tol

    def _clamped_solve(self, Am: np.ndarray, b: np.ndarray, nb: int, clamped: list[bool],
                       z: np.ndarray | None) -> tuple[list[float], float]:
        """The damped solve with clamped arm columns (and a fixed base's) zeroed (4.47, 2.3)."""
        if not self._base_fixed and not any(clamped):
            u, sigma = damped_pinv_solve(Am, b, self.config.damping, self.config.singular_region,
                                         z)
            return u.tolist(), sigma
        active = np.array([not self._base_fixed] * nb + [not c for c in clamped])
        u, sigma = clamped_damped_solve(Am, b, self.config.damping, self.config.singular_region,
                                        active, z)
        return u.tolist(), sigma

    def result(self, u_f: np.ndarray, q_dot: np.ndarray, state: WholeBodyState,
               clamped: np.ndarray, scale: float, sigma: float, t: float,
               x_err: tuple[float, ...]) -> StepResult:
        """Pack a tick's outcome; ``x_err`` is ``x_ref* x`` (short way)."""
        return StepResult(
            u_f=u_f,
            wheel_speeds=u_f[:2],
            arm_rates=u_f[2:],
            base_twist=np.array(self.model.base.body_speeds(*u_f[:2].tolist())),
            q_dot=q_dot,
            x=state.x,
            x_err=np.array(x_err),
            error_norm=dq.error_norm_t(x_err),
            saturation_scale=scale,
            clamped=clamped,
            sigma=sigma,
            t=t,
        )


class ControlLaw:
    """What both laws share: the model, the settings, the solver, and their life cycle.

    A law builds its task in :meth:`step`; :meth:`reconfigure` swaps settings between ticks and
    :meth:`reset` tells it the robot is at rest.  Subclasses keep their own state in
    :meth:`_configured` (called on every new configuration) and :meth:`reset`.
    """

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self.config = config
        self.solver = WholeBodySolver(model, config)
        self._configured()

    def _configured(self) -> None:
        """Derive what the kernels take from :attr:`config` (nothing by default)."""

    def reconfigure(self, config: ControllerConfig) -> None:
        """Use new gains from the next tick on, keeping the law's state (no jump)."""
        self.config = config
        self.solver.config = config
        self._configured()

    def reset(self) -> None:
        """The robot is at rest: the acceleration limit counts the next change from zero."""
        self.solver.reset()

    def step(self, q: np.ndarray, reference: Reference, t: float = 0.0) -> StepResult:
        """One control tick at configuration ``q`` (3 + n,) towards ``reference``; time in s."""
        raise NotImplementedError

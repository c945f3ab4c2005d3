"""What both control laws share: the reference, the step result, input mapping, limits.

A law turns the current configuration and the reference into a task-space equation
``A(q) q_dot = b`` in holonomic coordinates (``q_dot = [x_dot, y_dot, phi_dot, theta_dot]``).
:class:`WholeBodySolver` then solves it for the robot's feasible inputs
``u_f = [w_right, w_left, theta_dot_1..n]`` (rad/s):

* ``base_mapping = "nonholonomic_jacobian"``: substitute ``q_dot = G(phi) [v, w, theta_dot]`` with
  ``G = blkdiag(Gamma(phi), I)`` (4.21) and solve ``(A G)^dagger b`` directly for the base's body
  speeds, so every command is feasible by construction (docs/nonholonomic_mapping.md);
* ``base_mapping = "thesis_remap"``: solve ``A^dagger b`` in holonomic coordinates and remap the
  base part with ``F = blkdiag(D C^-1 B, I)`` (4.26, 4.27), as the thesis does.

Joint limits clamp Jacobian columns (4.47 or 2.3) and the result is scaled as a whole to the wheel
and joint speed limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ControllerConfig
from whole_body_control.control.limits import blocked_joints, saturation_scale
from whole_body_control.control.solver import clamped_damped_solve
from whole_body_control.kinematics.whole_body import WholeBody, WholeBodyState

__all__ = ["Reference", "StepResult", "WholeBodySolver", "ZERO_TWIST"]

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


@dataclass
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
        self._q_mid = 0.5 * (model.q_max + model.q_min)
        self._q_half_range = 0.5 * (model.q_max - model.q_min)

    # ------------------------------------------------------------------ mappings
    def feasible_to_holonomic(self, u_f: np.ndarray, phi: float) -> np.ndarray:
        """Holonomic rates ``q_dot`` (3 + n,) that wheel speeds and joint rates ``u_f`` produce."""
        v, w = self.model.base.body_speeds(u_f[:2])
        q_dot = np.empty(3 + self._n)
        q_dot[0], q_dot[1], q_dot[2] = v * math.cos(phi), v * math.sin(phi), w
        q_dot[3:] = u_f[2:]
        return q_dot

    def solve(self, A: np.ndarray, b: np.ndarray, state: WholeBodyState) -> tuple[
            np.ndarray, np.ndarray, np.ndarray, float, float]:
        """``(u_f, q_dot_command, clamped, scale, sigma)`` for the task ``A q_dot = b``.

        ``q_dot_command`` is the holonomic command before remapping (the thesis's ``u`` of 4.19);
        for the nonholonomic Jacobian it equals the executed rates.  ``sigma`` is the smallest task
        singular value of the (clamped) system that was solved.
        """
        cfg, model, n = self.config, self.model, self._n
        q = state.q
        phi = float(q[2])
        nonholonomic = cfg.base_mapping == "nonholonomic_jacobian"
        w_rot = 1.0 / model.config.base.lookahead_distance if cfg.lookahead_weighting else 1.0
        if nonholonomic:
            # (A G) with G = blkdiag(Gamma(phi), I): columns for v, w, theta_dot.
            Am = np.empty((8, 2 + n))
            Am[:, 0] = (A[:, 0] * math.cos(phi) + A[:, 1] * math.sin(phi)) * cfg.base_weight
            Am[:, 1] = A[:, 2] * cfg.base_weight * w_rot
            Am[:, 2:] = A[:, 3:]
            nb = 2
        else:
            Am = A
            nb = 3
        active = np.ones(nb + n, dtype=bool)
        if self._base_fixed:
            active[:nb] = False
        clamped = np.zeros(n, dtype=bool)
        if cfg.clamping == "original":
            clamped = blocked_joints(q[3:], None, model.q_min, model.q_max, "original",
                                     cfg.limit_tolerance)
            active[nb:] = ~clamped
        z = None
        if cfg.joint_centering_gain > 0.0:
            # Liegeois-style gradient towards mid-range, projected into the null space.
            z = np.zeros(nb + n)
            z[nb:] = -cfg.joint_centering_gain * (q[3:] - self._q_mid) / self._q_half_range
        u, sigma = clamped_damped_solve(Am, b, cfg.damping, cfg.singular_region, active, z)
        if cfg.clamping == "modified":
            # (4.47) tests the sign of the unclamped command; re-solving can push another joint
            # into its limit, so repeat until the blocked set stops growing (at most n times).
            for _ in range(n):
                newly = blocked_joints(q[3:], u[nb:], model.q_min, model.q_max, "modified",
                                       cfg.limit_tolerance) & ~clamped
                if not newly.any():
                    break
                clamped |= newly
                active[nb:] = ~clamped
                u, sigma = clamped_damped_solve(Am, b, cfg.damping, cfg.singular_region,
                                                active, z)
        u_f = np.empty(2 + n)
        if nonholonomic:
            vw = u[:2] * cfg.base_weight
            vw[1] *= w_rot
            u_f[:2] = model.base.wheel_speeds(vw[0], vw[1])
            q_dot_cmd = None
        else:
            u_f[:2] = model.base.remap(phi) @ u[:3]  # (4.26)
            q_dot_cmd = u
        u_f[2:] = u[nb:]
        scale = saturation_scale(u_f, self.u_max)
        if scale < 1.0:
            u_f *= scale
            if q_dot_cmd is not None:
                q_dot_cmd = q_dot_cmd * scale
        if q_dot_cmd is None:
            q_dot_cmd = self.feasible_to_holonomic(u_f, phi)
        return u_f, q_dot_cmd, clamped, scale, sigma

    def result(self, u_f: np.ndarray, q_dot: np.ndarray, state: WholeBodyState,
               x_ref: np.ndarray, clamped: np.ndarray, scale: float, sigma: float,
               t: float) -> StepResult:
        x_err = dq.pose_error(state.x, x_ref)
        return StepResult(
            u_f=u_f,
            wheel_speeds=u_f[:2],
            arm_rates=u_f[2:],
            base_twist=self.model.base.body_speeds(u_f[:2]),
            q_dot=q_dot,
            x=state.x,
            x_err=x_err,
            error_norm=dq.error_norm(x_err),
            saturation_scale=scale,
            clamped=clamped,
            sigma=sigma,
            t=t,
        )

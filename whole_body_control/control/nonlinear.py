"""The thesis's nonlinear whole-body law: a dynamic trajectory generator on unit dual quaternions.

Per tick (T = ``config.period``):

* error ``x~ = x_d* x_wb`` (4.8), shortest sign; body twist of the end effector
  ``xi_wb = 2 x_wb* vec8^-1(J_wb q_dot_wb)`` (4.17) from the last command;
* error twist ``xi~ = xi_wb - Ad(x~*) xi_d`` (4.10);
* feedback-linearizing input ``U = -kp log x~ - kv xi~ + Ad(x~*) xi_d_dot + (Ad(x~*) xi_d) x xi~``
  (4.14), so that ``d xi~/dt = -kp log x~ - kv xi~`` (4.15);
* twist input ``u_xi = T U + xi_wb`` (4.18) and the whole-body task
  ``J_wb q_dot = vec8(1/2 x_wb u_xi)`` (4.19), solved by :class:`WholeBodySolver`;
* adaptive ``kp = kp_bar A1 / A2`` (4.39), ``kp_bar`` where ``A2 = 0`` (4.44), bounded to
  ``[kp_min_ratio, kp_max_ratio] * kp_bar`` (docs/nonholonomic_mapping.md explains why a bound is
  needed: ``A1 / A2`` changes sign where ``xi~`` is orthogonal to ``log x~``).

The generator's state is ``q_dot_wb``, the last command.  :meth:`NonlinearController.reset` clears
it (after a halt the robot is at rest).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import Reference, StepResult, WholeBodySolver
from whole_body_control.kinematics.whole_body import WholeBody

__all__ = ["NonlinearController", "adaptive_kp_terms", "lyapunov_terms"]

# |A2| below this is treated as A2 = 0 in (4.44).
_A2_EPS = 1e-12


def adaptive_kp_terms(log_err: Sequence[float], twist_err: Sequence[float],
                      x_err: Sequence[float], error_log: str = "body") -> tuple[float, float]:
    """``(A1, A2)`` of (4.33) and (4.37) for ``log x~`` (8,), ``xi~`` (8,) and ``x~`` (8,).

    ``A1 = <P log x~, d/dt P log x~> + <D log x~, d/dt D log x~>`` along ``dx~/dt = 1/2 x~ xi~``
    (4.11), in closed form (checked against finite differences in the tests).  The rotation part
    of both logs is ``phi/2`` and ``<phi, d phi/dt> = <phi, w>`` (the rotation vector's rate
    differs from the angular velocity only orthogonally to ``phi``).  The translation part is
    ``p/2``:

    * ``error_log="spatial"`` (3.13): ``dp/dt = v_s - p x w_s`` with
      ``w_s + eps v_s = Ad(x~) xi~``, so ``A1 = (<phi, w> + <p, v_s>) / 4``, and ``A1 / A2``
      changes sign for large rotation errors;
    * ``error_log="body"`` (3.8): ``dp^b/dt = v - w x p^b``, so ``A1 = A2 / 2`` identically.
    """
    _, l1, l2, l3, _, l5, l6, l7 = log_err
    _, t1, t2, t3, _, t5, t6, t7 = twist_err
    rot = l1 * t1 + l2 * t2 + l3 * t3
    A2 = rot + l5 * t5 + l6 * t6 + l7 * t7
    if error_log == "body":
        return 0.5 * A2, A2
    spatial = dq.ad_t(x_err, twist_err)
    return 0.5 * rot + 0.5 * (l5 * spatial[5] + l6 * spatial[6] + l7 * spatial[7]), A2


def lyapunov_terms(log_err: Sequence[float], twist_err: Sequence[float],
                   kp_bar: float) -> tuple[float, float, float]:
    """``(V, V_xi, V_log)`` of (4.28)-(4.30)."""
    _, t1, t2, t3, _, t5, t6, t7 = twist_err
    _, l1, l2, l3, _, l5, l6, l7 = log_err
    v_xi = t1 * t1 + t2 * t2 + t3 * t3 + t5 * t5 + t6 * t6 + t7 * t7
    v_log = kp_bar * (l1 * l1 + l2 * l2 + l3 * l3 + l5 * l5 + l6 * l6 + l7 * l7)
    return v_xi + v_log, v_xi, v_log


class NonlinearController:
    """Nonlinear feedback-linearization law (4.14)-(4.19) with adaptive gain (4.39, 4.44)."""

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self.config = config
        self.solver = WholeBodySolver(model, config)
        self._q_dot_prev = np.zeros(model.dof)

    def reconfigure(self, config: ControllerConfig) -> None:
        """Use new gains from the next tick on, keeping the law's state (no jump)."""
        self.config = config
        self.solver.config = config

    def reset(self) -> None:
        """Forget the generator's state (the last command): the robot is at rest."""
        self._q_dot_prev[:] = 0.0

    def step(self, q: np.ndarray, reference: Reference, t: float = 0.0) -> StepResult:
        """One control tick at configuration ``q`` (3 + n,) towards ``reference``; time in s."""
        cfg, model = self.config, self.model
        state = model.state(q)
        x = state.x_t
        x_err = dq.shortest_t(dq.mult_t(reference.x_ref_conj_t, x))  # (4.8)
        # (4.17): the end effector's body twist under the last command, 2 x* vec8^-1(J q_dot)
        # = Ad(x*) (Xi q_dot) with the spatial twist Jacobian.
        w0, w1, w2, m0, m1, m2 = (state.Xi @ self._q_dot_prev).tolist()
        xi_wb = dq.ad_t(dq.conj_t(x), (0.0, w0, w1, w2, 0.0, m0, m1, m2))
        if cfg.error_log == "body":
            log_err = dq.dq_log_body_t(x_err)
        else:
            log_err = tuple(dq.dq_log(np.array(x_err)).tolist())
        if cfg.tracking_feedforward and reference.moving:
            x_err_c = dq.conj_t(x_err)
            xi_d = dq.ad(np.array(x_err_c), reference.twist)  # Ad(x~*) xi_d
            twist_err_a = np.array(xi_wb) - xi_d  # (4.10)
            feedforward = (dq.ad(np.array(x_err_c), reference.twist_rate)
                           + dq.cross(xi_d, twist_err_a)).tolist()
            twist_err = tuple(twist_err_a.tolist())
        else:
            twist_err = xi_wb
            feedforward = (0.0,) * 8
        kp = self.gain(log_err, twist_err, x_err)
        kv, T = cfg.kv, cfg.period
        # (4.14) U = -kp log x~ - kv xi~ (+ feed-forward); (4.18) u_xi = T U + xi_wb
        # Both pure: the real parts (0 and 4) stay zero.
        Tkp, Tkv = T * kp, T * kv
        u_xi = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        for i in (1, 2, 3, 5, 6, 7):
            u_xi[i] = T * feedforward[i] - Tkp * log_err[i] - Tkv * twist_err[i] + xi_wb[i]
        # (4.19) J_wb q_dot = vec8(1/2 x_wb u_xi), with J_wb = 1/2 H-(x) P Xi, in the tangent
        # coordinates at x: (1/2 R Xi) q_dot = E^T vec8(1/2 x u_xi).
        M = dq.tangent_factor(x, 0.5) @ state.Xi
        c = np.array(dq.tangent_coordinates_t(x, dq.mult_t(x, u_xi), 0.5))
        u_f, q_dot_cmd, clamped, scale, sigma = self.solver.solve(M, c, state)
        if cfg.base_mapping == "thesis_remap" and cfg.twist_source == "executed":
            self._q_dot_prev = self.solver.feasible_to_holonomic(u_f, float(q[2]))
        else:
            self._q_dot_prev = q_dot_cmd
        res = self.solver.result(u_f, self._q_dot_prev, state, reference, clamped, scale,
                                 sigma, t, x_err)
        res.kp = kp
        res.V, res.V_xi, res.V_log = lyapunov_terms(log_err, twist_err, cfg.kp_bar)
        return res

    def gain(self, log_err: Sequence[float], twist_err: Sequence[float],
             x_err: Sequence[float]) -> float:
        """``kp`` of (4.39)/(4.44), bounded to ``[kp_min_ratio, kp_max_ratio] * kp_bar``."""
        cfg = self.config
        if not cfg.kp_adaptive:
            return cfg.kp_bar
        A1, A2 = adaptive_kp_terms(log_err, twist_err, x_err, cfg.error_log)
        if abs(A2) <= _A2_EPS:
            return cfg.kp_bar
        ratio = min(max(A1 / A2, cfg.kp_min_ratio), cfg.kp_max_ratio)
        return cfg.kp_bar * ratio

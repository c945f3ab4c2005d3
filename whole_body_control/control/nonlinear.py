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

import numpy as np

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import Reference, StepResult, WholeBodySolver
from whole_body_control.kinematics.whole_body import WholeBody

__all__ = ["NonlinearController", "adaptive_kp_terms", "lyapunov_terms"]

# |A2| below this is treated as A2 = 0 in (4.44).
_A2_EPS = 1e-12


def adaptive_kp_terms(log_err: np.ndarray, twist_err: np.ndarray, x_err: np.ndarray,
                      error_log: str = "body") -> tuple[float, float]:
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
    lp, ld = log_err[1:4], log_err[5:8]
    tp, td = twist_err[1:4], twist_err[5:8]
    rot = float(lp @ tp)
    A2 = rot + float(ld @ td)
    if error_log == "body":
        return 0.5 * A2, A2
    spatial = dq.ad(x_err, twist_err)
    return 0.5 * rot + 0.5 * float(ld @ spatial[5:8]), A2


def lyapunov_terms(log_err: np.ndarray, twist_err: np.ndarray,
                   kp_bar: float) -> tuple[float, float, float]:
    """``(V, V_xi, V_log)`` of (4.28)-(4.30)."""
    v_xi = float(twist_err @ twist_err)
    v_log = kp_bar * float(log_err @ log_err)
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
        x, x_d = state.x, reference.x_ref
        x_err = dq.pose_error(x, x_d)
        # (4.17): the end effector's body twist under the last command.
        xi_wb = 2.0 * dq.mult(dq.conj(x), state.J @ self._q_dot_prev)
        log_err = dq.dq_log_body(x_err) if cfg.error_log == "body" else dq.dq_log(x_err)
        x_err_c = dq.conj(x_err)
        if cfg.tracking_feedforward and (reference.twist.any() or reference.twist_rate.any()):
            xi_d = dq.ad(x_err_c, reference.twist)  # Ad(x~*) xi_d
            twist_err = xi_wb - xi_d  # (4.10)
            feedforward = dq.ad(x_err_c, reference.twist_rate) + dq.cross(xi_d, twist_err)
        else:
            twist_err = xi_wb
            feedforward = None
        kp = self.gain(log_err, twist_err, x_err)
        U = -kp * log_err - cfg.kv * twist_err  # (4.14)
        if feedforward is not None:
            U += feedforward
        u_xi = cfg.period * U + xi_wb  # (4.18)
        b = 0.5 * dq.mult(x, u_xi)  # vec8(1/2 x_wb u_xi) of (4.19)
        u_f, q_dot_cmd, clamped, scale, sigma = self.solver.solve(state.J, b, state)
        if cfg.base_mapping == "thesis_remap" and cfg.twist_source == "executed":
            self._q_dot_prev = self.solver.feasible_to_holonomic(u_f, float(q[2]))
        else:
            self._q_dot_prev = q_dot_cmd
        res = self.solver.result(u_f, self._q_dot_prev, state, x_d, clamped, scale,
                                  sigma, t)
        res.kp = kp
        res.V, res.V_xi, res.V_log = lyapunov_terms(log_err, twist_err, cfg.kp_bar)
        return res

    def gain(self, log_err: np.ndarray, twist_err: np.ndarray, x_err: np.ndarray) -> float:
        """``kp`` of (4.39)/(4.44), bounded to ``[kp_min_ratio, kp_max_ratio] * kp_bar``."""
        cfg = self.config
        if not cfg.kp_adaptive:
            return cfg.kp_bar
        A1, A2 = adaptive_kp_terms(log_err, twist_err, x_err, cfg.error_log)
        if abs(A2) <= _A2_EPS:
            return cfg.kp_bar
        ratio = min(max(A1 / A2, cfg.kp_min_ratio), cfg.kp_max_ratio)
        return cfg.kp_bar * ratio

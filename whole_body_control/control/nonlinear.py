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

Discrete time leaves open *where* (4.17) evaluates the last command's twist.  Regulating to a
fixed goal, the thesis's reading is kept: at the current configuration.  Tracking a moving or
planned reference, it is the twist the robot executed during the last tick, at the configuration
that command was computed for: re-evaluating it at the new configuration adds ``T J_dot q_dot``
to the generator every tick, which the feed-forward ``Ad(x~*) xi_d_dot`` already contains, and the
doubled term made the tracking error grow steadily (to 0.03 over a 4 s drive with the default
gains; docs/reaching_and_tracking.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import ControlLaw, Reference, StepResult
from whole_body_control.control.qp import qp_tick_t
from whole_body_control.control.solver import (
    SolveResult,
    SolverSettings,
    feasible_to_holonomic_t,
    nonholonomic_t,
    whole_body_solve_t,
)
from whole_body_control.jit import jit, pack
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody, whole_body_state_t

__all__ = [
    "NonlinearController",
    "NonlinearGains",
    "NonlinearTick",
    "adaptive_gain_t",
    "adaptive_kp_terms",
    "kp_terms_t",
    "lyapunov_terms_t",
    "nonlinear_qp_tick_t",
    "nonlinear_task_t",
    "nonlinear_tick_t",
]

# |A2| below this is treated as A2 = 0 in (4.44).
_A2_EPS = 1e-12


class NonlinearGains(NamedTuple):
    """The law's settings as its kernels take them: by name, so two floats cannot be swapped."""

    #: ``error_log == "body"``: the body-frame log (3.8) rather than the spatial one (3.13)
    body_log: bool
    #: the adaptive gain (4.39) rather than the constant ``kp_bar``
    adaptive: bool
    kp_bar: float
    kp_min_ratio: float
    kp_max_ratio: float
    kv: float
    #: the control period T (s)
    period: float
    #: ``tracking_feedforward``: the moving reference's twist and its rate enter (4.14)
    feedforward: bool
    #: ``twist_source == "executed"``: the generator's state is the rates the sent command
    #: produces (with the thesis's remap), not the holonomic command
    executed_twist: bool

    @classmethod
    def from_config(cls, config: ControllerConfig) -> NonlinearGains:
        """The gains of a controller configuration."""
        return cls(config.error_log == "body", config.kp_adaptive, config.kp_bar,
                   config.kp_min_ratio, config.kp_max_ratio, config.kv, config.period,
                   config.tracking_feedforward, config.twist_source == "executed")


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
    return kp_terms_t(tuple(log_err), tuple(twist_err), tuple(x_err), error_log == "body")


@jit
def kp_terms_t(log_err: Sequence[float], twist_err: Sequence[float], x_err: Sequence[float],
               body_log: bool) -> tuple[float, float]:
    """:func:`adaptive_kp_terms` on plain floats (``body_log``: ``error_log == "body"``)."""
    _, l1, l2, l3, _, l5, l6, l7 = log_err
    _, t1, t2, t3, _, t5, t6, t7 = twist_err
    rot = l1 * t1 + l2 * t2 + l3 * t3
    A2 = rot + l5 * t5 + l6 * t6 + l7 * t7
    if body_log:
        return 0.5 * A2, A2
    spatial = dq.ad_t(x_err, twist_err)
    return 0.5 * rot + 0.5 * (l5 * spatial[5] + l6 * spatial[6] + l7 * spatial[7]), A2


@jit
def adaptive_gain_t(log_err: Sequence[float], twist_err: Sequence[float],
                    x_err: Sequence[float], gains: NonlinearGains) -> float:
    """``kp`` of (4.39)/(4.44), bounded to ``[kp_min_ratio, kp_max_ratio] * kp_bar``."""
    if not gains.adaptive:
        return gains.kp_bar
    A1, A2 = kp_terms_t(log_err, twist_err, x_err, gains.body_log)
    if abs(A2) <= _A2_EPS:
        return gains.kp_bar
    return gains.kp_bar * min(max(A1 / A2, gains.kp_min_ratio), gains.kp_max_ratio)


@jit
def lyapunov_terms_t(log_err: Sequence[float], twist_err: Sequence[float],
                     kp_bar: float) -> tuple[float, float, float]:
    """``(V, V_xi, V_log)`` of (4.28)-(4.30)."""
    _, t1, t2, t3, _, t5, t6, t7 = twist_err
    _, l1, l2, l3, _, l5, l6, l7 = log_err
    v_xi = t1 * t1 + t2 * t2 + t3 * t3 + t5 * t5 + t6 * t6 + t7 * t7
    v_log = kp_bar * (l1 * l1 + l2 * l2 + l3 * l3 + l5 * l5 + l6 * l6 + l7 * l7)
    return v_xi + v_log, v_xi, v_log


@jit
def nonlinear_task_t(x: tuple[float, ...], Xi: np.ndarray, x_prev: tuple[float, ...],
                     Xi_prev: np.ndarray, x_ref_conj: tuple[float, ...],
                     q_dot_prev: np.ndarray, twist: tuple[float, ...],
                     twist_rate: tuple[float, ...], feedforward: bool,
                     gains: NonlinearGains):
    """One tick of the law up to the whole-body task: ``(M, c, x_err, log_err, twist_err, kp)``.

    ``x`` (8-tuple) and ``Xi`` (6, 3 + n): the state's pose and spatial twist Jacobian;
    ``x_prev``, ``Xi_prev``: where the last command's twist is evaluated (module doc);
    ``x_ref_conj``: the goal's conjugate; ``q_dot_prev`` (3 + n,): the last command;
    ``twist`` / ``twist_rate``: the goal's body twist and its rate (used with ``feedforward``);
    ``gains``: the law's settings.
    ``M`` (6, 3 + n) and ``c`` (6,) are the task ``M q_dot = c`` in tangent coordinates at ``x``.
    """
    x_err = dq.shortest_t(dq.mult_t(x_ref_conj, x))  # (4.8)
    # (4.17): the end effector's body twist under the last command, 2 x* vec8^-1(J q_dot)
    # = Ad(x*) (Xi q_dot) with the spatial twist Jacobian.
    w0 = w1 = w2 = m0 = m1 = m2 = 0.0
    for k in range(Xi_prev.shape[1]):
        r = q_dot_prev[k]
        w0 += Xi_prev[0, k] * r
        w1 += Xi_prev[1, k] * r
        w2 += Xi_prev[2, k] * r
        m0 += Xi_prev[3, k] * r
        m1 += Xi_prev[4, k] * r
        m2 += Xi_prev[5, k] * r
    xi_wb = dq.ad_t(dq.conj_t(x_prev), (0.0, w0, w1, w2, 0.0, m0, m1, m2))
    log_err = dq.dq_log_body_t(x_err) if gains.body_log else dq.dq_log_t(x_err)
    if feedforward:
        x_err_c = dq.conj_t(x_err)
        d0, d1, d2, d3, d4, d5, d6, d7 = dq.ad_t(x_err_c, twist)  # Ad(x~*) xi_d
        b0, b1, b2, b3, b4, b5, b6, b7 = xi_wb
        # (4.10) xi~ = xi_wb - Ad(x~*) xi_d; feed-forward Ad(x~*) xi_d_dot + (Ad(x~*) xi_d) x xi~
        twist_err = (b0 - d0, b1 - d1, b2 - d2, b3 - d3, b4 - d4, b5 - d5, b6 - d6, b7 - d7)
        f = dq.ad_t(x_err_c, twist_rate)
        g = dq.cross_t((d0, d1, d2, d3, d4, d5, d6, d7), twist_err)
        ff = (f[0] + g[0], f[1] + g[1], f[2] + g[2], f[3] + g[3], f[4] + g[4], f[5] + g[5],
              f[6] + g[6], f[7] + g[7])
    else:
        twist_err = (xi_wb[0], xi_wb[1], xi_wb[2], xi_wb[3], xi_wb[4], xi_wb[5], xi_wb[6],
                     xi_wb[7])
        ff = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    kp = adaptive_gain_t(log_err, twist_err, x_err, gains)
    # (4.14) U = -kp log x~ - kv xi~ (+ feed-forward); (4.18) u_xi = T U + xi_wb.
    # Both pure: the real parts (0 and 4) stay zero.
    T = gains.period
    Tkp, Tkv = T * kp, T * gains.kv
    u = (0.0,
         T * ff[1] - Tkp * log_err[1] - Tkv * twist_err[1] + xi_wb[1],
         T * ff[2] - Tkp * log_err[2] - Tkv * twist_err[2] + xi_wb[2],
         T * ff[3] - Tkp * log_err[3] - Tkv * twist_err[3] + xi_wb[3],
         0.0,
         T * ff[5] - Tkp * log_err[5] - Tkv * twist_err[5] + xi_wb[5],
         T * ff[6] - Tkp * log_err[6] - Tkv * twist_err[6] + xi_wb[6],
         T * ff[7] - Tkp * log_err[7] - Tkv * twist_err[7] + xi_wb[7])
    # (4.19) J_wb q_dot = vec8(1/2 x_wb u_xi), with J_wb = 1/2 H-(x) P Xi, in the tangent
    # coordinates at x: (1/2 R Xi) q_dot = E^T vec8(1/2 x u_xi).
    M = dq.tangent_apply_t(x, 0.5, Xi)
    c = np.empty(6)
    c[0], c[1], c[2], c[3], c[4], c[5] = dq.tangent_coordinates_t(x, dq.mult_t(x, u), 0.5)
    return M, c, x_err, log_err, twist_err, kp


class NonlinearTick(NamedTuple):
    """What :func:`nonlinear_tick_t` returns: the solve's outcome, the generator's next state,
    the error and the law's internals for the status, this tick's pose and twist Jacobian."""

    solve: SolveResult
    #: the generator's next state (module doc)
    q_dot: np.ndarray
    x_err: tuple[float, ...]
    kp: float
    V: float
    V_xi: float
    V_log: float
    x: tuple[float, ...]
    Xi: np.ndarray


@jit
def nonlinear_tick_t(qs: np.ndarray, kin: tuple, ref: tuple, prev: tuple, u_prev: np.ndarray,
                     gains_packed: np.ndarray, settings: np.ndarray) -> NonlinearTick:
    """One whole tick of the law: its task (:func:`nonlinear_task_t`) solved for the robot's
    inputs (:func:`~whole_body_control.control.solver.whole_body_solve_t`).

    ``qs``: this tick's configuration; ``kin``: the model's
    :attr:`~whole_body_control.model.WholeBody.kinematics`; ``ref``: the reference's
    :attr:`~whole_body_control.control.common.Reference.kernel`; ``prev``: ``(x, Xi, have,
    q_dot)``, the last tick's pose and spatial twist Jacobian (where a tracked reference
    evaluates the last command, module doc; ``have`` False before the first tick) and the
    generator's state; ``u_prev``: the last command sent; ``gains_packed`` and ``settings``: the
    :class:`NonlinearGains` and :class:`~whole_body_control.control.solver.SolverSettings`
    :func:`~whole_body_control.jit.pack`-ed.
    """
    gains, st = gains_packed[0], settings[0]
    _, _, _, moving, planned, q_ref, u_ref = ref
    M, c, x_err, log_err, twist_err, kp, x, Xi = _tick_task_t(qs, kin, ref, prev, gains)
    s = whole_body_solve_t(M, c, qs, moving, planned, q_ref, u_ref, u_prev, st)
    q_dot, V, V_xi, V_log = _tick_end_t(s.u_f, s.q_dot, qs, moving, planned, log_err,
                                        twist_err, gains, st)
    return NonlinearTick(s, q_dot, x_err, kp, V, V_xi, V_log, x, Xi)


@jit
def _tick_task_t(qs: np.ndarray, kin: tuple, ref: tuple, prev: tuple, gains: NonlinearGains):
    """:func:`nonlinear_tick_t` up to the task: ``(M, c, x_err, log_err, twist_err, kp, x, Xi)``
    (:func:`nonlinear_task_t`'s, and this tick's pose and twist Jacobian)."""
    x_ref_conj, twist, twist_rate, moving, planned, _, _ = ref
    x_prev, Xi_prev, have_prev, q_dot_prev = prev
    x, Xi = whole_body_state_t(qs, kin)
    xp, Xp = (x_prev, Xi_prev) if (moving or planned) and have_prev else (x, Xi)
    M, c, x_err, log_err, twist_err, kp = nonlinear_task_t(
        x, Xi, xp, Xp, x_ref_conj, q_dot_prev, twist, twist_rate, gains.feedforward and moving,
        gains)
    return M, c, x_err, log_err, twist_err, kp, x, Xi


@jit
def _tick_end_t(u_f: np.ndarray, q_dot: np.ndarray, qs: np.ndarray, moving: bool,
                planned: bool, log_err: tuple, twist_err: tuple, gains: NonlinearGains,
                st: SolverSettings) -> tuple[np.ndarray, float, float, float]:
    """:func:`nonlinear_tick_t` after the solve: the generator's next state (the solve's
    holonomic command, or with ``executed_twist`` the rates the command sent produces) and the
    Lyapunov terms."""
    if gains.executed_twist and not nonholonomic_t(st.base_mapping, moving, planned):
        q_dot = feasible_to_holonomic_t(u_f, qs[2], st.wheel_radius, st.half_wheel_separation)
    V, V_xi, V_log = lyapunov_terms_t(log_err, twist_err, gains.kp_bar)
    return q_dot, V, V_xi, V_log


@jit
def _qp_task_plain_t(qs: np.ndarray, kin: tuple, ref: tuple, prev: tuple,
                     gains_packed: np.ndarray) -> tuple:
    """:func:`_tick_task_t` for a Python caller (``solver: qp``: the solve is daqp's)."""
    return _tick_task_t(qs, kin, ref, prev, gains_packed[0])


@jit
def _qp_end_plain_t(u_f: np.ndarray, q_dot: np.ndarray, qs: np.ndarray, moving: bool,
                    planned: bool, log_err: tuple, twist_err: tuple, gains_packed: np.ndarray,
                    settings: np.ndarray) -> tuple[np.ndarray, float, float, float]:
    """:func:`_tick_end_t` for a Python caller."""
    return _tick_end_t(u_f, q_dot, qs, moving, planned, log_err, twist_err, gains_packed[0],
                       settings[0])


@jit
def nonlinear_qp_tick_t(qs: np.ndarray, kin: tuple, ref: tuple, prev: tuple,
                        u_prev: np.ndarray, gains_packed: np.ndarray, settings: np.ndarray,
                        collision: np.ndarray, obstacles: np.ndarray, rows: np.ndarray,
                        turn_wheel_acceleration: float, self_collision: bool
                        ) -> tuple[NonlinearTick, float]:
    """:func:`nonlinear_tick_t` with ``solver: qp``: the task (:func:`_tick_task_t`), the
    solve (:func:`~whole_body_control.control.qp.qp_tick_t`, daqp's C entry; the last five
    arguments are its) and the generator's next state (:func:`_tick_end_t`); the tick and
    the clearance."""
    _, _, _, moving, planned, _, _ = ref
    M, c, x_err, log_err, twist_err, kp, x, Xi = _tick_task_t(qs, kin, ref, prev,
                                                              gains_packed[0])
    s, clearance = qp_tick_t(M, c, qs, ref, u_prev, settings, kin, collision, obstacles, rows,
                             turn_wheel_acceleration, self_collision)
    q_dot, V, V_xi, V_log = _tick_end_t(s.u_f, s.q_dot, qs, moving, planned, log_err,
                                        twist_err, gains_packed[0], settings[0])
    return NonlinearTick(s, q_dot, x_err, kp, V, V_xi, V_log, x, Xi), clearance


@jit
def _nonlinear_qp_tick_plain_t(qs: np.ndarray, ref: tuple, prev: tuple, u_prev: np.ndarray,
                               gains_packed: np.ndarray, settings: np.ndarray, kin: tuple,
                               collision: np.ndarray, obstacles: np.ndarray, rows: np.ndarray,
                               turn_wheel_acceleration: float, self_collision: bool) -> tuple:
    """:func:`nonlinear_qp_tick_t` for a Python caller: the fields of
    :func:`_nonlinear_tick_plain_t` and the clearance."""
    tick, clearance = nonlinear_qp_tick_t(qs, kin, ref, prev, u_prev, gains_packed, settings,
                                          collision, obstacles, rows, turn_wheel_acceleration,
                                          self_collision)
    return (tick.solve[:], *tick[1:], clearance)


@jit
def _nonlinear_tick_plain_t(qs: np.ndarray, kin: tuple, ref: tuple, prev: tuple,
                            u_prev: np.ndarray, gains_packed: np.ndarray,
                            settings: np.ndarray) -> tuple:
    """:func:`nonlinear_tick_t` for a Python caller: the same fields as plain tuples (numba
    hands those back several times faster than NamedTuples), unpacked by name by
    :meth:`NonlinearController.step`."""
    tick = nonlinear_tick_t(qs, kin, ref, prev, u_prev, gains_packed, settings)
    return (tick.solve[:], *tick[1:])


class NonlinearController(ControlLaw):
    """Nonlinear feedback-linearization law (4.14)-(4.19) with adaptive gain (4.39, 4.44)."""

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self._q_dot_prev = np.zeros(model.dof)
        self._prev: tuple[tuple[float, ...], np.ndarray] | None = None  # (x, Xi) of last tick
        super().__init__(model, config)

    def _configured(self) -> None:
        self._gains = pack(NonlinearGains.from_config(self.config))
        # A stand-in for the last tick's pose and Jacobian before the first (read by no kernel).
        self._no_prev = ((1.0,) + (0.0,) * 7, np.zeros((6, self.model.dof)))

    def reset(self) -> None:
        """Forget the generator's state (the last command): the robot is at rest."""
        self._q_dot_prev = np.zeros(self.model.dof)
        self._prev = None
        super().reset()

    def step(self, q: np.ndarray, reference: Reference, t: float = 0.0) -> StepResult:
        """One control tick at configuration ``q`` (3 + n,) towards ``reference``; time in s."""
        x_prev, Xi_prev = self._no_prev if self._prev is None else self._prev
        solver = self.solver
        qs = np.ascontiguousarray(q, dtype=float)
        prev = (x_prev, Xi_prev, self._prev is not None, self._q_dot_prev)
        if self.config.solver == "qp" and self._fused_qp():
            (solve, self._q_dot_prev, x_err, kp, V, V_xi, V_log, x, Xi,
             clearance) = _nonlinear_qp_tick_plain_t(
                qs, reference.kernel, prev, solver.u_prev, self._gains, solver.settings,
                *self.qp_inputs())
        elif self.config.solver == "qp":
            M, c, x_err, log_err, twist_err, kp, x, Xi = _qp_task_plain_t(
                qs, self.model.kinematics, reference.kernel, prev, self._gains)
            solve, clearance = self._qp(M, c, qs, reference)
            self._q_dot_prev, V, V_xi, V_log = _qp_end_plain_t(
                solve[0], solve[1], qs, reference.moving, reference.kernel[4], log_err,
                twist_err, self._gains, solver.settings)
        else:
            solve, self._q_dot_prev, x_err, kp, V, V_xi, V_log, x, Xi = _nonlinear_tick_plain_t(
                qs, self.model.kinematics, reference.kernel, prev, solver.u_prev, self._gains,
                solver.settings)
            clearance = float("nan")
        self._prev = (x, Xi)
        res = self._result(solve, x, t, x_err, q_dot=self._q_dot_prev)
        res.kp, res.V, res.V_xi, res.V_log = kp, V, V_xi, V_log
        res.clearance = clearance
        return res

    def gain(self, log_err: Sequence[float], twist_err: Sequence[float],
             x_err: Sequence[float]) -> float:
        """``kp`` of (4.39)/(4.44), bounded to ``[kp_min_ratio, kp_max_ratio] * kp_bar``."""
        return adaptive_gain_t(tuple(log_err), tuple(twist_err), tuple(x_err), self._gains[0])

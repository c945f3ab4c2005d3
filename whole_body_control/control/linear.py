"""The classic linear whole-body law the thesis compares against (4.46).

``u_f = F N^dagger K vec8(1 - x~')`` with the left-invariant error ``x~' = x_wb* x_d`` and the
constrained Jacobian ``N = H-(x_d) C8 J_wb`` (Figueredo et al., 2013): ``d vec8(x~')/dt = N
q_dot``, so ``N q_dot = K vec8(1 - x~')`` makes every coefficient of ``1 - x~'`` decay at rate
``K``.  The effort is proportional to the error, hence the large initial command the thesis
criticises.

For a moving reference (``dx_d/dt = 1/2 x_d xi_d``, body twist ``xi_d``) the classic tracking
feed-forward of the DQ kinematic controller is added: ``d x~'/dt = x_dot* x_d + x* x_d_dot``, so
``N q_dot = K vec8(1 - x~') - vec8(1/2 x~' xi_d)`` keeps the same error dynamics while the goal
moves (``tracking_feedforward``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import ControlLaw, Reference, StepResult
from whole_body_control.control.qp import qp_tick_t
from whole_body_control.control.solver import SolveResult, whole_body_solve_t
from whole_body_control.jit import jit, pack
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import whole_body_state_t

__all__ = ["LinearController", "LinearGains", "LinearTick", "linear_qp_tick_t", "linear_task_t",
           "linear_tick_t"]


class LinearGains(NamedTuple):
    """The law's settings as its kernels take them (:func:`~whole_body_control.jit.pack`-ed)."""

    #: the scalar gain ``K`` of ``K = linear_gain * I`` (1/s)
    gain: float
    #: ``tracking_feedforward``: a moving reference's twist enters (module doc)
    feedforward: bool

    @classmethod
    def from_config(cls, config: ControllerConfig) -> LinearGains:
        """The gains of a controller configuration."""
        return cls(float(config.linear_gain), bool(config.tracking_feedforward))


class LinearTick(NamedTuple):
    """What :func:`linear_tick_t` returns: the solve's outcome, the error ``x_ref* x`` (short
    way) and the end-effector pose."""

    solve: SolveResult
    x_err: tuple[float, ...]
    x: tuple[float, ...]


class LinearController(ControlLaw):
    """Classic kinematic controller (4.46) with scalar gain ``K = linear_gain * I``; the law
    itself is stateless (the acceleration limit in its solver is not)."""

    def _configured(self) -> None:
        self._gains = pack(LinearGains.from_config(self.config))

    def step(self, q: np.ndarray, reference: Reference, t: float = 0.0) -> StepResult:
        """One control tick at configuration ``q`` (3 + n,) towards ``reference``; time in s."""
        solver = self.solver
        qs = np.ascontiguousarray(q, dtype=float)
        if self.config.solver == "qp" and self._fused_qp():
            solve, x_err, x, clearance = _linear_qp_tick_plain_t(
                qs, reference.kernel, solver.u_prev, self._gains, solver.settings,
                *self.qp_inputs())
        elif self.config.solver == "qp":
            M, c, x_err, x = _qp_task_plain_t(qs, self.model.kinematics, reference.kernel,
                                              self._gains)
            solve, clearance = self._qp(M, c, qs, reference)
        else:
            solve, x_err, x = _linear_tick_plain_t(qs, self.model.kinematics, reference.kernel,
                                                   solver.u_prev, self._gains, solver.settings)
            clearance = float("nan")
        res = self._result(solve, x, t, x_err)
        res.clearance = clearance
        return res


@jit
def linear_tick_t(qs: np.ndarray, kin: tuple, ref: tuple, u_prev: np.ndarray,
                  gains_packed: np.ndarray, settings: np.ndarray) -> LinearTick:
    """One whole tick of the law: its task (:func:`linear_task_t`) solved for the robot's
    inputs (:func:`~whole_body_control.control.solver.whole_body_solve_t`).

    ``qs``: the configuration; ``kin``: the model's
    :attr:`~whole_body_control.model.WholeBody.kinematics`; ``ref``: the reference's
    :attr:`~whole_body_control.control.common.Reference.kernel`; ``u_prev``: the last command
    sent; ``gains_packed`` and ``settings``: the :class:`LinearGains` and
    :class:`~whole_body_control.control.solver.SolverSettings` packed.
    """
    _, _, _, moving, planned, q_ref, u_ref = ref
    M, c, x_err, x = _tick_task_t(qs, kin, ref, gains_packed[0])
    s = whole_body_solve_t(M, c, qs, moving, planned, q_ref, u_ref, u_prev, settings[0])
    return LinearTick(s, x_err, x)


@jit
def _tick_task_t(qs: np.ndarray, kin: tuple, ref: tuple, gains: LinearGains) -> tuple:
    """:func:`linear_tick_t` up to the task: ``(M, c, x_err, x)``."""
    x_ref_conj, twist, _, moving, _, _, _ = ref
    x_ref = dq.conj_t(x_ref_conj)  # exact: a conjugate flips signs
    x, Xi = whole_body_state_t(qs, kin)
    M, c, x_err = linear_task_t(x, Xi, x_ref, x_ref_conj, gains.gain, twist,
                                gains.feedforward and moving)
    return M, c, x_err, x


@jit
def _qp_task_plain_t(qs: np.ndarray, kin: tuple, ref: tuple, gains_packed: np.ndarray
                     ) -> tuple:
    """:func:`_tick_task_t` for a Python caller (``solver: qp``: the solve is daqp's)."""
    return _tick_task_t(qs, kin, ref, gains_packed[0])


@jit
def linear_qp_tick_t(qs: np.ndarray, kin: tuple, ref: tuple, u_prev: np.ndarray,
                     gains_packed: np.ndarray, settings: np.ndarray, collision: np.ndarray,
                     obstacles: np.ndarray, rows: np.ndarray, turn_wheel_acceleration: float,
                     self_collision: bool) -> tuple[LinearTick, float]:
    """:func:`linear_tick_t` with ``solver: qp``: the task (:func:`_tick_task_t`) solved by
    :func:`~whole_body_control.control.qp.qp_tick_t` (daqp's C entry; the last five arguments
    are its); the tick and the clearance."""
    M, c, x_err, x = _tick_task_t(qs, kin, ref, gains_packed[0])
    s, clearance = qp_tick_t(M, c, qs, ref, u_prev, settings, kin, collision, obstacles, rows,
                             turn_wheel_acceleration, self_collision)
    return LinearTick(s, x_err, x), clearance


@jit
def _linear_qp_tick_plain_t(qs: np.ndarray, ref: tuple, u_prev: np.ndarray,
                            gains_packed: np.ndarray, settings: np.ndarray, kin: tuple,
                            collision: np.ndarray, obstacles: np.ndarray, rows: np.ndarray,
                            turn_wheel_acceleration: float, self_collision: bool) -> tuple:
    """:func:`linear_qp_tick_t` for a Python caller: ``(solve, x_err, x, clearance)``, the
    solve as a plain tuple."""
    tick, clearance = linear_qp_tick_t(qs, kin, ref, u_prev, gains_packed, settings, collision,
                                       obstacles, rows, turn_wheel_acceleration, self_collision)
    return tick.solve[:], tick.x_err, tick.x, clearance


@jit
def _linear_tick_plain_t(qs: np.ndarray, kin: tuple, ref: tuple, u_prev: np.ndarray,
                         gains_packed: np.ndarray, settings: np.ndarray) -> tuple:
    """:func:`linear_tick_t` for a Python caller, as plain tuples (see
    ``_nonlinear_tick_plain_t``)."""
    tick = linear_tick_t(qs, kin, ref, u_prev, gains_packed, settings)
    return (tick.solve[:], *tick[1:])


@jit
def linear_task_t(x: tuple[float, ...], Xi: np.ndarray, x_ref: tuple[float, ...],
                  x_ref_conj: tuple[float, ...], K: float, twist: tuple[float, ...],
                  feedforward: bool):
    """The task ``M q_dot = c`` of (4.46) in tangent coordinates, and the error ``x_ref* x``.

    ``x`` (8-tuple) and ``Xi`` (6, 3 + n): the state's pose and spatial twist Jacobian; ``K``:
    the scalar gain; ``twist``: the reference's body twist ``xi_d`` (8-tuple), used with
    ``feedforward`` (module doc).  Returns ``(M (6, 3 + n), c (6,), x_err)``; ``x_err`` is the
    short-way ``x_ref* x`` the status reports (the law itself runs on ``x~' = x* x_ref``).
    """
    err = dq.shortest_t(dq.mult_t(dq.conj_t(x), x_ref))
    # Short way: if the sign flipped, this is the representative -x_ref, the same pose.
    # N q_dot = vec8(d/dt x* x_d) = -1/2 xi_b x~' with the body twist xi_b = Ad(x*) Xi q_dot,
    # i.e. N = H-(x_d) C8 J_wb = -1/2 H-(x~') P Ad(x*) Xi: in the tangent coordinates at x~',
    # M = -1/2 R Ad(x*) Xi and c = E^T K vec8(1 - x~').
    M = dq.tangent_apply_t(err, -0.5, dq.twist_adjoint_apply_t(dq.conj_t(x), Xi))
    e0, e1, e2, e3, e4, e5, e6, e7 = err
    v = (K * (1.0 - e0), -K * e1, -K * e2, -K * e3, -K * e4, -K * e5, -K * e6, -K * e7)
    if feedforward:
        f = dq.mult_t(err, twist)  # x~' xi_d; K (1 - x~') - 1/2 x~' xi_d
        v = (v[0] - 0.5 * f[0], v[1] - 0.5 * f[1], v[2] - 0.5 * f[2], v[3] - 0.5 * f[3],
             v[4] - 0.5 * f[4], v[5] - 0.5 * f[5], v[6] - 0.5 * f[6], v[7] - 0.5 * f[7])
    c = np.empty(6)
    c[0], c[1], c[2], c[3], c[4], c[5] = dq.tangent_coordinates_t(err, v, 1.0)
    return M, c, dq.shortest_t(dq.mult_t(x_ref_conj, x))

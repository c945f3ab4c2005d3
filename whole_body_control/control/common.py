"""What both control laws share: the reference a tick aims at, the step result, and the law's
life cycle around its tick kernel (:class:`ControlLaw`).  The solve itself is
:mod:`whole_body_control.control.solver`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.qp import daqp_c, qp_program_t, qp_solve
from whole_body_control.control.solver import WholeBodySolver
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import FLOOR_ROW, ROW
from whole_body_control.model.whole_body import WholeBody

__all__ = ["ZERO_TWIST", "ControlLaw", "Reference", "StepResult"]

ZERO_TWIST = np.zeros(8)
ZERO_TWIST.setflags(write=False)
# A plan's configuration and rates where a reference has none (read by no kernel then).  Left
# writable, as a plan's arrays are: one compiled signature serves both (a read-only array
# would make numba compile the tick kernels again, for tens of seconds, at the first planned
# tick after an install).
_NO_PLAN = np.zeros(0)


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
    #: The reference as the laws' tick kernels take it (computed once per reference):
    #: ``(x_ref*, twist, twist_rate, moving, planned, q_ref, u_ref)``, the goal's conjugate and
    #: the twists as plain-float 8-tuples, ``planned`` whether ``q_ref``/``u_ref`` are set
    #: (empty arrays where not).  The kernels unpack it by these names.
    kernel: tuple = field(init=False, default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        moving = bool(self.moving_rows(self.twist, self.twist_rate))
        object.__setattr__(self, "moving", moving)
        x_ref = tuple(np.asarray(self.x_ref, float).tolist())
        planned = self.q_ref is not None and self.u_ref is not None
        object.__setattr__(self, "kernel", (
            dq.conj_t(x_ref), tuple(np.asarray(self.twist, float).tolist()),
            tuple(np.asarray(self.twist_rate, float).tolist()), moving, planned,
            self.q_ref if planned else _NO_PLAN, self.u_ref if planned else _NO_PLAN))

    @staticmethod
    def moving_rows(twist: np.ndarray, twist_rate: np.ndarray) -> np.ndarray:
        """Whether references with these twists (..., 8) and rates move (:attr:`moving`)."""
        return np.any(twist != 0.0, axis=-1) | np.any(twist_rate != 0.0, axis=-1)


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
    #: ``solver: qp``: the least distance between the robot's collision model and an obstacle
    #: (the floor and the arm's own base included, as ``robot.collision`` says) within
    #: ``obstacle_influence`` (m); inf: none that close, NaN: no QP.
    clearance: float = float("nan")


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
        self.obstacles = np.zeros((0, ROW))
        self._qp_rows = self._qp_row_settings(config)
        self._configured()

    def _configured(self) -> None:
        """Derive what the kernels take from :attr:`config` (nothing by default)."""

    def reconfigure(self, config: ControllerConfig) -> None:
        """Use new gains from the next tick on, keeping the law's state (no jump)."""
        self.config = config
        self.solver.config = config
        self._qp_rows = self._qp_row_settings(config)
        self._configured()

    @staticmethod
    def _qp_row_settings(config: ControllerConfig) -> np.ndarray:
        """What :func:`~whole_body_control.control.qp.qp_program_t`'s obstacle rows take of
        the settings (``rows``)."""
        return np.array([config.obstacle_influence, config.obstacle_gain,
                         config.safety_distance])

    def reset(self) -> None:
        """The robot is at rest: the acceleration limit counts the next change from zero."""
        self.solver.reset()

    def step(self, q: np.ndarray, reference: Reference, t: float = 0.0) -> StepResult:
        """One control tick at configuration ``q`` (3 + n,) towards ``reference``; time in s."""
        raise NotImplementedError

    @property
    def obstacles(self) -> np.ndarray:
        """The obstacles the QP solve keeps clear of, as
        :func:`~whole_body_control.model.collision.obstacle_rows` gives them (k, 8)."""
        return self._obstacles

    @obstacles.setter
    def obstacles(self, rows: np.ndarray) -> None:
        self._obstacles = np.asarray(rows, dtype=float).reshape(-1, ROW)
        # What the program's rows are of: with the robot's floor, once (not every tick).
        floor = self.model.config.collision.floor
        self._obstacles_floor = np.ascontiguousarray(
            np.vstack((self._obstacles, FLOOR_ROW[None, :])) if floor else self._obstacles)

    def qp_inputs(self) -> tuple:
        """What the QP solve takes besides the task, the configuration, the reference and the
        solver's state (:func:`~whole_body_control.control.qp.qp_program_t`'s last six): the
        collision model, :attr:`obstacles` (and the floor), the rows' settings, the braking
        turn's acceleration and whether the arm keeps clear of its base."""
        turn_a = self.model.config.base.wheel_acceleration_max if (
            self.config.limit_acceleration and len(self._obstacles)) else 0.0
        return (self.model.kinematics, self.model.collision, self._obstacles_floor,
                self._qp_rows, turn_a, self.model.config.collision.self_collision)

    @staticmethod
    def _fused_qp() -> bool:
        """Whether a law's QP tick is one compiled call with daqp's C entry
        (:func:`~whole_body_control.control.qp.daqp_c`), or the solve goes through
        ``daqp.solve`` (:meth:`_qp`)."""
        return daqp_c()

    def _qp(self, M: np.ndarray, c: np.ndarray, qs: np.ndarray, reference: Reference
            ) -> tuple[tuple, float]:
        """The QP solve of the task ``M q_dot = c`` through ``daqp.solve``
        (:func:`~whole_body_control.control.qp.qp_program_t`,
        :func:`~whole_body_control.control.qp.qp_solve`) with the rows of :attr:`obstacles`
        (and the floor, the arm against the base where the robot's collision settings count
        them); and the clearance (:class:`StepResult`: NaN with nothing to keep clear of).
        Where daqp's C entry serves, the laws' fused ticks do this in their compiled call."""
        *program, clearance = qp_program_t(M, c, qs, reference.kernel, self.solver.u_prev,
                                           self.solver.settings, *self.qp_inputs())
        return qp_solve(program, qs, self.solver.settings), float(clearance)

    def _result(self, solve: tuple, x: tuple[float, ...], t: float, x_err: tuple[float, ...],
                q_dot: np.ndarray | None = None) -> StepResult:
        """Take a tick's solve (:class:`~whole_body_control.control.solver.SolveResult`'s
        fields, a plain tuple: the command sent, the acceleration limit's state) and pack its
        outcome: ``x`` the end-effector pose, ``x_err`` is ``x_ref* x`` (short way), ``q_dot``
        the holonomic command where the law's differs from the solve's."""
        u_f, solved, clamped, scale, sigma, acceleration_scale, acceleration_kept = solve
        q_dot = solved if q_dot is None else q_dot
        self.solver.u_prev = u_f
        self.solver.acceleration_scale = acceleration_scale
        self.solver.acceleration_kept = acceleration_kept
        return StepResult(
            u_f=u_f,
            wheel_speeds=u_f[:2],
            arm_rates=u_f[2:],
            base_twist=np.array(self.model.base.body_speeds(u_f[0], u_f[1])),
            q_dot=q_dot,
            x=np.array(x),
            x_err=np.array(x_err),
            error_norm=dq.error_norm_t(x_err),
            saturation_scale=scale,
            clamped=clamped,
            sigma=sigma,
            t=t,
        )


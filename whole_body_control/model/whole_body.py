"""Whole-body model of the mobile manipulator: ``x_wb = x_h x_m`` and ``J_wb`` (4.6, 4.7)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from whole_body_control.config import RobotConfig, load_robot_config
from whole_body_control.jit import jit
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.base import DifferentialDriveBase, base_fkm_t
from whole_body_control.model.chain import Chain, joint_step_t
from whole_body_control.model.serial_arm import SerialArm

__all__ = [
    "PURE",
    "WholeBody",
    "WholeBodyState",
    "arm_chain",
    "body_twist",
    "body_twist_jacobian",
    "body_twist_t",
    "joint_twist_t",
    "whole_body_state_t",
]


#: Rows of ``H-(x)`` (and of vec8) that hold the pure part of a dual quaternion: i, j, k, eps i..k.
PURE = (1, 2, 3, 5, 6, 7)


class WholeBodyState:
    """Per-step kinematic data of one configuration (Pinocchio's model/data split).

    ``x``: end-effector pose in the world (8,); ``Xi``: spatial twist Jacobian (6, 3 + n): column
    ``k`` is the twist ``[w; m]`` (the pure dual quaternion ``w + eps m``) the end effector gets
    from a unit rate of ``q_k``, with ``dx/dt = 1/2 xi x``.  For a revolute joint it is the
    Pluecker line of the joint's axis (direction, moment about the world origin).  The pose
    Jacobian of (4.7) follows as ``J = 1/2 H-(x) P Xi`` (:attr:`J`, built only when asked for);
    the control laws work on ``Xi`` directly.
    """

    __slots__ = ("Xi", "_J", "q", "qs", "x", "x_t")

    def __init__(self, q: np.ndarray, x_t: tuple[float, ...], Xi: np.ndarray,
                 qs: list[float] | None = None) -> None:
        self.q, self.x_t, self.Xi = q, x_t, Xi
        #: ``q`` as a list of floats (the hot paths read it per entry)
        self.qs = q.tolist() if qs is None else qs
        self.x = np.array(x_t)
        self._J: np.ndarray | None = None

    @property
    def J(self) -> np.ndarray:
        """Whole-body pose Jacobian ``J_wb`` (8, 3 + n) of (4.7)."""
        if self._J is None:
            self._J = 0.5 * (dq.haminus8(self.x)[:, PURE] @ self.Xi)
        return self._J


def arm_chain(config: RobotConfig) -> Chain:
    """The arm's chain: the DH table's, or the path of the robot's description folded (fixed
    and locked joints into the constants)."""
    a = config.arm
    if config.description:
        return Chain.from_elements(config.chain, a.joint_names, dict(config.locked_joints))
    return SerialArm(a.dh_theta, a.dh_d, a.dh_a, a.dh_alpha, a.joint_names)


class WholeBody:
    """A differential-drive base carrying an arm; API named after DQ Robotics.

    ``q = [x, y, phi, q_1 .. q_n]`` (m, m, rad, then rad or m per joint), the holonomic
    coordinates of (4.5).  The arm is a :class:`~whole_body_control.model.chain.Chain`: a DH
    table (:class:`SerialArm`), or the path from ``base_link`` to ``tip_link`` of the robot's
    description.  The arm's base frame sits at the mount offset in the base frame; an optional
    tool offset follows the arm's last frame.
    """

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        a = config.arm
        self.arm = arm_chain(config)
        b = config.base
        self.base = DifferentialDriveBase(b.wheel_radius, b.half_wheel_separation,
                                          b.lookahead_distance)
        self.x_b_m = dq.dual_quaternion_from_translation_rotation(
            np.array(b.mount_translation), np.array(b.mount_rotation))
        self.x_n_e = dq.dual_quaternion_from_translation_rotation(
            np.array(config.effector_translation), np.array(config.effector_rotation))
        self.n_arm = self.arm.dof
        self.dof = 3 + self.n_arm
        self.q_min = np.array(a.joint_position_min)
        self.q_max = np.array(a.joint_position_max)
        self.joint_velocity_max = np.array(a.joint_velocity_max)
        c = config.collision
        #: The collision model as :func:`~whole_body_control.model.collision.distance_rows_t`
        #: takes it: ``[base_radius, base_height, link_radius, tool_radius]`` and the link
        #: capsules' radii (n + 1, :meth:`~whole_body_control.config.CollisionConfig.radii`).
        self.collision = np.array([c.base_radius, c.base_height, c.link_radius, c.tool_radius,
                                   *c.radii(self.n_arm)])
        for arr in (self.x_b_m, self.x_n_e, self.q_min, self.q_max, self.joint_velocity_max,
                    self.collision):
            arr.setflags(write=False)
        #: What :func:`whole_body_state_t` takes besides ``q``, as one plain tuple (numba types
        #: a plain tuple of tuples quickly, a NamedTuple slowly): ``(x_b_0, x_n_e, joints)``,
        #: the arm's first joint frame in the base frame (mount and chain origin), the tool
        #: pose and :attr:`Chain.joints`.
        self.kinematics = (tuple(dq.mult(self.x_b_m, self.arm.origin).tolist()),
                           tuple(self.x_n_e.tolist()), self.arm.joints)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> WholeBody:
        """Build from ``config/robot.yaml`` or another robot file (the default robot if None)."""
        return cls(load_robot_config(path))

    # ------------------------------------------------------------------ kinematics
    def state(self, q: np.ndarray) -> WholeBodyState:
        """Pose and twist Jacobian of configuration ``q`` (3 + n,) in one pass.

        :func:`whole_body_state_t` on plain floats: this is the control step's kinematics, and
        per-product numpy arrays would cost more than the products.
        """
        qs = q.tolist()
        x, Xi = whole_body_state_t(tuple(qs), self.kinematics)
        return WholeBodyState(q, x, Xi, qs)

    def fkm(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose in the world (4.6), shape (8,)."""
        return self.state(q).x

    def pose_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Whole-body pose Jacobian ``J_wb`` (4.7), shape (8, 3 + n)."""
        return self.state(q).J

    def rest_configuration(self) -> np.ndarray:
        """The base at the origin facing x, each joint at the middle of its range (0 for a
        joint with no limits): a start for a robot with no scenario of its own."""
        lo, hi = self.q_min, self.q_max
        finite = np.isfinite(lo) & np.isfinite(hi)
        mid = np.where(finite, 0.5 * (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)),
                       np.clip(0.0, lo, hi))
        return np.concatenate((np.zeros(3), mid))

    def check_q(self, q: object) -> np.ndarray:
        """``q`` as a float array of shape (3 + n,), or ValueError naming the actual shape."""
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.dof,):
            raise ValueError(f"q must have shape ({self.dof},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"q has non-finite values: {arr}")
        return arr


@jit
def whole_body_state_t(q: Sequence[float] | np.ndarray, kin: tuple
                       ) -> tuple[tuple[float, ...], np.ndarray]:
    """``(x, Xi)`` of ``q = (x, y, phi, q_1..n)`` (a tuple or a float array): the
    end-effector pose (8-tuple) and the spatial twist Jacobian (6, 3 + n) of
    :class:`WholeBodyState`.

    ``kin``: :attr:`WholeBody.kinematics`, ``(x_b_0, x_n_e, joints)``: the arm's first joint
    frame in the base frame, the tool in the arm's last frame, :attr:`Chain.joints`.
    """
    x_b_0, x_n_e, joints = kin
    n = len(joints)
    px, py = q[0], q[1]
    x_w_b = base_fkm_t(px, py, q[2])  # (4.4)
    Xi = np.zeros((6, 3 + n))
    # Base columns: translations along world x and y; rotation about the vertical axis through
    # the base origin (the line k + eps (p_b x k)).
    Xi[3, 0] = 1.0
    Xi[4, 1] = 1.0
    Xi[2, 2], Xi[3, 2], Xi[4, 2] = 1.0, py, -px
    frame = dq.mult_t(x_w_b, x_b_0)
    for i in range(n):
        joint = joints[i]
        k = 3 + i
        Xi[0, k], Xi[1, k], Xi[2, k], Xi[3, k], Xi[4, k], Xi[5, k] = joint_twist_t(frame, joint)
        frame = joint_step_t(frame, joint, q[3 + i])
    return dq.mult_t(frame, x_n_e), Xi


@jit
def joint_twist_t(frame: tuple[float, ...], joint: Sequence[float]
                  ) -> tuple[float, float, float, float, float, float]:
    """The spatial twist ``(w, m)`` a unit rate of ``joint`` (:attr:`Chain.joints`), sitting at
    ``frame`` in the world, gives what comes after it.

    The joint moves about (along) its axis u in the frame it sits in: direction R u; a revolute
    joint's twist is the line through the frame's origin p, [R u; p x R u], a prismatic
    joint's a translation, [0; R u].
    """
    R = dq.rotation_matrix_t(frame)
    ux, uy, uz = joint[1], joint[2], joint[3]
    nx = R[0] * ux + R[1] * uy + R[2] * uz
    ny = R[3] * ux + R[4] * uy + R[5] * uz
    nz = R[6] * ux + R[7] * uy + R[8] * uz
    if joint[0] == 0.0:
        ax, ay, az = dq.translation_t(frame)
        return nx, ny, nz, ay * nz - az * ny, az * nx - ax * nz, ax * ny - ay * nx
    return 0.0, 0.0, 0.0, nx, ny, nz


def body_twist_jacobian(model: WholeBody, q: np.ndarray) -> np.ndarray:
    """``J_b`` (6, 3 + n): the end effector's body twist ``[w; v] = J_b q_dot`` at ``q``."""
    state = model.state(q)
    return dq.twist_adjoint_apply_t(dq.conj_t(state.x_t), state.Xi)


@jit
def body_twist_t(x: tuple[float, ...], Xi: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
    """The end effector's body twist ``xi = 2 x* x_dot`` (8,) at pose ``x`` with spatial twist
    Jacobian ``Xi`` (:class:`WholeBodyState`) under rates ``q_dot``."""
    J = dq.twist_adjoint_apply_t(dq.conj_t(x), Xi)
    # A loop, not BLAS: its rounding does not depend on where q_dot sits in memory, so one
    # sample and a row of many give the same bits.
    w = np.zeros(6)
    for r in range(6):
        for k in range(J.shape[1]):
            w[r] += J[r, k] * q_dot[k]
    return np.array([0.0, w[0], w[1], w[2], 0.0, w[3], w[4], w[5]])


def body_twist(model: WholeBody, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
    """The end effector's body twist ``xi = 2 x* x_dot`` (8,) at ``q`` under rates ``q_dot``."""
    state = model.state(q)
    return body_twist_t(state.x_t, state.Xi, np.asarray(q_dot, dtype=float))

"""Whole-body model of the mobile manipulator: ``x_wb = x_h x_m`` and ``J_wb`` (4.6, 4.7)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import RobotConfig, load_robot_config
from whole_body_control.kinematics.base import DifferentialDriveBase
from whole_body_control.kinematics.serial_arm import SerialArm

__all__ = ["WholeBody", "WholeBodyState"]


class WholeBodyState:
    """Per-step kinematic data of one configuration (Pinocchio's model/data split).

    ``x_w_b``: base pose in the world; ``x_b_e``: end effector in the base frame (mount, arm,
    tool); ``x``: end effector in the world; ``J``: whole-body pose Jacobian (8, 3 + n).
    """

    __slots__ = ("q", "x_w_b", "x_b_e", "x", "J")

    def __init__(self, q: np.ndarray, x_w_b: np.ndarray, x_b_e: np.ndarray, x: np.ndarray,
                 J: np.ndarray) -> None:
        self.q, self.x_w_b, self.x_b_e, self.x, self.J = q, x_w_b, x_b_e, x, J


class WholeBody:
    """A differential-drive base carrying a DH arm; API named after DQ Robotics.

    ``q = [x, y, phi, theta_1 .. theta_n]`` (m, m, rad, rad...), the holonomic coordinates of
    (4.5). The arm's base frame sits at the mount offset in the base frame; an optional tool offset
    follows
    the last DH frame.
    """

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        a = config.arm
        self.arm = SerialArm(a.dh_theta, a.dh_d, a.dh_a, a.dh_alpha)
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
        for arr in (self.x_b_m, self.x_n_e, self.q_min, self.q_max, self.joint_velocity_max):
            arr.setflags(write=False)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> WholeBody:
        """Build from ``config/robot.yaml`` or another robot file (the default robot if None)."""
        return cls(load_robot_config(path))

    # ------------------------------------------------------------------ kinematics
    def state(self, q: np.ndarray) -> WholeBodyState:
        """Pose and Jacobian of configuration ``q`` (3 + n,) in one pass."""
        frames = self.arm.frames(q[3:])
        J_arm = self.arm.pose_jacobian(q[3:], frames)
        x_arm_e = dq.mult(frames[-1], self.x_n_e)
        x_b_e = dq.mult(self.x_b_m, x_arm_e)
        x_w_b = self.base.fkm(q[:3])
        x = dq.mult(x_w_b, x_b_e)
        J = np.empty((8, self.dof))
        # (4.7): J_wb = [H-(x_m) J_h, H+(x_h) J_m], with the mount folded into x_h and the tool
        # offset into x_m: d(x_arm x_n_e) = d(x_arm) x_n_e.
        J[:, :3] = dq.hamiminus8(x_b_e) @ self.base.pose_jacobian(q[:3])
        J[:, 3:] = dq.hamiplus8(dq.mult(x_w_b, self.x_b_m)) @ dq.hamiminus8(self.x_n_e) @ J_arm
        return WholeBodyState(q, x_w_b, x_b_e, x, J)

    def fkm(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose in the world (4.6), shape (8,)."""
        x_b_e = dq.mult(self.x_b_m, dq.mult(self.arm.fkm(q[3:]), self.x_n_e))
        return dq.mult(self.base.fkm(q[:3]), x_b_e)

    def pose_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Whole-body pose Jacobian ``J_wb`` (4.7), shape (8, 3 + n)."""
        return self.state(q).J

    def check_q(self, q: object) -> np.ndarray:
        """``q`` as a float array of shape (3 + n,), or ValueError naming the actual shape."""
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.dof,):
            raise ValueError(f"q must have shape ({self.dof},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"q has non-finite values: {arr}")
        return arr

"""The robot's transform tree (what /tf and /tf_static carry), from the model; no ROS here.

Frames as in :mod:`whole_body_control.model.urdf`: ``world`` -> ``odom`` (static identity: the
kinematic robot's odometry is exact) -> ``base_link`` (the base pose) -> the wheels and
``arm_base`` -> ``arm_origin`` (static: the chain's first joint frame; the identity for a DH
arm) -> ``arm_link_i`` (joint i's motion, a DH ``theta`` offset included) -> ``arm_frame_i``
(static: the constant after it, Tz(d) Tx(a) Rx(alpha) for DH) -> ... -> ``end_effector``
(static tool offset), and ``world`` -> ``goal``.  Each transform is a unit dual quaternion of
the child frame in the parent frame, composed from the same chain the controller's kinematics
uses.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.urdf import (
    ARM_BASE_FRAME,
    ARM_ORIGIN_FRAME,
    BASE_FRAME,
    EFFECTOR_FRAME,
    WHEEL_LINKS,
    arm_frames,
    arm_links,
)
from whole_body_control.model.whole_body import WholeBody

__all__ = ["GOAL_FRAME", "ODOM_FRAME", "WORLD_FRAME", "Transform", "dynamic_transforms",
           "frame_poses", "static_transforms"]

WORLD_FRAME, ODOM_FRAME, GOAL_FRAME = "world", "odom", "goal"

#: (parent, child, pose of the child in the parent as a unit dual quaternion (8,))
Transform = tuple[str, str, np.ndarray]


def static_transforms(model: WholeBody) -> list[Transform]:
    """The transforms that never change: world -> odom, the mount, each DH link's constant
    part, the tool."""
    cfg = model.config
    out: list[Transform] = [(WORLD_FRAME, ODOM_FRAME, dq.IDENTITY.copy()),
                            (BASE_FRAME, ARM_BASE_FRAME, np.array(model.x_b_m)),
                            (ARM_BASE_FRAME, ARM_ORIGIN_FRAME, np.array(model.arm.origin))]
    for i, (link, frame) in enumerate(zip(arm_links(cfg), arm_frames(cfg), strict=True)):
        out.append((link, frame, model.arm.constant(i)))
    out.append((arm_frames(cfg)[-1], EFFECTOR_FRAME, np.array(model.x_n_e)))
    return out


def dynamic_transforms(model: WholeBody, q_in: npt.ArrayLike,
                       wheel_positions: npt.ArrayLike = (0.0, 0.0)) -> list[Transform]:
    """The transforms of configuration ``q = [x, y, phi, theta...]``: odom -> base_link, the
    wheels (rotation about y by their positions, rad) and each arm joint."""
    cfg = model.config
    q = np.asarray(q_in, dtype=float)
    wheels = np.asarray(wheel_positions, dtype=float)
    out: list[Transform] = [(ODOM_FRAME, BASE_FRAME, np.array(
        dq.dual_quaternion_from_translation_rotation(
            np.array([q[0], q[1], 0.0]), dq.rotation_quaternion(float(q[2]),
                                                                np.array([0.0, 0.0, 1.0])))))]
    b, r = cfg.base.half_wheel_separation, cfg.base.wheel_radius
    for link, y, angle in ((WHEEL_LINKS[0], -b, wheels[0]), (WHEEL_LINKS[1], b, wheels[1])):
        out.append((BASE_FRAME, link, dq.dual_quaternion_from_translation_rotation(
            np.array([0.0, y, r]), dq.rotation_quaternion(float(angle),
                                                          np.array([0.0, 1.0, 0.0])))))
    parents = [ARM_ORIGIN_FRAME, *arm_frames(cfg)[:-1]]
    for i, (parent, link) in enumerate(zip(parents, arm_links(cfg), strict=True)):
        out.append((parent, link, model.arm.motion(i, float(q[3 + i]))))
    return out


def frame_poses(model: WholeBody, q: npt.ArrayLike,
                wheel_positions: npt.ArrayLike = (0.0, 0.0)) -> dict[str, np.ndarray]:
    """Every frame's pose in ``world`` at ``q``, composed along the tree (markers, checks)."""
    poses = {WORLD_FRAME: dq.IDENTITY.copy()}
    pending = [*static_transforms(model), *dynamic_transforms(model, q, wheel_positions)]
    while pending:
        left = []
        for parent, child, x in pending:
            if parent in poses:
                poses[child] = dq.mult(poses[parent], x)
            else:
                left.append((parent, child, x))
        if len(left) == len(pending):
            raise ValueError(f"frames not connected to {WORLD_FRAME}: {[c for _, c, _ in left]}")
        pending = left
    return poses


"""A serial chain of revolute and prismatic joints: one FK and twist-Jacobian kernel for every
robot, whether its arm comes as a DH table or from a URDF or MJCF description.

Each controlled joint is a motion about (revolute) or along (prismatic) a unit axis of the frame
it sits in, followed by a constant transform to the next joint's frame::

    x = origin  M_1(q_1 + offset_1) C_1  M_2(q_2 + offset_2) C_2 ...  M_n(q_n + offset_n) C_n

``origin`` is the first joint's frame in the arm's base frame.  Standard DH is the case
``axis = z``, ``offset = theta``, ``C = Tz(d) Tx(a) Rx(alpha)`` (:meth:`Chain.from_dh`); a
description's fixed joints, locked joints and link origins fold into ``origin`` and the ``C``
(:meth:`Chain.from_elements`).  Poses are unit dual quaternions (8,), as everywhere here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from whole_body_control.jit import jit
from whole_body_control.model import dual_quaternion as dq

if TYPE_CHECKING:
    from whole_body_control.description import ChainElement

__all__ = ["PRISMATIC", "REVOLUTE", "Chain", "joint_step_t"]

#: Joint kinds as the kernel reads them (the first entry of a joint's tuple).
REVOLUTE, PRISMATIC = 0.0, 1.0


class Chain:
    """An n-joint serial chain (n >= 1), immutable once built.

    ``joints``: per joint the plain tuple the kernel reads, ``(kind, ux, uy, uz, offset,
    C_0..C_7)``; ``origin``: the first joint's frame in the arm's base frame (8,);
    ``names``: the joints' names; ``kinds``: ``"revolute"`` or ``"prismatic"`` per joint.
    """

    def __init__(self, joints: Sequence[Sequence[float]], origin: npt.ArrayLike = dq.IDENTITY,
                 names: Sequence[str] | None = None) -> None:
        self.joints = tuple(tuple(float(v) for v in j) for j in joints)
        if not self.joints or any(len(j) != 13 for j in self.joints):
            raise ValueError("a chain needs at least one joint of 13 numbers each")
        self.origin = np.array(origin, dtype=float)
        self.origin.setflags(write=False)
        self.dof = len(self.joints)
        self.names = tuple(names) if names is not None else tuple(
            f"joint_{i + 1}" for i in range(self.dof))
        self.kinds = tuple("prismatic" if j[0] == PRISMATIC else "revolute"
                           for j in self.joints)

    @classmethod
    def from_dh(cls, theta: npt.ArrayLike, d: npt.ArrayLike, a: npt.ArrayLike,
                alpha: npt.ArrayLike, names: Sequence[str] | None = None) -> Chain:
        """Standard DH, all revolute: ``x_{i-1,i} = Rz(q_i + theta_i) Tz(d_i) Tx(a_i)
        Rx(alpha_i)``."""
        rows = [np.asarray(v, dtype=float) for v in (theta, d, a, alpha)]
        n = rows[0].shape
        if len(n) != 1 or any(r.shape != n for r in rows):
            raise ValueError("DH rows must be 1-D and of equal length")
        joints = []
        for theta_i, d_i, a_i, alpha_i in zip(*(r.tolist() for r in rows), strict=True):
            # C = Tz(d) Tx(a) Rx(alpha): primary ca + i sa, dual 1/2 (a i + d k)(ca + i sa).
            ca, sa = math.cos(0.5 * alpha_i), math.sin(0.5 * alpha_i)
            constant = (ca, sa, 0.0, 0.0, -0.5 * a_i * sa, 0.5 * a_i * ca, 0.5 * d_i * sa,
                        0.5 * d_i * ca)
            joints.append((REVOLUTE, 0.0, 0.0, 1.0, theta_i, *constant))
        return cls(joints, dq.IDENTITY, names)

    @classmethod
    def from_elements(cls, elements: Sequence[ChainElement], joint_names: Sequence[str],
                      locked: Mapping[str, float] | None = None) -> Chain:
        """Fold a description's path from the base link to the tip link
        (:meth:`whole_body_control.description.Description.chain`) into a chain whose joints
        are ``joint_names``, in this order along the path.  Fixed joints fold into the next
        constant; a movable joint not named is locked at ``locked[name]`` (default 0)."""
        locked = dict(locked or {})
        wanted = list(joint_names)
        on_path = [e.name for e in elements if e.kind != "fixed"]
        missing = [n for n in wanted if n not in on_path]
        if missing:
            raise ValueError(f"robot.arm.joint_names: {', '.join(missing)} not on the chain "
                             f"(its movable joints: {', '.join(on_path) or 'none'})")
        order = [n for n in on_path if n in wanted]
        if order != wanted:
            raise ValueError("robot.arm.joint_names must follow the chain from base to tip: "
                             f"{', '.join(order)}")
        extra = sorted(set(locked) - set(on_path) - set(wanted))
        if extra:
            raise ValueError(f"robot.locked_joints: {', '.join(extra)} not movable joints of "
                             "the chain")
        pending = dq.IDENTITY.copy()  # what has accumulated since the last controlled joint
        origin = None
        joints: list[tuple[float, ...]] = []
        axes: list[tuple[float, float, float, float]] = []
        for e in elements:
            pending = dq.mult(pending, dq.dual_quaternion_from_translation_rotation(
                np.array(e.translation), np.array(e.rotation)))
            if e.kind == "fixed":
                continue
            if e.name not in wanted:
                pending = dq.mult(pending, _motion(e.kind, e.axis, locked.get(e.name, 0.0)))
                continue
            if origin is None:
                origin = pending
            else:
                joints.append((*axes[-1], *pending.tolist()))
            axes.append((PRISMATIC if e.kind == "prismatic" else REVOLUTE, *e.axis))
            pending = dq.IDENTITY.copy()
        if origin is None:
            raise ValueError("the chain has no controlled joint")
        joints.append((*axes[-1], *pending.tolist()))
        # No offsets: a description's zero is the joint's zero.
        return cls([(j[0], j[1], j[2], j[3], 0.0, *j[4:]) for j in joints], origin, wanted)

    def link(self, i: int, value: float) -> np.ndarray:
        """Pose of the frame after joint i (0-based) in the frame before it, at ``value``
        (rad or m): ``M_i(value + offset_i) C_i``, shape (8,)."""
        return np.array(joint_step_t(dq.IDENTITY_T, self.joints[i], float(value)))

    def motion(self, i: int, value: float) -> np.ndarray:
        """``M_i(value + offset_i)`` alone (8,): the moving part of :meth:`link`."""
        j = self.joints[i]
        return _motion(self.kinds[i], j[1:4], value + j[4])

    def constant(self, i: int) -> np.ndarray:
        """``C_i`` (8,): the fixed part of :meth:`link`."""
        return np.array(self.joints[i][5:])

    def frames(self, q: npt.ArrayLike) -> list[np.ndarray]:
        """Poses of the frames after each joint in the chain's first frame (n + 1 entries,
        the first the identity; ``origin`` not applied)."""
        out = [dq.IDENTITY]
        x: tuple[float, ...] = dq.IDENTITY_T
        for joint, value in zip(self.joints, np.asarray(q, dtype=float).tolist(), strict=True):
            x = joint_step_t(x, joint, value)
            out.append(np.array(x))
        return out

    def fkm(self, q: npt.ArrayLike) -> np.ndarray:
        """Pose of the last frame in the arm's base frame (``origin`` applied), shape (8,)."""
        return dq.mult(self.origin, self.frames(q)[-1])


def _motion(kind: str, axis: Sequence[float], value: float) -> np.ndarray:
    u = np.asarray(axis, dtype=float)
    if kind == "prismatic":
        return dq.dual_quaternion_from_translation_rotation(value * u, np.array([1.0, 0, 0, 0]))
    return dq.dual_quaternion_from_translation_rotation(np.zeros(3),
                                                        dq.rotation_quaternion(value, u))


@jit
def joint_step_t(frame: Sequence[float], joint: Sequence[float],
                 value: float) -> tuple[float, ...]:
    """``frame M(value + offset) C`` on plain floats for one joint of :attr:`Chain.joints`:
    ``M`` a rotation by the angle about the unit axis (revolute) or a translation by the length
    along it (prismatic)."""
    kind, ux, uy, uz, offset = joint[0], joint[1], joint[2], joint[3], joint[4]
    p0, p1, p2, p3, d0, d1, d2, d3 = frame
    v = value + offset
    if kind == 0.0:
        h = 0.5 * v
        c, s = math.cos(h), math.sin(h)
        r1, r2, r3 = s * ux, s * uy, s * uz
        # (p + eps d)(c + r): the same quaternion product on the primary and the dual part
        a0 = p0 * c - p1 * r1 - p2 * r2 - p3 * r3
        a1 = p0 * r1 + p1 * c + p2 * r3 - p3 * r2
        a2 = p0 * r2 - p1 * r3 + p2 * c + p3 * r1
        a3 = p0 * r3 + p1 * r2 - p2 * r1 + p3 * c
        b0 = d0 * c - d1 * r1 - d2 * r2 - d3 * r3
        b1 = d0 * r1 + d1 * c + d2 * r3 - d3 * r2
        b2 = d0 * r2 - d1 * r3 + d2 * c + d3 * r1
        b3 = d0 * r3 + d1 * r2 - d2 * r1 + d3 * c
    else:
        # (p + eps d)(1 + eps t), t = v/2 (ux i + uy j + uz k): primary p, dual d + p t
        t1, t2, t3 = 0.5 * v * ux, 0.5 * v * uy, 0.5 * v * uz
        a0, a1, a2, a3 = p0, p1, p2, p3
        b0 = d0 - p1 * t1 - p2 * t2 - p3 * t3
        b1 = d1 + p0 * t1 + p2 * t3 - p3 * t2
        b2 = d2 + p0 * t2 - p1 * t3 + p3 * t1
        b3 = d3 + p0 * t3 + p1 * t2 - p2 * t1
    return dq.mult_t((a0, a1, a2, a3, b0, b1, b2, b3),
                     (joint[5], joint[6], joint[7], joint[8], joint[9], joint[10], joint[11],
                      joint[12]))

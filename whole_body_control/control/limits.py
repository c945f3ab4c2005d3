"""Joint-limit clamping (2.3, 4.47) and direction-keeping speed saturation."""

from __future__ import annotations

from collections.abc import Sequence
from operator import truediv

import numpy as np

__all__ = ["blocked_joints", "saturation_scale"]


def blocked_joints(q: Sequence[float], u: Sequence[float] | None, q_min: Sequence[float],
                   q_max: Sequence[float], mode: str, tol: float) -> list[bool]:
    """Which arm joints (n,) have their Jacobian column clamped to zero.

    ``modified`` (4.47): a joint at a limit is blocked only while the command ``u`` pushes it
    further out, so it unblocks as soon as the task pulls it back.  ``original`` (2.3, Colome and
    Torras): a joint at or past a limit is blocked whatever the command, and since a blocked joint
    does not move, it stays blocked.  ``none``: nothing is blocked (the plant's hard limits act).
    "At a limit" means within ``tol`` rad of it: encoders and integration never land exactly on it.
    Plain sequences of floats (n is small; numpy per joint would cost more).
    """
    if mode == "none":
        return [False] * len(q)
    if mode == "original":
        return [qi >= hi - tol or qi <= lo + tol for qi, lo, hi in zip(q, q_min, q_max,
                                                                         strict=True)]
    assert u is not None
    return [(qi >= hi - tol and ui > 0.0) or (qi <= lo + tol and ui < 0.0)
            for qi, ui, lo, hi in zip(q, u, q_min, q_max, strict=True)]


def saturation_scale(u: np.ndarray | list[float], u_max: np.ndarray | list[float]) -> float:
    """Largest ``s`` in (0, 1] with ``|s u_i| <= u_max_i`` for all i.

    Scaling the whole command by one factor keeps its direction, and with it the base's curvature
    ``w / v`` and the end effector's direction of motion (unlike clipping each wheel).
    """
    us = u.tolist() if isinstance(u, np.ndarray) else u
    ms = u_max.tolist() if isinstance(u_max, np.ndarray) else u_max
    if len(us) != len(ms):
        raise ValueError(f"u has {len(us)} entries, u_max {len(ms)}")
    worst = max(map(truediv, map(abs, us), ms), default=0.0)
    return 1.0 if worst <= 1.0 else 1.0 / worst

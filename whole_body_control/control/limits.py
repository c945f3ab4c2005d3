"""Joint-limit clamping (2.3, 4.47) and direction-keeping speed saturation."""

from __future__ import annotations

import numpy as np

__all__ = ["blocked_joints", "saturation_scale"]


def blocked_joints(q: np.ndarray, u: np.ndarray | None, q_min: np.ndarray, q_max: np.ndarray,
                   mode: str, tol: float) -> np.ndarray:
    """Boolean mask (n,) of arm joints whose column of the Jacobian is clamped to zero.

    ``modified`` (4.47): a joint at a limit is blocked only while the command ``u`` pushes it
    further out, so it unblocks as soon as the task pulls it back.  ``original`` (2.3, Colome and
    Torras): a joint at or past a limit is blocked whatever the command, and since a blocked joint
    does not move, it stays blocked.  ``none``: nothing is blocked (the plant's hard limits act).
    "At a limit" means within ``tol`` rad of it: encoders and integration never land exactly on it.
    """
    if mode == "none":
        return np.zeros(q.shape, dtype=bool)
    at_max = q >= q_max - tol
    at_min = q <= q_min + tol
    if mode == "original":
        return at_max | at_min
    assert u is not None
    return (at_max & (u > 0.0)) | (at_min & (u < 0.0))


def saturation_scale(u: np.ndarray, u_max: np.ndarray) -> float:
    """Largest ``s`` in (0, 1] with ``|s u_i| <= u_max_i`` for all i.

    Scaling the whole command by one factor keeps its direction, and with it the base's curvature
    ``w / v`` and the end effector's direction of motion (unlike clipping each wheel).
    """
    ratio = np.abs(u) / u_max
    worst = float(ratio.max()) if ratio.size else 0.0
    return 1.0 if worst <= 1.0 else 1.0 / worst

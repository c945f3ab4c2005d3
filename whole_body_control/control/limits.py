"""Joint-limit clamping (2.3, 4.47) and direction-keeping speed saturation."""

from __future__ import annotations

from collections.abc import Sequence
from operator import truediv

import numpy as np

__all__ = ["blocked_joints", "limit_acceleration", "saturation_scale"]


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


def limit_acceleration(u: list[float], u_prev: list[float], du_max: list[float]
                       ) -> tuple[list[float], float, bool]:
    """``(u', s, kept)``: the command ``u`` changed from the last one ``u_prev`` by at most
    ``du_max`` (acceleration limit x period) in every entry.

    Like :func:`saturation_scale`, it first keeps the command's direction (and with it the base's
    curvature and the end effector's direction of motion): the largest ``s`` in [0, 1] with
    ``|s u_i - u_prev_i| <= du_max_i`` for all i, ``u' = s u`` (``kept`` True).  Where no such
    ``s`` exists (the command turns or reverses faster than the limits allow) it moves from
    ``u_prev`` towards ``u`` by the largest common fraction ``s`` of the change, ``u' = u_prev +
    s (u - u_prev)`` (``kept`` False).  Both stay within the speed limits if ``u`` and
    ``u_prev`` do.
    """
    lo, hi = 0.0, 1.0
    for ui, pi, di in zip(u, u_prev, du_max, strict=True):
        if ui == 0.0:
            if abs(pi) > di:
                lo, hi = 1.0, 0.0  # this entry cannot be reached by scaling u
                break
            continue
        a, b = (pi - di) / ui, (pi + di) / ui
        if ui < 0.0:
            a, b = b, a
        lo, hi = max(lo, a), min(hi, b)
    if lo <= hi:
        return ([hi * ui for ui in u] if hi < 1.0 else list(u)), hi, True
    s = 1.0
    for ui, pi, di in zip(u, u_prev, du_max, strict=True):
        change = abs(ui - pi)
        if change > di:
            s = min(s, di / change)
    return [pi + s * (ui - pi) for ui, pi in zip(u, u_prev, strict=True)], s, False

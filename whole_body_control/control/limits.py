"""Joint-limit clamping (2.3, 4.47) and direction-keeping speed and acceleration limits.

Compiled kernels (numba, :mod:`whole_body_control.jit`) on float arrays, called from the
whole-body solve (:func:`~whole_body_control.control.solver.whole_body_solve_t`).
"""

from __future__ import annotations

import numpy as np

from whole_body_control.config import CLAMPING_MODES
from whole_body_control.jit import jit

__all__ = ["blocked_joints_t", "limit_acceleration_t", "saturation_scale_t"]

# The kernels take a clamping mode as its index in config.CLAMPING_MODES.
MODIFIED, ORIGINAL, NONE = (CLAMPING_MODES.index(m) for m in ("modified", "original", "none"))


@jit
def blocked_joints_t(q: np.ndarray, u: np.ndarray, q_min: np.ndarray, q_max: np.ndarray,
                     mode: int, tol: float) -> np.ndarray:
    """Which arm joints (n,) have their Jacobian column clamped to zero (``mode``: the
    index in ``config.CLAMPING_MODES``; ``u`` is read only by ``modified``).

    ``modified`` (4.47): a joint at a limit is blocked only while the command ``u`` pushes it
    further out, so it unblocks as soon as the task pulls it back.  ``original`` (2.3, Colome and
    Torras): a joint at or past a limit is blocked whatever the command, and since a blocked joint
    does not move, it stays blocked.  ``none``: nothing is blocked (the plant's hard limits act).
    "At a limit" means within ``tol`` rad of it: encoders and integration never land exactly on it.
    """
    out = np.zeros(q.shape[0], dtype=np.bool_)
    if mode == NONE:
        return out
    for i in range(q.shape[0]):
        at_hi = q[i] >= q_max[i] - tol
        at_lo = q[i] <= q_min[i] + tol
        if mode == ORIGINAL:
            out[i] = at_hi or at_lo
        else:
            out[i] = (at_hi and u[i] > 0.0) or (at_lo and u[i] < 0.0)
    return out


@jit
def saturation_scale_t(u: np.ndarray, u_max: np.ndarray) -> float:
    """Largest ``s`` in (0, 1] with ``|s u_i| <= u_max_i`` for all i (float arrays of equal
    length).

    Scaling the whole command by one factor keeps its direction, and with it the base's curvature
    ``w / v`` and the end effector's direction of motion (unlike clipping each wheel).
    """
    worst = 0.0
    for i in range(u.shape[0]):
        worst = max(worst, abs(u[i]) / u_max[i])
    return 1.0 if worst <= 1.0 else 1.0 / worst


@jit
def limit_acceleration_t(u: np.ndarray, u_prev: np.ndarray, du_max: np.ndarray
                         ) -> tuple[np.ndarray, float, bool]:
    """``(u', s, kept)``: the command ``u`` changed from the last one ``u_prev`` by at most
    ``du_max`` (acceleration limit x period) in every entry.

    Like :func:`saturation_scale_t`, it first keeps the command's direction (and with it the base's
    curvature and the end effector's direction of motion): the largest ``s`` in [0, 1] with
    ``|s u_i - u_prev_i| <= du_max_i`` for all i, ``u' = s u`` (``kept`` True).  Where no such
    ``s`` exists (the command turns or reverses faster than the limits allow) it moves from
    ``u_prev`` towards ``u`` by the largest common fraction ``s`` of the change, ``u' = u_prev +
    s (u - u_prev)`` (``kept`` False).  Both stay within the speed limits if ``u`` and
    ``u_prev`` do.

    Float arrays of equal length; a new array is returned.
    """
    lo, hi = 0.0, 1.0
    for i in range(u.shape[0]):
        ui, pi, di = u[i], u_prev[i], du_max[i]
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
        return (hi * u if hi < 1.0 else u.copy()), hi, True
    s = 1.0
    for i in range(u.shape[0]):
        change = abs(u[i] - u_prev[i])
        if change > du_max[i]:
            s = min(s, du_max[i] / change)
    return u_prev + s * (u - u_prev), s, False



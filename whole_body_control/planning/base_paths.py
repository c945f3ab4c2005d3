"""Base paths a differential drive can drive: turn in place, drive straight, turn in place
(step 2 of :func:`~whole_body_control.planning.plan.plan_whole_body`).

Time-optimal paths of a differential drive with bounded wheel speeds consist of exactly such
spins and straight lines (Balkcom and Mason, IJRR 2002), and every piece is feasible: the wheels
never need a lateral velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from whole_body_control.model.base import wrap_angle

__all__ = ["MIN_DRIVE", "MIN_TURN", "BasePiece", "base_pieces"]

#: Below this base displacement (m) no drive is planned: the arm takes up the rest.
MIN_DRIVE = 0.01
#: Below this rotation (rad) no turn is planned.
MIN_TURN = 1e-3


@dataclass(frozen=True)
class BasePiece:
    """One piece of a base path: ``kind`` ``"turn"`` (``amount`` rad, in place) or ``"drive"``
    (``amount`` m along the heading, negative backwards), from base pose ``start`` [x, y, phi]."""

    kind: str
    amount: float
    start: tuple[float, float, float]


def base_pieces(start: npt.ArrayLike, goal: npt.ArrayLike, *,
                max_reverse: float = math.inf) -> list[BasePiece]:
    """Turn, drive straight, turn from ``start`` to ``goal`` (base poses ``[x, y, phi]``).

    The drive goes forwards or backwards, whichever needs less turning in all; a displacement
    under :data:`MIN_DRIVE` is left to the arm (one turn only), turns under :data:`MIN_TURN` are
    left out.
    """
    x0, y0, phi0 = (float(v) for v in np.asarray(start, dtype=float)[:3])
    xg, yg, phig = (float(v) for v in np.asarray(goal, dtype=float)[:3])
    dx, dy = xg - x0, yg - y0
    dist = math.hypot(dx, dy)
    pieces: list[BasePiece] = []
    if dist < MIN_DRIVE:
        turn = wrap_angle(phig - phi0)
        if abs(turn) >= MIN_TURN:
            pieces.append(BasePiece("turn", turn, (x0, y0, phi0)))
        return pieces
    bearing = math.atan2(dy, dx)
    forward = (wrap_angle(bearing - phi0), dist, wrap_angle(phig - bearing))
    backward = (wrap_angle(bearing + math.pi - phi0), -dist, wrap_angle(phig - bearing - math.pi))
    candidates = [forward] if dist > max_reverse else [forward, backward]
    turn1, drive, turn2 = min(candidates, key=lambda p: abs(p[0]) + abs(p[2]))
    phi = phi0
    if abs(turn1) >= MIN_TURN:
        pieces.append(BasePiece("turn", turn1, (x0, y0, phi)))
        phi += turn1
    pieces.append(BasePiece("drive", drive, (x0, y0, phi)))
    if abs(turn2) >= MIN_TURN:
        pieces.append(BasePiece("turn", turn2, (xg, yg, phi)))
    return pieces

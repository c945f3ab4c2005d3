"""The obstacles a controller keeps clear of, as they come: a fixed set (a file) and obstacles
that come and go by key (the ``obstacles`` topic's markers), each with its velocity estimated
from the stamps of its samples.

Pure bookkeeping (no ROS): the controller node feeds it markers converted to the scenario's
obstacle entries (:func:`~whole_body_control.model.collision.obstacle_rows`) and asks for the
rows at each tick (:meth:`ObstacleMap.rows_at`), every obstacle moved from its last sample's
stamp to the tick along its velocity.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass

import numpy as np

from whole_body_control.model.collision import CYLINDER, ROW, VELOCITY, obstacles_at

__all__ = ["VELOCITY_WINDOW", "ObstacleMap"]

#: s between the two samples a velocity is estimated from: samples closer than this (a tracker
#: at hundreds of Hz) update the pose but wait to update the velocity, which a difference over
#: a millisecond would make of the tracker's noise.
VELOCITY_WINDOW = 0.1


@dataclass
class _Tracked:
    row: np.ndarray  # (ROW,), its velocity included
    stamp: float  # s, of the last sample
    lifetime: float  # s after the stamp it is dropped (0: kept until deleted)
    anchor: np.ndarray  # the centre (3,) at the velocity's last estimate
    anchor_stamp: float


class ObstacleMap:
    """Obstacles by key; :attr:`fixed` rows (a file's) are always in, from :attr:`origin` on
    moved along their own velocities (the scenario's ``velocity``)."""

    def __init__(self, fixed: np.ndarray | None = None) -> None:
        #: The file's rows (k, ROW).
        self.fixed = np.zeros((0, ROW)) if fixed is None else np.asarray(fixed, dtype=float)
        #: The clock's time the fixed rows' velocities count from (the first tick's), or None.
        self.origin: float | None = None
        self._tracked: dict[Hashable, _Tracked] = {}
        #: How many samples of the topic have been taken (0: none ever came).
        self.samples = 0

    def __len__(self) -> int:
        return len(self.fixed) + len(self._tracked)

    def update(self, key: Hashable, row: np.ndarray, stamp: float, lifetime: float = 0.0
               ) -> None:
        """A sample of obstacle ``key`` (its row; a velocity in it is taken as given), at
        ``stamp`` (s).  Its velocity, unless given, is the change of its centre over at least
        :data:`VELOCITY_WINDOW` s of samples of the same kind and size (zero for a new one)."""
        row = np.array(row, dtype=float)
        centre = _centre(row)
        self.samples += 1
        old = self._tracked.get(key)
        if (old is None or old.row[0] != row[0] or not np.array_equal(_shape(old.row),
                                                                      _shape(row))
                or stamp < old.anchor_stamp):
            self._tracked[key] = _Tracked(row, stamp, lifetime, centre, stamp)
            return
        if not np.any(row[VELOCITY]):
            dt = stamp - old.anchor_stamp
            if dt >= VELOCITY_WINDOW:
                v = (centre - old.anchor) / dt
                if int(row[0]) == CYLINDER:
                    v[2] = 0.0
                row[VELOCITY] = v
                old.anchor, old.anchor_stamp = centre, stamp
            else:
                row[VELOCITY] = old.row[VELOCITY]
        old.row, old.stamp, old.lifetime = row, stamp, lifetime

    def delete(self, key: Hashable) -> None:
        """Forget obstacle ``key`` (a DELETE marker); nothing if it is not known."""
        self._tracked.pop(key, None)

    def clear(self) -> None:
        """Forget every obstacle that came by key (a DELETEALL marker); the fixed stay."""
        self._tracked.clear()

    def rows_at(self, t: float) -> np.ndarray:
        """Every obstacle at time ``t`` (s), (k, ROW): the fixed ones moved from
        :attr:`origin`, each of the others from its last sample's stamp; one whose lifetime has
        passed is dropped."""
        if self.origin is None:
            self.origin = t
        fixed = obstacles_at(self.fixed, t - self.origin)
        for key in [k for k, o in self._tracked.items()
                    if o.lifetime > 0.0 and t > o.stamp + o.lifetime]:
            del self._tracked[key]
        if not self._tracked:
            return fixed
        moved = [obstacles_at(o.row[None, :], t - o.stamp) for o in self._tracked.values()]
        return np.vstack([fixed, *moved])


def _centre(row: np.ndarray) -> np.ndarray:
    """An obstacle's reference point (3,): a cylinder's is on the floor."""
    c = np.array(row[1:4], dtype=float)
    if int(row[0]) == CYLINDER:
        c[2] = 0.0
    return c


def _shape(row: np.ndarray) -> np.ndarray:
    """What of a row is not its position or velocity (a cylinder's radius, a box's size)."""
    return row[3:4] if int(row[0]) == CYLINDER else row[4:8]

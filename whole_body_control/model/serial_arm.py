"""Serial arm by standard Denavit-Hartenberg parameters, all joints revolute (4.1-4.3): one way
to build a :class:`~whole_body_control.model.chain.Chain`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from whole_body_control.model.chain import Chain

__all__ = ["SerialArm"]


class SerialArm(Chain):
    """An n-DOF revolute arm by standard DH: ``x_{i-1,i} = Rz(q_i + theta_i) Tz(d) Tx(a)
    Rx(alpha)``.

    Immutable once built.  ``q`` holds the joint angles (n,) in radians; the DH ``theta`` row is an
    offset added to them.  The DH rows stay readable as ``theta``, ``d``, ``a``, ``alpha``.
    """

    def __init__(self, theta: npt.ArrayLike, d: npt.ArrayLike, a: npt.ArrayLike,
                 alpha: npt.ArrayLike, names: Sequence[str] | None = None) -> None:
        built = Chain.from_dh(theta, d, a, alpha, names)
        super().__init__(built.joints, built.origin, built.names)
        self.theta, self.d, self.a, self.alpha = (np.array(v, dtype=float)
                                                  for v in (theta, d, a, alpha))
        for arr in (self.theta, self.d, self.a, self.alpha):
            arr.setflags(write=False)

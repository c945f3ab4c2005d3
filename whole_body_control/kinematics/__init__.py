"""Deprecated alias of :mod:`whole_body_control.model` (the package's layout before 0.2).

``from whole_body_control import WholeBody`` is the stable name; this module still gives the
classes it gave, with a :class:`DeprecationWarning`.
"""

import warnings

from whole_body_control.model import DifferentialDriveBase, SerialArm, WholeBody, WholeBodyState

__all__ = ["DifferentialDriveBase", "SerialArm", "WholeBody", "WholeBodyState"]

warnings.warn("whole_body_control.kinematics is deprecated: import WholeBody from "
              "whole_body_control (or whole_body_control.model)", DeprecationWarning,
              stacklevel=2)

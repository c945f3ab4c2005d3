"""Control laws: the thesis's nonlinear law, the classic linear law, limits and mappings."""

from __future__ import annotations

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import Reference, StepResult, WholeBodySolver
from whole_body_control.control.linear import LinearController
from whole_body_control.control.nonlinear import NonlinearController
from whole_body_control.kinematics.whole_body import WholeBody

__all__ = [
    "Controller",
    "LinearController",
    "NonlinearController",
    "Reference",
    "StepResult",
    "WholeBodySolver",
    "make_controller",
]

Controller = NonlinearController | LinearController


def make_controller(model: WholeBody, config: ControllerConfig) -> Controller:
    """The law ``config.law`` names, built for ``model``."""
    if config.law == "nonlinear":
        return NonlinearController(model, config)
    return LinearController(model, config)

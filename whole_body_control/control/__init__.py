"""Control laws: the thesis's nonlinear law, the classic linear law, limits and mappings."""

from __future__ import annotations

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import Reference, StepResult
from whole_body_control.control.linear import LinearController
from whole_body_control.control.nonlinear import NonlinearController
from whole_body_control.control.solver import WholeBodySolver
from whole_body_control.model.collision import FLOOR_ROW, closest_points
from whole_body_control.model.whole_body import WholeBody

__all__ = [
    "Controller",
    "LinearController",
    "NonlinearController",
    "Reference",
    "StepResult",
    "WholeBodySolver",
    "make_controller",
    "warm_up",
]

Controller = NonlinearController | LinearController


def make_controller(model: WholeBody, config: ControllerConfig) -> Controller:
    """The law ``config.law`` names, built for ``model``."""
    if config.law == "nonlinear":
        return NonlinearController(model, config)
    return LinearController(model, config)


def warm_up(model: WholeBody, config: ControllerConfig) -> None:
    """Step both laws once with each solver, and find the closest points to an obstacle once,
    so that compiling their kernels (numba, :mod:`whole_body_control.jit`) or loading them from
    its cache happens now and not in the first control tick.

    A fraction of a second with a warm cache, tens of seconds on the first run after an install
    (the README's table has the figures).
    """
    q = model.rest_configuration()
    goal = Reference(model.fkm(q + 0.1))
    for law in ("nonlinear", "linear"):
        make_controller(model, config.replace(law=law)).step(q, goal)
        # and the QP solve's (a runtime switch to it must not stall a tick either)
        make_controller(model, config.replace(law=law, solver="qp", base_mapping="auto")
                        ).step(q, goal)
    # and the closest points the controller shows with obstacles (15-40 ms on a first call)
    closest_points(q, model.kinematics, model.collision, FLOOR_ROW[None, :],
                   config.obstacle_influence)

"""The reference of each tick for a goal: direct, planned, or a moving goal's
(:class:`ReferenceGenerator`, shared by the node, the runners and ``replay --verify``)."""

from __future__ import annotations

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import ZERO_TWIST, Reference
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning.plan import WholeBodyPlan, plan_whole_body

__all__ = ["REPLAN_TOLERANCE", "UNREACHABLE_ERROR", "ReferenceGenerator"]

#: A fixed goal that moves less than this (||vec8(1 - x~)||, about 1 cm or 1 degree) keeps the
#: current plan: a ceiling tracker's noise does not make the controller replan every frame.
REPLAN_TOLERANCE = 0.01
#: A goal the inverse kinematics misses by more than this (||vec8(1 - x~)||) cannot be reached
#: within the joint limits: the plan's end, the nearest pose, is regulated to instead (the
#: robot stops there, not driving on for ever).  A reachable goal's is below 1e-9.
UNREACHABLE_ERROR = 1e-3


class ReferenceGenerator:
    """Per-tick references for a goal: direct, planned, or a moving goal (module doc).

    ``set_goal`` whenever a goal arrives (a pose equal to the current goal changes nothing);
    ``reference(q, t)`` at each tick.  A new goal, or :meth:`reset` (after a halt: the robot
    stopped), makes the next tick plan from the configuration it is at.
    """

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self.config = config
        self.goal: np.ndarray | None = None
        #: The goal the current plan was made for.
        self.planned_goal: np.ndarray | None = None
        self.plan: WholeBodyPlan | None = None
        self._plan_start = 0.0
        self._replan = True
        self._static: Reference | None = None
        self._twist: np.ndarray | None = None
        self._goal_time = 0.0
        #: How many plans were made (a node reports it).
        self.plans = 0
        #: The current plan's goal cannot be reached: how near the plan comes
        #: (||vec8(1 - x~)||), None when it can (or nothing is planned).
        self.unreachable: float | None = None
        #: ||vec8(1 - x~)|| a plan may miss its goal by before the goal counts as unreachable
        self.unreachable_tolerance = UNREACHABLE_ERROR

    def reconfigure(self, config: ControllerConfig) -> None:
        """New settings; a change of reference mode or of the plan's limits plans anew."""
        if config != self.config:
            self._replan = True
        self.config = config

    def reset(self) -> None:
        """The robot stopped (halt): plan again from where it is at the next tick."""
        self._replan = True

    def set_goal(self, x_goal: np.ndarray, t: float, twist: np.ndarray | None = None) -> bool:
        """A goal pose (8,) valid at ``t`` (s), moving with body ``twist`` (8,) if given.

        Returns whether it is a new goal (a different pose, or a moving goal's new sample).
        """
        moving = twist is not None and bool(np.any(twist))
        if not moving and self._twist is None and self.goal is not None and dq.same_pose(
                x_goal, self.goal):
            return False
        x_goal = np.asarray(x_goal, dtype=float)
        if (not moving and self.plan is not None and not self._replan and self._twist is None
                and self.planned_goal is not None
                and dq.error_norm(dq.pose_error(x_goal, self.planned_goal)) < REPLAN_TOLERANCE):
            # A fixed goal that moved by less than a tracker's noise: keep the plan, regulate
            # to the new pose at its end (no replanning at the tracker's rate).
            self.goal = x_goal
            self._static = None
            return True
        self.goal = x_goal
        self._goal_time = t
        self.unreachable = None
        self._twist = np.asarray(twist, dtype=float) if moving else None
        self._static = None
        if not moving:
            self._replan = True
        return True

    @property
    def moving(self) -> bool:
        """Whether the goal moves (it was given with a non-zero twist)."""
        return self._twist is not None

    def reference(self, q: np.ndarray, t: float) -> Reference:
        """The reference for the tick at ``t`` (s) with the robot at ``q`` (3 + n,)."""
        if self.goal is None:
            raise ValueError("no goal yet")
        if self._twist is not None:
            # A moving goal: extrapolate the last sample along its body twist to now.
            dt = t - self._goal_time
            x = dq.mult(self.goal, dq.twist_motion(self._twist, dt))
            return Reference(x, self._twist)
        if self.config.reference == "direct" or self.model.config.base.fixed:
            if self._static is None:
                self._static = Reference(self.goal)
            return self._static
        if self._replan or self.plan is None:
            self.plan = plan_whole_body(self.model, q, self.goal, self.config)
            self.unreachable = (self.plan.ik_error
                                if self.plan.ik_error > self.unreachable_tolerance else None)
            self.planned_goal = self.goal
            self._plan_start = t
            self._replan = False
            self.plans += 1
        s = t - self._plan_start
        if s >= self.plan.duration:
            if self._static is None:
                q_goal = self.plan.q_goal
                # An unreachable goal: the nearest pose, where the plan ends.
                target = self.goal if self.unreachable is None else self.model.fkm(q_goal)
                self._static = Reference(target, ZERO_TWIST, ZERO_TWIST, q_ref=q_goal,
                                         u_ref=np.zeros(self.model.dof - 1))
            return self._static
        return self.plan.reference(s)

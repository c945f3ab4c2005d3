"""The reference of each tick for a goal: direct, planned, or a moving goal's
(:class:`ReferenceGenerator`, shared by the node, the runners and ``replay --verify``)."""

from __future__ import annotations

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import ZERO_TWIST, Reference
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import ROW, point_distance_t
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning.following import FollowingPosture
from whole_body_control.planning.plan import (
    PlanState,
    WholeBodyPlan,
    plan_from_ik,
    plan_whole_body,
)
from whole_body_control.planning.worker import WALL_FACTOR, PlanJob, PlanWorker

__all__ = ["BACKGROUND_LEAD", "MAX_REPLANS", "REPLAN_TOLERANCE", "STALL_ERROR",
           "UNREACHABLE_ERROR", "ReferenceGenerator"]

#: A fixed goal that moves less than this (||vec8(1 - x~)||, about 1 cm or 1 degree) keeps the
#: current plan: a ceiling tracker's noise does not make the controller replan every frame.
REPLAN_TOLERANCE = 0.01
#: A goal the inverse kinematics misses by more than this (||vec8(1 - x~)||) cannot be reached
#: within the joint limits: the plan's end, the nearest pose, is regulated to instead (the
#: robot stops there, not driving on for ever).  A reachable goal's is below 1e-9.
UNREACHABLE_ERROR = 1e-3
#: ``plan_replan_time``: once a plan has ended, an error above this (||vec8(1 - x~)||, the
#: convergence threshold) that has not fallen by a tenth for that long plans again from where
#: the robot is, at most :data:`MAX_REPLANS` times per goal.
STALL_ERROR = 1e-3
MAX_REPLANS = 3
#: s ahead along the plan being followed that a background plan for a new goal starts from:
#: the worker plans (and checks among the obstacles) from where that plan will be then, and
#: the new plan takes over at that instant.  A plan among obstacles takes tens of milliseconds;
#: one that comes later than that instant is made again in the tick from where the followed
#: plan is when it comes (5-10 ms among two obstacles, its samples checked again; ``make bench``:
#: ``takeover_plan_ms``).
BACKGROUND_LEAD = 0.25


class ReferenceGenerator:
    """Per-tick references for a goal: direct, planned, or a moving goal (module doc).

    ``set_goal`` whenever a goal arrives (a pose equal to the current goal changes nothing);
    ``reference(q, t)`` at each tick.  A new goal makes the next tick plan (in real time: ask
    for a plan); a goal that comes while a plan is followed is planned from that plan's motion
    at the tick the new plan starts, so the reference goes on at speed (in real time: from
    :data:`BACKGROUND_LEAD` ahead along it, where the new plan takes over); otherwise, and
    after :meth:`reset` (a halt) or :meth:`stopped`, from the configuration the robot is at, at
    rest.
    """

    def __init__(self, model: WholeBody, config: ControllerConfig, *, background: bool = False,
                 budget: float = 0.0) -> None:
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
        #: Plan in a worker process (the real-time node, :mod:`.worker`): a tick never waits
        #: for a plan; until it is ready the robot follows the plan it was on, or holds where
        #: it was.  Started at once, so that it is ready when the first goal comes.
        self.background = background
        #: s of wall-clock time a background plan may take before it is abandoned and the goal
        #: given up (:attr:`refused`); 0: no limit.  Synchronous planning (lockstep, the
        #: runners) always waits: their runs are the same on any machine.
        self.budget = budget
        #: Why the current goal was given up (its plan took longer than :attr:`budget`, or no
        #: configuration reaches it clear of :attr:`obstacles`), or None.
        self.refused: str | None = None
        #: The obstacles plans keep clear of (:func:`~whole_body_control.model.collision.
        #: obstacle_rows`, (k, ROW)), as they are when a plan is asked for.
        self.obstacles = np.zeros((0, ROW))
        self._worker: PlanWorker | None = (PlanWorker(model.config, config)
                                            if background else None)
        self._job: PlanJob | None = None
        #: The background job's start predicted along the plan followed: that plan, and the
        #: time the new plan takes over (None: the job starts where the robot was).
        self._ahead: tuple[WholeBodyPlan, float] | None = None
        #: A background plan that came before its start: ``(plan, goal, time it takes over)``.
        self._pending: tuple[WholeBodyPlan, np.ndarray, float] | None = None
        #: Whether the robot follows ``plan`` (False after a halt or while tracking a moving
        #: goal: a background plan's wait then holds the pose the robot was at).
        self._following = False
        self._hold: Reference | None = None
        #: Plans made again for the current goal because the error stalled after its plan
        #: (``plan_replan_time``); the stall watch: since when, and the least error since.
        self.replans = 0
        self._stall_since: float | None = None
        self._stall_best = np.inf
        #: The posture from which the robot follows a moving goal rigidly (the null-space
        #: pull while one is tracked, :mod:`.following`); continued across the goal's samples.
        self.following = FollowingPosture(model)

    def reconfigure(self, config: ControllerConfig) -> None:
        """New settings; a change of reference mode or of the plan's limits plans anew."""
        if config != self.config:
            self._replan = True
        self.config = config

    def reset(self) -> None:
        """The robot stopped (halt): plan again from where it is at the next tick."""
        self._replan = True
        self._following = False
        self._hold = None
        self.following.reset()
        self._cancel_job()  # asked for before the robot stopped

    def stopped(self) -> None:
        """The robot was stopped (zero sent: a goal refused, a stop when stuck) though the plan
        it followed goes on: the next plan starts from rest where the robot is, not at the
        plan's speed."""
        if self._following:
            self._following = False
            self._hold = None
        if self._pending is not None:  # made from the plan's motion: plan again from rest
            self._pending = None
            self._replan = True
        self._ahead = None  # a plan on its way from the plan's motion is made again from rest

    def _start(self, q: np.ndarray, t: float) -> np.ndarray | PlanState:
        """Where a plan made at the tick at ``t`` starts: the plan being followed, at its speed
        (a new goal while moving), or the robot's ``q`` at rest."""
        if self._following and self.plan is not None:
            s = t - self._plan_start
            if s < self.plan.duration:
                return self.plan.state(s)
        return q

    def _cancel_job(self, kill: bool = False) -> None:
        if self._job is not None and self._worker is not None:
            if kill:
                self._worker.abandon()  # killed: it stops computing
            else:
                self._worker.forget()
        self._job = None
        self._ahead = self._pending = None

    def close(self) -> None:
        """Stop a background plan and its worker (the node's shutdown)."""
        if self._worker is not None:
            self._worker.close()
            self._worker = None
        self._job = None

    @property
    def planning(self) -> bool:
        """Whether a background plan is being made (the tick follows the hold reference)."""
        return self._job is not None

    @property
    def holding_still(self) -> bool:
        """Whether the tick's reference is the pose the robot was at: a plan is being made (or
        was given up) and there is no plan to follow meanwhile."""
        return (self._job is not None or self.refused is not None) and not self._following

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
                and self._job is None and self._pending is None and self.planned_goal is not None
                and dq.error_norm(dq.pose_error(x_goal, self.planned_goal)) < REPLAN_TOLERANCE):
            # A fixed goal that moved by less than a tracker's noise: keep the plan, regulate
            # to the new pose at its end (no replanning at the tracker's rate).
            self.goal = x_goal
            self._static = None
            return True
        self.goal = x_goal
        self._goal_time = t
        self.replans = 0
        self.unreachable = None
        self.refused = None
        self._twist = np.asarray(twist, dtype=float) if moving else None
        self._static = None
        if moving:
            self._following = False  # the reference is the goal's own, not the plan's
            self._hold = None
            self._cancel_job()
        else:
            self.following.reset()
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
            return self.following.attach(Reference(x, self._twist), q, t)
        if self.config.reference == "direct" or self.model.config.base.fixed:
            if self._static is None:
                self._static = Reference(self.goal)
            return self._static
        if self.background:
            waiting = self._background(q, t)
            if waiting is not None:
                return waiting
        else:
            holding = self._plan_here(q, t)
            if holding is not None:
                return holding
        assert self.plan is not None
        s = t - self._plan_start
        if s >= self.plan.duration:
            if self._static is None:
                q_goal = self.plan.q_goal
                # An unreachable goal: the nearest pose, where the plan ends.
                target = self.goal if self.unreachable is None else self.model.fkm(q_goal)
                self._static = Reference(target, ZERO_TWIST, ZERO_TWIST, q_ref=q_goal,
                                         u_ref=np.zeros(self.model.dof - 1))
                self._stall_since, self._stall_best = None, np.inf
            if self._stalled(q, t):
                self.replans += 1
                self._replan = True  # the next tick plans from where the robot is
            return self._static
        return self.plan.reference(s)

    def _plan_here(self, q: np.ndarray, t: float) -> Reference | None:
        """Synchronous planning at the tick at ``t``: plan a new goal here, clear of
        :attr:`obstacles`; a goal no configuration reaches clear of them is refused
        (:attr:`refused`) and the robot holds where it is.  The reference to hold, or None when
        the plan applies."""
        if self.refused is not None:
            return self._holding(q)
        if self._replan or self.plan is None:
            assert self.goal is not None
            inside = self._inside_obstacle(self.goal)
            if inside is not None:
                self.refused = inside
                self._replan = False
                self._following = False
                return self._holding(q)
            plan = plan_whole_body(self.model, self._start(q, t), self.goal, self.config,
                                   obstacles=self.obstacles)
            self._replan = False
            self.refused = self._blocked(plan)
            if self.refused is not None:
                self._following = False
                return self._holding(q)
            self._take(plan, self.goal, t)
        return None

    def _blocked(self, plan: WholeBodyPlan) -> str | None:
        """Why ``plan``'s goal is refused: no configuration reaches it clear of the obstacles
        (the nearest clear one comes too close, or misses where the one that ignores them does
        not); None when it is not."""
        tol = self.unreachable_tolerance
        if plan.ik_clearance < self.config.safety_distance or (
                plan.ik_error > tol >= plan.ik_free_error):
            return (f"no configuration reaches the goal clear of the obstacles (the nearest "
                    f"clear one misses it by {plan.ik_error:.3g} and comes "
                    f"{plan.ik_clearance:.3f} m from one; the safety distance is "
                    f"{self.config.safety_distance:g} m)")
        return None

    def _inside_obstacle(self, goal: np.ndarray) -> str | None:
        """Why ``goal`` cannot be reached at all: its position is inside an obstacle, or nearer
        one than the tool's radius and the safety distance (None: it is not)."""
        p = dq.translation(goal)
        col = self.model.config.collision
        need = col.tool_radius + self.config.safety_distance
        for row in self.obstacles:
            d, _ = point_distance_t(p, row)
            if d < need:
                return (f"the goal is inside an obstacle or nearer one than the tool's radius and "
                        f"the safety distance ({d:.3f} m from it; {need:g} m needed)")
        if self.config.solver == "qp" and col.floor and p[2] < need:
            # the QP keeps the tool that far above the floor (robot.collision.floor)
            return (f"the goal is {p[2]:.3f} m above the floor; the tool keeps its radius and "
                    f"the safety distance, {need:g} m, from it (robot.collision.floor)")
        return None

    def _stalled(self, q: np.ndarray, t: float) -> bool:
        """Whether the error to the end of the plan (above :data:`STALL_ERROR`) has not fallen
        by a tenth for ``plan_replan_time`` s, and a replan is still allowed."""
        period = self.config.plan_replan_time
        if period <= 0.0 or self.replans >= MAX_REPLANS or self._job is not None:
            return False
        assert self._static is not None
        error = dq.error_norm(dq.pose_error(self.model.fkm(q), self._static.x_ref))
        if error <= STALL_ERROR:
            self._stall_since = None
            return False
        if self._stall_since is None or error < 0.9 * self._stall_best:
            self._stall_since, self._stall_best = t, min(error, self._stall_best)
            return False
        if t - self._stall_since < period:
            return False
        self._stall_since, self._stall_best = None, np.inf
        return True

    def _take(self, plan: WholeBodyPlan, goal: np.ndarray, t: float) -> None:
        """Follow ``plan`` (made for ``goal``) from the tick at ``t``."""
        self.plan = plan
        self.unreachable = plan.ik_error if plan.ik_error > self.unreachable_tolerance else None
        self.planned_goal = goal
        self._plan_start = t
        self._static = None
        self._hold = None
        self._following = True
        self.plans += 1

    def _background(self, q: np.ndarray, t: float) -> Reference | None:
        """Background planning at the tick at ``t``: take up a finished plan, give up one over
        the budget, ask for one for a new goal.  The reference to follow while a plan is being
        made, or None when the current plan applies."""
        assert self.goal is not None
        if self._worker is None:
            self._worker = PlanWorker(self.model.config, self.config)
        if self._pending is not None and t >= self._pending[2]:
            plan, goal, begins = self._pending
            self._pending = None
            self._take(plan, goal, begins)
        job = self._job
        answered = job is not None and self._worker.poll()
        # The CPU time the plan took (answered), or has taken so far, and the wall-clock time
        # so far (the worker's start excluded from both).
        waiting = job is not None and not answered and self._worker.ready
        spent = 0.0 if job is None else job.seconds if answered else (
            self._worker.spent(job) if waiting else 0.0)
        wall = job.elapsed() if waiting and job is not None else 0.0
        if job is not None and 0.0 < self.budget and (
                self.budget < spent or WALL_FACTOR * self.budget < wall):
            self._cancel_job(kill=not answered)  # still running: killed
            self._replan = False  # given up: nothing is planned until another goal
            self.refused = (f"planning took longer than the planning budget "
                            f"({self.budget:g} s)" + ("" if self.budget < spent else
                                                      f", {WALL_FACTOR:g} times over on the "
                                                      "wall clock (a machine too busy to plan)"))
            self._following = False
            return self._holding(q)
        if job is not None and answered:
            self._job = None
            refused = self._answered(job, q, t)
            if refused is not None:
                return refused
            # A newer goal that came meanwhile (_replan set again) is asked for now; the
            # finished plan is followed until its answer comes.
            if not self._replan:
                return None
        if self.refused is not None:
            return self._holding(q)
        if self._job is None and self._pending is None and (self._replan or self.plan is None):
            self._replan = False
            inside = self._inside_obstacle(self.goal)
            if inside is not None:
                self.refused = inside
                self._following = False
                return self._holding(q)
            self._ask(q, t)
        return self._holding(q, t) if self._job is not None else None

    def _answered(self, job: PlanJob, q: np.ndarray, t: float) -> Reference | None:
        """Take up the worker's answer at the tick at ``t``: follow its plan (now, or from the
        instant it was made to start at, :attr:`_pending`), or refuse its goal (the reference
        to hold then; None otherwise)."""
        if isinstance(job.answer, BaseException):
            raise job.answer  # the planner's error is the tick's, as when planned here
        assert job.answer is not None
        ik, paths, timing = job.answer
        ahead, self._ahead = self._ahead, None
        predicted = isinstance(job.q_start, PlanState)  # asked for from the plan's motion
        on_time = (predicted and ahead is not None and self._following
                   and self.plan is ahead[0] and t <= ahead[1])
        # Made from where the plan followed is at its start, or from where the robot held
        # still: timed as the worker checked it among the obstacles, not checked again here.
        # Else (it came late, or the robot stopped meanwhile) from the plan followed, at its
        # speed, or from where the robot is now.
        if on_time or not (predicted or self._following):
            start = job.q_start
        else:
            start = self._start(q, t) if self._following else q
        plan = plan_from_ik(self.model, start, ik, job.config, job.obstacles,
                            timing if start is job.q_start else None)
        if start is job.q_start:  # the worker's display paths are this plan's
            plan.keep_paths(paths)
        blocked = self._blocked(plan)
        if blocked is None and on_time:
            assert ahead is not None
            self._pending = (plan, job.goal, ahead[1])  # the old plan goes on till then
        elif blocked is None:
            self._take(plan, job.goal, t)
        elif not self._replan:  # (a newer goal that came meanwhile is asked for next)
            self.refused = blocked
            self._following = False
            return self._holding(q)
        return None

    def _ask(self, q: np.ndarray, t: float) -> None:
        """Ask the worker for the goal's plan.  One at a time: a goal that comes while one is
        made (or waits to take over) waits for it.  From the plan followed,
        :data:`BACKGROUND_LEAD` ahead, if it goes on so long; else from where the robot is."""
        assert self._worker is not None
        assert self.goal is not None
        start: np.ndarray | PlanState = q
        if self._following and self.plan is not None:
            s = t - self._plan_start + BACKGROUND_LEAD
            if s < self.plan.duration:
                start = self.plan.state(s)
                self._ahead = (self.plan, self._plan_start + s)
        self._job = self._worker.submit(self.goal, start, t, self.config, self.obstacles)

    def _holding(self, q: np.ndarray, t: float | None = None) -> Reference:
        """While a plan is made: the plan being followed (its end held, not counted as the
        goal), else the pose the robot was at when the plan was asked for."""
        if self._following and self.plan is not None and t is not None:
            s = t - self._plan_start
            if s < self.plan.duration:
                return self.plan.reference(s)
        if self._hold is None:
            at = self.plan.q_goal if self._following and self.plan is not None else q
            self._hold = Reference(self.model.fkm(at), ZERO_TWIST, ZERO_TWIST,
                                   q_ref=np.array(at, dtype=float),
                                   u_ref=np.zeros(self.model.dof - 1), final=False)
        return self._hold

"""Feasible whole-body references for the nonholonomic base (the thesis's open problem, ch. 6).

The thesis's laws regulate straight to the goal; their stability holds only while the generated
twist lies in the range of the whole-body Jacobian, which for a differential drive excludes
sideways motion.  Goals behind, beside or facing away from the robot are then reached slowly or
not at all (docs/reaching_and_tracking.md).  :func:`plan_whole_body` instead builds a timed
reference that the robot can follow exactly:

1. **Final configuration** by whole-body inverse kinematics (``ik.py``): the arm as close as
   it can stay to a comfortable posture (by default the start's, kept off the joint limits), the
   planar base wherever that puts it (scipy's bounded least squares).
2. **A base path a differential drive can drive** (``base_paths.py``): turn in place, drive
   straight (forwards or backwards, whichever turns less), turn in place.  Time-optimal paths of
   a differential drive with bounded wheel speeds consist of exactly such spins and straight
   lines (Balkcom and Mason, IJRR 2002), and every piece is feasible: the wheels never need a
   lateral velocity.
3. **Timing** with Ruckig (``timing.py``: jerk-limited, time-optimal, rest to rest): each base
   piece on its own, within the speed, acceleration and jerk limits of the configuration; the
   arm, all joints together, synchronised to the base's duration (``plan.py``).

:class:`ReferenceGenerator` turns a goal into the reference of each tick: in ``direct`` mode the
goal itself (the thesis's regulation, bit for bit; also for a fixed base, where nothing is
nonholonomic); in ``planned`` mode the plan's pose, its body
twist and twist rate (for the laws' feed-forward), and its configuration and feasible rates (the
solver's null-space motion), then, once the plan has run out, the goal with the plan's final
configuration (plain regulation near the goal).  A moving goal (with a twist) is tracked
directly: its pose extrapolated along its twist (``references.py``; goal motions and the
goal-twist estimate in ``motions.py``), with the posture from which the whole robot follows
it rigidly as the null-space pull (``following.py``).  No rclpy: the node, the pure runner and
``replay --verify`` use the same object, so they agree tick for tick.
"""

from whole_body_control.model.whole_body import body_twist
from whole_body_control.planning.base_paths import BasePiece, base_pieces
from whole_body_control.planning.ik import IKResult, solve_ik
from whole_body_control.planning.motions import (
    MOTIONS,
    GoalMotion,
    GoalTwistEstimator,
    SampledMotion,
    differentiated_reference,
)
from whole_body_control.planning.plan import WholeBodyPlan, plan_whole_body, warm_up
from whole_body_control.planning.references import ReferenceGenerator
from whole_body_control.planning.timing import plan_accelerations

__all__ = ["MOTIONS", "BasePiece", "GoalMotion", "GoalTwistEstimator", "IKResult",
           "ReferenceGenerator", "SampledMotion", "WholeBodyPlan", "base_pieces",
           "body_twist", "differentiated_reference", "plan_accelerations", "plan_whole_body",
           "solve_ik", "warm_up"]

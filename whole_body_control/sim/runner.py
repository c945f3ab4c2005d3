"""Closed-loop runs without ROS: :func:`run_closed_loop` steps a controller against a plant
tick by tick, through the phases of a run, and records a :class:`Trajectory`;
:class:`StopCriterion` and :class:`HoldCounter` say when a phase has converged, and
:class:`ProgressWatch` when it is stuck (the node uses the same three)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from whole_body_control.control import Controller, Reference, StepResult
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import ROW, VELOCITY, obstacles_at
from whole_body_control.planning import ReferenceGenerator
from whole_body_control.sim.plant import Plant
from whole_body_control.sim.sensing import BasePosePredictor, TrackerModel

__all__ = ["DEFAULT_STOP", "STUCK_TIME", "HoldCounter", "Phase", "ProgressWatch", "StopCriterion",
           "Trajectory", "run_closed_loop"]


@dataclass(frozen=True)
class StopCriterion:
    """Converged when ``||vec8(1 - x~)|| < threshold`` for ``hold_ticks`` consecutive ticks.

    ``measure="command"`` tests ``||u_f||`` (rad/s) instead: the robot has settled, which is how a
    phase with an unreachable goal ends (thesis 5.2.3.1: "as soon as it converged").
    """

    threshold: float = 1e-4
    hold_ticks: int = 50
    measure: str = "error"

    def value(self, res: StepResult) -> float:
        """What is compared with the threshold: the error, or the command's norm."""
        return res.error_norm if self.measure == "error" else float(np.linalg.norm(res.u_f))

    @staticmethod
    def per_goal(thresholds: Sequence[float], hold_ticks: Sequence[int],
                 measures: Sequence[str]) -> list[StopCriterion]:
        """One criterion per goal from per-goal lists (the controller's ``stop.*`` parameters);
        a shorter list repeats its last entry."""
        n = max(len(thresholds), len(hold_ticks), len(measures))
        return [StopCriterion(float(thresholds[min(i, len(thresholds) - 1)]),
                              int(hold_ticks[min(i, len(hold_ticks) - 1)]),
                              str(measures[min(i, len(measures) - 1)])) for i in range(n)]


class HoldCounter:
    """Counts the consecutive ticks that meet a :class:`StopCriterion`."""

    def __init__(self) -> None:
        self.below = 0

    def reset(self) -> None:
        """Start counting again (a new goal)."""
        self.below = 0

    def update(self, stop: StopCriterion, res: StepResult, final: bool = True) -> bool:
        """Count this tick; True once ``stop.hold_ticks`` in a row have met ``stop``.

        A tick towards a reference that is not ``final`` (a plan leading to the goal) does not
        count: its error is a tracking error.
        """
        met = final and stop.value(res) < stop.threshold
        self.below = self.below + 1 if met else 0
        return self.below >= stop.hold_ticks


#: The stop criterion of a run that names none (immutable, so safe as a default argument).
DEFAULT_STOP = StopCriterion()
#: s without progress after a plan has ended before a run is stuck (the node's ``stuck_time``).
STUCK_TIME = 10.0


@dataclass
class Trajectory:
    """Recorded closed-loop run, one row per tick (arrays stacked by :meth:`finish`)."""

    period: float
    t: list[float] = field(default_factory=list)
    q: list[np.ndarray] = field(default_factory=list)
    u_f: list[np.ndarray] = field(default_factory=list)
    x: list[np.ndarray] = field(default_factory=list)
    x_ref: list[np.ndarray] = field(default_factory=list)
    x_err: list[np.ndarray] = field(default_factory=list)
    error_norm: list[float] = field(default_factory=list)
    #: ``||vec8(1 - x_goal* x)||`` to the phase's goal; equals ``error_norm`` except while a plan
    #: leads there (then ``error_norm`` is the error to the plan's reference).  For a goal out of
    #: reach, once the plan has ended, it is the error to the nearest pose the run goes to
    #: (``phase_unreachable`` has the miss).
    goal_error: list[float] = field(default_factory=list)
    kp: list[float] = field(default_factory=list)
    V: list[float] = field(default_factory=list)
    scale: list[float] = field(default_factory=list)
    clamped: list[np.ndarray] = field(default_factory=list)
    sigma: list[float] = field(default_factory=list)
    phase: list[int] = field(default_factory=list)
    phase_converged: list[int | None] = field(default_factory=list)
    converged_tick: int | None = None
    q_min: np.ndarray | None = None
    q_max: np.ndarray | None = None
    #: The planned base paths ``[x, y, phi]`` (k, 3) and end-effector positions (k, 3), one per
    #: plan made (``reference: planned``), for the report.
    planned_base_paths: list[np.ndarray] = field(default_factory=list)
    planned_paths: list[np.ndarray] = field(default_factory=list)
    #: Where the controller saw the base ``[x, y, phi]`` each tick, when that is not the truth
    #: (a tracker's late, noisy pose, or wheel odometry); empty when it saw the truth.
    q_seen: list[np.ndarray] = field(default_factory=list)
    #: The robot's least distance to an obstacle each tick (``StepResult.clearance``): NaN
    #: without the QP solve, inf with none within its influence.
    clearance: list[float] = field(default_factory=list)
    #: The obstacles of the run as at t = 0 (:func:`~whole_body_control.model.collision.
    #: obstacle_rows`, each moving along its velocity), for the animation.
    obstacles: np.ndarray = field(default_factory=lambda: np.zeros((0, ROW)))
    #: Why the last goal was refused (``ReferenceGenerator.refused``: no configuration reaches
    #: it clear of the obstacles, ...), or None.
    refused: str | None = None
    #: Per phase: how far the nearest pose of a goal out of reach misses it
    #: (``ReferenceGenerator.unreachable``, ``||vec8(1 - x~)||``; the run went to that pose), or
    #: None for a goal in reach (and a moving one).
    phase_unreachable: list[float | None] = field(default_factory=list)
    #: Per phase: the time (s) from which the error had not fallen by a tenth for
    #: :data:`STUCK_TIME` s after the plan ended (:class:`ProgressWatch`, as the node's status
    #: says ``stuck``), or None.
    phase_stuck: list[float | None] = field(default_factory=list)

    def append(self, q: np.ndarray, x_ref: np.ndarray, res: StepResult) -> None:
        """Record one tick: the configuration, the reference and the step's result."""
        self.t.append(res.t)
        self.q.append(q.copy())
        self.u_f.append(res.u_f.copy())
        self.x.append(res.x)
        self.x_ref.append(x_ref)
        self.x_err.append(res.x_err)
        self.error_norm.append(res.error_norm)
        self.kp.append(res.kp)
        self.V.append(res.V)
        self.scale.append(res.saturation_scale)
        self.clamped.append(res.clamped.copy())
        self.sigma.append(res.sigma)
        self.clearance.append(res.clearance)

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded columns as numpy arrays (ticks along axis 0).

        ``goal_error`` is ``error_norm`` where a run did not record it (bags without it).
        """
        if len(self.goal_error) != len(self.error_norm):
            self.goal_error = list(self.error_norm)
        return {k: np.asarray(getattr(self, k)) for k in (
            "t", "q", "u_f", "x", "x_ref", "x_err", "error_norm", "goal_error", "kp", "V", "scale",
            "clamped", "sigma", "phase")}


@dataclass(frozen=True)
class Phase:
    """One goal of a run: a fixed pose (8,) or a moving one ``t -> Reference`` (t in s, from the
    start of the run), held until ``stop`` holds (None: for the whole ``max_time``) or
    ``max_time`` seconds have passed in this phase."""

    goal: np.ndarray | Callable[[float], Reference]
    stop: StopCriterion | None = StopCriterion()
    max_time: float = 60.0


def _sensed(q: np.ndarray, t: float, tracker: TrackerModel,
            predictor: BasePosePredictor | None) -> np.ndarray:
    """The configuration the controller sees: the base as the tracker last delivered it
    (carried to ``t`` by ``predictor``), the arm exact."""
    q_seen = q.copy()
    seen = tracker.observe(q[:3], t)
    if seen is not None:
        base, stamp = seen
        q_seen[:3] = base if predictor is None else predictor.predict(base, stamp, t)
    return q_seen


def _reference(phase: Phase, generator: ReferenceGenerator, q_seen: np.ndarray, t: float,
               traj: Trajectory) -> Reference:
    """A phase's reference at ``t``: its moving goal's, or the generator's (a new plan is
    recorded in ``traj``)."""
    if callable(phase.goal):
        return generator.following.attach(phase.goal(t), q_seen, t)
    plans = generator.plans
    ref = generator.reference(q_seen, t)
    if generator.plans != plans and generator.plan is not None:
        traj.planned_base_paths.append(generator.plan.base_path())
        traj.planned_paths.append(np.array(
            [dq.translation(x) for x in generator.plan.end_effector_path()]))
    return ref


class ProgressWatch:
    """Whether the robot is stuck: the error to a fixed goal, once its plan has ended (the
    reference is final), has not fallen by ``drop`` (a fraction) for ``period`` s.

    ``update(t, error, final)`` each tick returns the reason while stuck, else ``""``; a new
    goal or a reference that is not final starts the watch again.  ``period`` 0 turns it off.
    """

    def __init__(self, period: float, drop: float = 0.1) -> None:
        self.period, self.drop = period, drop
        self._since: float | None = None
        self._best = math.inf

    def restart(self) -> None:
        """A new goal: watch from its first final tick."""
        self._since, self._best = None, math.inf

    def update(self, t: float, error: float, final: bool) -> str:
        """The stuck reason at ``t`` (s) with ``error`` (``||vec8(1 - x~)||``), or ``""``."""
        if not final or self.period <= 0.0:
            self.restart()
            return ""
        if self._since is None or error < (1.0 - self.drop) * self._best:
            self._since, self._best = t, min(error, self._best)
            return ""
        if t - self._since >= self.period:
            # The same words while stuck: the status says it once (error_norm has the figure).
            return f"stuck: the error has not fallen by {self.drop:.0%} in {self.period:g} s"
        return ""


def run_closed_loop(controller: Controller, plant: Plant,
                    goal: np.ndarray | Sequence[Phase], *, max_time: float = 60.0,
                    stop: StopCriterion | None = DEFAULT_STOP,
                    tracker: TrackerModel | None = None,
                    predictor: BasePosePredictor | None = None,
                    odometry: bool = False) -> Trajectory:
    """Run ``controller`` on ``plant`` through the phases of ``goal``; record every tick.

    ``goal`` is a fixed pose (8,) -- one phase with ``stop`` and ``max_time`` -- or a sequence
    of :class:`Phase`.  A phase ends when its stop criterion holds (its converged tick is recorded
    in ``Trajectory.phase_converged``) or when its time is up; the run ends after the last phase.
    A fixed goal goes through the :class:`~whole_body_control.planning.ReferenceGenerator` of the
    controller's ``reference`` mode (planned or direct), as in the node; a moving phase's
    references are used as they are.  With a ``tracker`` the controller sees the base pose as a
    ceiling tracker delivers it (rate, latency, noise; the arm joints stay exact), compensated
    by ``predictor`` if given; with ``odometry`` it sees the base where the plant's wheel
    odometry puts it (``base_pose_source: odom``; in physics it drifts where the wheels slip).
    The trajectory records the true configuration.
    """
    if isinstance(goal, np.ndarray) or (len(goal) == 8 and not isinstance(goal[0], Phase)):
        phases: Sequence[Phase] = [Phase(dq.check_unit_dual_quaternion(goal, "goal"), stop,
                                         max_time)]
    else:
        phases = goal
    T = controller.config.period
    # Limits as the controller has them (a run may give it tighter ones than the hardware).
    traj = Trajectory(period=T, q_min=controller.model.q_min, q_max=controller.model.q_max)
    generator = ReferenceGenerator(controller.model, controller.config)
    # Obstacles that move are where their velocities put them at each tick (plans see them
    # where they are when planned).
    obstacles = controller.obstacles
    moving = bool(len(obstacles)) and bool(np.any(obstacles[:, VELOCITY]))
    generator.obstacles = obstacles
    traj.obstacles = obstacles
    k = 0
    for index, phase in enumerate(phases):
        hold = HoldCounter()
        converged = None
        watch, stuck = ProgressWatch(STUCK_TIME), None
        if not callable(phase.goal):
            generator.set_goal(phase.goal, k * T)
        generator.following.reset()  # a moving phase's posture starts from where the robot is
        for _ in range(round(phase.max_time / T)):
            t = k * T
            q = plant.q.copy()
            q_seen = q if tracker is None else _sensed(q, t, tracker, predictor)
            if odometry:
                q_seen = np.concatenate((plant.odometry_pose, q[3:]))
            if moving:
                controller.obstacles = generator.obstacles = obstacles_at(obstacles, t)
            ref = _reference(phase, generator, q_seen, t, traj)
            res = controller.step(q_seen, ref, t)
            if predictor is not None:
                v, w = plant.model.base.body_speeds(*res.u_f[:2].tolist())
                predictor.command(t, float(v), float(w))
            if tracker is not None or odometry:
                traj.q_seen.append(q_seen[:3].copy())
                res.x = plant.model.fkm(q)  # the trajectory records the truth
                res.error_norm = dq.error_norm(dq.pose_error(res.x, ref.x_ref))
            traj.append(q, ref.x_ref, res)
            # Not final only while a plan leads to a fixed goal (a moving one is always final).
            traj.goal_error.append(res.error_norm if ref.final or callable(phase.goal)
                                   else dq.error_norm(dq.pose_error(res.x, phase.goal)))
            traj.phase.append(index)
            if stuck is None and not callable(phase.goal) and generator.refused is None and (
                    watch.update(t, res.error_norm, ref.final)):
                stuck = t  # (a refused goal holds the robot still: that is no stall)
            plant.step(res.u_f, T)
            k += 1
            if phase.stop is not None and hold.update(phase.stop, res, ref.final):
                converged = k
                break
        traj.phase_converged.append(converged)
        traj.phase_unreachable.append(None if callable(phase.goal) else generator.unreachable)
        traj.phase_stuck.append(stuck)
        traj.refused = generator.refused
    controller.obstacles = obstacles
    traj.converged_tick = traj.phase_converged[-1] if traj.phase_converged else None
    return traj

"""Kinematic plant and pure closed-loop runs, without ROS.

:class:`KinematicPlant` integrates wheel speeds and arm joint rates with hard limits (a joint stops
at its limit, a wheel turns no faster than its limit).  :func:`run_closed_loop` closes the loop
with a controller tick by tick and records a :class:`Trajectory`; :func:`metrics` summarises it
(effort of Table 5.1 and the rest).  The ROS kinematic robot node wraps the same plant, so the
multi-process experiments and these runs share the same math tick for tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from whole_body_control import dual_quaternion as dq
from whole_body_control.control import Controller, Reference, StepResult
from whole_body_control.jit import jit, pack
from whole_body_control.kinematics.base import body_speeds_t
from whole_body_control.kinematics.whole_body import WholeBody
from whole_body_control.planning import ReferenceGenerator
from whole_body_control.sensing import BasePosePredictor, TrackerModel, unicycle_step_t

__all__ = [
    "HoldCounter",
    "KinematicPlant",
    "Phase",
    "PlantLimits",
    "StopCriterion",
    "Trajectory",
    "metrics",
    "overshoot",
    "plant_step_t",
    "run_closed_loop",
]


#: The thesis's stop criterion on the real robot: ||vec8(1 - x~)|| < 0.04 (section 5.1).
REAL_ROBOT_CRITERION = 0.04


class KinematicPlant:
    """Unicycle base plus single-integrator arm joints, with hard speed and position limits.

    ``q = [x, y, phi, theta...]``.  The base moves on the exact arc of constant ``v, w`` over a
    step, so the plant is not the controller's first-order model.
    """

    def __init__(self, model: WholeBody, q0: npt.ArrayLike) -> None:
        self.model = model
        self.q = model.check_q(q0).copy()
        self.wheel_positions = np.zeros(2)
        #: The plant's limits as :func:`plant_step_t` takes them (packed).
        self.limits = pack(PlantLimits.of(model))
        #: ``(v, w)`` of the last step (m/s, rad/s): what wheel odometry measures.
        self.body_speeds = (0.0, 0.0)

    def step(self, u_f: np.ndarray, dt: float) -> None:
        """Apply ``u_f = [w_right, w_left, theta_dot...]`` (rad/s) for ``dt`` seconds."""
        self.q, wheels, v, w = plant_step_t(self.q, np.asarray(u_f, dtype=float), float(dt),
                                            self.limits)
        self.body_speeds = (v, w)
        self.wheel_positions += wheels * dt


class PlantLimits(NamedTuple):
    """The plant's hard limits and wheel geometry, as :func:`plant_step_t` takes them."""

    wheel_speed_max: float
    #: a base that cannot move (its wheels are held)
    fixed: bool
    wheel_radius: float
    half_wheel_separation: float
    joint_velocity_max: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray

    @classmethod
    def of(cls, model: WholeBody) -> PlantLimits:
        """The limits of ``model``'s robot."""
        b = model.config.base
        return cls(float(b.wheel_speed_max), bool(b.fixed), float(b.wheel_radius),
                   float(b.half_wheel_separation), model.joint_velocity_max.copy(),
                   model.q_min.copy(), model.q_max.copy())


@jit
def plant_step_t(q: np.ndarray, u_f: np.ndarray, dt: float, limits: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(q', wheels, v, w)``: the configuration after applying ``u_f`` for ``dt`` s, the wheel
    speeds applied (clipped to their limit, zero for a fixed base) and the body speeds;
    ``limits``: :class:`PlantLimits` :func:`~whole_body_control.jit.pack`-ed.

    Joint rates are clipped to their speed limits and positions to the joint limits; the base
    moves on the exact arc of constant ``v, w``.
    """
    lim = limits[0]
    n = q.shape[0] - 3
    wheels = np.zeros(2)
    if not lim.fixed:
        for i in range(2):
            wheels[i] = min(max(u_f[i], -lim.wheel_speed_max), lim.wheel_speed_max)
    v, w = body_speeds_t(wheels[0], wheels[1], lim.wheel_radius, lim.half_wheel_separation)
    out = np.empty_like(q)
    out[0], out[1], out[2] = unicycle_step_t(q[0], q[1], q[2], v, w, dt)
    for j in range(n):
        vmax = lim.joint_velocity_max[j]
        rate = min(max(u_f[2 + j], -vmax), vmax)
        out[3 + j] = min(max(q[3 + j] + rate * dt, lim.q_min[j]), lim.q_max[j])
    return out, wheels, v, w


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
    #: leads there (then ``error_norm`` is the error to the plan's reference).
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
        return phase.goal(t)
    plans = generator.plans
    ref = generator.reference(q_seen, t)
    if generator.plans != plans and generator.plan is not None:
        traj.planned_base_paths.append(generator.plan.base_path())
        traj.planned_paths.append(np.array(
            [dq.translation(x) for x in generator.plan.end_effector_path()]))
    return ref


def run_closed_loop(controller: Controller, plant: KinematicPlant,
                    goal: np.ndarray | Sequence[Phase], *, max_time: float = 60.0,
                    stop: StopCriterion | None = DEFAULT_STOP,
                    tracker: TrackerModel | None = None,
                    predictor: BasePosePredictor | None = None) -> Trajectory:
    """Run ``controller`` on ``plant`` through the phases of ``goal``; record every tick.

    ``goal`` is a fixed pose (8,) -- one phase with ``stop`` and ``max_time`` -- or a sequence
    of :class:`Phase`.  A phase ends when its stop criterion holds (its converged tick is recorded
    in ``Trajectory.phase_converged``) or when its time is up; the run ends after the last phase.
    A fixed goal goes through the :class:`~whole_body_control.planning.ReferenceGenerator` of the
    controller's ``reference`` mode (planned or direct), as in the node; a moving phase's
    references are used as they are.  With a ``tracker`` the controller sees the base pose as a
    ceiling tracker delivers it (rate, latency, noise; the arm joints stay exact), compensated
    by ``predictor`` if given; the trajectory records the true configuration.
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
    k = 0
    for index, phase in enumerate(phases):
        hold = HoldCounter()
        converged = None
        if not callable(phase.goal):
            generator.set_goal(phase.goal, k * T)
        for _ in range(round(phase.max_time / T)):
            t = k * T
            q = plant.q.copy()
            q_seen = q if tracker is None else _sensed(q, t, tracker, predictor)
            ref = _reference(phase, generator, q_seen, t, traj)
            res = controller.step(q_seen, ref, t)
            if predictor is not None:
                v, w = plant.model.base.body_speeds(*res.u_f[:2].tolist())
                predictor.command(t, float(v), float(w))
            if tracker is not None:
                res.x = plant.model.fkm(q)  # the trajectory records the truth
                res.error_norm = dq.error_norm(dq.pose_error(res.x, ref.x_ref))
            traj.append(q, ref.x_ref, res)
            # Not final only while a plan leads to a fixed goal (a moving one is always final).
            traj.goal_error.append(res.error_norm if ref.final or callable(phase.goal)
                                   else dq.error_norm(dq.pose_error(res.x, phase.goal)))
            traj.phase.append(index)
            plant.step(res.u_f, T)
            k += 1
            if phase.stop is not None and hold.update(phase.stop, res, ref.final):
                converged = k
                break
        traj.phase_converged.append(converged)
    traj.converged_tick = traj.phase_converged[-1] if traj.phase_converged else None
    return traj


def overshoot(x_err: np.ndarray, *, significant: float = 0.05) -> float:
    """Largest overshoot of the error's coefficients (Figs. 5.2, 5.3, 5.5), as a fraction.

    For each coefficient of ``x~`` (rows of ``x_err``, shape (ticks, 8)) that starts at least
    ``significant`` away from its final value, the furthest it swings past that final value,
    relative to where it started.  0 for a monotone approach.
    """
    if len(x_err) < 2:
        return 0.0
    final = x_err[-1]
    start = x_err[0] - final
    worst = 0.0
    for i in np.nonzero(np.abs(start) >= significant)[0]:
        past = -(x_err[:, i] - final[i]) * math.copysign(1.0, start[i])
        worst = max(worst, float(past.max()) / abs(float(start[i])))
    return worst


def metrics(traj: Trajectory, stop: StopCriterion | None = None) -> dict[str, float]:
    """Summary figures of a run; effort and smoothness as in Table 5.1, SI units.

    * ``ticks``: ticks run; ``time``: simulated seconds;
    * ``effort``: ``sqrt(sum ||u_f||^2 T)`` (the thesis's sqrt(int ||u_f||^2 dt));
    * ``smoothness``: ``sqrt(sum ||du_f/dt||^2 T)``, finite differences;
    * ``peak_wheel_speed``, ``peak_joint_speed``: max abs (rad/s);
    * ``peak_command_first_second``: max ``||u_f||`` in the first second (the initial jump);
    * ``peak_wheel_acceleration``, ``peak_joint_acceleration``: max ``|du_f/dt|`` of a wheel, a
      joint (rad/s^2, from rest: the first command's jump counts); ``peak_acceleration`` the
      larger; ``peak_jerk``: max ``|d^2u_f/dt^2|`` of any entry (rad/s^3, finite differences);
    * ``limit_excess``: worst joint excursion beyond its limits (rad, 0 if none);
    * ``final_error``: ``||vec8(1 - x~)||`` at the last tick;
    * ``ticks_to_threshold``: first tick from which the error stays below ``stop.threshold``;
    * ``overshoot``: see :func:`overshoot`;
    * ``max_error_after_15s``: the largest error to the goal from 15 s on (tracking a moving
      goal; NaN for shorter runs);
    * ``ticks_to_real_criterion``: the same for the thesis's real-robot criterion, 0.04 (ch. 5).
    """
    a = traj.arrays()
    T = traj.period
    u = a["u_f"]
    du = np.diff(u, axis=0) / T if len(u) > 1 else np.zeros((0, u.shape[1] if u.ndim == 2 else 0))
    q = a["q"]
    excess = 0.0
    if traj.q_min is not None and len(q):
        arm = q[:, 3:]
        excess = float(max(0.0, (arm - traj.q_max).max(), (traj.q_min - arm).max()))
    first = max(1, round(1.0 / T))
    out = {
        "ticks": float(len(u)),
        "time": float(len(u) * T),
        "effort": float(math.sqrt(float((u * u).sum()) * T)),
        "smoothness": float(math.sqrt(float((du * du).sum()) * T)),
        "peak_wheel_speed": float(np.abs(u[:, :2]).max()) if len(u) else 0.0,
        "peak_joint_speed": float(np.abs(u[:, 2:]).max()) if len(u) else 0.0,
        "peak_command_first_second": float(np.linalg.norm(u[:first], axis=1).max())
        if len(u) else 0.0,
        "limit_excess": excess,
        "final_error": float(a["goal_error"][-1]) if len(u) else float("nan"),
        "converged": float(traj.converged_tick is not None),
    }
    # From rest: the command before the first is zero.
    rest = np.vstack((np.zeros((1, u.shape[1])), u)) if len(u) else np.zeros((1, 0))
    acc = np.diff(rest, axis=0) / T
    jerk = np.diff(acc, axis=0) / T
    out["peak_wheel_acceleration"] = float(np.abs(acc[:, :2]).max()) if len(u) else 0.0
    out["peak_joint_acceleration"] = float(np.abs(acc[:, 2:]).max()) if len(u) else 0.0
    out["peak_acceleration"] = max(out["peak_wheel_acceleration"],
                                   out["peak_joint_acceleration"])
    out["peak_jerk"] = float(np.abs(jerk).max()) if len(jerk) else 0.0
    out["overshoot"] = overshoot(a["x_err"])
    # Tracking a moving goal (issue 11's measure): the largest error from 15 s on.
    late = a["goal_error"][round(15.0 / T):] if len(u) else np.zeros(0)
    out["max_error_after_15s"] = float(np.max(late)) if len(late) else float("nan")
    e = a["goal_error"]
    for key, threshold in (("ticks_to_threshold", stop.threshold if stop else None),
                           ("ticks_to_real_criterion", REAL_ROBOT_CRITERION)):
        if threshold is not None and len(e):
            above = np.nonzero(e >= threshold)[0]
            out[key] = float(above[-1] + 1 if len(above) else 0)
    return out

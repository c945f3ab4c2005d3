"""A run's figures: one summary, written once, that the compiled loop
(:func:`~whole_body_control.sim.batch.closed_loop_t`) keeps as it runs and :func:`metrics`
computes from a recorded :class:`~whole_body_control.sim.runner.Trajectory` (the same kernel
over its rows), plus the figures only a whole trajectory gives (smoothness, jerk, overshoot,
ticks to a threshold).

The summary's entries (:data:`SUMMARY`, SI units, rad/s and rad/s^2 for commands):

* ``ticks``: ticks run; ``effort``: ``sqrt(sum ||u_f||^2 T)`` (the thesis's
  ``sqrt(int ||u_f||^2 dt)``, Table 5.1);
* ``peak_command``: max ``||u_f||``; ``peak_wheel_speed``, ``peak_joint_speed``: max abs;
* ``peak_wheel_acceleration``, ``peak_joint_acceleration``: max ``|du_f/dt|`` of a wheel, a
  joint (from rest: the first command's jump counts); ``peak_acceleration`` the larger;
* ``final_error``: ``||vec8(1 - x~)||`` to the goal at the last tick;
* ``max_error_after_15s``: the largest error to the goal from :data:`TRACKING_FROM` on
  (tracking a moving goal; NaN for shorter runs);
* ``limit_excess``: worst joint excursion beyond its limits (rad, 0 if none);
* ``finite``: 1 if every command was finite, else 0.
"""

from __future__ import annotations

import math

import numpy as np

from whole_body_control.jit import jit
from whole_body_control.sim.runner import StopCriterion, Trajectory

__all__ = ["REAL_ROBOT_CRITERION", "SUMMARY", "TRACKING_FROM", "metrics", "overshoot",
           "summarize_t", "summary_add_t", "summary_start_t", "summary_values_t"]

#: The thesis's stop criterion on the real robot: ||vec8(1 - x~)|| < 0.04 (section 5.1).
REAL_ROBOT_CRITERION = 0.04
#: A moving goal is judged from this time on (s): the robot has caught up by then.  The summary's
#: ``max_error_after_15s`` names it.
TRACKING_FROM = 15.0

#: The summary's entries, in the order :func:`summary_values_t` returns them.
SUMMARY = ("ticks", "effort", "peak_command", "peak_wheel_speed", "peak_joint_speed",
           "peak_wheel_acceleration", "peak_joint_acceleration", "peak_acceleration",
           "final_error", "max_error_after_15s", "limit_excess", "finite")

# The running sums and peaks, as the kernels below keep them (nowhere else reads them).
_TICKS, _SQUARES, _PEAK_CMD, _WHEEL, _JOINT, _WHEEL_ACC, _JOINT_ACC = 0, 1, 2, 3, 4, 5, 6
_FINAL, _LATE, _EXCESS, _FINITE = 7, 8, 9, 10
_STATE = 11


@jit
def summary_start_t() -> np.ndarray:
    """The running summary of a run with no tick yet."""
    acc = np.zeros(_STATE)
    acc[_FINAL] = math.nan
    acc[_LATE] = -1.0
    acc[_FINITE] = 1.0
    return acc


@jit
def summary_add_t(acc: np.ndarray, k: int, u_f: np.ndarray, u_prev: np.ndarray, q: np.ndarray,
                  goal_error: float, period: float, q_min: np.ndarray, q_max: np.ndarray,
                  late_tick: int) -> float:
    """Add tick ``k`` to the running summary ``acc`` (in place): command ``u_f`` (2 + n,) after
    ``u_prev`` (zeros before the first), configuration ``q`` (3 + n,) and the error to the goal;
    errors from ``late_tick`` on count for tracking.  Returns ``||u_f||^2``."""
    n = q.shape[0] - 3
    square = 0.0
    for j in range(2 + n):
        square += u_f[j] * u_f[j]
        speed, acceleration = abs(u_f[j]), abs(u_f[j] - u_prev[j]) / period
        if j < 2:
            acc[_WHEEL] = max(acc[_WHEEL], speed)
            acc[_WHEEL_ACC] = max(acc[_WHEEL_ACC], acceleration)
        else:
            acc[_JOINT] = max(acc[_JOINT], speed)
            acc[_JOINT_ACC] = max(acc[_JOINT_ACC], acceleration)
        if not math.isfinite(u_f[j]):
            acc[_FINITE] = 0.0
    acc[_SQUARES] += square
    acc[_PEAK_CMD] = max(acc[_PEAK_CMD], math.sqrt(square))
    for j in range(n):
        acc[_EXCESS] = max(acc[_EXCESS], q[3 + j] - q_max[j], q_min[j] - q[3 + j])
    if k >= late_tick:
        acc[_LATE] = max(acc[_LATE], goal_error)
    acc[_FINAL] = goal_error
    acc[_TICKS] = k + 1
    return square


@jit
def summary_values_t(acc: np.ndarray, period: float) -> np.ndarray:
    """The summary's entries (:data:`SUMMARY`) from the running summary ``acc``."""
    return np.array([acc[_TICKS], math.sqrt(acc[_SQUARES] * period), acc[_PEAK_CMD],
                     acc[_WHEEL], acc[_JOINT], acc[_WHEEL_ACC], acc[_JOINT_ACC],
                     max(acc[_WHEEL_ACC], acc[_JOINT_ACC]), acc[_FINAL],
                     acc[_LATE] if acc[_LATE] >= 0.0 else math.nan, acc[_EXCESS],
                     acc[_FINITE]])


@jit
def summarize_t(u_f: np.ndarray, q: np.ndarray, goal_error: np.ndarray, period: float,
                q_min: np.ndarray, q_max: np.ndarray, late_tick: int) -> np.ndarray:
    """The summary (:data:`SUMMARY`) of a recorded run: commands (K, 2 + n), configurations
    (K, 3 + n) and errors to the goal (K,), tick by tick as the compiled loop keeps it."""
    acc = summary_start_t()
    u_prev = np.zeros(u_f.shape[1])
    for k in range(u_f.shape[0]):
        summary_add_t(acc, k, u_f[k], u_prev, q[k], goal_error[k], period, q_min, q_max,
                      late_tick)
        u_prev = u_f[k]
    return summary_values_t(acc, period)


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
    """A run's figures: the summary (module doc, :data:`SUMMARY`) and

    * ``time``: simulated seconds; ``converged``: 1 if the run's stop criterion held;
    * ``smoothness``: ``sqrt(sum ||du_f/dt||^2 T)``, finite differences;
    * ``peak_command_first_second``: max ``||u_f||`` in the first second (the initial jump);
    * ``peak_jerk``: max ``|d^2u_f/dt^2|`` of any entry (rad/s^3, from rest);
    * ``ticks_to_threshold``: first tick from which the error stays below ``stop.threshold``;
      ``ticks_to_real_criterion``: the same for the thesis's real-robot criterion, 0.04;
    * ``overshoot``: see :func:`overshoot`;
    * ``min_clearance``: the least distance (m) between the robot's collision model and an
      obstacle (the floor included) within ``obstacle_influence`` over the run (QP runs only:
      ``Trajectory.clearance``; inf when none came that close).
    """
    a = traj.arrays()
    T = traj.period
    u = a["u_f"]
    if not len(u):
        return {"ticks": 0.0, "time": 0.0, "converged": float(traj.converged_tick is not None)}
    dof = u.shape[1] + 1
    inf = np.full(dof - 3, np.inf)
    q_min = inf * -1.0 if traj.q_min is None else np.asarray(traj.q_min, dtype=float)
    q_max = inf if traj.q_max is None else np.asarray(traj.q_max, dtype=float)
    summary = summarize_t(np.ascontiguousarray(u, dtype=float),
                          np.ascontiguousarray(a["q"], dtype=float),
                          np.ascontiguousarray(a["goal_error"], dtype=float), T, q_min, q_max,
                          round(TRACKING_FROM / T))
    out = dict(zip(SUMMARY, summary.tolist(), strict=True))
    out["time"] = float(len(u) * T)
    out["converged"] = float(traj.converged_tick is not None)
    du = np.diff(u, axis=0) / T
    out["smoothness"] = float(math.sqrt(float((du * du).sum()) * T))
    out["peak_command_first_second"] = float(
        np.linalg.norm(u[:max(1, round(1.0 / T))], axis=1).max())
    # From rest: the command before the first is zero.
    acc = np.diff(np.vstack((np.zeros((1, u.shape[1])), u)), axis=0) / T
    jerk = np.diff(acc, axis=0) / T
    out["peak_jerk"] = float(np.abs(jerk).max()) if len(jerk) else 0.0
    out["overshoot"] = overshoot(a["x_err"])
    clearance = np.asarray(traj.clearance, dtype=float)
    if len(clearance) and not np.all(np.isnan(clearance)):
        out["min_clearance"] = float(np.nanmin(clearance))
    e = a["goal_error"]
    for key, threshold in (("ticks_to_threshold", stop.threshold if stop else None),
                           ("ticks_to_real_criterion", REAL_ROBOT_CRITERION)):
        if threshold is not None:
            above = np.nonzero(e >= threshold)[0]
            out[key] = float(above[-1] + 1 if len(above) else 0)
    return out

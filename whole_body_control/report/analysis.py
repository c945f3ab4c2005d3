"""Plots of closed-loop runs (matplotlib, Agg); no ROS.  Figures in the style of chapter 5."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from whole_body_control.sim.runner import Trajectory

__all__ = [
    "plot_error_and_commands",
    "plot_error_coefficients",
    "plot_joints",
    "plot_lyapunov_and_gain",
    "plot_paths",
    "write_report",
]


def _time_axes(axes, legend=None) -> None:
    """Time in seconds along x, a light grid, and a legend on ``legend`` (default: every axis
    that has labelled lines)."""
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    for ax in axes if legend is None else legend:
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)


def save_figure(fig, path: Path, title: str, *, dpi: int = 90) -> Path:
    """Title ``fig``, lay it out (unless it lays itself out), write it to ``path``, close it."""
    fig.suptitle(title)
    if not fig.get_constrained_layout():
        fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _time(traj: Trajectory) -> np.ndarray:
    """Seconds since the run's first tick."""
    return np.arange(len(traj.t)) * traj.period


#: x̃ = x̃₁ + îx̃₂ + ĵx̃₃ + k̂x̃₄ + ε(x̃₅ + îx̃₆ + ĵx̃₇ + k̂x̃₈), vec8 of (3.14).
COEFFICIENT_LABELS = ("x̃₁ (1)", "x̃₂ (î)", "x̃₃ (ĵ)", "x̃₄ (k̂)",
                      "x̃₅ (ε)", "x̃₆ (εî)", "x̃₇ (εĵ)", "x̃₈ (εk̂)")
#: A limit is drawn when the commands come this close to it.
LIMIT_SHOWN_AT = 0.8


def plot_error_coefficients(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """The eight coefficients of x~ against time (as Fig. 5.5), one line per run."""
    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True)
    for name, traj in runs.items():
        x = np.asarray(traj.x_err)
        for i, ax in enumerate(axes.flat):
            ax.plot(_time(traj), x[:, i], label=name)
    for i, ax in enumerate(axes.flat):
        ax.set_title(COEFFICIENT_LABELS[i])
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend()
    return save_figure(fig, path, title)


def _limit_lines(ax, peak: float, limit: float | None, what: str) -> None:
    """Dashed lines at ±limit when the commands reached LIMIT_SHOWN_AT of it."""
    if limit is not None and peak >= LIMIT_SHOWN_AT * limit:
        ax.axhline(limit, color="r", lw=0.8, ls="--", label=f"{what} limit ±{limit:g}")
        if ax.get_ylim()[0] < 0:
            ax.axhline(-limit, color="r", lw=0.8, ls="--")


def plot_error_and_commands(runs: Mapping[str, Trajectory], path: Path, title: str,
                            model=None) -> Path:
    """||vec8(1 - x~)|| (Fig. 5.6, log scale; to the goal, and dotted to the plan's reference
    where a plan leads there), wheel speeds and the largest arm joint rate (Fig. 5.7), with the
    robot's speed limits (``model``) drawn where the commands reach them."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    peaks = [0.0, 0.0]
    for name, traj in runs.items():
        k = _time(traj)
        u = np.asarray(traj.u_f)
        a = traj.arrays()
        (line,) = axes[0].semilogy(k, a["goal_error"], label=name)
        if not np.array_equal(a["goal_error"], a["error_norm"]):
            # A planned run: the error to the plan's reference beside the error to the goal.
            axes[0].semilogy(k, a["error_norm"], ":", color=line.get_color(),
                             label=f"{name}, to the plan")
        axes[1].plot(k, u[:, 0], color=line.get_color(), label=f"{name} right")
        axes[1].plot(k, u[:, 1], "--", color=line.get_color(), label=f"{name} left")
        axes[2].plot(k, np.abs(u[:, 2:]).max(axis=1), color=line.get_color(), label=name)
        if len(u):
            peaks = [max(peaks[0], float(np.abs(u[:, :2]).max())),
                     max(peaks[1], float(np.abs(u[:, 2:]).max()))]
    if model is not None:
        _limit_lines(axes[1], peaks[0], model.config.base.wheel_speed_max, "wheel")
        _limit_lines(axes[2], peaks[1], min(model.config.arm.joint_velocity_max), "joint")
    axes[0].axhline(0.04, color="k", lw=0.8, ls=":", label="real-robot criterion 0.04")
    axes[0].set_title("‖vec8(1 − x̃)‖")
    axes[1].set_title("wheel speeds ω_r, ω_l [rad/s]")
    axes[2].set_title("largest arm joint rate |θ̇ᵢ| [rad/s]")
    _time_axes(axes)
    return save_figure(fig, path, title)


def plot_joints(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """Joint angles against their limits (Fig. 5.10)."""
    first = next(iter(runs.values()))
    n = np.asarray(first.q).shape[1] - 3
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.6), sharey=True)
    for name, traj in runs.items():
        q = np.asarray(traj.q)
        for j, ax in enumerate(axes):
            ax.plot(_time(traj), q[:, 3 + j], label=name)
    for j, ax in enumerate(axes):
        if first.q_max is not None and first.q_min is not None:
            ax.axhline(first.q_max[j], color="k", lw=1, label="limits" if j == 0 else None)
            ax.axhline(first.q_min[j], color="k", lw=1)
        ax.set_title(f"θ{j + 1} [rad]")
    _time_axes(axes, legend=axes[:1])
    return save_figure(fig, path, title)


def plot_lyapunov_and_gain(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """V (4.30) and kp (4.39) over time; the linear law has neither (NaN, not drawn)."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for name, traj in runs.items():
        k = _time(traj)
        V = np.asarray(traj.V, dtype=float)
        if np.isfinite(V).any():
            axes[0].semilogy(k, np.where(V > 0, V, np.nan), label=name)
        axes[1].plot(k, traj.kp, label=name)
    axes[0].set_title("V = Vξ + Vlog (4.30)")
    axes[1].set_title("kp (4.39)")
    _time_axes(axes)
    return save_figure(fig, path, title)


def plot_paths(runs: Mapping[str, Trajectory], model, path: Path, title: str) -> Path:
    """Base and end-effector paths seen from above, the goal marked; planned paths (reference:
    planned) beside the driven ones; the base as the controller saw it, where that was not the
    truth (a tracker, odometry that slipped)."""
    from whole_body_control.model import dual_quaternion as dq

    fig, ax = plt.subplots()
    points = []
    goal_labelled = False
    for name, traj in runs.items():
        q = np.asarray(traj.q)
        ee = np.array([dq.translation(model.fkm(qq)) for qq in q[:: max(1, len(q) // 400)]])
        points += [q[:, :2], ee[:, :2]]
        (line,) = ax.plot(q[:, 0], q[:, 1], "--", label=f"{name} base")
        seen = np.asarray(traj.q_seen, dtype=float).reshape(-1, 3)  # (0, 3): it saw the truth
        if len(seen):
            points.append(seen[:, :2])
            ax.plot(seen[:, 0], seen[:, 1], "-", color=line.get_color(), lw=0.8, alpha=0.6,
                    label=f"{name} base as the controller saw it")
        ax.plot(ee[:, 0], ee[:, 1], color=line.get_color(), label=f"{name} end effector")
        for i, planned in enumerate(traj.planned_base_paths):
            ax.plot(planned[:, 0], planned[:, 1], ":", color=line.get_color(), lw=2.5,
                    alpha=0.5, label=f"{name} planned base" if i == 0 else None)
        for i, planned in enumerate(traj.planned_paths):
            ax.plot(planned[:, 0], planned[:, 1], "-", color=line.get_color(), lw=4,
                    alpha=0.2, label=f"{name} planned end effector" if i == 0 else None)
        # Each goal of a sequence: the reference at the last tick of its phase.
        phases = np.asarray(traj.phase) if len(traj.phase) == len(q) else np.zeros(len(q))
        for k in [int(np.nonzero(phases == p)[0][-1]) for p in np.unique(phases)]:
            if len(traj.x_ref) == len(q):
                x_goal = np.asarray(traj.x_ref[k])
            else:  # a recorded run: x~ = x_d* x, so x_d = x x~*
                x_goal = dq.mult(model.fkm(q[k]), dq.conj(np.asarray(traj.x_err[k])))
            goal = dq.translation(x_goal)
            points.append(goal[None, :2])
            ax.plot(goal[0], goal[1], "k*", ms=12, label=None if goal_labelled else "goal")
            goal_labelled = True
    # The figure takes the paths' own proportions (equal axes), the legend beside them.
    xy = np.concatenate(points) if points else np.zeros((1, 2))
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 0.2)
    lo, hi = lo - pad, hi + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    width = 6.0
    height = float(np.clip(width * (hi[1] - lo[1]) / (hi[0] - lo[0]), 2.5, 9.0))
    fig.set_size_inches(width + 3.2, height + 0.9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    return save_figure(fig, path, title)


def _file_name(run: str) -> str:
    """A run's name as a file name (runs are named freely in scenarios)."""
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in run) or "run"


REPORT_COLUMNS = ("ticks", "time", "ticks_to_real_criterion", "effort", "smoothness",
                  "peak_wheel_speed", "peak_joint_speed", "peak_acceleration", "peak_jerk",
                  "limit_excess", "final_error")


def write_report(runs: Mapping[str, Trajectory], model, out: Path, title: str,
                 metrics_of, thesis: Mapping[str, Any] | None = None,
                 animations: bool = True) -> list[Path]:
    """``report.md``, ``report.csv``, the PNGs and (``animations``) one GIF per run
    (:func:`whole_body_control.report.animation.animate_run`) for ``runs`` in ``out``.

    ``metrics_of(traj)`` gives a run's figures (:func:`whole_body_control.sim.metrics.metrics`).
    ``thesis`` is a scenario's ``thesis:`` block (per-run ``effort``/``ticks`` and
    ``effort_ratio``); its figures are shown beside the measured ones.
    """
    out.mkdir(parents=True, exist_ok=True)
    thesis = thesis or {}
    rows = {name: metrics_of(traj) for name, traj in runs.items()}
    extra = ["thesis effort", "thesis ticks"] if any(n in thesis for n in rows) else []
    head = "| run | " + " | ".join([*REPORT_COLUMNS, *extra]) + " |"
    md = [f"# {title}", "", head, "|" + "---|" * (len(REPORT_COLUMNS) + len(extra) + 1)]
    csv = ["run," + ",".join(REPORT_COLUMNS)]
    for name, m in rows.items():
        ref = thesis.get(name, {}) if isinstance(thesis.get(name), Mapping) else {}
        cells = [f"{m.get(c, float('nan')):.6g}" for c in REPORT_COLUMNS]
        if extra:
            cells += [str(ref.get("effort", "")), str(ref.get("ticks", ""))]
        md.append(f"| {name} | " + " | ".join(cells) + " |")
        csv.append(name + "," + ",".join(repr(float(m.get(c, float("nan"))))
                                         for c in REPORT_COLUMNS))
    names = list(rows)
    if {"nonlinear", "linear"} <= set(names):  # the thesis's ratio, whatever the bags' order
        names = ["nonlinear", "linear"]
    if len(names) >= 2 and rows[names[1]].get("effort"):
        ratio = rows[names[0]]["effort"] / rows[names[1]]["effort"]
        md += ["", f"effort ratio {names[0]} / {names[1]}: {ratio:.4f}"
               + (f" (thesis Table 5.1: {float(thesis['effort_ratio']):.4f})"
                  if "effort_ratio" in thesis and set(names[:2]) == {"nonlinear", "linear"}
                  else "")]
    figures = [
        plot_error_coefficients(runs, out / "error_coefficients.png", f"{title}: x̃"),
        plot_error_and_commands(runs, out / "error_and_commands.png",
                                f"{title}: error and commands", model),
        plot_joints(runs, out / "joints.png", f"{title}: joint angles and limits"),
        plot_lyapunov_and_gain(runs, out / "lyapunov_and_gain.png", f"{title}: V and kp"),
        plot_paths(runs, model, out / "paths.png", f"{title}: paths from above"),
    ]
    md += [""] + [f"![{p.stem}]({p.name})" for p in figures]
    if animations:
        from whole_body_control.report.animation import animate_run

        movies = [animate_run(traj, model, out / f"{_file_name(name)}.gif", f"{title}: {name}")
                  for name, traj in runs.items()]
        md += ["", "Animations (the robot from above and in 3D, the error and the commands):",
               *(f"![{p.stem}]({p.name})" for p in movies)]
        figures += movies
    (out / "report.md").write_text("\n".join(md) + "\n")
    (out / "report.csv").write_text("\n".join(csv) + "\n")
    return [out / "report.md", out / "report.csv", *figures]

"""Plots of closed-loop runs (matplotlib, Agg); no ROS.  Figures in the style of chapter 5."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from whole_body_control.simulation import Trajectory  # noqa: E402

__all__ = ["plot_error_coefficients", "plot_error_and_commands", "plot_joints"]


def _save(fig, path: Path, title: str) -> Path:
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _ticks(traj: Trajectory) -> np.ndarray:
    return np.arange(len(traj.t))


def plot_error_coefficients(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """The eight coefficients of x~ against ticks (as Fig. 5.5), one line per run."""
    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True)
    for name, traj in runs.items():
        x = np.asarray(traj.x_err)
        for i, ax in enumerate(axes.flat):
            ax.plot(_ticks(traj), x[:, i], label=name)
    for i, ax in enumerate(axes.flat):
        ax.set_title(f"x̃ coefficient {i + 1}")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("tick")
    axes[0, 0].legend()
    return _save(fig, path, title)


def plot_error_and_commands(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """||vec8(1 - x~)|| (Fig. 5.6, log scale), wheel speeds and arm rates (Fig. 5.7)."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for name, traj in runs.items():
        k = _ticks(traj)
        u = np.asarray(traj.u_f)
        axes[0].semilogy(k, traj.error_norm, label=name)
        axes[1].plot(k, u[:, 0], label=f"{name} right")
        axes[1].plot(k, u[:, 1], "--", label=f"{name} left")
        axes[2].plot(k, np.linalg.norm(u[:, 2:], axis=1), label=name)
    axes[0].axhline(0.04, color="k", lw=0.8, ls=":", label="real-robot criterion 0.04")
    axes[0].set_title("‖vec8(1 − x̃)‖")
    axes[1].set_title("wheel speeds [rad/s]")
    axes[2].set_title("‖arm joint rates‖ [rad/s]")
    for ax in axes:
        ax.set_xlabel("tick")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, path, title)


def plot_joints(runs: Mapping[str, Trajectory], path: Path, title: str) -> Path:
    """Joint angles against their limits (Fig. 5.10)."""
    first = next(iter(runs.values()))
    n = np.asarray(first.q).shape[1] - 3
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.6), sharey=True)
    for name, traj in runs.items():
        q = np.asarray(traj.q)
        for j, ax in enumerate(axes):
            ax.plot(_ticks(traj), q[:, 3 + j], label=name)
    for j, ax in enumerate(axes):
        ax.axhline(first.q_max[j], color="k", lw=1)
        ax.axhline(first.q_min[j], color="k", lw=1)
        ax.set_title(f"θ{j + 1} [rad]")
        ax.set_xlabel("tick")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return _save(fig, path, title)

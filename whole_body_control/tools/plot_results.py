"""``python -m whole_body_control.tools.plot_results [DIR]``: the PNGs of docs/results.md and
docs/reaching_and_tracking.md.

Runs the thesis scenarios (5.2.1-5.2.3.2), ``reach_anywhere`` and ``moving_goal`` in pure
simulation and writes
the figures into DIR (default docs/).
"""

from __future__ import annotations

import sys
from pathlib import Path

from whole_body_control.model.whole_body import WholeBody
from whole_body_control.report.analysis import (
    plot_error_and_commands,
    plot_error_coefficients,
    plot_joints,
    plot_paths,
)
from whole_body_control.sim.scenarios import load_scenario, run_scenario


def main(argv: list[str] | None = None) -> int:
    """Draw the figures of ``docs/results.md`` into the folder given (default ``docs``)."""
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "docs")
    out.mkdir(parents=True, exist_ok=True)
    def runs(name: str):
        return {r.name: r.trajectory for r in run_scenario(load_scenario(name))}

    model = WholeBody.from_yaml()
    comparison, gains, clamping = (runs(f"thesis_{n}.yaml")
                                   for n in ("comparison", "gains", "clamping"))
    plot_error_coefficients(comparison, out / "comparison_error.png",
                            "thesis_comparison: coefficients of x̃ (cf. Fig. 5.5)")
    plot_error_and_commands(comparison, out / "comparison_commands.png",
                            "thesis_comparison: error norm and commands (cf. Figs. 5.6, 5.7)",
                            model)
    plot_error_and_commands(gains, out / "gains.png",
                            "thesis_gains: kv and k̄p sweeps (cf. Figs. 5.2, 5.3)", model)
    plot_joints(clamping, out / "clamping_joints.png",
                "thesis_clamping: joint angles and ±π/2 limits (cf. Fig. 5.10)")
    plot_error_and_commands(clamping, out / "clamping_error.png",
                            "thesis_clamping: infeasible goal, then back to the start", model)
    real = runs("thesis_real_limits.yaml")
    plot_joints(real, out / "real_limits_joints.png",
                "thesis_real_limits: joint angles and the real robot's limits (cf. Fig. 5.10)")
    plot_error_and_commands(real, out / "real_limits_error.png",
                            "thesis_real_limits: whole body, without and with clamping, and the "
                            "QP", model)
    reach = runs("reach_anywhere.yaml")
    plot_paths(reach, model, out / "reach_paths.png",
               "reach_anywhere: behind, beside, heading reversed (planned vs direct)")
    plot_error_and_commands(reach, out / "reach_error.png",
                            "reach_anywhere: error to each goal, and to the plan", model)
    moving = runs("moving_goal.yaml")
    plot_paths({k: v for k, v in moving.items() if k.endswith("circle")}, model,
               out / "moving_paths.png", "moving_goal: circle, 0.15 m/s, 0.3 rad/s")
    plot_error_and_commands(moving, out / "moving_error.png",
                            "moving_goal: tracking a line and a circle", model)
    for p in sorted(out.glob("*.png")):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())

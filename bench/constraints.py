"""``python bench/constraints.py [--goals N]``: the QP solve among obstacles, the layout table
of docs/constraints.md (issue 23 item 6).

Per layout, N seeded goals (seed 23), both laws, ``solver: qp`` with the default safety
distance, on the default robot from rest at the origin: how many are reached (1e-3, held 50
ticks, within 20 s), the least clearance any part kept over all runs (m; below 0 is a
collision), and how many runs came closer than the safety distance less 5 mm.

    pillar   a vertical cylinder (r 0.15 m) 0.8 m ahead, goals 1.2-1.6 m ahead behind it
    table    a table 0.35 m high, its near edge 0.95 m ahead, goals 0.05-0.25 m above its top
    wall     a wall 0.4 m behind the robot, goals anywhere within 1 m (behind too)
    inside   goals inside a box 1 m ahead (none can be reached; none may be entered)

Without plans that go around obstacles (not built yet, issue 23 item 4) a goal the planned
reference reaches through an obstacle is not reached: the robot stops at the safety distance.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from whole_body_control import ControllerConfig, WholeBody
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import obstacle_rows
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import StopCriterion, run_closed_loop

LAYOUTS = {
    "pillar": ([{"type": "cylinder", "center": [0.8, 0.0], "radius": 0.15}],
               ((1.2, 1.6), (-0.4, 0.4), (0.15, 0.45))),
    "table": ([{"type": "box", "center": [1.25, 0.0, 0.175], "size": [0.6, 0.8, 0.35]}],
              ((1.0, 1.2), (-0.3, 0.3), (0.40, 0.60))),
    "wall": ([{"type": "plane", "point": [-0.4, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}],
             ((-0.1, 1.0), (-1.0, 1.0), (0.15, 0.45))),
    "inside": ([{"type": "box", "center": [1.0, 0.0, 0.3], "size": [0.4, 0.4, 0.4]}],
               ((0.9, 1.1), (-0.1, 0.1), (0.2, 0.4))),
}
#: The end effector's orientation at every goal: as at the rest posture (reaching forward).
ORIENTATION = np.array([1.0, 0.0, 0.0, 0.0])


def layout_rows(goals: int) -> list[str]:
    """The table's rows, one per layout and law."""
    model = WholeBody.from_yaml()
    start = model.rest_configuration()
    rng = np.random.default_rng(23)
    out = ["| layout | law | reached | refused | least clearance [m] | "
           "runs closer than d_safe - 5 mm | median s per run |", "|---|---|---|---|---|---|---|"]
    for name, (entries, box) in LAYOUTS.items():
        obstacles = obstacle_rows(entries)
        positions = np.column_stack([rng.uniform(lo, hi, goals) for lo, hi in box])
        for law in ("nonlinear", "linear"):
            config = ControllerConfig(law=law, solver="qp")
            reached, refused, least, close, seconds = 0, 0, np.inf, 0, []
            for p in positions:
                ctrl = make_controller(model, config)
                ctrl.obstacles = obstacles
                goal = dq.dual_quaternion_from_translation_rotation(p, ORIENTATION)
                started = time.perf_counter()
                traj = run_closed_loop(ctrl, KinematicPlant(model, start), goal, max_time=20.0,
                                       stop=StopCriterion(1e-3, 50))
                seconds.append(time.perf_counter() - started)
                clearance = np.asarray(traj.clearance)
                run_least = float(np.min(clearance))
                least = min(least, run_least)
                close += int(run_least < config.safety_distance - 0.005)
                # reached: the goal itself (not the nearest pose of an unreachable one)
                reached += int(traj.converged_tick is not None and traj.goal_error[-1] < 1e-3)
                refused += int(traj.refused is not None)
            out.append(f"| {name} | {law} | {reached}/{goals} | {refused} | {least:.4f} | "
                       f"{close} | {np.median(seconds):.2f} |")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="constraints", description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=50, help="goals per layout (default 50)")
    args = parser.parse_args(argv)
    print("\n".join(layout_rows(args.goals)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``python bench/constraints.py [--goals N]``: the QP solve among obstacles, the layout table
of docs/constraints.md (issue 23 item 6).

Per layout, N seeded goals (seed 23), both laws, ``solver: qp`` with the default safety
distance, on the default robot from rest at the origin: how many are reached (the last pose
within 1e-3 of the goal itself, held 50 ticks, within 60 s, the issue's limit), how many are
refused, the least clearance any part kept over all runs (m; below 0 is a collision), and how
many runs came closer than the safety distance less 1 mm.  ``in reach`` counts the goals some
configuration within the joint limits reaches with every part at the safety distance from the
layout's obstacles, as a search broader than the planner's finds it (:func:`in_reach`).

    pillar   a vertical cylinder (r 0.15 m) 0.8 m ahead, goals 1.2-1.6 m ahead behind it
    table    a table 0.2 m high, its near edge 0.95 m ahead, goals 0.08-0.2 m above its top
    wall     a wall 0.4 m behind the robot, goals anywhere within 1 m (behind too)
    inside   goals inside a box 1 m ahead (none can be reached; none may be entered)
    high table   the table 0.35 m high, goals 0.05-0.25 m above its top: mostly out of the
             arm's reach (its tool is 0.27 m up at rest; ``in reach`` says how many are not)
    fence    five pillars (r 0.12 m) in a row across the way 0.8 m ahead, their gaps narrower
             than the base, goals 1.3-1.6 m ahead behind them: around the row's end

``--layouts NAME ...`` runs only those (each layout's goals are the same either way).

"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from whole_body_control import ControllerConfig, WholeBody
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import ROW, distance_rows_t, obstacle_rows
from whole_body_control.planning.ik import _base_for_arm  # the base under the goal
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import StopCriterion, run_closed_loop

LAYOUTS = {
    "pillar": ([{"type": "cylinder", "center": [0.8, 0.0], "radius": 0.15}],
               ((1.2, 1.6), (-0.4, 0.4), (0.15, 0.45))),
    "table": ([{"type": "box", "center": [1.25, 0.0, 0.1], "size": [0.6, 0.8, 0.2]}],
              ((1.0, 1.25), (-0.3, 0.3), (0.28, 0.40))),
    "wall": ([{"type": "plane", "point": [-0.4, 0.0, 0.0], "normal": [1.0, 0.0, 0.0]}],
             ((-0.1, 1.0), (-1.0, 1.0), (0.15, 0.45))),
    "inside": ([{"type": "box", "center": [1.0, 0.0, 0.3], "size": [0.4, 0.4, 0.4]}],
               ((0.9, 1.1), (-0.1, 0.1), (0.2, 0.4))),
    "high table": ([{"type": "box", "center": [1.25, 0.0, 0.175], "size": [0.6, 0.8, 0.35]}],
                   ((1.0, 1.2), (-0.3, 0.3), (0.40, 0.60))),
    "fence": ([{"type": "cylinder", "center": [0.8, y], "radius": 0.12}
               for y in (-0.9, -0.45, 0.0, 0.45, 0.9)],
              ((1.3, 1.6), (-0.4, 0.4), (0.15, 0.45))),
}
#: The end effector's orientation at every goal: as at the rest posture (reaching forward).
ORIENTATION = np.array([1.0, 0.0, 0.0, 0.0])
#: ||vec8(1 - x~)|| of a goal reached (the stop criterion's).
REACHED = 1e-3


def in_reach(model: WholeBody, goal: np.ndarray, obstacles: np.ndarray | None = None,
             clearance: float = 0.05, starts: int = 300, tries: int = 8, seed: int = 0) -> bool:
    """Whether a configuration within the joint limits (no margin) puts the end effector within
    :data:`REACHED` of ``goal`` with every part at least ``clearance`` from ``obstacles``:
    least squares on the pose error and the distances short of the clearance (scipy's
    trust-region reflective method, a holonomic base) from the rest posture, then from the
    ``tries`` of ``starts`` random arm configurations whose best base placement misses least.
    The planner's inverse kinematics starts from the posture only, with margins: this broader
    search judges which goals a layout's reached count is out of."""
    from scipy.optimize import least_squares

    rows = np.zeros((0, ROW)) if obstacles is None else obstacles

    def distances(q: np.ndarray) -> np.ndarray:  # the robot's least distance to each obstacle
        return np.array([np.min(distance_rows_t(q, model.kinematics, model.collision,
                                                rows[o:o + 1], np.inf)[0], initial=np.inf)
                         for o in range(len(rows))])

    def error(q: np.ndarray) -> float:
        return float(dq.error_norm(dq.pose_error(model.fkm(q), goal)))

    p_goal, r_goal = dq.translation(goal), dq.rotation(goal)

    def residual(q: np.ndarray) -> np.ndarray:  # position (m) and rotation (the quaternion's
        x = model.fkm(q)                           # vector part, on the short side) errors
        r = dq.qmult(dq.qconj(r_goal), dq.rotation(x))
        return np.concatenate((dq.translation(x) - p_goal, np.sign(r[0] or 1.0) * r[1:],
                               10.0 * np.minimum(distances(q) - clearance, 0.0)))

    lo = np.concatenate((np.full(3, -np.inf), model.q_min))
    hi = np.concatenate((np.full(3, np.inf), model.q_max))
    rng = np.random.default_rng(seed)
    arms = [model.rest_configuration()[3:], *rng.uniform(model.q_min, model.q_max,
                                                         (starts, model.dof - 3))]
    placed = [np.concatenate((_base_for_arm(model, goal, arm), arm)) for arm in arms]
    order = [0, *sorted(range(1, len(placed)), key=lambda i: error(placed[i]))[:tries]]
    for i in order:
        q = least_squares(residual, placed[i], bounds=(lo, hi), method="trf", max_nfev=400).x
        if error(q) < REACHED and (not len(rows) or distances(q).min() >= clearance - 1e-6):
            return True
    return False


def layout_rows(goals: int, layouts: list[str] | None = None) -> list[str]:
    """The table's rows, one per layout (``layouts``: those only) and law."""
    model = WholeBody.from_yaml()
    start = model.rest_configuration()
    rng = np.random.default_rng(23)
    out = ["| layout | in reach | law | reached | refused | least clearance [m] | "
           "runs closer than d_safe - 1 mm | median s per run |",
           "|---|---|---|---|---|---|---|---|"]
    for name, (entries, box) in LAYOUTS.items():
        obstacles = obstacle_rows(entries)
        positions = np.column_stack([rng.uniform(lo, hi, goals) for lo, hi in box])
        if layouts and name not in layouts:
            continue
        reach = sum(in_reach(model, dq.dual_quaternion_from_translation_rotation(p, ORIENTATION),
                             obstacles, ControllerConfig().safety_distance) for p in positions)
        for law in ("nonlinear", "linear"):
            config = ControllerConfig(law=law, solver="qp")
            reached, refused, least, close, seconds = 0, 0, np.inf, 0, []
            for p in positions:
                ctrl = make_controller(model, config)
                ctrl.obstacles = obstacles
                goal = dq.dual_quaternion_from_translation_rotation(p, ORIENTATION)
                started = time.perf_counter()
                traj = run_closed_loop(ctrl, KinematicPlant(model, start), goal, max_time=60.0,
                                       stop=StopCriterion(REACHED, 50))
                seconds.append(time.perf_counter() - started)
                clearance = np.asarray(traj.clearance)
                run_least = float(np.min(clearance))
                least = min(least, run_least)
                close += int(run_least < config.safety_distance - 0.001)
                # reached: the goal itself, not the nearest pose of an unreachable one (to which
                # the trajectory's goal_error is measured once the plan has ended there)
                last = dq.error_norm(dq.pose_error(model.fkm(traj.q[-1]), goal))
                reached += int(traj.converged_tick is not None and last < REACHED)
                refused += int(traj.refused is not None)
            out.append(f"| {name} | {reach}/{goals} | {law} | {reached}/{goals} | {refused} | "
                       f"{least:.4f} | {close} | {np.median(seconds):.2f} |")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="constraints", description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=50, help="goals per layout (default 50)")
    parser.add_argument("--layouts", nargs="+", choices=sorted(LAYOUTS), metavar="NAME",
                        help=f"run only these layouts (of {', '.join(LAYOUTS)})")
    args = parser.parse_args(argv)
    print("\n".join(layout_rows(args.goals, args.layouts)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

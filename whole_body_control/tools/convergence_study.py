"""``python -m whole_body_control.tools.convergence_study``: where each formulation converges.

Runs every variant on the same seeded goal sets
(:func:`~whole_body_control.sim.scenarios.goal_set`: ``ahead``, ``any-heading``, ``behind``) from
the default start and prints a Markdown table: goals converged (||vec8(1 - x~)|| < 1e-3 to the
goal, held for 50 ticks, within 60 s), median and worst ticks, the largest wheel speed, the median
effort, the worst joint-limit excess and whether any command was not finite.  ``--tracking`` prints
the tracking table instead: moving goals (line, circle) from the start's end-effector pose carried
0.3 m ahead, the largest error from 15 s on, with exact sensing and with the base pose of a ceiling
tracker (30 Hz, 50 ms late, 5 mm / 0.01 rad noise), without and with the latency compensation.
docs/reaching_and_tracking.md quotes both.  Runs go over all cores (a process pool).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from whole_body_control.config import load_controller_config, load_robot_config
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning import GoalMotion
from whole_body_control.sim.metrics import metrics
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import Phase, run_closed_loop
from whole_body_control.sim.scenarios import GOAL_SETS, goal_set
from whole_body_control.sim.sensing import BasePosePredictor, TrackerModel
from whole_body_control.tools.progress import bar
from whole_body_control.tools.study import Case, run_case

Q_START = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])

VARIANTS = {
    "nonlinear, planned (default)": {},
    "nonlinear, planned, no acceleration limit": {"limit_acceleration": False},
    "linear, planned": {"law": "linear"},
    "nonlinear, direct (the thesis's regulation)": {"reference": "direct"},
    "linear, direct": {"law": "linear", "reference": "direct"},
    "linear, direct, no acceleration limit": {"law": "linear", "reference": "direct",
                                              "limit_acceleration": False},
    "nonlinear, direct, nonholonomic Jacobian": {"reference": "direct",
                                                 "base_mapping": "nonholonomic_jacobian"},
    "nonlinear, direct, thesis literal: executed twist in (4.17)": {
        "reference": "direct", "base_mapping": "thesis_remap", "twist_source": "executed"},
    "nonlinear, direct, spatial log (3.13)": {"reference": "direct", "error_log": "spatial"},
}


def run_one(args: tuple[dict, np.ndarray]) -> dict[str, float]:
    """One closed-loop run to the pose of goal configuration ``q_goal``: :func:`study.run_case`'s
    summary (converged: ||vec8(1 - x~)|| < 1e-3 held 50 ticks, within 60 s)."""
    overrides, q_goal = args
    robot = load_robot_config()
    case = Case(goal=tuple(WholeBody(robot).fkm(q_goal).tolist()),
                controller=load_controller_config().replace(**overrides), robot=robot,
                start=tuple(Q_START.tolist()), threshold=1e-3, hold_ticks=50, max_time=60.0)
    return run_case(case)


#: The ceiling tracker of the thesis's robot: rate (Hz), latency (s), position / heading noise.
TRACKER = (30.0, 0.05, 0.005, 0.01)

MOTIONS = {
    "line 0.05 m/s": ("line", 0.05, 0.5),
    "line 0.15 m/s": ("line", 0.15, 0.5),
    "circle r 1 m, 0.05 m/s": ("circle", 0.05, 1.0),
    "circle r 0.5 m, 0.15 m/s (0.3 rad/s)": ("circle", 0.15, 0.5),
}
SENSING = ("exact", "tracker", "tracker + compensation")


def track_one(args: tuple[str, str, tuple[str, float, float], int]) -> float:
    """Largest error to a moving goal from 15 s on (30 s run)."""
    law, sensing, (kind, speed, radius), seed = args
    model = WholeBody.from_yaml()
    x0 = model.fkm(Q_START)
    start = dq.mult(dq.dual_quaternion_from_translation_rotation(np.array([0.3, 0.0, 0.0]),
                                                                 np.array([1.0, 0, 0, 0])), x0)
    motion = GoalMotion(kind, start, speed, 0.0, radius)
    tracker = None if sensing == "exact" else TrackerModel(*TRACKER, seed=seed)
    predictor = BasePosePredictor() if sensing.endswith("compensation") else None
    cfg = load_controller_config().replace(law=law)
    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                           [Phase(motion.reference, stop=None, max_time=30.0)],
                           tracker=tracker, predictor=predictor)
    return metrics(traj)["max_error_after_15s"]


def tracking_study(seed: int, workers: int | None = None) -> str:
    """The Markdown table of the moving-goal study: each law and sensing model on each motion."""
    cols = [f"{law}, {sensing}" for law in ("nonlinear", "linear") for sensing in SENSING]
    lines = ["| goal | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    with ProcessPoolExecutor(workers) as pool:
        for name, motion in MOTIONS.items():
            jobs = [(law, sensing, motion, seed) for law in ("nonlinear", "linear")
                    for sensing in SENSING]
            cells = [f"{e:.1e}" for e in _progress(pool.map(track_one, jobs), len(jobs), name)]
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
            print(lines[-1], file=sys.stderr, flush=True)
    return "\n".join(lines)


def _progress(items: Iterable, total: int, what: str) -> Iterable:
    """``items`` with a progress bar on a terminal (runs done, rate, time left)."""
    return bar(items, total=total, what=what, unit="run")


def cell(results: Sequence[dict[str, float]]) -> str:
    """``converged/count (median m, worst w ticks; wheel ..., effort ..., excess ...)``."""
    ticks = [r["ticks"] for r in results if not math.isnan(r["ticks"])]
    med = f"{np.median(ticks):.0f}" if ticks else "–"
    worst = f"{max(ticks):.0f}" if ticks else "–"
    wheel = max(r["peak_wheel_speed"] for r in results)
    effort = float(np.median([r["effort"] for r in results]))
    excess = max(r["limit_excess"] for r in results)
    finite = "" if all(r["finite"] for r in results) else ", NaN"
    return (f"{len(ticks)}/{len(results)} (median {med}, worst {worst}; peak wheel "
            f"{wheel:.1f} rad/s, effort {effort:.1f}, excess {excess:.0e}{finite})")


def study(count: int, seed: int, variants: Sequence[str], sets: Sequence[str],
          workers: int | None = None) -> str:
    """The Markdown table of the convergence study: each variant on each goal set."""
    model = WholeBody.from_yaml()
    goals = {s: goal_set(model, Q_START, s, count, seed=seed + i) for i, s in enumerate(sets)}
    lines = ["| variant | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
    with ProcessPoolExecutor(workers) as pool:
        for name in variants:
            cells = []
            for s in sets:
                results = list(_progress(pool.map(run_one, [(VARIANTS[name], q)
                                                            for q in goals[s]]),
                                             len(goals[s]), f"{name} / {s}"))
                cells.append(cell(results))
            lines.append(f"| {name} | " + " | ".join(cells) + " |")
            print(lines[-1], file=sys.stderr, flush=True)
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m whole_body_control.tools.convergence_study``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=50, help="goals per set (default 50)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the first set")
    parser.add_argument("--sets", nargs="+", choices=list(GOAL_SETS), default=list(GOAL_SETS))
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS),
                        metavar="VARIANT", help="; ".join(VARIANTS))
    parser.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    parser.add_argument("--tracking", action="store_true",
                        help="the tracking table (moving goals, exact and tracker sensing)")
    args = parser.parse_args(argv)
    if args.tracking:
        print(tracking_study(args.seed, args.workers))
        return 0
    print(study(args.goals, args.seed, args.variants, args.sets, args.workers))
    return 0


if __name__ == "__main__":
    sys.exit(main())

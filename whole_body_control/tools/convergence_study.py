"""``python -m whole_body_control.tools.convergence_study``: where each formulation converges.

Runs every variant on the same seeded goal sets (``sample_reachable_goals``) from the default
start and prints a Markdown table: goals converged (||vec8(1 - x~)|| < 1e-3 held for 50 ticks
within 60 s), median and worst ticks.  docs/nonholonomic_mapping.md quotes its output.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

import numpy as np

from whole_body_control.config import load_controller_config
from whole_body_control.control import make_controller
from whole_body_control.kinematics.whole_body import WholeBody
from whole_body_control.scenarios import sample_reachable_goals
from whole_body_control.simulation import KinematicPlant, StopCriterion, run_closed_loop

Q_START = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])

VARIANTS = {
    "nonlinear, default (thesis_remap, commanded twist, body log, kv 1, k̄p 1)": {},
    "nonlinear, thesis's gains (kv 0.5, k̄p 0.6)": {"kv": 0.5, "kp_bar": 0.6},
    "nonlinear, thesis literal: executed twist in (4.17)": {"twist_source": "executed"},
    "nonlinear, spatial log (3.13)": {"error_log": "spatial"},
    "nonlinear, nonholonomic Jacobian (J Γ)†": {"base_mapping": "nonholonomic_jacobian"},
    "linear (4.46), default (thesis_remap)": {"law": "linear"},
    "linear, nonholonomic Jacobian (J Γ)†": {"law": "linear",
                                             "base_mapping": "nonholonomic_jacobian"},
}

GOAL_SETS = {
    "A: heading ±30°, arm ±0.4 rad (the test set)": {"heading_spread": math.pi / 6,
                                                      "arm_spread": 0.4},
    "B: any heading, arm ±0.4 rad": {"heading_spread": math.pi, "arm_spread": 0.4},
}


def study(count: int, seed: int, variants: Sequence[str], sets: Sequence[str]) -> str:
    model = WholeBody.from_yaml()
    lines = ["| variant | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
    goal_sets = {s: sample_reachable_goals(model, Q_START, count, seed=seed, **GOAL_SETS[s])
                 for s in sets}
    for name in variants:
        cfg = load_controller_config().replace(**VARIANTS[name])
        cells = []
        for s in sets:
            ticks, ok = [], 0
            for q_goal in goal_sets[s]:
                traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                                       model.fkm(q_goal), max_time=60.0,
                                       stop=StopCriterion(1e-3, 50))
                if traj.converged_tick is not None:
                    ok += 1
                    ticks.append(traj.converged_tick)
            med = f"{np.median(ticks):.0f}" if ticks else "–"
            worst = f"{max(ticks)}" if ticks else "–"
            cells.append(f"{ok}/{count} (median {med}, worst {worst} ticks)")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(lines[-1], file=sys.stderr, flush=True)
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--goals", type=int, default=50)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    print(study(args.goals, args.seed, list(VARIANTS), list(GOAL_SETS)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

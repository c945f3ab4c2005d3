"""Both laws reach every goal of three seeded sets with the default configuration (planned).

Sets (``goal_set``, 50 goals each, seeds not used anywhere else): ``ahead`` (base 0.4-2.2 m at
any bearing, heading within 25 degrees of the bearing), ``any-heading`` (the same distances, any
heading: parking-like goals), ``behind`` (0.3-1.0 m behind the robot, any heading); arms within
0.4 rad of the start's posture.  Converged: ||vec8(1 - x~)|| < 1e-3 to the goal, held for 50
ticks, within 60 s simulated.  Runs go over a process pool (two cores in CI).
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest
from conftest import Q_START

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.scenarios import GOAL_SETS, goal_set
from whole_body_control.tools.convergence_study import run_one

pytestmark = pytest.mark.slow

GOALS = 50
SEEDS = {"ahead": 101, "any-heading": 202, "behind": 303}


@pytest.fixture(scope="module")
def sets(model):
    return {kind: goal_set(model, Q_START, kind, GOALS, seed=SEEDS[kind]) for kind in GOAL_SETS}


@pytest.fixture(scope="module")
def outcomes(sets):
    """Metrics of every run: (law, set) -> list of dicts."""
    jobs = [(law, kind, q) for law in ("nonlinear", "linear") for kind in sets
            for q in sets[kind]]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(run_one, [({"law": law}, q) for law, _, q in jobs]))
    out: dict[tuple[str, str], list[dict[str, float]]] = {}
    for (law, kind, _), m in zip(jobs, results, strict=True):
        out.setdefault((law, kind), []).append(m)
    return out


def test_goal_sets_are_where_they_say(model, sets):
    x0, y0 = Q_START[:2]
    for kind, goals in sets.items():
        spec = GOAL_SETS[kind]
        headings = []
        for q in goals:
            assert np.all(q[3:] > model.q_min)
            assert np.all(q[3:] < model.q_max)
            d = math.hypot(q[0] - x0, q[1] - y0)
            assert spec["distance"][0] <= d <= spec["distance"][1]
            bearing = math.atan2(q[1] - y0, q[0] - x0)
            if kind == "behind":
                assert abs(math.remainder(bearing - math.pi, math.tau)) <= math.pi / 4 + 1e-12
            if kind == "ahead":
                assert abs(math.remainder(q[2] - bearing, math.tau)) <= math.radians(25) + 1e-12
            headings.append(math.remainder(q[2] - bearing, math.tau))
        if kind != "ahead":
            # Goals facing away from the way there are part of the set.
            assert max(abs(h) for h in headings) > 0.75 * math.pi
        assert len({tuple(dq.translation(model.fkm(q)).round(6)) for q in goals}) == GOALS


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
@pytest.mark.parametrize("kind", list(GOAL_SETS))
def test_every_goal_is_reached_within_a_thousand_ticks_median(outcomes, law, kind):
    runs = outcomes[law, kind]
    missed = [(i, round(r["final_error"], 4)) for i, r in enumerate(runs)
              if math.isnan(r["ticks"])]
    assert not missed, f"{law}, {kind}: goals not reached in 60 s (index, final error): {missed}"
    assert all(r["finite"] for r in runs)
    assert max(r["limit_excess"] for r in runs) <= 1e-9
    ticks = [r["ticks"] for r in runs]
    # The peer of issue 11 (a holistic QP controller) needs a median of 500-660 ticks; 1.5x that.
    assert np.median(ticks) <= 1000, f"median {np.median(ticks)} ticks"
    # The plan keeps the wheels below their limit, with room for feedback.
    assert max(r["peak_wheel_speed"] for r in runs) < 13.9

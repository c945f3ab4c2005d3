"""Both laws converge from the default start for 50 seeded reachable goals in any direction.

Goals: bases 0.3-2.5 m away at any bearing, heading along the bearing within 30 degrees, arms
within 0.4 rad of the start's posture (``sample_reachable_goals``); default controller settings.
Converged: ||vec8(1 - x~)|| < 1e-3 held for 50 ticks within 60 s simulated.  docs/results.md has
the region of convergence beyond this set.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import Q_START

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import load_controller_config
from whole_body_control.control import make_controller
from whole_body_control.scenarios import sample_reachable_goals
from whole_body_control.simulation import KinematicPlant, StopCriterion, metrics, run_closed_loop

GOALS = 50


@pytest.fixture(scope="module")
def goals(model):
    return sample_reachable_goals(model, Q_START, GOALS, seed=7)


def test_goal_set_is_reachable_and_spread(model, goals):
    x0 = dq.translation(model.fkm(Q_START))
    bearings = []
    for q in goals:
        assert np.all(q[3:] >= model.q_min) and np.all(q[3:] <= model.q_max)
        d = dq.translation(model.fkm(q)) - x0
        assert 0.3 <= np.linalg.norm(d) <= 2.5
        bearings.append(math.atan2(d[1], d[0]))
    # Every quadrant is represented: goals ahead, behind and to both sides.
    quadrants = {int((b + math.pi) // (math.pi / 2)) for b in bearings}
    assert quadrants == {0, 1, 2, 3}


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_every_goal_converges(model, goals, law):
    cfg = load_controller_config().replace(law=law)
    stop = StopCriterion(1e-3, 50)
    failures = []
    for i, q_goal in enumerate(goals):
        plant = KinematicPlant(model, Q_START)
        traj = run_closed_loop(make_controller(model, cfg), plant, model.fkm(q_goal),
                               max_time=60.0, stop=stop)
        m = metrics(traj)
        u = np.asarray(traj.u_f)
        assert np.all(np.isfinite(u)) and np.all(np.isfinite(np.asarray(traj.q)))
        assert m["limit_excess"] <= 1e-9
        if traj.converged_tick is None:
            failures.append((i, m["final_error"]))
    assert not failures, f"{law}: goals that did not converge (index, final error): {failures}"

"""The ceiling tracker of the thesis's robot (30 Hz, late, noisy) and the latency compensation."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import Q_START

from whole_body_control.config import load_controller_config
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.planning import GoalMotion
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import Phase, run_closed_loop
from whole_body_control.sim.sensing import BasePosePredictor, TrackerModel


def test_tracker_delivers_frames_at_its_rate_and_latency():
    tracker = TrackerModel(rate=30.0, latency=0.05)
    seen = []
    for k in range(300):
        t = k * 0.01
        out = tracker.observe(np.array([t, 0.0, 0.0]), t)  # the true x is the time
        seen.append(None if out is None else (t, out[1], out[0][0]))
    assert all(s is None for s in seen[:5])  # nothing before the first frame's latency
    stamps = sorted({s[1] for s in seen if s is not None})
    # Frames fall on the 100 Hz ticks: 30 or 40 ms apart, 1/30 s on average.
    gaps = np.diff(stamps)
    assert np.all((np.abs(gaps - 0.03) < 1e-9) | (np.abs(gaps - 0.04) < 1e-9))
    assert np.mean(gaps) == pytest.approx(1 / 30, rel=0.02)
    for t, stamp, x in (s for s in seen if s is not None):
        assert 0.05 - 1e-9 <= t - stamp <= 0.05 + 1 / 30 + 0.01
        assert x == pytest.approx(stamp)


def test_predictor_reproduces_the_plant_from_a_late_measurement(model):
    plant = KinematicPlant(model, Q_START)
    predictor = BasePosePredictor(horizon=0.5)
    rng = np.random.default_rng(4)
    history = []
    for k in range(100):
        t = k * 0.01
        u = np.concatenate((rng.uniform(-5, 5, 2), np.zeros(5)))
        history.append(plant.q[:3].copy())
        v, w = model.base.body_speeds(*u[:2])
        predictor.command(t, float(v), float(w))
        plant.step(u, 0.01)
    # Measured 60 ms ago: carried forward with the commands sent since, it is where the base is.
    predicted = predictor.predict(history[94], 0.94, 1.0)
    np.testing.assert_allclose(predicted, plant.q[:3], atol=1e-12)
    # Beyond the horizon it predicts no further back than the horizon.
    short = BasePosePredictor(horizon=0.02)
    for k in range(100):
        short.command(k * 0.01, 1.0, 0.0)
    assert short.predict(np.zeros(3), 0.5, 1.0)[0] == pytest.approx(0.02)


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_moving_goal_with_the_thesis_tracker_stays_below_1e2(model, law):
    """Issue 11 item 4: 30 Hz, 50 ms, 5 mm / 0.01 rad noise; the fast circle (0.3 rad/s)."""
    x0 = model.fkm(Q_START)
    start = dq.mult(dq.dual_quaternion_from_translation_rotation(np.array([0.3, 0.0, 0.0]),
                                                                 np.array([1.0, 0, 0, 0])), x0)
    motion = GoalMotion("circle", start, 0.15, 0.0, 0.5)
    errors = {}
    for compensate in (False, True):
        traj = run_closed_loop(
            make_controller(model, load_controller_config().replace(law=law)),
            KinematicPlant(model, Q_START), [Phase(motion.reference, stop=None, max_time=30.0)],
            tracker=TrackerModel(30.0, 0.05, 0.005, 0.01, seed=9),
            predictor=BasePosePredictor() if compensate else None)
        errors[compensate] = float(np.max(np.asarray(traj.goal_error)[1500:]))
    assert errors[True] < 1e-2
    # The compensation is what gets it there: without it the lag is several times larger.
    assert errors[False] > 3 * errors[True]


@pytest.mark.slow
def test_tracker_sensing_scenario_tracks_to_1e2():
    """The shipped scenario of issue 11 item 4 (pure simulation): every run below 1e-2."""
    from whole_body_control.sim.scenarios import load_scenario, run_scenario

    scenario = load_scenario("tracker_sensing.yaml")
    assert scenario.sensing["rate"] == 30.0
    for run in run_scenario(scenario):
        assert run.metrics["max_error_after_15s"] < 1e-2, run.name

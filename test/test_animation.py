"""Runs as moving pictures (issue 13, item 5): report writes a GIF per run."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from PIL import Image

from whole_body_control.records.bag_io import read_metadata
from whole_body_control.report.animation import FPS, MAX_FRAMES, frame_ticks

REPO = Path(__file__).resolve().parents[1]
BAGS = REPO / "bags" / "thesis_comparison"


def test_frames_follow_simulated_time_up_to_a_cap():
    ticks = frame_ticks(1000, 0.01)  # 10 s: a frame every 1 / FPS s, the last tick included
    assert ticks[0] == 0
    assert ticks[-1] == 999
    assert len(ticks) == 10 * FPS + 1
    assert len(frame_ticks(30000, 0.01)) == MAX_FRAMES  # 300 s: capped
    assert list(frame_ticks(2, 0.01)) == [0, 1]


@pytest.mark.slow
def test_report_writes_an_animation_of_each_reference_bag(tmp_path):
    from whole_body_control.tools import report

    bags = [BAGS / "nonlinear", BAGS / "linear"]
    assert report.main([*map(str, bags), "--output", str(tmp_path)]) == 0
    for bag in bags:
        gif = tmp_path / f"{bag.name}.gif"
        seconds = read_metadata(bag)["topics"]["/controller_state"]["count"] * 0.01
        with Image.open(gif) as im:
            assert im.n_frames == min(MAX_FRAMES, math.ceil(seconds * FPS) + 1)
            assert im.size[0] >= 800  # legible
            assert im.info["duration"] == 1000 // FPS
        assert gif.stat().st_size < 5e6
        assert f"![{bag.name}]({bag.name}.gif)" in (tmp_path / "report.md").read_text()
    # --no-animation: tables and PNGs only
    out = tmp_path / "still"
    assert report.main([str(bags[0]), "--output", str(out), "--no-animation"]) == 0
    assert not list(out.glob("*.gif"))


def test_obstacles_are_outlined_where_they_are(tmp_path):
    """Issue 23: each obstacle's outline lies on its surface (a box's edges on its faces, a
    cylinder's rims at its radius, a sphere's circles at its radius, a wall's trace in the
    wall), and an animation of a run among obstacles draws them (red in its frames, none
    without them)."""
    import numpy as np

    from whole_body_control.config import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.model import WholeBody
    from whole_body_control.model.collision import obstacle_rows, point_distance_t
    from whole_body_control.report.animation import animate_run, obstacle_outlines
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import run_closed_loop

    rows = obstacle_rows([
        {"type": "sphere", "center": [0.4, 0.1, 0.4], "radius": 0.1},
        {"type": "cylinder", "center": [0.5, -0.3], "radius": 0.15},
        {"type": "box", "center": [0.6, 0.0, 0.2], "size": [0.3, 0.5, 0.4], "yaw": 0.4},
        {"type": "plane", "point": [0.8, 0.0, 0.0], "normal": [-1.0, 0.2, 0.0]}])
    for row in rows:
        top, wire = obstacle_outlines(row, 1.0)
        assert wire
        for p in np.vstack(wire):
            assert abs(point_distance_t(np.asarray(p, dtype=float), row)[0]) < 1e-9
        at = {1: 0.0, 2: row[3], 3: 0.0}.get(int(row[0]))  # the height seen from above
        for p in np.vstack(top) if top and at is not None else []:
            assert abs(point_distance_t(np.array([p[0], p[1], at]), row)[0]) < 1e-9

    model = WholeBody.from_yaml()
    goal = model.fkm(model.rest_configuration() + 0.1)

    def pixels(obstacles: np.ndarray) -> tuple[int, int]:
        ctrl = make_controller(model, ControllerConfig(solver="qp", reference="direct"))
        ctrl.obstacles = obstacles
        traj = run_closed_loop(ctrl, KinematicPlant(model, model.rest_configuration()), goal,
                               max_time=0.3, stop=None)
        gif = animate_run(traj, model, tmp_path / f"{len(obstacles)}.gif", "obstacles")
        with Image.open(gif) as im:
            im.seek(im.n_frames - 1)
            px = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
        # the outlines' red (tab:red at alpha 0.7 on white), not the cursors' pure red; and
        # the closest points' lines, magenta ("m": 191, 0, 191)
        r, g, b = px.T
        return (int(((r > 200) & (g > 80) & (g < 130) & (b > 80) & (b < 130)).sum()),
                int(((r > 150) & (g < 60) & (b > 150) & (abs(r - b) < 30)).sum()))

    red, magenta = pixels(rows[:3])
    red_none, magenta_none = pixels(rows[:0])
    assert red > red_none + 200
    # The robot's parts within 0.3 m of the three obstacles: lines to them (issue 23 item 5).
    assert magenta > 50
    assert magenta_none == 0

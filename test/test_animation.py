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

"""config/foxglove_layout.json: a Foxglove layout whose every panel, topic and vector index
matches what the nodes publish (nothing here can check it inside Foxglove itself)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from whole_body_control.config import load_robot_config
from whole_body_control.nodes.recorder import DEFAULT_TOPICS
from whole_body_control.records.state_layout import state_labels

LAYOUT = Path(__file__).resolve().parents[1] / "config" / "foxglove_layout.json"


def _panel_ids(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    return _panel_ids(node["first"]) + _panel_ids(node["second"])


def test_layout_panels_topics_and_indices_match_the_nodes():
    layout = json.loads(LAYOUT.read_text())
    used = _panel_ids(layout["layout"])
    assert sorted(used) == sorted(layout["configById"]), "every panel is placed exactly once"
    labels = state_labels(load_robot_config().arm.joint_names)
    arm = list(load_robot_config().arm.joint_names)
    topics = {f"/{t}" for t in DEFAULT_TOPICS}
    paths = [p for cfg in layout["configById"].values() for p in cfg.get("paths", [])]
    assert len(paths) >= 20
    for p in paths:
        m = re.fullmatch(r"(/\w+)\.(data|position)\[(\d+)\]", p["value"])
        assert m, p["value"]
        topic, field, index = m.group(1), m.group(2), int(m.group(3))
        assert topic in topics, topic
        if topic == "/controller_state":
            # The label shown is the field at that index of the state vector.
            assert labels[index] == p["label"], (p["value"], p["label"], labels[index])
        elif topic == "/joint_states":
            # The kinematic robot publishes the arm joints first, in the robot file's order.
            assert arm[index] == p["label"]
        elif topic == "/arm_joint_velocities":
            assert index < len(arm)
        elif topic == "/wheel_velocities":
            assert index < 2
        assert field == ("position" if topic == "/joint_states" else "data")
    scene = layout["configById"]["3D!scene"]["topics"]
    # robot_markers comes from the visualizer node (live or beside a replay), not from bags.
    assert set(scene) <= topics | {"/robot_markers"}
    assert {"/base_pose", "/goal_pose"} <= set(scene)
    # The robot model: Foxglove's URDF layer reads /robot_description, which bag_frames adds to
    # every bag experiment records (with the /tf it needs), from the same robot config.
    from whole_body_control.records.bag_frames import FRAME_TOPICS

    (urdf,) = [layer for layer in layout["configById"]["3D!scene"]["layers"].values()
               if layer["layerId"] == "foxglove.Urdf"]
    assert urdf["sourceType"] == "topic"
    assert urdf["topic"] in FRAME_TOPICS
    assert layout["configById"]["3D!scene"]["followTf"] == "world"

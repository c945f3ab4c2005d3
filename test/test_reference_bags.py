"""The committed reference bags (bags/, made by ``make reference-bags``): each one reproduces
with the current controller library, tick by tick, as ``replay --verify`` checks it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from whole_body_control.nodes import replay
from whole_body_control.records.bag_io import read_metadata
from whole_body_control.records.verify import verify_bag

BAGS = Path(__file__).resolve().parents[1] / "bags"
SCENARIOS = {"thesis_comparison": {"nonlinear", "linear"},
             "thesis_gains": {"kv1_kp0.6", "kv2_kp0.6", "kv3_kp0.6", "kv2_kp1.4", "kv2_kp2"},
             "thesis_clamping": {"modified", "original"}}
REFERENCE = sorted(BAGS / s / r for s, runs in SCENARIOS.items() for r in runs)


def test_every_scenario_and_run_has_a_reference_bag_and_they_stay_small():
    for bag in REFERENCE:
        assert (bag / "metadata.yaml").is_file(), f"{bag} is missing: run make reference-bags"
    size = sum(f.stat().st_size for f in BAGS.rglob("*") if f.is_file())
    assert size < 4_000_000, f"bags/ has grown to {size / 1e6:.1f} MB (issue: well under 5)"


@pytest.mark.parametrize("bag", REFERENCE, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_reference_bag_verifies_against_the_library(bag, capsys):
    meta = read_metadata(bag)
    custom = meta["custom_data"]
    assert custom["scenario"] == bag.parent.name
    assert custom["run"] == bag.name
    assert json.loads(custom["dropped_messages"])["total"] == 0
    result = verify_bag(bag)
    assert result.ticks >= 400
    assert result.ok(1e-9), result.report(1e-9)
    # The command users run, with its exit code.
    assert replay.main([str(bag), "--verify"]) == 0
    assert "FAILED" not in capsys.readouterr().out


def test_clamping_reference_bags_include_the_switch_of_goals():
    """The verified ticks include the return phase, where the two clampings differ: the
    controller_state's goal field names the goal each tick used."""
    from whole_body_control.records.bag_io import read_messages
    from whole_body_control.records.state_layout import fields_of

    for run in ("modified", "original"):
        msgs = [m for _t, _s, m in read_messages(BAGS / "thesis_clamping" / run,
                                                 ["controller_state"])]
        col = fields_of(msgs[0]).index("goal")
        goals = [int(m.data[col]) for m in msgs]
        assert goals[0] == 1
        assert goals[-1] == 2
        assert goals == sorted(goals)


def test_state_fields_of_a_bag_without_labels_are_the_first_layout():
    from types import SimpleNamespace

    from whole_body_control.records.state_layout import STATE_FIELDS, fields_of

    n = 5
    msg = SimpleNamespace(layout=SimpleNamespace(dim=[]),
                          data=[0.0] * (len(STATE_FIELDS) + 8 + n + 3 + n + 2 + n))
    labels = fields_of(msg)
    assert len(labels) == len(msg.data)
    assert "goal" not in labels
    assert labels[:9] == list(STATE_FIELDS)
    assert labels[9] == "x_err_0"

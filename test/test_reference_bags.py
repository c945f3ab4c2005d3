"""The committed reference bags (bags/, made by ``make reference-bags``): each one reproduces
with the current controller library, tick by tick, as ``replay --verify`` checks it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from whole_body_control.bag_io import read_metadata
from whole_body_control.nodes import replay
from whole_body_control.verify import verify_bag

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
    assert custom["scenario"] == bag.parent.name and custom["run"] == bag.name
    assert json.loads(custom["dropped_messages"])["total"] == 0
    result = verify_bag(bag)
    assert result.ticks >= 400
    assert result.ok(1e-9), result.report(1e-9)
    # The command users run, with its exit code.
    assert replay.main([str(bag), "--verify"]) == 0
    assert "FAILED" not in capsys.readouterr().out

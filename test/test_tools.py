"""The command-line tools and plots work as documented."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import Q_START

from whole_body_control.config import load_controller_config
from whole_body_control.control import make_controller
from whole_body_control.report.analysis import (
    plot_error_and_commands,
    plot_error_coefficients,
    plot_joints,
)
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import run_closed_loop
from whole_body_control.tools import simulate


def test_simulate_prints_the_table_and_writes_json(tmp_path, capsys):
    out = tmp_path / "m.json"
    assert simulate.main(["pick_and_place.yaml", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "### pick_and_place" in text
    assert "effort ratio nonlinear / linear" in text
    report = json.loads(out.read_text())
    assert set(report["pick_and_place"]) == {"nonlinear", "linear"}


def test_simulate_reports_a_bad_scenario(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("phases: []\nruns: []\n")
    assert simulate.main([str(bad)]) == 2
    assert "at least one phase" in capsys.readouterr().err


def test_plots_are_written(model, tmp_path):
    cfg = load_controller_config()
    traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, Q_START),
                           model.fkm(Q_START + 0.05), max_time=2.0)
    runs = {"a": traj}
    for f in (plot_error_coefficients, plot_error_and_commands, plot_joints):
        path = f(runs, tmp_path / f"{f.__name__}.png", "t")
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_experiment_refuses_a_topic_set_that_would_make_an_unverifiable_bag(capsys):
    from whole_body_control.tools import experiment

    with pytest.raises(SystemExit) as exc:
        experiment.main(["thesis_comparison.yaml", "--topics", "base_pose", "joint_states"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "arm_joint_velocities, controller_state, goal_pose, wheel_velocities needed" in err
    with pytest.raises(SystemExit):
        experiment.main(["thesis_comparison.yaml", "--topics", *experiment.NEEDED_TOPICS,
                         "no_such_topic"])
    assert "unknown no_such_topic" in capsys.readouterr().err


def test_an_unknown_run_name_is_an_error_that_lists_the_runs(capsys, tmp_path):
    """Issue 12 item 7: `--runs nope` ran nothing and exited 0 with an empty table."""
    from whole_body_control.config import ConfigError
    from whole_body_control.sim.scenarios import load_scenario, run_scenario
    from whole_body_control.tools import experiment

    out = tmp_path / "exp"
    code = experiment.main(["thesis_gains.yaml", "--runs", "nope", "--output", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == ["experiment: thesis_gains: no run named nope; its runs are kv1_kp0.6, "
                   "kv2_kp0.6, kv3_kp0.6, kv2_kp1.4, kv2_kp2"]
    assert not out.exists()  # nothing was started or written
    with pytest.raises(ConfigError, match="no run named nope"):
        run_scenario(load_scenario("thesis_gains.yaml"), runs=["kv1_kp0.6", "nope"])


def test_report_refuses_an_output_that_is_a_file(capsys, tmp_path):
    """Issue 12 item 12: a FileExistsError traceback before."""
    from whole_body_control.tools import report

    existing = tmp_path / "taken.txt"
    existing.write_text("keep me")
    bag = Path(__file__).resolve().parents[1] / "bags" / "thesis_comparison" / "linear"
    code = report.main([str(bag), "--output", str(existing)])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert f"report: --output {existing} is a file" in err
    assert existing.read_text() == "keep me"


def test_report_of_a_runs_folder_skips_its_report_and_puts_the_thesis_ratio_right(
        capsys, tmp_path):
    """Issue 24 item 7: ``report bags/thesis_comparison/*/*.mcap`` (linear first in the glob)
    printed "effort ratio linear / nonlinear: 1.2982 (thesis Table 5.1: 0.5293)", and the
    README's ``report out/demo_*/thesis_comparison/*`` exited 2 on the report/ folder the
    experiment had written there."""
    import shutil

    from whole_body_control.tools import report

    runs = tmp_path / "thesis_comparison"
    for name in ("linear", "nonlinear"):
        shutil.copytree(Path(__file__).resolve().parents[1] / "bags" / "thesis_comparison" / name,
                        runs / name)
    (runs / "report").mkdir()
    (runs / "report" / "report.md").write_text("# an earlier report\n")
    out = tmp_path / "out"
    args = [str(runs / "linear"), str(runs / "nonlinear"), str(runs / "report")]
    assert report.main([*args, "--output", str(out), "--no-animation"]) == 0
    assert f"skipping {runs / 'report'}: a report, not a bag" in capsys.readouterr().err
    md = (out / "report.md").read_text()
    assert "effort ratio nonlinear / linear: " in md
    assert "effort ratio linear / nonlinear" not in md


def test_a_second_experiment_into_the_same_output_stops_before_it_starts(capsys, tmp_path):
    """Issue 24 item 7: a second ``experiment thesis_gains.yaml`` exited 2 ("kv1_kp0.6 exists
    already") after it had started its session; now before anything starts, in one line."""
    import time

    from whole_body_control.tools import experiment

    out = tmp_path / "exp"
    (out / "thesis_gains" / "kv2_kp1.4").mkdir(parents=True)  # a bag of an earlier run
    t0 = time.monotonic()
    assert experiment.main(["thesis_gains.yaml", "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "kv2_kp1.4 exists already (bags are never overwritten)" in err
    assert time.monotonic() - t0 < 10.0  # no run was started
    assert sorted(p.name for p in (out / "thesis_gains").iterdir()) == ["kv2_kp1.4"]


def test_simulate_names_a_json_folder_that_does_not_exist_before_it_runs(capsys):
    """Issue 24 item 7: a traceback after the whole run before."""
    from whole_body_control.tools import simulate

    assert simulate.main(["thesis_comparison.yaml", "--json", "/nonexistent/dir/m.json"]) == 2
    err = capsys.readouterr().err
    assert err == "simulate: --json /nonexistent/dir/m.json: its folder does not exist\n"


def test_precompile_fills_the_kernel_cache_and_says_so_without_numba(tmp_path):
    """Issue 24 item 5: ``make venv`` compiles the kernels at install time (this command), so a
    first controller start loads them from the cache; without numba it has nothing to do."""
    import os
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "whole_body_control.tools.precompile"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("precompile: control kernels compiled or loaded"), done.stdout
    plain = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path,
                           env=dict(os.environ, WBC_JIT="0"))
    assert plain.returncode == 0, plain.stderr
    assert "nothing to compile" in plain.stdout

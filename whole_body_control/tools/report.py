"""``report BAG... --output DIR``: metrics table (Markdown and CSV), plots and an animation
(GIF) of each recorded run.

Several bags overlay in each figure (named by their ``run`` custom data, or their folder). The
robot and period come from each bag's ``custom_data`` (the package defaults otherwise).  A bag
without ``controller_state`` (another controller, a bag written by hand) is rebuilt from its
``base_pose``, ``joint_states``, ``goal_pose`` and command topics; V and kp are then unknown.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from whole_body_control.config import default_config_dir
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.records.bag_io import (
    BagError,
    read_metadata,
    robot_config_from_bag,
    trajectory_from_bag,
)
from whole_body_control.report.analysis import write_report
from whole_body_control.sim.metrics import REAL_ROBOT_CRITERION, metrics
from whole_body_control.sim.runner import StopCriterion
from whole_body_control.sim.scenarios import load_scenario


def _thesis_figures(scenarios: set[str]) -> dict:
    """The ``thesis:`` block of the shipped scenario the bags all come from, if any."""
    if len(scenarios) != 1:
        return {}
    path = default_config_dir() / "scenarios" / f"{next(iter(scenarios))}.yaml"
    if not path.is_file():
        return {}
    return dict(load_scenario(path).thesis)


def main(argv: Sequence[str] | None = None) -> int:
    """The ``report`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="report", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "BAG is a bag folder or its .mcap file.  Exit codes: 0 done, 2 bad input.\n\n"
            "examples:\n"
            "  report out/demo/thesis_comparison/nonlinear out/demo/thesis_comparison/linear "
            "--output out/report\n"
            "  report bags/thesis_comparison/*/*.mcap --output out/report --title comparison"))
    parser.add_argument("bags", nargs="+", metavar="BAG", help="bags to report on")
    parser.add_argument("--output", required=True, help="folder for report.md, report.csv and "
                                                        "the PNGs (created if missing)")
    parser.add_argument("--title", default="report", help="title of the report")
    parser.add_argument("--no-animation", action="store_true",
                        help="tables and PNGs only (no GIF per run)")
    args = parser.parse_args(argv)
    if Path(args.output).exists() and not Path(args.output).is_dir():
        print(f"report: --output {args.output} is a file; give a folder (created if missing)",
              file=sys.stderr)
        return 2
    runs, model = {}, None
    scenarios: set[str] = set()
    bags = []
    for bag in args.bags:
        # The report folder experiment writes beside its bags (`report DIR/*` meets it).
        if Path(bag).is_dir() and (Path(bag) / "report.md").is_file() and not any(
                Path(bag).glob("*.mcap")):
            print(f"report: skipping {bag}: a report, not a bag", file=sys.stderr)
            continue
        bags.append(bag)
    if not bags:
        print("report: no bags among the arguments", file=sys.stderr)
        return 2
    try:
        for i, bag in enumerate(bags, 1):
            print(f"[{i}/{len(bags)}] reading {bag}", file=sys.stderr, flush=True)
            custom = read_metadata(bag)["custom_data"]
            robot = robot_config_from_bag(custom)
            period = json.loads(custom["gains"])["period"] if "gains" in custom else 0.01
            for key, assumed in (("robot", "the default robot (config/robot.yaml)"),
                                 ("gains", "a control period of 0.01 s"),
                                 ("run", f"the run name {Path(bag).name!r}")):
                if key not in custom:
                    print(f"report: {bag} records no {key} (custom_data {key!r}); assuming "
                          f"{assumed}", file=sys.stderr)
            model = WholeBody(robot)
            name = custom.get("run", Path(bag).name)
            scenarios.add(custom.get("scenario", ""))
            runs[name] = trajectory_from_bag(bag, period=period, q_min=model.q_min,
                                             q_max=model.q_max, model=model)
    except BagError as exc:
        print(f"report: {exc}", file=sys.stderr)
        return 2
    print("plotting ...", file=sys.stderr, flush=True)
    files = write_report(runs, model, Path(args.output), args.title,
                         lambda t: metrics(t, StopCriterion(REAL_ROBOT_CRITERION, 1)),
                         thesis=_thesis_figures(scenarios), animations=not args.no_animation)
    for f in files:
        print(f)
    return 0


if __name__ == "__main__":
    sys.exit(main())

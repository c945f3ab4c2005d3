"""``simulate``: run scenarios in pure simulation (no ROS) and print their tables.

    simulate [SCENARIO.yaml ...] [--json FILE] [--animate DIR]

With no scenario it runs ``thesis_comparison.yaml``.  Scenario names are looked up in the
package's ``config/scenarios/`` when they are not paths.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from whole_body_control.config import ConfigError
from whole_body_control.sim.scenarios import (
    TABLE_LEGEND,
    format_table,
    load_scenario,
    run_notes,
    run_scenario,
)


def main(argv: Sequence[str] | None = None) -> int:
    """The ``simulate`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="simulate", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 done, 2 bad input.\n\nexamples:\n"
            "  simulate thesis_comparison.yaml thesis_gains.yaml thesis_clamping.yaml\n"
            "  simulate my_scenario.yaml --json metrics.json\n"
            "  simulate stretch_like_physics.yaml --animate out/   # a GIF per run"))
    parser.add_argument("scenarios", nargs="*", default=["thesis_comparison.yaml"],
                        help="scenario files or names in config/scenarios/")
    parser.add_argument("--json", help="also write the metrics to this JSON file")
    parser.add_argument("--animate", metavar="DIR",
                        help="also draw each run as an animated GIF, DIR/<scenario>_<run>.gif")
    args = parser.parse_args(argv)
    if args.animate and not Path(args.animate).resolve().parent.is_dir():
        print(f"simulate: --animate {args.animate}: its folder does not exist", file=sys.stderr)
        return 2
    if args.json and not Path(args.json).resolve().parent.is_dir():
        # Said now, not after the whole run (it was a traceback then).
        print(f"simulate: --json {args.json}: its folder does not exist", file=sys.stderr)
        return 2
    report = {}
    for name in args.scenarios:
        try:
            scenario = load_scenario(name)
        except ConfigError as exc:
            print(f"simulate: {exc}", file=sys.stderr)
            return 2
        results = run_scenario(scenario)
        rows = [{"name": r.name, "metrics": r.metrics} for r in results]
        print(format_table(scenario, rows, legend=False))
        print()
        notes = run_notes(scenario, results)
        if notes:
            print("\n".join(notes))
            print()
        report[scenario.name] = {r["name"]: r["metrics"] for r in rows}
        if args.animate:
            from whole_body_control.report.animation import animate_run

            out = Path(args.animate)
            out.mkdir(exist_ok=True)
            for r in results:
                gif = animate_run(r.trajectory, scenario.model(), out /
                                  f"{scenario.name}_{r.name}.gif", f"{scenario.name}: {r.name}")
                print(gif)
    print("\n".join(TABLE_LEGEND))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

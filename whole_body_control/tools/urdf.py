"""``urdf``: write the robot's URDF, generated from a robot config (default: the package's).

The package installs the default robot's as ``share/whole_body_control/urdf/
whole_body_robot.urdf``; this regenerates it, or makes one for another robot file.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from whole_body_control.config import ConfigError, load_robot_config
from whole_body_control.model.urdf import robot_urdf


def main(argv: Sequence[str] | None = None) -> int:
    """The ``urdf`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="urdf", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 written, 2 bad input.\n\nexamples:\n"
            "  urdf > robot.urdf\n"
            "  urdf --robot config/robot_thesis_real_limits.yaml --output real_limits.urdf"))
    parser.add_argument("--robot", help="robot config (default: the package's robot.yaml)")
    parser.add_argument("--output", help="file to write (default: standard output)")
    parser.add_argument("--name", default="whole_body_robot", help="the URDF robot's name")
    args = parser.parse_args(argv)
    try:
        text = robot_urdf(load_robot_config(args.robot), args.name)
    except ConfigError as exc:
        print(f"urdf: {exc}", file=sys.stderr)
        return 2
    if args.output:
        try:
            Path(args.output).write_text(text)
        except OSError as exc:
            print(f"urdf: cannot write {args.output} ({exc.strerror})", file=sys.stderr)
            return 2
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``add_tf``: add ``/tf``, ``/tf_static`` and ``/robot_description`` to bags of this package.

Bags ``experiment`` records have them already; this adds them to older ones and to bags the
recorder wrote by hand (``whole_body_control.records.bag_frames``), so Foxglove's 3D panel and RViz
show the robot model moving.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from whole_body_control.config import ConfigError
from whole_body_control.records.bag_frames import add_robot_frames
from whole_body_control.records.bag_io import BagError


def main(argv: Sequence[str] | None = None) -> int:
    """The ``add_tf`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="add_tf", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 written, 2 bad input.\n\nexamples:\n"
            "  add_tf bags/my_run                       # in place\n"
            "  add_tf bags/thesis_comparison/nonlinear --output out/nonlinear_tf"))
    parser.add_argument("bags", nargs="+", metavar="BAG", help="bag folders (or .mcap files)")
    parser.add_argument("--output", help="write the new bag here instead of in place (one BAG)")
    args = parser.parse_args(argv)
    if args.output and len(args.bags) > 1:
        parser.error("--output takes one BAG")
    for bag in args.bags:
        try:
            counts = add_robot_frames(bag, args.output)
        except (BagError, ConfigError) as exc:
            print(f"add_tf: {exc}", file=sys.stderr)
            return 2
        print(f"{args.output or bag}: " + ", ".join(f"{n} {t}" for t, n in counts.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``repair_bag BAG [--output DIR]``: recover a bag whose recorder was killed (SIGKILL, power).

Writes ``DIR`` (default ``BAG_repaired``) with every fully written chunk of BAG and a fresh
metadata.yaml, and prints the messages recovered per topic.  The unflushed tail (up to the last
1 MiB of messages) is lost; ``custom_data`` lived in the metadata that was never written.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from whole_body_control.records.bag_io import BagError, repair_bag


def main(argv: Sequence[str] | None = None) -> int:
    """The ``repair_bag`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="repair_bag", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 repaired, 2 bad input.\n\nexamples:\n"
            "  repair_bag bags/run_20261215T101500Z --output bags/run_repaired"))
    parser.add_argument("bag", help="the bag folder a killed recorder left")
    parser.add_argument("--output", help="the repaired bag (default: BAG_repaired)")
    args = parser.parse_args(argv)
    out = Path(args.output or f"{args.bag.rstrip('/')}_repaired")
    try:
        counts = repair_bag(args.bag, out)
    except BagError as exc:
        print(f"repair_bag: {exc}", file=sys.stderr)
        return 2
    for topic, n in sorted(counts.items()):
        print(f"{topic}: {n} messages")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

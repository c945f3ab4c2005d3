"""Progress bars for long work (tqdm), shown on a terminal only; no ROS here.

On a terminal that reports no size (a pty nobody sized, as under ``script``) tqdm prints
nothing at all: width and height come from ``shutil.get_terminal_size`` (80 x 24 by default).
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Iterable
from typing import Any

from tqdm import tqdm

__all__ = ["bar"]


def bar(iterable: Iterable[Any] | None = None, *, total: int | None, what: str,
        unit: str) -> tqdm:
    """A tqdm bar on stderr: ``what``, done/total, rate in ``unit``/s, time left; disabled
    (no output at all) when stderr is not a terminal, so logs and pipes stay clean."""
    size = shutil.get_terminal_size()
    return tqdm(iterable, total=total, desc=what, unit=unit, leave=False, file=sys.stderr,
                disable=not sys.stderr.isatty(), mininterval=0.5,
                ncols=size.columns or 80, nrows=size.lines or 24)

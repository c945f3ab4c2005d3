"""Progress bars for long work (tqdm), shown on a terminal only; no ROS here.

On a terminal that reports no size (a pty nobody sized, as under ``script``) tqdm prints
nothing at all: width and height come from ``shutil.get_terminal_size`` (80 x 24 by default).
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Iterable, MutableMapping
from typing import Any

from tqdm import tqdm

__all__ = ["Bar", "bar"]


#: The time left is shown once this share of the work is done and this many seconds passed:
#: before, the rate is the start's (nodes starting, kernels loading), and the first estimate
#: read ``<15:57:04`` for a run of a minute.
ETA_AFTER_SHARE = 0.02
ETA_AFTER_SECONDS = 3.0
_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed}<{eta}, {rate_fmt}{postfix}]"


class Bar(tqdm):
    """tqdm with the time left shown as ``?`` until the rate means something."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        if kwargs.get("total"):
            kwargs.setdefault("bar_format", _FORMAT)
        super().__init__(*args, **kwargs)

    @property
    def format_dict(self) -> MutableMapping[str, Any]:
        """tqdm's fields, and ``eta``: the time left, or ``?`` this early."""
        d = super().format_dict
        total, n, elapsed = d.get("total"), d.get("n", 0), d.get("elapsed", 0.0)
        settled = (total and n >= max(1.0, ETA_AFTER_SHARE * total)
                   and elapsed >= ETA_AFTER_SECONDS)
        rate = (n - d.get("initial", 0)) / elapsed if elapsed else 0.0
        d["eta"] = (tqdm.format_interval((total - n) / rate) if settled and rate > 0 else "?")
        return d


def bar(iterable: Iterable[Any] | None = None, *, total: int | None, what: str,
        unit: str) -> tqdm:
    """A tqdm bar on stderr: ``what``, done/total, rate in ``unit``/s, time left (once
    :data:`ETA_AFTER_SHARE` of the work is done); disabled (no output at all) when stderr is not
    a terminal, so logs and pipes stay clean."""
    size = shutil.get_terminal_size()
    return Bar(iterable, total=total, desc=what, unit=unit, leave=False, file=sys.stderr,
               disable=not sys.stderr.isatty(), mininterval=0.5,
               ncols=size.columns or 80, nrows=size.lines or 24)

"""Loop timing statistics of a periodic controller: period error and tick latency.

No ROS here: the controller node feeds it wall-clock readings, the status reports it and the
benchmarks print it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LoopStats"]


class _Ring:
    """The last ``size`` floats, in a preallocated array (no allocation per tick)."""

    def __init__(self, size: int) -> None:
        self.data = np.empty(size)
        self.n = 0

    def append(self, value: float) -> None:
        self.data[self.n % self.data.shape[0]] = value
        self.n += 1

    def values(self) -> np.ndarray:
        return self.data[:min(self.n, self.data.shape[0])]

    def clear(self) -> None:
        self.n = 0


class LoopStats:
    """Rolling record of the last ``window`` ticks of a loop of nominal ``period`` (s).

    ``period=None``: ticks are event-driven (lockstep); only latency is recorded.

    :meth:`tick_started` takes the wall time at which a tick began, :meth:`tick_done` the time its
    command was published.  Period error is ``|t_k - t_{k-1} - period|``; latency is publish time
    minus start time (the controller's own computation and conversion, callback to publish).
    """

    def __init__(self, period: float | None, window: int = 2000) -> None:
        self.period = None if period is None else float(period)
        self._errors = _Ring(window)
        self._latencies = _Ring(window)
        self._last_start: float | None = None
        self._start: float | None = None

    def reset(self, period: float | None = None) -> None:
        """Forget the history (after a change of period)."""
        if period is not None and self.period is not None:
            self.period = float(period)
        self._errors.clear()
        self._latencies.clear()
        self._last_start = self._start = None

    def tick_started(self, now: float) -> None:
        """A tick started at wall time ``now`` (s): its period error is counted."""
        if self._last_start is not None and self.period is not None:
            self._errors.append(abs(now - self._last_start - self.period))
        self._last_start = self._start = now

    def tick_done(self, now: float) -> None:
        """The tick started last ended at ``now`` (s): its latency is counted."""
        if self._start is not None:
            self._latencies.append(now - self._start)
            self._start = None

    def summary(self) -> dict[str, float]:
        """p50/p99/max of the period error and latency in ms over the window (NaN if empty)."""
        out: dict[str, float] = {}
        for name, ring in (("period_error", self._errors), ("latency", self._latencies)):
            arr = ring.values()
            if arr.size:
                p50, p99 = np.percentile(arr, (50, 99)) * 1e3
                out.update({f"{name}_p50_ms": float(p50), f"{name}_p99_ms": float(p99),
                            f"{name}_max_ms": float(arr.max()) * 1e3})
            else:
                out.update({f"{name}_{k}_ms": float("nan") for k in ("p50", "p99", "max")})
        out["samples"] = float(min(self._latencies.n, self._latencies.data.shape[0]))
        return out

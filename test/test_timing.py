"""LoopStats: the controller's loop timing figures (status loop.*, bench/realtime_jitter.py)."""

from __future__ import annotations

import math

from whole_body_control.nodes.timing import LoopStats


def test_loop_stats_report_period_error_and_latency():
    stats = LoopStats(0.01, window=100)
    t = 0.0
    for k in range(300):  # the last 100 ticks: every 10th is 2 ms late, latency 0.3 ms
        t += 0.01 + (0.002 if k % 10 == 0 else 0.0)
        stats.tick_started(t)
        stats.tick_done(t + 0.0003)
    s = stats.summary()
    assert s["samples"] == 100
    assert s["period_error_p50_ms"] < 1e-6
    assert abs(s["period_error_max_ms"] - 2.0) < 1e-6
    assert abs(s["latency_p50_ms"] - 0.3) < 1e-6
    lockstep = LoopStats(None)
    lockstep.tick_started(1.0)
    lockstep.tick_done(1.001)
    assert math.isnan(lockstep.summary()["period_error_p99_ms"])

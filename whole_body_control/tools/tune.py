"""``tune``: gains that meet a convergence target, printed as a params-file snippet.

    tune --match LAW [--scenario S | --goals KIND ... --count N] [--law LAW]
    tune --time SECONDS [--scenario S | --goals KIND ... --count N] [--law LAW]

The target is a median time to converge over a goal set (``study``'s definition: reached when
``||vec8(1 - x~)||`` stays below the threshold for 50 ticks): ``--match LAW`` takes it from
LAW's runs with its configured gains (the thesis's "similar convergence rates" of 5.2.2, found
instead of adjusted by trial and error); ``--time`` gives it in seconds.

One gain is searched, the others follow it: the linear law's ``linear_gain``; the nonlinear
law's ``kp_bar`` with ``kv = zeta sqrt(kp_bar)``, keeping the configuration's damping ratio
``zeta = kv / sqrt(kp_bar)`` (the linearised error obeys ``y'' + kv y' + kp_bar/4 y = 0``).  The
time falls as the gain grows, so the gain that meets the target is a root, found by Brent's
method (scipy) on the logarithm of the gain; along the family it is also the least effort that
meets the target, since the effort grows with the gain.  The snippet gives the gains, and the
median effort against the target's.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import brentq

from whole_body_control.config import BOUNDS, ConfigError, ControllerConfig
from whole_body_control.tools.study import GOAL_KINDS, Case, build_cases, replace_cell, run_cases

__all__ = ["TuneResult", "main", "median_time", "tune"]

#: The search spans the configured gain times and divided by this.
SPAN = 64.0


@dataclass(frozen=True)
class TuneResult:
    """The tuned settings, the time they give against the target, and the efforts."""

    law: str
    settings: dict[str, float]
    time: float
    target: float
    effort: float
    target_effort: float
    evaluations: int


def _family(law: str, base: Any) -> tuple[float, float, Callable[[float], dict[str, float]]]:
    """The configured gain, the largest the configuration allows (:data:`BOUNDS`), and the
    settings of each gain of the searched family."""
    if law == "linear":
        high = BOUNDS["controller.linear_gain"].high or math.inf
        return base.linear_gain, high, lambda g: {"linear_gain": g}
    zeta = base.kv / math.sqrt(base.kp_bar)
    kv_high = BOUNDS["controller.kv"].high or math.inf
    high = min(BOUNDS["controller.kp_bar"].high or math.inf, (kv_high / zeta) ** 2)
    return base.kp_bar, high, lambda g: {"kp_bar": g, "kv": min(zeta * math.sqrt(g), kv_high)}


def median_time(cases: Sequence[Case], results: Sequence[dict[str, float]]) -> float:
    """Median time to converge over the cases, a missed goal counting as twice its max time
    (so that the median of a gain too low to converge is large, not undefined)."""
    return float(np.median([r["time"] if r["reached"] else 2.0 * c.max_time
                            for c, r in zip(cases, results, strict=True)]))


def _run(cases: Sequence[Case], settings: dict[str, Any], **kw: Any) -> tuple[float, float]:
    """Median time and median effort of ``cases`` with ``settings``."""
    tuned = [replace_cell(c, **settings) for c in cases]
    results = run_cases(tuned, **kw)
    return median_time(tuned, results), float(np.median([r["effort"] for r in results]))


def tune(cases: Sequence[Case], *, law: str, target: float | None = None,
         match: str | None = None, **run: Any) -> TuneResult:
    """Settings of ``law`` whose median time over ``cases`` is ``target`` (s), or that of the
    law ``match`` with the cases' own gains.  ``run`` goes to
    :func:`~whole_body_control.tools.study.run_cases` (workers, scheduler)."""
    base = cases[0].controller
    target_effort = math.nan
    if match is not None:
        target, target_effort = _run(cases, {"law": match}, **run)
    if target is None or not target > 0:
        raise ConfigError("give --time SECONDS or --match LAW")
    g0, g_max, settings_of = _family(law, base)
    seen: dict[float, tuple[float, float]] = {}

    def gain(log_g: float) -> float:
        return min(math.exp(log_g), g_max)  # exp(log(100)) is 100.00000000000004

    def excess(log_g: float) -> float:
        settings = {"law": law, **settings_of(gain(log_g))}
        seen[log_g] = _run(cases, settings, **run)
        return seen[log_g][0] - target

    lo, hi = math.log(g0 / SPAN), math.log(min(g0 * SPAN, g_max))
    if excess(lo) < 0 or excess(hi) > 0:
        raise ConfigError(f"no {law} gain between {math.exp(lo):.3g} and {math.exp(hi):.3g} "
                          f"gives a "
                          f"median time of {target:.3g} s (from {seen[lo][0]:.3g} to "
                          f"{seen[hi][0]:.3g} s)")
    root = brentq(excess, lo, hi, xtol=1e-4)
    # The time is a step function of the gain (whole ticks): take the evaluated gain nearest
    # the target.
    best = min(seen, key=lambda k: (abs(seen[k][0] - target), abs(k - root)))
    settings = settings_of(gain(best))
    return TuneResult(law, settings, seen[best][0], target, seen[best][1], target_effort,
                      len(seen))


def snippet(result: TuneResult, what: str, under: dict[str, Any] | None = None) -> str:
    """The result as a params file for the controller node, with what it was tuned for;
    ``under``: the settings it was tuned under that are not the defaults (a scenario's
    ``reference: direct``, a ``--set``), which the gains need beside them."""
    lines = [f"# tune: {result.law} for {what}",
             f"# median time {result.time:.4g} s (target {result.target:.4g} s), "
             f"median effort {result.effort:.4g}"
             + (f" against {result.target_effort:.4g} (ratio "
                f"{result.effort / result.target_effort:.3f})"
                if math.isfinite(result.target_effort) else ""),
             f"# {result.evaluations} evaluations of the goal set",
             "controller:", "  ros__parameters:", "    controller:",
             f"      law: {result.law}"]
    lines += [f"      {k}: {v:.6g}" for k, v in result.settings.items()]
    if under:
        lines.append("      # tuned under these, which the gains above need:")
        lines += [f"      {k}: {_yaml_value(v)}" for k, v in sorted(under.items())]
    return "\n".join(lines)


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def tuned_under(config: ControllerConfig, tuned: Iterable[str]) -> dict[str, Any]:
    """``config``'s settings that differ from the package's defaults, but the law and the
    tuned gains."""
    default = ControllerConfig()
    skip = {"law", *tuned}
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
            if f.name not in skip and getattr(config, f.name) != getattr(default, f.name)}


def main(argv: Sequence[str] | None = None) -> int:
    """The ``tune`` executable; returns its exit code."""
    parser = argparse.ArgumentParser(
        prog="tune", description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 done, 2 bad input or no gain meets the target.\n\nexamples:\n"
            "  tune --match linear --scenario thesis_comparison.yaml\n"
            "  tune --match linear --goals any-heading --count 16 --set reference=direct\n"
            "  tune --time 8 --goals ahead --count 50"))
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--match", choices=("nonlinear", "linear"),
                        help="the law whose convergence to meet, with its configured gains")
    target.add_argument("--time", type=float, help="the median time to converge (s)")
    parser.add_argument("--law", choices=("nonlinear", "linear"),
                        help="the law to tune (default: the other one with --match, else "
                             "nonlinear)")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--goals", nargs="+", choices=GOAL_KINDS[:-1], metavar="KIND",
                        help="seeded fixed goal sets (default: ahead any-heading behind)")
    source.add_argument("--scenario", help="the goals and settings of a scenario")
    source.add_argument("--goals-file", help="YAML file with 'goals:' configurations")
    parser.add_argument("--count", type=int, default=16, help="goals per set (default 16)")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--set", nargs="+", default=[], metavar="NAME=V",
                        help="controller parameters for every run, e.g. reference=direct")
    parser.add_argument("--controller", help="controller.yaml-style file to start from")
    parser.add_argument("--robot", help="robot file, as for study (default: config/robot.yaml)")
    parser.add_argument("--plant", choices=("kinematic", "mujoco"),
                        help="as for study: kinematic (default) or mujoco (physics, slower)")
    parser.add_argument("--threshold", type=float, help="what counts as converged, as for "
                        "study (default 1e-3; with --scenario its criterion)")
    parser.add_argument("--max-time", type=float, default=60.0)
    parser.add_argument("--scheduler", help="Dask scheduler address (default: local pool)")
    parser.add_argument("--workers", type=int)
    args = parser.parse_args(argv)
    law = args.law or ({"linear": "nonlinear", "nonlinear": "linear"}[args.match]
                       if args.match else "nonlinear")
    try:
        args.law, args.grid = [], []
        cases, _title = build_cases(args)
        result = tune(cases, law=law, target=args.time, match=args.match,
                      scheduler=args.scheduler, workers=args.workers)
    except ConfigError as exc:
        print(f"tune: {exc}", file=sys.stderr)
        return 2
    where = args.scenario or args.goals_file or \
        f"{' '.join(args.goals or ['ahead', 'any-heading', 'behind'])} goals " \
        f"({args.count} per set, seed {args.seed})"
    what = (f"the convergence of {args.match}" if args.match else f"{args.time:g} s") + \
        f" on {where}"
    print(snippet(result, what, tuned_under(cases[0].controller, result.settings)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""tiago_like on the tight, fast circle in MuJoCo (docs/physics.md, "Moving goals"): the wheel
servos' steady lag in the turn, and the tracking error it leaves, for three servo stiffnesses;
then the default servo switched to the kinematic plant at 20 s.

    python bench/turn_lag.py
"""

from __future__ import annotations

import sys

import numpy as np

from whole_body_control import ControllerConfig, WholeBody, load_robot_config
from whole_body_control.config import default_config_dir
from whole_body_control.control import make_controller
from whole_body_control.sim.mujoco_plant import WHEEL_SERVO_GAIN, MujocoPlant
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import Phase, run_closed_loop
from whole_body_control.sim.scenarios import rest_configuration
from whole_body_control.tools.study import TRACKING_TIME, Case, _motion

MODEL = WholeBody(load_robot_config(default_config_dir() / "robots" / "tiago_like.yaml"))
START = rest_configuration(MODEL)
CASE = Case(goal=None, motion=("circle", 0.15, 0.0, 0.5),
            controller=ControllerConfig(law="nonlinear"), robot=MODEL.config,
            start=tuple(START.tolist()), plant="mujoco")


class _SwitchedPlant:
    """MuJoCo physics until ``at`` s, then the kinematic plant from where physics left it."""

    def __init__(self, at: float, wheel_gain: float, wheel_integral: float) -> None:
        self.plant: MujocoPlant | KinematicPlant = MujocoPlant(
            MODEL, START, wheel_gain=wheel_gain, wheel_integral=wheel_integral)
        self.at, self.t = at, 0.0

    def step(self, u: np.ndarray, dt: float) -> None:
        self.t += dt
        if isinstance(self.plant, MujocoPlant) and self.t >= self.at:
            self.plant = KinematicPlant(MODEL, self.plant.q.copy())
        self.plant.step(u, dt)

    def __getattr__(self, name: str):
        return getattr(self.plant, name)


def run(wheel_gain: float, switch_at: float = np.inf, wheel_integral: float = 0.0
        ) -> dict[str, float]:
    law = make_controller(MODEL, CASE.controller)
    plant = _SwitchedPlant(switch_at, wheel_gain, wheel_integral)
    traj = run_closed_loop(law, plant, [Phase(_motion(MODEL, CASE).reference, stop=None,
                                              max_time=TRACKING_TIME)])
    q, u, e = np.array(traj.q), np.array(traj.u_f), np.array(traj.goal_error)
    base = MODEL.config.base
    late = slice(2000, len(q) - 1)  # 20 s to the end
    w_cmd = base.wheel_radius * (u[:, 0] - u[:, 1]) / (2.0 * base.half_wheel_separation)
    w_true = np.diff(np.unwrap(q[:, 2])) / traj.period
    return {"w_cmd": float(np.median(w_cmd[late])), "w_true": float(np.median(w_true[late])),
            "after_15s": float(e[1500:].max()), "at_20s": float(e[2000]), "end": float(e[-1])}


def main() -> int:
    print("| wheel servo kv | integral [1/s] | commanded turn rate [rad/s] | true "
          "| error after 15 s, largest | at 30 s |")
    print("|---|---|---|---|---|---|")
    for gain, integral in ((WHEEL_SERVO_GAIN, 0.0), (200.0, 0.0), (2000.0, 0.0),
                           (WHEEL_SERVO_GAIN, 5.0), (WHEEL_SERVO_GAIN, 20.0)):
        r = run(gain, wheel_integral=integral)
        print(f"| {gain:g} | {integral:g} | {r['w_cmd']:.3f} | {r['w_true']:.3f} | "
              f"{r['after_15s']:.1e} | {r['end']:.1e} |")
    r = run(WHEEL_SERVO_GAIN, switch_at=20.0)
    print(f"\nkv {WHEEL_SERVO_GAIN:g}, the kinematic plant from 20 s: error "
          f"{r['at_20s']:.1e} at 20 s, {r['end']:.1e} at 30 s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

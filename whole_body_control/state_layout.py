"""Layout of the controller's ``controller_state`` vector, shared by the node and the bag tools.

One Float64MultiArray per tick: the fields below, then the 8 coefficients of x~, the n clamped
flags (1.0 = blocked), the configuration q (3 + n) the tick used and the command u_f (2 + n)
it published (so a recorded tick is complete even if a command message is dropped or a zero
command from a halt or a shutdown is interleaved).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from whole_body_control.control.common import StepResult

__all__ = ["STATE_FIELDS", "state_labels", "state_vector"]

STATE_FIELDS = ("t", "error_norm", "V", "V_xi", "V_log", "kp", "saturation_scale", "sigma",
                "converged")


def state_labels(joint_names: Sequence[str]) -> list[str]:
    return (list(STATE_FIELDS) + [f"x_err_{i}" for i in range(8)]
            + [f"clamped_{n}" for n in joint_names]
            + ["q_x", "q_y", "q_phi"] + [f"q_{n}" for n in joint_names]
            + ["u_right_wheel", "u_left_wheel"] + [f"u_{n}" for n in joint_names])


def state_vector(t: float, res: StepResult, converged: bool, q: np.ndarray) -> np.ndarray:
    return np.concatenate(([t, res.error_norm, res.V, res.V_xi, res.V_log, res.kp,
                            res.saturation_scale, res.sigma, float(converged)], res.x_err,
                           res.clamped.astype(float), q, res.u_f))

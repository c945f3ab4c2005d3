"""Layout of the controller's ``controller_state`` vector, shared by the node and the bag tools.

One Float64MultiArray per tick: the fields below, then the 8 coefficients of x~, the n clamped
flags (1.0 = blocked), the configuration q (3 + n) the tick used and the command u_f (2 + n)
it published (so a recorded tick is complete even if a command message is dropped or a zero
command from a halt or a shutdown is interleaved), then the fields added since, at the end so
that the indices above never move (plots and layouts keep working): ``goal``, the 1-based count
of distinct goals the controller had received, i.e. which goal of a sequence the tick used;
``goal_error``, ||vec8(1 - x_goal* x)|| to the goal itself (``error_norm`` is to the reference,
which a plan moves; once the plan to a goal out of reach has ended, both are to its nearest
pose, where the robot goes); ``final``, 1 when the reference was the goal itself (0 while a
plan leads there); ``x_ref_0..7`` and ``xi_ref_0..7``, the reference pose and its body twist
the law used.

The labels travel in the message's layout (``layout.dim[0].label``, comma-separated), and the
readers look fields up by label, so bags recorded before a field was added still read.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from whole_body_control.control.common import Reference, StepResult

__all__ = ["STATE_FIELDS", "TRAILING_FIELDS", "fields_of", "state_labels", "state_vector"]

STATE_FIELDS = ("t", "error_norm", "V", "V_xi", "V_log", "kp", "saturation_scale", "sigma",
                "converged")
#: Appended after the command, newest last.
TRAILING_FIELDS = ("goal", "goal_error", "final", *(f"x_ref_{i}" for i in range(8)),
                   *(f"xi_ref_{i}" for i in range(8)), "clearance")


def state_labels(joint_names: Sequence[str], trailing: Sequence[str] = TRAILING_FIELDS
                 ) -> list[str]:
    """The name of every entry of the ``controller_state`` vector, in order."""
    return (list(STATE_FIELDS) + [f"x_err_{i}" for i in range(8)]
            + [f"clamped_{n}" for n in joint_names]
            + ["q_x", "q_y", "q_phi"] + [f"q_{n}" for n in joint_names]
            + ["u_right_wheel", "u_left_wheel"] + [f"u_{n}" for n in joint_names]
            + list(trailing))


def state_vector(t: float, res: StepResult, converged: bool, q: np.ndarray, goal: int,
                 goal_error: float, reference: Reference) -> np.ndarray:
    """One tick's ``controller_state`` vector (:func:`state_labels` names the entries)."""
    return np.concatenate(([t, res.error_norm, res.V, res.V_xi, res.V_log, res.kp,
                            res.saturation_scale, res.sigma, float(converged)],
                           res.x_err, res.clamped.astype(float), q, res.u_f,
                           [float(goal), goal_error, float(reference.final)], reference.x_ref,
                           reference.twist, [res.clearance]))


def fields_of(msg) -> list[str]:
    """Labels of a recorded ``controller_state`` message's entries: its layout's, or, where the
    message carries none, those of the first version (no trailing fields) for its n arm joints."""
    dims = list(msg.layout.dim)
    if dims and dims[0].label:
        return dims[0].label.split(",")
    n = (len(msg.data) - len(STATE_FIELDS) - 13) // 3
    return state_labels([str(i + 1) for i in range(n)], trailing=())

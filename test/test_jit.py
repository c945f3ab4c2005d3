"""The compiled kernels (numba) and the same source run as plain Python (``WBC_JIT=0``) agree.

``python test/test_jit.py OUT.npz`` runs :func:`closed_loop_commands` and saves them; the test
runs it in two children, compiled and with ``WBC_JIT=0``, and compares their runs.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

#: Each case: (law, config changes, moving goal), covering every branch of the laws' kernels.
CASES = {
    "nonlinear": ("nonlinear", {}, False),
    "nonlinear_spatial_log": ("nonlinear", {"error_log": "spatial"}, False),
    "nonlinear_fixed_gain": ("nonlinear", {"kp_adaptive": False}, False),
    "nonlinear_tracking": ("nonlinear", {"base_mapping": "nonholonomic_jacobian"}, True),
    "linear": ("linear", {}, False),
    "linear_nonholonomic": ("linear", {"base_mapping": "nonholonomic_jacobian"}, False),
    # the QP solve's kernels (the program built and read compiled, daqp between them)
    "nonlinear_qp": ("nonlinear", {"solver": "qp"}, False),
    "linear_qp_tracking": ("linear", {"solver": "qp"}, True),
}


def closed_loop_commands(seconds: float = 3.0) -> dict[str, np.ndarray]:
    """Per case, every tick's ``u_f`` and status numbers of a closed loop from a fixed start."""
    from whole_body_control.config import load_controller_config
    from whole_body_control.control import Reference, make_controller
    from whole_body_control.model import WholeBody
    from whole_body_control.model import dual_quaternion as dq
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import Phase, run_closed_loop

    model = WholeBody.from_yaml()
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])
    x0 = model.fkm(q0 + np.array([0.3, -0.2, 0.4, 0.2, 0.1, 0.2, -0.1, 0.3]))
    v = np.array([0.03, 0.01, 0.0])

    def moving(t: float) -> Reference:
        x = dq.dual_quaternion_from_translation_rotation(dq.translation(x0) + v * t, x0[:4])
        return Reference(x, twist=dq.ad(dq.conj(x), np.array([0, 0, 0, 0, 0, *v])),
                         twist_rate=np.zeros(8))

    out = {}
    for name, (law, changes, is_moving) in CASES.items():
        cfg = load_controller_config().replace(law=law, **changes)
        goal = moving if is_moving else x0
        traj = run_closed_loop(make_controller(model, cfg), KinematicPlant(model, q0),
                               [Phase(goal, stop=None, max_time=seconds)])
        out[name] = np.column_stack((np.array(traj.u_f), traj.error_norm, traj.kp, traj.V,
                                     traj.sigma, traj.scale))
    # The compiled closed loop (batch.simulate) with a plan, a clamping joint and the
    # acceleration limit: the loop itself is a kernel too.
    from whole_body_control.sim.batch import simulate

    for law in ("nonlinear", "linear"):
        cfg = load_controller_config().replace(law=law)
        run = simulate(model, cfg, q0, x0, max_time=seconds, stop=None, trace_every=1)
        assert run.trace is not None
        out[f"batch_{law}"] = np.column_stack((run.trace["u_f"], run.trace["q"],
                                               run.trace["error_norm"]))
    return out


def test_the_suite_runs_the_compiled_kernels():
    """numba is pinned in requirements.txt: here every test exercises the compiled path."""
    from whole_body_control.jit import JIT_ENABLED
    from whole_body_control.model import dual_quaternion as dq
    from whole_body_control.model.whole_body import whole_body_state_t

    assert JIT_ENABLED
    assert hasattr(dq.mult_t, "signatures")
    assert hasattr(whole_body_state_t, "signatures")


def test_direct_planned_and_moving_references_share_the_compiled_tick():
    """A node warms its law up on a direct goal; a planned or moving reference must not make
    numba compile the tick kernel again (half a minute mid-run on a cold cache)."""
    from whole_body_control.config import load_controller_config
    from whole_body_control.control import Reference, make_controller
    from whole_body_control.control.linear import _linear_tick_plain_t
    from whole_body_control.control.nonlinear import _nonlinear_tick_plain_t
    from whole_body_control.model import WholeBody
    from whole_body_control.model import dual_quaternion as dq
    from whole_body_control.planning import ReferenceGenerator

    model = WholeBody.from_yaml()
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3])
    goal = model.fkm(q + 0.3)
    generator = ReferenceGenerator(model, load_controller_config())
    generator.set_goal(goal, 0.0)
    planned = generator.reference(q, 0.5)
    moving = Reference(goal, twist=dq.ad(dq.conj(goal), np.array([0, 0, 0, 0, 0, 0.1, 0, 0])))
    assert planned.u_ref is not None
    assert moving.moving
    for law, kernel in (("nonlinear", _nonlinear_tick_plain_t), ("linear", _linear_tick_plain_t)):
        ctrl = make_controller(model, load_controller_config().replace(law=law))
        ctrl.step(q, Reference(goal))
        before = set(kernel.signatures)
        ctrl.step(q, planned)
        ctrl.step(q, moving)
        assert set(kernel.signatures) == before, law


_CLOSEST_POINTS_AFTER_WARM_UP = """
import numpy as np
from whole_body_control.config import load_controller_config
from whole_body_control.control import warm_up
from whole_body_control.model import WholeBody
from whole_body_control.model import collision

model = WholeBody.from_yaml()
warm_up(model, load_controller_config())
kernels = (collision.robot_points_t, collision.arm_part_t, collision.segment_distance_t)
before = [set(kernel.signatures) for kernel in kernels]
rows = collision.obstacle_rows([
    {"type": "cylinder", "center": [0.3, 0.0], "radius": 0.1},
    {"type": "sphere", "center": [0.3, 0.1, 0.4], "radius": 0.05},
    {"type": "box", "center": [0.4, 0.3, 0.2], "size": [0.2, 0.2, 0.2], "yaw": 0.3},
    {"type": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]}])
assert collision.closest_points(model.rest_configuration(), model.kinematics, model.collision,
                                rows, 0.3)
print([sorted(map(str, set(kernel.signatures) - b)) for kernel, b in zip(kernels, before)])
"""


def test_the_warm_up_leaves_nothing_for_the_first_clearance_markers():
    """The controller shows the closest points to obstacles every status period; their first
    call compiled or loaded three kernels in the tick (15-40 ms against a 10 ms period).  The
    warm-up does that now: in a fresh process, after it, that call adds no signature."""
    out = subprocess.run([sys.executable, "-c", _CLOSEST_POINTS_AFTER_WARM_UP],
                         capture_output=True, text=True, timeout=600, check=True).stdout
    assert out.strip() == "[[], [], []]", out


def _blas_pinned_env(**changes: str) -> dict[str, str]:
    """The environment for a child run with OpenBLAS's kernels pinned on x86.

    The compiled kernels call LAPACK through scipy's OpenBLAS (numba binds
    ``scipy.linalg.cython_lapack``), the plain-Python ones through numpy's: two builds of
    OpenBLAS that pick their kernels for the CPU at load time.  On an AVX-512 machine they picked
    different ones, and the runs parted by 7e-11 after 200 ticks (rounding in the 6 x 6 solve,
    grown by the loop).  Both children use the same kernels (``OPENBLAS_CORETYPE``), so the test
    compares the two paths through our source, not two BLAS builds."""
    env = dict(os.environ, **changes)
    if platform.machine().lower() in ("x86_64", "amd64"):
        env["OPENBLAS_CORETYPE"] = "Haswell"
    return env


def test_compiled_and_plain_python_kernels_give_the_same_runs(tmp_path):
    runs = {}
    for name, jit in (("compiled", "1"), ("plain", "0")):
        runs[name] = tmp_path / f"{name}.npz"
        subprocess.run([sys.executable, str(Path(__file__)), str(runs[name])],
                       env=_blas_pinned_env(WBC_JIT=jit), check=True, timeout=600)
    compiled, plain = np.load(runs["compiled"]), np.load(runs["plain"])
    assert set(compiled.files) == set(plain.files) == {*CASES, "batch_nonlinear", "batch_linear"}
    for name in compiled.files:
        assert compiled[name].shape == plain[name].shape, name
        assert len(plain[name]) >= 300, name
        # Same source, same IEEE operations in the same order: equal to rounding, in practice
        # bit for bit (the largest difference seen here was 0).  The QP solve's cases to 1e-9:
        # daqp's active set amplifies the last bits in which numba's and numpy's LAPACK calls
        # may differ (3.8e-11 with the Jazzy versions, numpy 1.26 and numba 0.59).
        tol = 1e-9 if name.endswith(("_qp", "_qp_tracking")) else 1e-12
        np.testing.assert_allclose(compiled[name], plain[name], rtol=0, atol=tol, err_msg=name)
        assert np.abs(compiled[name][:, :7]).max() > 1e-3, name  # the robot did move


if __name__ == "__main__":
    from whole_body_control.jit import JIT_ENABLED

    assert JIT_ENABLED == (os.environ.get("WBC_JIT") != "0")
    np.savez(sys.argv[1], **closed_loop_commands())

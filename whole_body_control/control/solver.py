"""Damped least squares with Jacobian clamping (4.19, 4.47, 2.3).

The damping is singularity-robust (Chiaverini, 1997, the reference the thesis gives for its
damped pseudoinverse): ``lambda^2 = damping^2 (1 - (sigma / singular_region)^2)`` while the
smallest task singular value ``sigma`` is inside the singular region, and zero outside it.  A
constant damping would act, through (4.17), as extra viscous friction on the nonlinear law's twist
generator in every poorly conditioned direction: with ``lambda = 0.01`` and ``sigma = 0.04`` the
generated twist loses 6 % per tick along that direction and the last millimetres take minutes
(docs/nonholonomic_mapping.md, "damping").
"""

from __future__ import annotations

import numpy as np

__all__ = ["TASK_DIM", "clamped_damped_solve", "damped_pinv_solve"]

#: Dimension of the pose task: unit dual quaternions are a 6-dimensional manifold in R^8.
TASK_DIM = 6
# Singular values below this are exact null directions (redundancy, non-tangent rows).
_NULL = 1e-10


def damped_pinv_solve(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                      secondary: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """``(A^dagger b + (I - A^dagger A) z, sigma_min)``, the damped pseudoinverse of (4.19).

    ``z`` (``secondary``, shape (m,)) is a motion wanted in the task's null space (joint-limit
    avoidance); it changes nothing the task can see.  ``sigma_min`` is the smallest of the first
    ``min(6, m)`` singular values of ``A`` (m columns), the task's own conditioning; the further
    ones are null directions of a redundant robot.
    """
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    k = min(TASK_DIM, s.shape[0])
    sigma = float(s[k - 1]) if k else 0.0
    lam2 = 0.0
    if sigma < singular_region:
        lam2 = damping * damping * (1.0 - (sigma / singular_region) ** 2)
    inv = np.divide(s, s * s + lam2, out=np.zeros_like(s), where=s > _NULL)
    u = Vt.T @ (inv * (U.T @ b))
    if secondary is not None:
        # (I - A^dagger A) z with A^dagger A = V diag(s inv) V^T.
        u += secondary - Vt.T @ ((s * inv) * (Vt @ secondary))
    return u, sigma


def clamped_damped_solve(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                         active: np.ndarray, secondary: np.ndarray | None = None
                         ) -> tuple[np.ndarray, float]:
    """``H (A H)^dagger b`` (+ null-space ``z``) with ``H = diag(active)``.

    Blocked inputs get exactly zero, in the task and in the null-space motion.
    """
    if active.all():
        return damped_pinv_solve(A, b, damping, singular_region, secondary)
    u = np.zeros(A.shape[1])
    sigma = 0.0
    if active.any():
        z = None if secondary is None else secondary[active]
        u[active], sigma = damped_pinv_solve(A[:, active], b, damping, singular_region, z)
    return u, sigma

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

import math

import numpy as np

from whole_body_control.jit import jit

__all__ = ["TASK_DIM", "clamped_damped_solve", "clamped_damped_solve_t", "damped_pinv_solve",
           "damped_pinv_solve_t"]

#: Dimension of the pose task: unit dual quaternions are a 6-dimensional manifold in R^8.
TASK_DIM = 6
# Singular values below this are exact null directions (redundancy, non-tangent rows).
_NULL = 1e-10
# Eigenvalues of a Gram matrix below this fraction of the largest are rounding noise.
_GRAM_EPS = 1e-13


@jit
def damped_pinv_solve_t(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                        secondary: np.ndarray, use_secondary: bool) -> tuple[np.ndarray, float]:
    """:func:`damped_pinv_solve` as a compiled kernel (``secondary`` is read only with
    ``use_secondary``); LAPACK's symmetric eigen-solver and LU solve, as numpy's."""
    k, m = A.shape
    rows = k <= m
    G = A @ A.T if rows else A.T @ A
    w = np.linalg.eigvalsh(G)  # ascending
    nw = w.shape[0]
    n_task = min(TASK_DIM, nw)
    w_task = w[nw - n_task] if n_task else 0.0
    sigma = math.sqrt(w_task) if w_task > 0.0 else 0.0
    lam2 = 0.0
    if sigma < singular_region:
        lam2 = damping * damping * (1.0 - (sigma / singular_region) ** 2)
    null = max(_NULL * _NULL, _GRAM_EPS * w[nw - 1]) if nw else 0.0
    if rows and nw and w[0] > null:
        # Full row rank: the regularised normal equations, no null directions to drop.
        if lam2 > 0.0:
            G = G + lam2 * np.eye(k)
        u = A.T @ np.linalg.solve(G, b)
        if use_secondary:
            u += secondary - A.T @ np.linalg.solve(G, A @ secondary)
        return u, sigma
    wv, V = np.linalg.eigh(G)
    inv = np.zeros_like(wv)
    for i in range(wv.shape[0]):
        if wv[i] > null:
            inv[i] = 1.0 / (wv[i] + lam2)
    if rows:
        # u = A^T V diag(1 / (s^2 + lam2)) V^T b over the non-null directions
        u = A.T @ (V @ (inv * (V.T @ b)))
        if use_secondary:
            u += secondary - A.T @ (V @ (inv * (V.T @ (A @ secondary))))
    else:
        u = V @ (inv * (V.T @ (A.T @ b)))
        if use_secondary:
            u += secondary - V @ ((wv * inv) * (V.T @ secondary))
    return u, sigma


def damped_pinv_solve(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                      secondary: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """``(A^dagger b + (I - A^dagger A) z, sigma_min)``, the damped pseudoinverse of (4.19).

    ``A`` (k, m), ``b`` (k,).  ``z`` (``secondary``, shape (m,)) is a motion wanted in the task's
    null space (joint-limit avoidance); it changes nothing the task can see.  ``sigma_min`` is the
    smallest of the first ``min(6, k, m)`` singular values of ``A``, the task's own conditioning;
    further ones are null directions of a redundant robot.

    Computed on the smaller Gram matrix (``A A^T`` for the 6-row tasks the laws build, see
    :func:`~whole_body_control.model.dual_quaternion.tangent_factor`): its eigenvalues give the
    singular values and, when none is null, ``u = A^T (A A^T + lambda^2 I)^-1 b`` is one 6 x 6
    solve.  That is a third of an SVD's time.  Squaring loses half the digits of the smallest
    singular values, so directions with ``sigma < ~3e-7 sigma_max`` count as null (exact rank loss,
    handled by an eigen-decomposition); inside the singular region (``sigma < 0.02`` by default)
    the damping keeps the solution bounded anyway.
    """
    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    z = np.zeros(A.shape[1]) if secondary is None else np.ascontiguousarray(secondary, float)
    u, sigma = damped_pinv_solve_t(A, b, float(damping), float(singular_region), z,
                                   secondary is not None)
    return u, float(sigma)


@jit
def clamped_damped_solve_t(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                           active: np.ndarray, secondary: np.ndarray, use_secondary: bool
                           ) -> tuple[np.ndarray, float]:
    """:func:`clamped_damped_solve` as a compiled kernel (``active``: bool (m,))."""
    m = A.shape[1]
    n_active = 0
    for j in range(m):
        if active[j]:
            n_active += 1
    if n_active == m:
        return damped_pinv_solve_t(A, b, damping, singular_region, secondary, use_secondary)
    u = np.zeros(m)
    if n_active == 0:
        return u, 0.0
    cols = np.empty(n_active, dtype=np.int64)
    i = 0
    for j in range(m):
        if active[j]:
            cols[i] = j
            i += 1
    Aa = np.empty((A.shape[0], n_active))
    za = np.empty(n_active)
    for i in range(n_active):
        Aa[:, i] = A[:, cols[i]]
        za[i] = secondary[cols[i]]
    ua, sigma = damped_pinv_solve_t(Aa, b, damping, singular_region, za, use_secondary)
    for i in range(n_active):
        u[cols[i]] = ua[i]
    return u, sigma


def clamped_damped_solve(A: np.ndarray, b: np.ndarray, damping: float, singular_region: float,
                         active: np.ndarray, secondary: np.ndarray | None = None
                         ) -> tuple[np.ndarray, float]:
    """``H (A H)^dagger b`` (+ null-space ``z``) with ``H = diag(active)``.

    Blocked inputs get exactly zero, in the task and in the null-space motion.
    """
    A = np.ascontiguousarray(A, dtype=float)
    z = np.zeros(A.shape[1]) if secondary is None else np.ascontiguousarray(secondary, float)
    u, sigma = clamped_damped_solve_t(A, np.ascontiguousarray(b, dtype=float), float(damping),
                                      float(singular_region), np.asarray(active, dtype=bool), z,
                                      secondary is not None)
    return u, float(sigma)

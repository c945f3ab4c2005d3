"""Dual-quaternion algebra on plain numpy arrays (thesis eqs. 3.1-3.16).

A dual quaternion ``x = P(x) + eps D(x)`` is stored as its ``vec8`` (3.14): an array of shape (8,)
``[p1, pi, pj, pk, d1, di, dj, dk]``, quaternions scalar-first.  A quaternion is an array of shape
(4,).  A unit dual quaternion ``x = r + eps 1/2 p r`` (3.7) is a pose: ``r`` the rotation, ``p``
the translation in the frame ``x`` is expressed in (metres).

Unit dual quaternions double-cover the poses: ``x`` and ``-x`` are the same pose.  Every function
that compares poses (:func:`pose_error`, :func:`error_norm`) takes the short way by choosing the
sign whose real part is non-negative, so a tracker that sends either sign changes nothing.

The functions never import rclpy and trust the shapes of their arguments: validate at the boundary
with :func:`check_dual_quaternion` / :func:`check_unit_dual_quaternion`.

The ``*_t`` functions are the kernels: plain floats in, 8-tuples out (pass tuples, not lists),
compiled by :func:`whole_body_control.jit.jit` where numba is installed; the array functions wrap
them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from whole_body_control.jit import jit

__all__ = [
    "C8",
    "IDENTITY",
    "IDENTITY_T",
    "DualQuaternionError",
    "ad",
    "ad_t",
    "check_dual_quaternion",
    "check_unit_dual_quaternion",
    "conj",
    "conj_t",
    "cross",
    "cross_t",
    "dot",
    "dq_exp",
    "dq_exp_body",
    "dq_log",
    "dq_log_body",
    "dq_log_body_t",
    "dq_log_t",
    "dual_quaternion_from_pose",
    "dual_quaternion_from_translation_rotation",
    "error_norm",
    "error_norm_t",
    "from_translation_rotation_t",
    "haminus4",
    "haminus8",
    "hamiplus4",
    "hamiplus8",
    "inverse_vec8",
    "is_unit",
    "log_scale_t",
    "mult",
    "mult_t",
    "norm",
    "normalize",
    "pose_error",
    "pose_from_dual_quaternion",
    "qconj",
    "qmult",
    "rotation",
    "rotation_matrix",
    "rotation_matrix_t",
    "rotation_quaternion",
    "same_pose",
    "shortest",
    "shortest_t",
    "tangent_apply_t",
    "tangent_coordinates_t",
    "tangent_factor",
    "translation",
    "translation_t",
    "twist_adjoint",
    "twist_adjoint_apply_t",
    "vec8",
]

#: ``C8 = diag(1, -1, -1, -1, 1, -1, -1, -1)``: ``vec8(x*) = C8 vec8(x)`` (used in 4.46).
C8 = np.diag([1.0, -1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0])
C8.setflags(write=False)


def _floats(x: np.ndarray) -> tuple[float, ...]:
    """An array as a tuple of Python floats: what the ``*_t`` kernels take (fast in plain Python,
    one compiled signature under numba)."""
    return tuple(x.tolist())


_EYE6 = np.eye(6)
_EYE6.setflags(write=False)


#: The identity pose ``1``.
IDENTITY = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
IDENTITY.setflags(write=False)
#: The identity as a tuple, for the plain-float kernels.
IDENTITY_T = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

# Below this rotation angle (rad) the exp/log series replace sin(a)/a, which loses precision.
_SMALL_ANGLE = 1e-6


class DualQuaternionError(ValueError):
    """An array is not a (unit) dual quaternion."""


# --------------------------------------------------------------------------- quaternions (3.1-3.3)
def qmult(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of two quaternions, shapes (4,) -> (4,): the primary part of
    :func:`mult_t` (3.5) with zero dual parts."""
    a1, a2, a3, a4 = a.tolist()
    b1, b2, b3, b4 = b.tolist()
    return np.array(mult_t((a1, a2, a3, a4, 0.0, 0.0, 0.0, 0.0),
                           (b1, b2, b3, b4, 0.0, 0.0, 0.0, 0.0))[:4])


def qconj(q: np.ndarray) -> np.ndarray:
    """Quaternion conjugate, shape (4,): the primary part of :func:`conj_t`."""
    q1, q2, q3, q4 = q.tolist()
    return np.array(conj_t((q1, q2, q3, q4, 0.0, 0.0, 0.0, 0.0))[:4])


def rotation_quaternion(angle: float, axis: np.ndarray) -> np.ndarray:
    """``cos(angle/2) + n sin(angle/2)`` (3.3) for a rotation of ``angle`` rad about ``axis``.

    ``axis`` (3,) is normalised here; a zero axis raises :class:`DualQuaternionError`.
    """
    axis = np.asarray(axis, dtype=float)
    n = float(np.linalg.norm(axis))
    if not n > 0.0:
        raise DualQuaternionError("rotation axis must be non-zero")
    s = math.sin(0.5 * angle) / n
    return np.array([math.cos(0.5 * angle), axis[0] * s, axis[1] * s, axis[2] * s])


# ----------------------------------------------------------------------- dual quaternions
# (3.4-3.8)
@jit
def mult_t(a: Sequence[float], b: Sequence[float]) -> tuple[float, ...]:
    """Dual-quaternion product on plain floats: 8 in, 8 out (the kernel of :func:`mult`).

    Hot paths (the control step) chain these on tuples: one numpy array per product would cost
    more than the arithmetic.
    """
    a1, a2, a3, a4, a5, a6, a7, a8 = a
    b1, b2, b3, b4, b5, b6, b7, b8 = b
    return (
        a1 * b1 - a2 * b2 - a3 * b3 - a4 * b4,
        a1 * b2 + a2 * b1 + a3 * b4 - a4 * b3,
        a1 * b3 - a2 * b4 + a3 * b1 + a4 * b2,
        a1 * b4 + a2 * b3 - a3 * b2 + a4 * b1,
        a1 * b5 - a2 * b6 - a3 * b7 - a4 * b8 + a5 * b1 - a6 * b2 - a7 * b3 - a8 * b4,
        a1 * b6 + a2 * b5 + a3 * b8 - a4 * b7 + a5 * b2 + a6 * b1 + a7 * b4 - a8 * b3,
        a1 * b7 - a2 * b8 + a3 * b5 + a4 * b6 + a5 * b3 - a6 * b4 + a7 * b1 + a8 * b2,
        a1 * b8 + a2 * b7 - a3 * b6 + a4 * b5 + a5 * b4 + a6 * b3 - a7 * b2 + a8 * b1,
    )


@jit
def conj_t(x: Sequence[float]) -> tuple[float, ...]:
    """:func:`conj` on plain floats."""
    return (x[0], -x[1], -x[2], -x[3], x[4], -x[5], -x[6], -x[7])


@jit
def ad_t(x: Sequence[float], y: Sequence[float]) -> tuple[float, ...]:
    """:func:`ad` on plain floats."""
    return mult_t(mult_t(x, y), conj_t(x))


@jit
def shortest_t(x: Sequence[float]) -> tuple[float, ...]:
    """:func:`shortest` on plain floats."""
    x0, x1, x2, x3, x4, x5, x6, x7 = x
    if x0 < 0.0:
        return (-x0, -x1, -x2, -x3, -x4, -x5, -x6, -x7)
    return (x0, x1, x2, x3, x4, x5, x6, x7)


@jit
def translation_t(x: Sequence[float]) -> tuple[float, float, float]:
    """:func:`translation` on plain floats: ``p = 2 D(x) P(x)*``."""
    a1, a2, a3, a4, b1, b2, b3, b4 = x
    return (2.0 * (-b1 * a2 + b2 * a1 - b3 * a4 + b4 * a3),
            2.0 * (-b1 * a3 + b2 * a4 + b3 * a1 - b4 * a2),
            2.0 * (-b1 * a4 - b2 * a3 + b3 * a2 + b4 * a1))


@jit
def rotation_matrix_t(x: Sequence[float]) -> tuple[float, ...]:
    """The rotation matrix of ``P(x)`` (unit), row by row: ``(R00, R01, R02, R10, ..., R22)``."""
    r0, r1, r2, r3 = x[0], x[1], x[2], x[3]
    return (1.0 - 2.0 * (r2 * r2 + r3 * r3), 2.0 * (r1 * r2 - r0 * r3), 2.0 * (r1 * r3 + r0 * r2),
            2.0 * (r1 * r2 + r0 * r3), 1.0 - 2.0 * (r1 * r1 + r3 * r3), 2.0 * (r2 * r3 - r0 * r1),
            2.0 * (r1 * r3 - r0 * r2), 2.0 * (r2 * r3 + r0 * r1), 1.0 - 2.0 * (r1 * r1 + r2 * r2))


def mult(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dual-quaternion product ``a b``, shapes (8,) -> (8,)."""
    return np.array(mult_t(_floats(a), _floats(b)))


def conj(x: np.ndarray) -> np.ndarray:
    """Conjugate ``x* = P(x)* + eps D(x)*`` (3.6), shape (8,)."""
    return np.array(conj_t(_floats(x)))


def norm(x: np.ndarray) -> np.ndarray:
    """Dual-number norm ``sqrt(x x*)`` (3.6), returned as a dual quaternion ``[n, 0, 0, 0, m, 0,
    0, 0]``.

    For a unit dual quaternion this is :data:`IDENTITY`.  Zero primary part raises.
    """
    p2 = float(x[0] ** 2 + x[1] ** 2 + x[2] ** 2 + x[3] ** 2)
    if not p2 > 0.0:
        raise DualQuaternionError(
            "the norm of a dual quaternion with zero primary part is undefined")
    n = math.sqrt(p2)
    pd = float(x[0] * x[4] + x[1] * x[5] + x[2] * x[6] + x[3] * x[7])
    return np.array([n, 0.0, 0.0, 0.0, pd / n, 0.0, 0.0, 0.0])


def normalize(x: np.ndarray) -> np.ndarray:
    """``x / ||x||``: the nearest unit dual quaternion in the algebra's sense, shape (8,).

    The primary part is scaled to unit length and the dual part made orthogonal to it, so the
    result satisfies ``x x* = 1`` exactly up to rounding.
    """
    p = x[:4]
    p2 = float(p @ p)
    if not p2 > 0.0:
        raise DualQuaternionError("cannot normalise a dual quaternion with zero primary part")
    inv_n = 1.0 / math.sqrt(p2)
    pd = float(p @ x[4:])
    out = np.empty(8)
    out[:4] = p * inv_n
    out[4:] = x[4:] * inv_n - p * (pd * inv_n**3)
    return out


def is_unit(x: np.ndarray, tol: float = 1e-9) -> bool:
    """True when ``x x* = 1`` to within ``tol``."""
    p = x[:4]
    return abs(float(p @ p) - 1.0) <= tol and abs(float(p @ x[4:])) <= tol


def shortest(x: np.ndarray) -> np.ndarray:
    """The representative of the pose ``x`` whose real part is non-negative (double cover)."""
    return np.array(shortest_t(_floats(x)))


def translation(x: np.ndarray) -> np.ndarray:
    """Translation ``p = 2 D(x) P(x)*`` of a unit dual quaternion, as a 3-vector (metres)."""
    return np.array(translation_t(_floats(x)))


def rotation(x: np.ndarray) -> np.ndarray:
    """Rotation ``P(x)`` of a unit dual quaternion, shape (4,)."""
    return np.array(x[:4])


def rotation_matrix(x: np.ndarray) -> np.ndarray:
    """The rotation matrix (3, 3) of ``P(x)``: ``R v`` is the vector ``v`` turned by ``x``."""
    return np.array(rotation_matrix_t(_floats(x[:4]))).reshape(3, 3)


def dual_quaternion_from_translation_rotation(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    """``x = r + eps 1/2 p r`` (3.7) from translation ``p`` (3,) and unit quaternion ``r`` (4,)."""
    px, py, pz = (float(v) for v in p)
    w, x, y, z = (float(v) for v in r)
    return np.array(from_translation_rotation_t(px, py, pz, w, x, y, z))


@jit
def from_translation_rotation_t(px: float, py: float, pz: float, w: float, x: float, y: float,
                                z: float) -> tuple[float, ...]:
    """:func:`dual_quaternion_from_translation_rotation` on plain floats."""
    # 1/2 (i px + j py + k pz)(w + i x + j y + k z)
    return (w, x, y, z,
            0.5 * (-px * x - py * y - pz * z),
            0.5 * (px * w + py * z - pz * y),
            0.5 * (-px * z + py * w + pz * x),
            0.5 * (px * y - py * x + pz * w))


def dual_quaternion_from_pose(
    position: np.ndarray, orientation: np.ndarray, *, tol: float = 1e-6
) -> np.ndarray:
    """Unit dual quaternion of a pose given as ``position`` (3,) and ``orientation`` (4, w x y z).

    The orientation is normalised when its norm is within ``tol`` of one, otherwise
    :class:`DualQuaternionError` is raised (a zero or garbage quaternion is a bad message, not a
    rotation).  Non-finite input raises as well.
    """
    # Plain floats: this runs on every pose message at up to 1 kHz.
    try:
        p = [float(v) for v in position]
        r = [float(v) for v in orientation]
    except (TypeError, ValueError):
        p = r = []
    if len(p) != 3 or len(r) != 4:
        raise DualQuaternionError(
            f"expected position (3,) and orientation (4,), got {np.shape(position)} and "
            f"{np.shape(orientation)}"
        )
    if not all(math.isfinite(v) for v in (*p, *r)):
        raise DualQuaternionError("pose has non-finite values")
    w, x, y, z = r
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if abs(n - 1.0) > tol:
        raise DualQuaternionError(
            f"orientation quaternion norm {n:.6g} is not within {tol:g} of 1")
    px, py, pz = p
    return np.array(from_translation_rotation_t(px, py, pz, w / n, x / n, y / n, z / n))


def pose_from_dual_quaternion(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(position (3,), orientation (4, w x y z))`` of a unit dual quaternion, shortest sign."""
    x = shortest(x)
    return translation(x), rotation(x)


# ----------------------------------------------------------------------------- operators
# (3.9-3.16)
def vec8(x: np.ndarray) -> np.ndarray:
    """``vec8 x`` (3.14).  Dual quaternions are stored as their vec8, so this is a copy."""
    return np.array(x, dtype=float)


def inverse_vec8(v: np.ndarray) -> np.ndarray:
    """The inverse mapping of :func:`vec8` (3.15), checking the shape."""
    return check_dual_quaternion(v, "vec8")


def hamiplus4(h: np.ndarray) -> np.ndarray:
    """``H+_4(h)`` (3.16): ``vec4(h q) = H+_4(h) vec4(q)``, shape (4, 4)."""
    h1, h2, h3, h4 = h.tolist()
    return np.array([[h1, -h2, -h3, -h4], [h2, h1, -h4, h3], [h3, h4, h1, -h2], [h4, -h3, h2, h1]])


def haminus4(h: np.ndarray) -> np.ndarray:
    """``H-_4(h)`` (3.16): ``vec4(q h) = H-_4(h) vec4(q)``, shape (4, 4)."""
    h1, h2, h3, h4 = h.tolist()
    return np.array([[h1, -h2, -h3, -h4], [h2, h1, h4, -h3], [h3, -h4, h1, h2], [h4, h3, -h2, h1]])


def _hamilton8(x: np.ndarray, h4) -> np.ndarray:
    out = np.zeros((8, 8))
    p = h4(x[:4])
    out[:4, :4] = p
    out[4:, 4:] = p
    out[4:, :4] = h4(x[4:])
    return out


def hamiplus8(x: np.ndarray) -> np.ndarray:
    """``H+(x)`` (3.16): ``vec8(x y) = H+(x) vec8(y)``, shape (8, 8)."""
    return _hamilton8(x, hamiplus4)


def haminus8(x: np.ndarray) -> np.ndarray:
    """``H-(x)`` (3.16): ``vec8(y x) = H-(x) vec8(y)``, shape (8, 8)."""
    return _hamilton8(x, haminus4)


def ad(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Adjoint ``Ad(x) y = x y x*``: ``y`` (a twist or a pose) expressed through ``x``."""
    return np.array(ad_t(_floats(x), _floats(y)))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of pure (dual) quaternions ``(a b - b a) / 2`` (3.10, 4.12)."""
    return np.array(cross_t(_floats(a), _floats(b)))


@jit
def cross_t(a: Sequence[float], b: Sequence[float]) -> tuple[float, ...]:
    """:func:`cross` on plain floats."""
    ab0, ab1, ab2, ab3, ab4, ab5, ab6, ab7 = mult_t(a, b)
    ba0, ba1, ba2, ba3, ba4, ba5, ba6, ba7 = mult_t(b, a)
    return (0.5 * (ab0 - ba0), 0.5 * (ab1 - ba1), 0.5 * (ab2 - ba2), 0.5 * (ab3 - ba3),
            0.5 * (ab4 - ba4), 0.5 * (ab5 - ba5), 0.5 * (ab6 - ba6), 0.5 * (ab7 - ba7))


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product of pure (dual) quaternions ``-(a b + b a) / 2`` (3.11).

    For pure quaternions the result is real: ``[a.b, 0, 0, 0, ...]``.  For pure dual quaternions
    it is a dual number ``<P a, P b> + eps (<P a, D b> + <D a, P b>)``.
    """
    return -0.5 * (mult(a, b) + mult(b, a))


# ------------------------------------------------------------------------------ log / exp (3.13)
def dq_log(x: np.ndarray) -> np.ndarray:
    """``log x = theta n / 2 + eps p / 2`` (3.13) of a unit dual quaternion (a pure one).

    The rotation angle ``theta`` is taken in ``[0, pi]``: ``x`` is first replaced by its shortest
    representative, so ``log(-x) = log(x)`` and a 350 degree rotation gives 10 degrees.  Finite
    and exact at the identity (no 0/0).
    """
    return np.array(dq_log_t(_floats(x)))


@jit
def log_scale_t(a1: float, a2: float, a3: float, a4: float) -> float:
    """``k`` with ``P(log x) = k (a2 i + a3 j + a4 k)`` for ``P(x) = a1 + a2 i + a3 j + a4 k``,
    ``a1 >= 0`` (3.13): ``theta/2 n = half_angle v / s`` with ``s = |v|``, finite at ``s = 0``.
    """
    s = math.sqrt(a2 * a2 + a3 * a3 + a4 * a4)
    # half_angle = atan2(s, a1) is in [0, pi/2] since a1 >= 0; half_angle / s -> 1 near identity.
    return math.atan2(s, a1) / s if s > _SMALL_ANGLE else 1.0 + s * s / 6.0


@jit
def dq_log_t(x: Sequence[float]) -> tuple[float, ...]:
    """:func:`dq_log` on plain floats."""
    y = shortest_t(x)
    a1, a2, a3, a4 = y[0], y[1], y[2], y[3]
    k = log_scale_t(a1, a2, a3, a4)
    px, py, pz = translation_t(y)
    return (0.0, k * a2, k * a3, k * a4, 0.0, 0.5 * px, 0.5 * py, 0.5 * pz)


def dq_exp(y: np.ndarray) -> np.ndarray:
    """Inverse of :func:`dq_log`: ``exp(theta n / 2 + eps p / 2) = r + eps 1/2 p r``.

    ``y`` must be a pure dual quaternion (real parts are ignored).  Finite at ``y = 0``.
    """
    phi = math.sqrt(float(y[1] ** 2 + y[2] ** 2 + y[3] ** 2))
    sinc = math.sin(phi) / phi if phi > _SMALL_ANGLE else 1.0 - phi * phi / 6.0
    r = np.array([math.cos(phi), sinc * y[1], sinc * y[2], sinc * y[3]])
    out = np.empty(8)
    out[:4] = r
    out[4:] = qmult(np.array([0.0, y[5], y[6], y[7]]), r)
    return out


def dq_log_body(x: np.ndarray) -> np.ndarray:
    """Body-frame logarithm ``theta n / 2 + eps p^b / 2`` of ``x = r + eps 1/2 r p^b`` (3.8).

    The same rotation part as :func:`dq_log`; the translation is the one of (3.8), expressed in
    the frame of ``x`` itself: ``p^b = 2 P(x)* D(x)``.  For the error ``x~`` of (4.8), whose body
    twist drives the closed loop (4.11), this is the log whose gradient points at the goal.
    """
    return np.array(dq_log_body_t(_floats(x)))


@jit
def dq_log_body_t(x: Sequence[float]) -> tuple[float, ...]:
    """:func:`dq_log_body` on plain floats."""
    a1, a2, a3, a4, b1, b2, b3, b4 = shortest_t(x)
    k = log_scale_t(a1, a2, a3, a4)
    # p^b / 2 = P(x)* D(x), imaginary part
    return (0.0, k * a2, k * a3, k * a4, 0.0,
            a1 * b2 - a2 * b1 - a3 * b4 + a4 * b3,
            a1 * b3 + a2 * b4 - a3 * b1 - a4 * b2,
            a1 * b4 - a2 * b3 + a3 * b2 - a4 * b1)


def dq_exp_body(y: np.ndarray) -> np.ndarray:
    """Inverse of :func:`dq_log_body`: ``r + eps r (p^b / 2)``."""
    r = dq_exp(np.array([0.0, y[1], y[2], y[3], 0.0, 0.0, 0.0, 0.0]))[:4]
    out = np.empty(8)
    out[:4] = r
    out[4:] = qmult(r, np.array([0.0, y[5], y[6], y[7]]))
    return out


def twist_motion(xi: np.ndarray, dt: float) -> np.ndarray:
    """The displacement ``x(0)* x(dt)`` (8,) of a frame moving with constant body twist ``xi``.

    ``xi = w + eps v`` (pure, 8,) with ``dx/dt = 1/2 x xi`` (3.12): a screw motion, the rotation
    ``exp(w dt / 2)`` and the translation ``int_0^dt R(s) v ds`` in the start frame (the closed
    form of that integral, exact for any ``dt``, also near ``|w| = 0``).
    """
    w = np.array([xi[1], xi[2], xi[3]], dtype=float)
    v = np.array([xi[5], xi[6], xi[7]], dtype=float)
    wn = float(np.linalg.norm(w))
    theta = wn * dt
    if wn * dt > _SMALL_ANGLE:
        k = w / wn
        p = (dt * v + (1.0 - math.cos(theta)) / wn * np.cross(k, v)
             + (dt - math.sin(theta) / wn) * np.cross(k, np.cross(k, v)))
        r = np.concatenate(([math.cos(0.5 * theta)], math.sin(0.5 * theta) * k))
    else:
        p = dt * v + 0.5 * dt * dt * np.cross(w, v)
        r = np.concatenate(([1.0], 0.5 * dt * w))
        r /= np.linalg.norm(r)
    return dual_quaternion_from_translation_rotation(p, r)


def body_twist_from_velocity(x: np.ndarray, linear: np.ndarray,
                             angular: np.ndarray) -> np.ndarray:
    """Body twist ``xi = 2 x* x_dot`` (8,) of a frame ``x`` whose origin moves at ``linear``
    (3,, m/s) while it turns at ``angular`` (3,, rad/s), both in the world frame (how
    geometry_msgs/TwistStamped states a velocity in its header's frame).

    ``x = r + eps 1/2 p r`` gives ``x_dot = r_dot + eps 1/2 (p_dot r + p r_dot)`` with
    ``r_dot = 1/2 w r``.
    """
    r = np.asarray(x[:4], dtype=float)
    p = translation(x)
    w = np.concatenate(([0.0], np.asarray(angular, dtype=float)))
    r_dot = 0.5 * qmult(w, r)
    x_dot = np.concatenate((r_dot, 0.5 * (qmult(np.concatenate(([0.0], linear)), r)
                                          + qmult(np.concatenate(([0.0], p)), r_dot))))
    return 2.0 * mult(conj(x), x_dot)


def velocity_from_body_twist(x: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`body_twist_from_velocity`: the world-frame ``(linear, angular)``
    velocity (3,, 3,) of the origin of ``x`` moving with body twist ``xi`` (8,)."""
    x_dot = 0.5 * mult(x, xi)
    r, d = np.asarray(x[:4], dtype=float), np.asarray(x[4:], dtype=float)
    r_dot, d_dot = x_dot[:4], x_dot[4:]
    r_c, r_dot_c = qconj(r), qconj(r_dot)
    angular = 2.0 * qmult(r_dot, r_c)
    linear = 2.0 * (qmult(d_dot, r_c) + qmult(d, r_dot_c))  # p = 2 d r*
    return linear[1:], angular[1:]


# -------------------------------------------------------------------------------- pose errors
# (4.8)
def pose_error(x: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """Right error ``x~ = x_ref* x`` (4.8), shortest representative (``x~ -> 1`` as ``x ->
    x_ref``)."""
    return shortest(mult(conj(x_ref), x))


def same_pose(a: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> bool:
    """Whether ``a`` and ``b`` are the same pose (either sign): ``||vec8(1 - b* a)|| <= tol``.

    The controller counts a goal as new when it is not the same pose as the last one.
    """
    return error_norm(pose_error(a, b)) <= tol


def error_norm(x_err: np.ndarray) -> float:
    """``||vec8(1 - x~)||`` of an error, taken on the short side (:func:`pose_error`)."""
    return error_norm_t(_floats(x_err))


@jit
def error_norm_t(x_err: Sequence[float]) -> float:
    """:func:`error_norm` on plain floats (``|e0|``: the short side, as :func:`shortest_t`)."""
    e0, e1, e2, e3, e4, e5, e6, e7 = x_err
    return math.sqrt((1.0 - abs(e0)) ** 2 + e1 * e1 + e2 * e2 + e3 * e3 + e4 * e4 + e5 * e5
                     + e6 * e6 + e7 * e7)


# ----------------------------------------------------------------------- tangent coordinates
# A pose task ``A q_dot = b`` on unit dual quaternions lives in the 6-dimensional tangent space
# ``T_y = {xi y : xi pure}`` of R^8 (vec8).  With ``W = H-(y) P`` (8, 6), P picking the pure
# part, the Euclidean Gram matrix factors in closed form as ``W^T W = R^T R``,
#     R = [[I + a h h^T, 0], [-[h]x, I]],   h = p(y) / 2,   a = 1 / (sqrt(1 + |h|^2) + 1),
# so ``E = W R^-1`` is an orthonormal basis of T_y.  Solving in E's coordinates
# (``E^T A q_dot = E^T b``, 6 rows) gives the same least-squares and damped solutions and the
# same singular values as the 8-row system, at less than half the cost.
def tangent_factor(y: Sequence[float], scale: float = 1.0) -> np.ndarray:
    """``R`` (6, 6) with ``H-(y) P = E R``, ``E`` orthonormal, for a unit dual quaternion ``y``
    (times ``scale``, which the control laws fold in).

    A twist ``xi = [w; m]`` (6,) moves ``y`` by ``vec8(xi y) = W xi = E (R xi)``, so ``R xi`` are
    its coordinates in the orthonormal basis ``E``.
    """
    return tangent_apply_t(tuple(y), scale, _EYE6)


@jit
def tangent_apply_t(y: Sequence[float], scale: float, X: np.ndarray) -> np.ndarray:
    """``tangent_factor(y, scale) @ X`` for twists ``X`` (6, m), without forming ``R``.

    ``R = scale [[I + a h h^T, 0], [-[h]x, I]]``: the rows of ``X`` are combined directly.
    """
    px, py, pz = translation_t(y)
    hx, hy, hz = 0.5 * px, 0.5 * py, 0.5 * pz
    a = scale / (math.sqrt(1.0 + hx * hx + hy * hy + hz * hz) + 1.0)
    ax, ay, az = a * hx, a * hy, a * hz
    sx, sy, sz = scale * hx, scale * hy, scale * hz
    m = X.shape[1]
    out = np.empty((6, m))
    for k in range(m):
        w0, w1, w2, m0, m1, m2 = X[0, k], X[1, k], X[2, k], X[3, k], X[4, k], X[5, k]
        hw = hx * w0 + hy * w1 + hz * w2
        out[0, k] = scale * w0 + ax * hw
        out[1, k] = scale * w1 + ay * hw
        out[2, k] = scale * w2 + az * hw
        out[3, k] = sz * w1 - sy * w2 + scale * m0
        out[4, k] = sx * w2 - sz * w0 + scale * m1
        out[5, k] = sy * w0 - sx * w1 + scale * m2
    return out


@jit
def tangent_coordinates_t(y: Sequence[float], v: Sequence[float],
                          scale: float = 1.0) -> tuple[float, ...]:
    """``E^T v`` (6,) for ``v`` (8,) and the basis ``E`` of :func:`tangent_factor` (times
    ``scale``).

    ``E^T v = R^-T W^T v``, with ``W^T v = [Im(P(v) r* + D(v) d*); Im(D(v) r*)]`` for
    ``y = r + eps d``.
    """
    r0, r1, r2, r3, d0, d1, d2, d3 = y
    p0, p1, p2, p3, q0, q1, q2, q3 = v
    # Im(u a*) for quaternions u, a
    y1 = (-p0 * r1 + p1 * r0 - p2 * r3 + p3 * r2 - q0 * d1 + q1 * d0 - q2 * d3 + q3 * d2,
          -p0 * r2 + p1 * r3 + p2 * r0 - p3 * r1 - q0 * d2 + q1 * d3 + q2 * d0 - q3 * d1,
          -p0 * r3 - p1 * r2 + p2 * r1 + p3 * r0 - q0 * d3 - q1 * d2 + q2 * d1 + q3 * d0)
    y2 = (-q0 * r1 + q1 * r0 - q2 * r3 + q3 * r2,
          -q0 * r2 + q1 * r3 + q2 * r0 - q3 * r1,
          -q0 * r3 - q1 * r2 + q2 * r1 + q3 * r0)
    px, py, pz = translation_t(y)
    hx, hy, hz = 0.5 * px, 0.5 * py, 0.5 * pz
    sq = math.sqrt(1.0 + hx * hx + hy * hy + hz * hz)
    beta = -1.0 / (sq * (sq + 1.0))  # S^-1 = I + beta h h^T
    # top = S^-1 (y1 - h x y2)
    t0 = y1[0] - (hy * y2[2] - hz * y2[1])
    t1 = y1[1] - (hz * y2[0] - hx * y2[2])
    t2 = y1[2] - (hx * y2[1] - hy * y2[0])
    k = beta * (hx * t0 + hy * t1 + hz * t2)
    return (scale * (t0 + k * hx), scale * (t1 + k * hy), scale * (t2 + k * hz),
            scale * y2[0], scale * y2[1], scale * y2[2])


def twist_adjoint(x: Sequence[float]) -> np.ndarray:
    """``Ad(x)`` on twists ``[w; m]`` (6, 6): ``[[R, 0], [[p]x R, R]]``, ``x = r + eps 1/2 p r``.

    ``twist_adjoint(x) @ xi`` is the pure part of ``x xi x*`` (a line or twist moved by ``x``).
    """
    return twist_adjoint_apply_t(tuple(x), _EYE6)


@jit
def twist_adjoint_apply_t(x: Sequence[float], X: np.ndarray) -> np.ndarray:
    """``twist_adjoint(x) @ X`` for twists ``X`` (6, m): each column rotated, and its moment
    shifted by ``p x (R w)``."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = rotation_matrix_t(x)
    px, py, pz = translation_t(x)
    m = X.shape[1]
    out = np.empty((6, m))
    for k in range(m):
        w0, w1, w2, m0, m1, m2 = X[0, k], X[1, k], X[2, k], X[3, k], X[4, k], X[5, k]
        v0 = R00 * w0 + R01 * w1 + R02 * w2
        v1 = R10 * w0 + R11 * w1 + R12 * w2
        v2 = R20 * w0 + R21 * w1 + R22 * w2
        out[0, k], out[1, k], out[2, k] = v0, v1, v2
        out[3, k] = py * v2 - pz * v1 + R00 * m0 + R01 * m1 + R02 * m2
        out[4, k] = pz * v0 - px * v2 + R10 * m0 + R11 * m1 + R12 * m2
        out[5, k] = px * v1 - py * v0 + R20 * m0 + R21 * m1 + R22 * m2
    return out


# ------------------------------------------------------------------------------------ validation
def check_dual_quaternion(x: object, name: str = "x") -> np.ndarray:
    """Return ``x`` as a float array of shape (8,), or raise :class:`DualQuaternionError`."""
    arr = np.asarray(x, dtype=float)
    if arr.shape != (8,):
        raise DualQuaternionError(f"{name} must have shape (8,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DualQuaternionError(f"{name} has non-finite values: {arr}")
    return arr


def check_unit_dual_quaternion(x: object, name: str = "x", tol: float = 1e-6) -> np.ndarray:
    """Like :func:`check_dual_quaternion`, and also require ``x x* = 1`` within ``tol``.

    A value within ``tol`` is returned normalised, so rounding in a message does not accumulate.
    """
    arr = check_dual_quaternion(x, name)
    if not is_unit(arr, tol):
        raise DualQuaternionError(f"{name} is not a unit dual quaternion (tolerance {tol:g})")
    return normalize(arr)

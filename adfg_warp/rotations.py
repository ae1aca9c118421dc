"""Rotation conversions on the host: quaternions ``(x, y, z, w)``, matrices, roll-pitch-yaw, the 6-D representation
and rigid transforms ``[p(3), q(4)]``; NumPy float64, vectorized over leading dimensions where noted.

Every stage that needs one on the host imports it from here (kernels have their own ``@wp.func`` versions in
``kernels/rotation.py``). The 6-D conversions also accept torch tensors (autograd), for the torch FK and the network.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def quat_to_matrix(quat, *, normalize: bool = True) -> np.ndarray:
    """Quaternions ``[..., 4]`` (x, y, z, w) → rotation matrices ``[..., 3, 3]`` (float64).

    ``normalize=False`` skips the normalization (for quaternions that are unit already, as the Warp FK kernel reads
    them; the result then matches ``wp.quat_to_matrix``)."""
    q = np.asarray(quat, dtype=np.float64)
    if normalize:
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def matrix_to_quat(matrix, *, arithmetic: str = "batch") -> np.ndarray:
    """Rotation matrices ``[..., 3, 3]`` → unit quaternions ``[..., 4]`` (x, y, z, w) with w ≥ 0 (Shepperd's method).

    Two arithmetics give the same rotation to ~1e-15 and differ only in the last bits; each call site keeps the one
    that produced its stored results (see :data:`ARITHMETICS`):

    * ``"batch"``: of the four algebraic solutions, the one with the largest pivot (synthesis' ``wrist_quat``).
    * ``"scalar"``: the trace branch when the trace is positive, else the branch of the largest diagonal entry, each
      row computed as the scalar textbook formula with ``np.linalg.norm``'s dot product (the USD converter, the
      six-axis validator, the URDF/MJCF importer); a batch and a single matrix give the same bits.
    """
    m = np.asarray(matrix, dtype=np.float64)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    q = _matrix_to_quat_scalar(m) if _arithmetic(arithmetic) == "scalar" else _matrix_to_quat_batch(m)
    return q.reshape(*shape, 4)


ARITHMETICS = ("batch", "scalar")
"""Arithmetic variants of :func:`matrix_to_quat` and :func:`rot6d_to_matrix` (same values up to the last bits)."""


def _arithmetic(name: str) -> str:
    if name not in ARITHMETICS:
        raise ValueError(f"arithmetic {name!r}: expected one of {', '.join(ARITHMETICS)}")
    return name


def _matrix_to_quat_batch(m: np.ndarray) -> np.ndarray:
    diag = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    tr = diag.sum(axis=1)
    cand = np.stack([
        np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1], 1.0 + tr], 1),
        np.stack([1.0 + 2 * diag[:, 0] - tr, m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0],
                  m[:, 2, 1] - m[:, 1, 2]], 1),
        np.stack([m[:, 0, 1] + m[:, 1, 0], 1.0 + 2 * diag[:, 1] - tr, m[:, 1, 2] + m[:, 2, 1],
                  m[:, 0, 2] - m[:, 2, 0]], 1),
        np.stack([m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1], 1.0 + 2 * diag[:, 2] - tr,
                  m[:, 1, 0] - m[:, 0, 1]], 1),
    ], axis=1)
    pivot = np.stack([tr, diag[:, 0], diag[:, 1], diag[:, 2]], axis=1).argmax(axis=1)
    q = cand[np.arange(len(m)), pivot]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.where(q[:, 3:4] < 0, -q, q)


def _matrix_to_quat_scalar(m: np.ndarray) -> np.ndarray:
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    t = m00 + m11 + m22
    by_trace = t > 0
    by_x = ~by_trace & (m00 > m11) & (m00 > m22)
    by_y = ~by_trace & ~by_x & (m11 > m22)
    by_z = ~by_trace & ~by_x & ~by_y
    q = np.empty((len(m), 4))
    r = by_trace
    s = np.sqrt(t[r] + 1.0) * 2
    q[r] = np.stack([(m[r, 2, 1] - m[r, 1, 2]) / s, (m[r, 0, 2] - m[r, 2, 0]) / s, (m[r, 1, 0] - m[r, 0, 1]) / s,
                     0.25 * s], axis=1)
    r = by_x
    s = np.sqrt(1.0 + m00[r] - m11[r] - m22[r]) * 2
    q[r] = np.stack([0.25 * s, (m[r, 0, 1] + m[r, 1, 0]) / s, (m[r, 0, 2] + m[r, 2, 0]) / s,
                     (m[r, 2, 1] - m[r, 1, 2]) / s], axis=1)
    r = by_y
    s = np.sqrt(1.0 + m11[r] - m00[r] - m22[r]) * 2
    q[r] = np.stack([(m[r, 0, 1] + m[r, 1, 0]) / s, 0.25 * s, (m[r, 1, 2] + m[r, 2, 1]) / s,
                     (m[r, 0, 2] - m[r, 2, 0]) / s], axis=1)
    r = by_z
    s = np.sqrt(1.0 + m22[r] - m00[r] - m11[r]) * 2
    q[r] = np.stack([(m[r, 0, 2] + m[r, 2, 0]) / s, (m[r, 1, 2] + m[r, 2, 1]) / s, 0.25 * s,
                     (m[r, 1, 0] - m[r, 0, 1]) / s], axis=1)
    q = q / np.sqrt(np.vecdot(q, q))[:, None]  # vecdot: the dot product np.linalg.norm takes of one vector
    return np.where(q[:, 3:4] < 0, -q, q)


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product ``a ⊗ b`` of quaternions ``[..., 4]`` in (x, y, z, w) order (not normalized)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def quat_from_axis_angle(axis, angle: float) -> np.ndarray:
    """Quaternion [4] of a rotation by ``angle`` [rad] about ``axis`` [3] (normalized first)."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    s = np.sin(0.5 * angle)
    return np.array([axis[0] * s, axis[1] * s, axis[2] * s, np.cos(0.5 * angle)])


def matrix_from_axis_angle(axis, angle: float) -> np.ndarray:
    """Rotation matrix [3, 3] by ``angle`` [rad] about ``axis`` [3] (normalized first; Rodrigues,
    ``I + sin θ K + (1 − cos θ) K²``)."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def quat_between(u, v) -> np.ndarray:
    """Shortest-arc quaternion [4] rotating vector ``u`` [3] onto vector ``v`` [3] (both normalized first)."""
    u = np.asarray(u, dtype=np.float64) / np.linalg.norm(u)
    v = np.asarray(v, dtype=np.float64) / np.linalg.norm(v)
    d = float(np.dot(u, v))
    if d > 1.0 - 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    if d < -1.0 + 1e-12:
        ortho = np.cross(u, [1.0, 0.0, 0.0])
        if np.linalg.norm(ortho) < 1e-6:
            ortho = np.cross(u, [0.0, 1.0, 0.0])
        return quat_from_axis_angle(ortho, np.pi)
    c = np.cross(u, v)
    q = np.array([c[0], c[1], c[2], 1.0 + d])
    return q / np.linalg.norm(q)


def quat_from_rpy(rpy) -> tuple[float, float, float, float]:
    """URDF roll-pitch-yaw [rad] (fixed axes X, then Y, then Z: ``R = Rz(y) Ry(p) Rx(r)``) → ``(x, y, z, w)``."""
    r, p, y = (float(v) for v in rpy)
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def matrix_to_rpy(matrix) -> np.ndarray:
    """Rotation matrices ``[..., 3, 3]`` → URDF roll-pitch-yaw ``[..., 3]`` [rad] (``R = Rz(y) Ry(p) Rx(r)``, also
    called static x-y-z Euler angles, ``sxyz``); gimbal lock: everything in yaw.

    Pitch from ``atan2(-m20, cos(pitch))``, not ``asin(-m20)``: near ±90° the arcsine turns a 1e-11 change of ``m20``
    into 6e-6 rad, and roll and yaw stay well defined until ``cos(pitch)`` is at rounding level."""
    m = np.asarray(matrix, dtype=np.float64)
    cos_pitch = np.hypot(m[..., 0, 0], m[..., 1, 0])
    pitch = np.arctan2(-m[..., 2, 0], cos_pitch)
    regular = cos_pitch > 1e-12
    roll = np.where(regular, np.arctan2(m[..., 2, 1], m[..., 2, 2]), 0.0)
    yaw = np.where(regular, np.arctan2(m[..., 1, 0], m[..., 0, 0]), np.arctan2(-m[..., 0, 1], m[..., 1, 1]))
    return np.stack([roll, pitch, yaw], axis=-1)


def rpy_to_matrix(rpy) -> np.ndarray:
    """Inverse of :func:`matrix_to_rpy`: ``[..., 3]`` → ``Rz(y) Ry(p) Rx(r)`` ``[..., 3, 3]``."""
    a = np.asarray(rpy, dtype=np.float64)
    cr, sr, cp, sp = np.cos(a[..., 0]), np.sin(a[..., 0]), np.cos(a[..., 1]), np.sin(a[..., 1])
    cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
    rows = [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr]
    return np.stack(rows, axis=-1).reshape(a.shape[:-1] + (3, 3))


def is_torch(x: Any) -> bool:
    """True when ``x`` is a torch tensor (checked without importing torch)."""
    return type(x).__module__.startswith("torch")


def rot6d_to_matrix(r6: Any, *, arithmetic: str = "batch") -> Any:
    """6-D representation ``[..., 6]`` (``a = R[:, 0]``, ``b = R[:, 1]``, any scale) → rotation matrices
    ``[..., 3, 3]`` by Gram–Schmidt. NumPy arrays or torch tensors (autograd ok).

    NumPy ``arithmetic``: ``"batch"`` (sum reductions; synthesis) or ``"scalar"`` (float64, the dot products
    ``np.dot`` takes of single vectors, so a batch gives a single row's bits; the six-axis validator)."""
    if is_torch(r6):
        import torch

        a, b = r6[..., 0:3], r6[..., 3:6]
        e1 = a / torch.linalg.norm(a, dim=-1, keepdim=True)
        b = b - (e1 * b).sum(-1, keepdim=True) * e1
        e2 = b / torch.linalg.norm(b, dim=-1, keepdim=True)
        e3 = torch.cross(e1, e2, dim=-1)
        return torch.stack([e1, e2, e3], dim=-1)
    if _arithmetic(arithmetic) == "scalar":
        r6 = np.ascontiguousarray(r6, dtype=np.float64)
        a, b = r6[..., 0:3], r6[..., 3:6]
        e1 = a / np.sqrt(np.vecdot(a, a))[..., None]
        b = b - np.vecdot(e1, b)[..., None] * e1
        e2 = b / np.sqrt(np.vecdot(b, b))[..., None]
        return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)
    r6 = np.asarray(r6)
    a, b = r6[..., 0:3], r6[..., 3:6]
    e1 = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b - (e1 * b).sum(-1, keepdims=True) * e1
    e2 = b / np.linalg.norm(b, axis=-1, keepdims=True)
    e3 = np.cross(e1, e2)
    return np.stack([e1, e2, e3], axis=-1)


def matrix_to_rot6d(matrix: Any) -> Any:
    """Rotation matrices ``[..., 3, 3]`` → 6-D representation ``[..., 6]`` (the first two columns; NumPy or torch)."""
    if is_torch(matrix):
        import torch

        return torch.cat([matrix[..., :, 0], matrix[..., :, 1]], dim=-1)
    matrix = np.asarray(matrix)
    return np.concatenate([matrix[..., :, 0], matrix[..., :, 1]], axis=-1)


def tf_mul(a, b) -> np.ndarray:
    """Compose rigid transforms ``a * b`` (``[p [m], q xyzw]`` each, shape [7]); the quaternion is renormalized."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    p = a[:3] + quat_to_matrix(a[3:]) @ b[:3]
    q = quat_mul(a[3:], b[3:])
    return np.concatenate([p, q / np.linalg.norm(q)])

"""Rotation conversions on NumPy arrays (quaternions ``(x, y, z, w)``), vectorized over leading dimensions.

Every stage that needs one on the host imports it from here (kernels have their own ``@wp.func`` versions).
"""

from __future__ import annotations

import numpy as np


def quat_to_matrix(quat) -> np.ndarray:
    """Quaternions ``[..., 4]`` (x, y, z, w; normalized first) → rotation matrices ``[..., 3, 3]`` (float64)."""
    q = np.asarray(quat, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def matrix_to_quat(matrix) -> np.ndarray:
    """Rotation matrices ``[..., 3, 3]`` → unit quaternions ``[..., 4]`` (x, y, z, w) with w ≥ 0 (Shepperd's method:
    of the four algebraic solutions, the one with the largest pivot)."""
    m = np.asarray(matrix, dtype=np.float64)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    diag = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    tr = diag.sum(axis=1)
    cand = np.stack([
        np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1], 1.0 + tr], 1),
        np.stack([1.0 + 2 * diag[:, 0] - tr, m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0], m[:, 2, 1] - m[:, 1, 2]], 1),
        np.stack([m[:, 0, 1] + m[:, 1, 0], 1.0 + 2 * diag[:, 1] - tr, m[:, 1, 2] + m[:, 2, 1], m[:, 0, 2] - m[:, 2, 0]], 1),
        np.stack([m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1], 1.0 + 2 * diag[:, 2] - tr, m[:, 1, 0] - m[:, 0, 1]], 1),
    ], axis=1)
    pivot = np.stack([tr, diag[:, 0], diag[:, 1], diag[:, 2]], axis=1).argmax(axis=1)
    q = cand[np.arange(len(m)), pivot]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q = np.where(q[:, 3:4] < 0, -q, q)
    return q.reshape(*shape, 4)

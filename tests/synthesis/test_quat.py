"""The stored wrist quaternion matches the rotation of q (checked against an independent conversion)."""

import numpy as np

from adfg_warp.hands.layout import random_rotations
from adfg_warp.synthesis.optimize import _matrix_to_quat


def _quat_matrix(q):
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def test_matrix_to_quat_round_trip():
    rot = random_rotations(500, seed=3)
    rot[:4] = [np.eye(3), np.diag([1, -1, -1]), np.diag([-1, 1, -1]), np.diag([-1, -1, 1])]  # w = 0 pivots
    q = _matrix_to_quat(rot)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert (q[:, 3] >= 0).all()
    np.testing.assert_allclose(_quat_matrix(q), rot, atol=1e-9)

"""Quaternion ↔ matrix conversions round-trip, including the w = 0 pivots, and batch over leading dimensions."""

import numpy as np

from adfg_warp.hands.layout import random_rotations
from adfg_warp.rotations import matrix_to_quat, quat_to_matrix


def test_matrix_to_quat_round_trip():
    rot = random_rotations(500, seed=3)
    rot[:4] = [np.eye(3), np.diag([1, -1, -1]), np.diag([-1, 1, -1]), np.diag([-1, -1, 1])]  # w = 0 pivots
    q = matrix_to_quat(rot)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert (q[:, 3] >= 0).all()
    np.testing.assert_allclose(quat_to_matrix(q), rot, atol=1e-9)


def test_leading_dimensions():
    rot = random_rotations(12, seed=1).reshape(3, 4, 3, 3)
    q = matrix_to_quat(rot)
    assert q.shape == (3, 4, 4)
    np.testing.assert_allclose(quat_to_matrix(q), rot, atol=1e-9)
    np.testing.assert_allclose(quat_to_matrix([0, 0, 0, 2.0]), np.eye(3))

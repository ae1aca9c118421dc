"""Host rotation conversions (adfg_warp.rotations) against independent references: rotation matrices composed by
hand, scipy-free analytic cases, and the two arithmetics of one conversion agreeing to rounding."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.hands.layout import random_rotations
from adfg_warp.rotations import (
    matrix_from_axis_angle,
    matrix_to_quat,
    quat_between,
    quat_from_axis_angle,
    quat_mul,
    quat_to_matrix,
    rot6d_to_matrix,
    tf_mul,
)


def _rodrigues(axis, angle):
    """R = cos θ I + sin θ [k]× + (1 − cos θ) k kᵀ (the outer-product form)."""
    k = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.cos(angle) * np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * np.outer(k, k)


def test_quat_from_axis_angle_matches_rodrigues():
    rng = np.random.default_rng(0)
    for _ in range(20):
        axis, angle = rng.normal(size=3), rng.uniform(-np.pi, np.pi)
        np.testing.assert_allclose(quat_to_matrix(quat_from_axis_angle(axis, angle)), _rodrigues(axis, angle),
                                   atol=1e-12)
        np.testing.assert_allclose(matrix_from_axis_angle(axis, angle), _rodrigues(axis, angle), atol=1e-12)


def test_quat_mul_is_matrix_product():
    rot = random_rotations(30, seed=5)
    q = matrix_to_quat(rot)
    prod = quat_mul(q[:15], q[15:])  # batched
    np.testing.assert_allclose(quat_to_matrix(prod), rot[:15] @ rot[15:], atol=1e-12)
    np.testing.assert_allclose(quat_mul(q[0], q[15]), prod[0], atol=0)  # one pair = the batch row


def test_quat_between_rotates_u_onto_v():
    rng = np.random.default_rng(1)
    for u, v in [(rng.normal(size=3), rng.normal(size=3)) for _ in range(20)] + [([1, 0, 0], [-1, 0, 0]),
                                                                                  ([0, 0, 2], [0, 0, 3])]:
        R = quat_to_matrix(quat_between(u, v))
        np.testing.assert_allclose(R @ (np.asarray(u) / np.linalg.norm(u)), np.asarray(v) / np.linalg.norm(v),
                                   atol=1e-12)


def test_tf_mul_composes_homogeneous_matrices():
    rot = random_rotations(2, seed=2)
    p = np.array([[0.1, -0.2, 0.3], [0.5, 0.0, -0.1]])
    a, b = (np.concatenate([p[i], matrix_to_quat(rot[i])]) for i in range(2))
    ab = tf_mul(a, b)
    np.testing.assert_allclose(quat_to_matrix(ab[3:]), rot[0] @ rot[1], atol=1e-12)
    np.testing.assert_allclose(ab[:3], p[0] + rot[0] @ p[1], atol=1e-12)


@pytest.mark.parametrize("arithmetic", ["batch", "scalar"])
def test_matrix_to_quat_round_trip_and_sign(arithmetic):
    rot = np.concatenate([random_rotations(200, seed=3),
                          [_rodrigues(ax, np.pi) for ax in np.eye(3)],  # trace −1: the diagonal branches
                          [np.eye(3)]])
    q = matrix_to_quat(rot, arithmetic=arithmetic)
    np.testing.assert_allclose(quat_to_matrix(q), rot, atol=1e-12)
    assert np.all(q[:, 3] >= 0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-15)


def test_arithmetics_agree_and_scalar_is_row_exact():
    rng = np.random.default_rng(4)
    r6 = rng.normal(size=(500, 6)).astype(np.float32)
    batch, scalar = rot6d_to_matrix(r6.astype(np.float64)), rot6d_to_matrix(r6, arithmetic="scalar")
    np.testing.assert_allclose(batch, scalar, atol=1e-15)
    for i in (0, 17, 499):  # "scalar": a row of a batch has the bits of that row alone
        assert rot6d_to_matrix(r6[i], arithmetic="scalar").tobytes() == scalar[i].tobytes()
        assert matrix_to_quat(scalar[i], arithmetic="scalar").tobytes() == \
            matrix_to_quat(scalar, arithmetic="scalar")[i].tobytes()
    np.testing.assert_allclose(matrix_to_quat(batch), matrix_to_quat(batch, arithmetic="scalar"), atol=1e-14)
    with pytest.raises(ValueError, match="arithmetic"):
        matrix_to_quat(batch, arithmetic="fast")


def test_quat_to_matrix_normalize_flag():
    q = np.array([0.2, -0.4, 0.1, 0.8])
    np.testing.assert_allclose(quat_to_matrix(2.0 * q), quat_to_matrix(q), atol=1e-15)
    unit = q / np.linalg.norm(q)
    assert quat_to_matrix(unit, normalize=False).tobytes() != quat_to_matrix(2.0 * unit, normalize=False).tobytes()
    np.testing.assert_allclose(quat_to_matrix(unit, normalize=False), quat_to_matrix(unit), atol=1e-15)

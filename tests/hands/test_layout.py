"""Grasp-parameter layout helpers: slices, 6-D ↔ matrix (NumPy and torch), make_q."""

from __future__ import annotations

import numpy as np
import torch

from adfg_warp.hands import layout


def test_slices_and_make_q():
    rot = layout.random_rotations(5, seed=1)
    t = np.arange(15.0).reshape(5, 3)
    j = np.random.default_rng(0).normal(size=(5, 4))
    q = layout.make_q(t, rot, j)
    assert q.shape == (5, layout.q_width(4)) and q.dtype == np.float32
    np.testing.assert_allclose(layout.translation(q), t)
    np.testing.assert_allclose(layout.joints(q), j, rtol=1e-6)
    np.testing.assert_allclose(q[:, layout.joint_slice(4)], j, rtol=1e-6)
    np.testing.assert_allclose(layout.rot6d_to_matrix(layout.rotation6d(q).astype(np.float64)), rot, atol=1e-6)


def test_random_rotations_are_rotations_and_seeded():
    rot = layout.random_rotations(50, seed=3)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, 1, 2), np.tile(np.eye(3), (50, 1, 1)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    np.testing.assert_array_equal(rot, layout.random_rotations(50, seed=3))
    assert not np.allclose(rot, layout.random_rotations(50, seed=4))


def test_gram_schmidt_numpy_and_torch_agree():
    r6 = np.random.default_rng(2).normal(size=(7, 6))
    m_np = layout.rot6d_to_matrix(r6)
    m_t = layout.rot6d_to_matrix(torch.as_tensor(r6))
    np.testing.assert_allclose(m_t.numpy(), m_np, atol=1e-12)
    # e1 is the normalized first column, e2 lies in the span of a and b
    np.testing.assert_allclose(m_np[:, :, 0], r6[:, :3] / np.linalg.norm(r6[:, :3], axis=1, keepdims=True), atol=1e-12)
    np.testing.assert_allclose(np.einsum("bi,bi->b", np.cross(r6[:, :3], r6[:, 3:]), m_np[:, :, 1]), 0, atol=1e-12)
    back = layout.matrix_to_rot6d(torch.as_tensor(m_np))
    np.testing.assert_allclose(layout.rot6d_to_matrix(back).numpy(), m_np, atol=1e-12)

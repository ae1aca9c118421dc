"""Axis alignment: GF maps exactly, FA maps within the plane orthogonal to GF, results are rotations."""

import numpy as np

from adfg_warp.synthesis.align import align_rotation, axis_angle_matrix


def test_align_rotation_maps_axes():
    rng = np.random.default_rng(0)
    gf_h, fa_h, gf_o, fa_o = (rng.normal(size=(50, 3)) for _ in range(4))
    r = align_rotation(gf_h, fa_h, gf_o, fa_o)
    np.testing.assert_allclose(r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)
    unit = lambda v: v / np.linalg.norm(v, axis=-1, keepdims=True)  # noqa: E731
    np.testing.assert_allclose(np.einsum("bij,bj->bi", r, unit(gf_h)), unit(gf_o), atol=1e-9)
    # FA: the image of the hand FA, with its GF part removed, points along the object FA with its GF part removed.
    perp = lambda v, g: unit(v - (v * unit(g)).sum(-1, keepdims=True) * unit(g))  # noqa: E731
    np.testing.assert_allclose(np.einsum("bij,bj->bi", r, perp(fa_h, gf_h)), perp(fa_o, gf_o), atol=1e-9)


def test_degenerate_fa_still_gives_rotation():
    r = align_rotation(np.array([[0, 0, 1.0]]), np.array([[0, 0, 2.0]]), np.array([[1.0, 0, 0]]),
                       np.array([[0, 1.0, 0]]))
    np.testing.assert_allclose(r[0] @ [0, 0, 1.0], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r[0]), 1.0)


def test_axis_angle_matrix():
    r = axis_angle_matrix(np.array([[0, 0, 1.0]]), np.array([np.pi / 2]))
    np.testing.assert_allclose(r[0] @ [1.0, 0, 0], [0, 1, 0], atol=1e-12)

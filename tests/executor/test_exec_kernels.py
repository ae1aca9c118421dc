"""Value and determinism tests of the executor's Warp kernels (ray casting, ICP rows) against NumPy references.
Neither kernel is differentiated (no tape), so there is no gradient test."""

from __future__ import annotations

import numpy as np
import trimesh
import warp as wp

from adfg_warp.executor.camera import CameraModel, look_at, raycast
from adfg_warp.executor.perception import _rows


def _box_mesh(device):
    m = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    m.apply_translation([0.5, 0.0, 0.02])
    v = np.asarray(m.vertices, np.float64)
    f = np.asarray(m.faces, np.int64)
    mesh = wp.Mesh(wp.array(v.astype(np.float32), dtype=wp.vec3, device=device),
                   wp.array(f.astype(np.int32).reshape(-1), dtype=int, device=device))
    return v, f, mesh


def _ray_reference(v, f, origin, dirs):
    """Nearest hit distance per ray by Möller-Trumbore over every triangle (inf: miss)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    e1, e2 = b - a, c - a
    out = np.full(len(dirs), np.inf)
    for i, d in enumerate(dirs):
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = origin - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        w = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
        if hit.any():
            out[i] = t[hit].min()
    return out


def test_raycast_matches_numpy_and_is_deterministic(device):
    v, f, mesh = _box_mesh(device)
    cam = CameraModel(width=16, height=12, fov_deg=40.0)
    E = look_at([0.25, -0.2, 0.25], [0.5, 0.0, 0.02])
    depth, cos, face = raycast(mesh, cam, E, device)
    K = cam.intrinsics
    u, w = np.meshgrid(np.arange(16) + 0.5, np.arange(12) + 0.5)
    d_cam = np.stack([(u - K[0, 2]) / K[0, 0], (w - K[1, 2]) / K[1, 1], np.ones_like(u)], -1).reshape(-1, 3)
    d_cam /= np.linalg.norm(d_cam, axis=1, keepdims=True)
    t = _ray_reference(v, f, E[:3, 3], d_cam @ E[:3, :3].T)
    ref = np.where(np.isfinite(t), t * d_cam[:, 2], 0.0).reshape(12, 16)
    assert (ref > 0).sum() > 20 and (ref == 0).sum() > 20  # the box fills part of the image
    np.testing.assert_array_equal(depth > 0, ref > 0)
    np.testing.assert_allclose(depth, ref, atol=1e-5)
    assert np.all(face[depth > 0] >= 0) and np.all(cos[depth > 0] > 0)
    again = raycast(mesh, cam, E, device)
    for x, y in zip((depth, cos, face), again):
        np.testing.assert_array_equal(x, y)


def _closest_reference(v, f, x):
    """Closest point on the triangle set, brute force over every triangle (NumPy): distance, point, the face's
    normal and whether the point lies inside that face (else on an edge, where either face's normal is right)."""
    best_d, best_c, best_n, best_in = np.inf, None, None, False
    for tri in f:
        a, b, c = v[tri]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        # project onto the plane, then clamp to the triangle by checking edges
        p = x - np.dot(x - a, n) * n
        inside = _inside(p, a, b, c, n)
        cands = [p] if inside else [_seg(x, a, b), _seg(x, b, c), _seg(x, c, a)]
        for q in cands:
            d = np.linalg.norm(x - q)
            if d < best_d - 1e-12:
                best_d, best_c, best_n, best_in = d, q, n, inside
    return best_d, best_c, best_n, best_in


def _inside(p, a, b, c, n):
    return all(np.dot(np.cross(e1 - e0, p - e0), n) >= -1e-12 for e0, e1 in ((a, b), (b, c), (c, a)))


def _seg(x, a, b):
    t = np.clip(np.dot(x - a, b - a) / np.dot(b - a, b - a), 0, 1)
    return a + t * (b - a)


def test_icp_rows_match_numpy_and_are_deterministic(device):
    v, f, mesh = _box_mesh(device)
    rng = np.random.default_rng(3)
    pts = v.mean(axis=0) + rng.uniform(-0.07, 0.07, (40, 3))
    poses = np.stack([np.eye(4), np.eye(4)])
    poses[1, :3, 3] = [0.004, -0.003, 0.002]
    P = wp.array(pts.astype(np.float32), dtype=wp.vec3, device=device)
    r, J, dist = _rows(mesh, P, poses, 0.05, device)
    checked = 0
    for s in range(2):
        x_all = (np.linalg.inv(poses[s]) @ np.c_[pts, np.ones(len(pts))].T).T[:, :3]
        for i, x in enumerate(x_all):
            d, c, n, inside = _closest_reference(v, f, x)
            if d > 0.05:
                assert dist[s, i] > 0.05 and r[s, i] == 0.0
                continue
            np.testing.assert_allclose(dist[s, i], d, atol=2e-6)
            assert abs(r[s, i]) <= dist[s, i] + 1e-6
            if inside:  # one face: residual, normal and Jacobian row are determined
                checked += 1
                np.testing.assert_allclose(r[s, i], np.dot(n, x - c), atol=2e-6)
                np.testing.assert_allclose(J[s, i, 3:], n, atol=1e-5)
                np.testing.assert_allclose(J[s, i, :3], np.cross(x, n), atol=1e-5)
    assert checked > 10
    again = _rows(mesh, P, poses, 0.05, device)
    for x, y in zip((r, J, dist), again):
        np.testing.assert_array_equal(x, y)

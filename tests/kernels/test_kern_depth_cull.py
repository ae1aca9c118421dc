"""d_IP with grid culling equals d_IP from exact queries at every point, and the brute-force torch reference."""

import numpy as np
import torch
import torch_reference as tr
import warp as wp

from adfg_warp.energy import exact_penetration_depth
from adfg_warp.objects.generators import generate
from adfg_warp.objects.model import ObjectModel


def test_culled_depth_equals_exact(device):
    assets = [generate("drill", 0).scaled(0.22), generate("lotion_bottle", 1).scaled(0.18)]
    objects = ObjectModel.build(assets, device, point_count=256, sdf_res=32)
    rng = np.random.default_rng(0)
    B, P = 6, 400
    # Points around and inside the objects: surface samples pushed in and out by up to 2 cm, plus far points.
    surf = objects.points.numpy()
    off = objects.host["point_offsets"]
    obj = np.array([0, 1, 0, 1, 0, 1], np.int32)
    pts = np.empty((B, P, 3), np.float32)
    for b in range(B):
        s = surf[off[obj[b]]:off[obj[b] + 1]]
        pick = s[rng.integers(0, len(s), P)]
        pts[b] = pick + rng.normal(scale=0.01, size=(P, 3))
    pts[:, :20] += 0.5  # far outside
    grasp_object = wp.array(obj, dtype=wp.int32, device=device)
    points = wp.array(pts, dtype=wp.vec3, device=device)
    culled = exact_penetration_depth(objects, grasp_object, points)
    exact = exact_penetration_depth(objects, grasp_object, points, cull_cells=None)
    assert (exact > 0.002).all()  # the test has real penetration in every grasp
    np.testing.assert_array_equal(culled, exact)
    np.testing.assert_array_equal(exact_penetration_depth(objects, grasp_object, points), culled)  # deterministic
    # against the brute-force torch reference (closest point over all triangles, winding-number sign), on 60 near
    # points per grasp (the reference is O(points × triangles))
    near = pts[:, 20:80]
    got = exact_penetration_depth(objects, grasp_object, wp.array(near, dtype=wp.vec3, device=device))
    ref = tr.exact_penetration_depth(tr.TorchObjects.from_model(objects, dtype=torch.float64),
                                     torch.as_tensor(obj), torch.as_tensor(near, dtype=torch.float64)).numpy()
    assert (ref > 0.001).all()
    np.testing.assert_allclose(got, ref, atol=2e-6)

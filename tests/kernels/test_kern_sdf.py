"""Object SDF at hand points: exact (BVH + winding number) and dense-grid trilinear, values, sign, gradients."""

from __future__ import annotations

import kernel_cases as kc
import numpy as np
import torch
import torch_reference as tr
import warp as wp

from adfg_warp.energy import GraspEnergy, LossWeights, exact_object_sdf, exact_penetration_depth, grid_object_sdf
from adfg_warp.objects.model import ObjectModel


def _pts(a, device):
    return wp.array(np.asarray(a, dtype=np.float32), dtype=wp.vec3, device=device)


def test_exact_sdf_vs_torch_reference_and_analytic(device):
    model = kc.build_objects(device)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-0.07, 0.07, size=(2, 300, 3)).astype(np.float32)
    g = wp.array(np.array([0, 1], np.int32), dtype=wp.int32, device=device)
    d = exact_object_sdf(model, g, _pts(pts, device))
    to = tr.TorchObjects.from_model(model, dtype=torch.float64)
    for o in range(2):
        ref, _, _ = tr.mesh_sdf(torch.as_tensor(pts[o], dtype=torch.float64), to.vertices[o], to.faces[o])
        np.testing.assert_allclose(d[o], ref.numpy(), atol=2e-6)
    # analytic box SDF (the box mesh is exact)
    q = np.abs(pts[1]) - kc.BOX_HALF
    box = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    np.testing.assert_allclose(d[1], box, atol=2e-6)
    np.testing.assert_allclose(d[0], np.linalg.norm(pts[0], axis=1) - kc.SPHERE_RADIUS, atol=0.005 * kc.SPHERE_RADIUS)


def test_sign_on_mesh_with_hole(device):
    model = ObjectModel.build([kc.open_sphere_asset()], device, point_count=32, sdf_res=8)
    rng = np.random.default_rng(2)
    dirs = rng.normal(size=(200, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    inner = dirs * rng.uniform(0.0, 0.6, size=(200, 1)) * kc.SPHERE_RADIUS
    outer = dirs * rng.uniform(1.3, 3.0, size=(200, 1)) * kc.SPHERE_RADIUS
    g = wp.array([0], dtype=wp.int32, device=device)
    d = exact_object_sdf(model, g, _pts(np.concatenate([inner, outer])[None], device))[0]
    assert np.all(d[:200] < 0) and np.all(d[200:] > 0)
    to = tr.TorchObjects.from_model(model, dtype=torch.float64)
    corners = [to.vertices[0][to.faces[0][:, k]] for k in range(3)]
    w = tr.winding_number(torch.as_tensor(np.concatenate([inner, outer])), *corners)
    assert np.all(w[:200].numpy() > 0.5) and np.all(w[200:].numpy() < 0.5)


def test_points_on_surface_and_far_outside(device):
    model = kc.build_objects(device)
    verts = model.meshes[1].points.numpy()[:50]
    far = np.array([[5.0, 0, 0], [0, -30.0, 2.0], [1e3, 1e3, 1e3]], np.float32)
    g = wp.array(np.array([1, 1], np.int32), dtype=wp.int32, device=device)
    pts = np.stack([verts, np.concatenate([far, verts[: 50 - len(far)]])])
    exact = exact_object_sdf(model, g, _pts(pts, device))
    np.testing.assert_allclose(exact[0], 0.0, atol=1e-6)
    grid = grid_object_sdf(model, g, _pts(pts, device)).numpy()
    np.testing.assert_allclose(grid[0], 0.0, atol=0.5 * model.sdf_cell.numpy()[1])
    # far points: grid value is at least the distance to the grid box (a lower bound of the true SDF)
    lo = model.sdf_origin.numpy()[1]
    hi = lo + model.sdf_cell.numpy()[1] * (model.sdf_res - 1)
    box_dist = np.linalg.norm(far - np.clip(far, lo, hi), axis=1)
    assert np.all(grid[1, :3] >= box_dist - 1e-4)
    true = np.linalg.norm(np.maximum(np.abs(far) - kc.BOX_HALF, 0), axis=1)
    np.testing.assert_allclose(grid[1, :3], true, rtol=0.02)
    # the exact metric's search radius caps far points at a positive bound; d_IP is 0
    assert np.all(exact[1, :3] > 0) and np.all(exact_penetration_depth(model, g, _pts(pts, device)) == 0.0)


def test_grid_sample_matches_torch_reference(device):
    model = kc.build_objects(device)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.09, 0.09, size=(4, 100, 3)).astype(np.float32)
    gi = np.array([0, 1, 1, 0], np.int32)
    grid = grid_object_sdf(model, wp.array(gi, dtype=wp.int32, device=device), _pts(pts, device)).numpy()
    to = tr.TorchObjects.from_model(model, dtype=torch.float64)
    ref = tr.grid_sdf(to.sdf_values, to.sdf_origin, to.sdf_cell, torch.as_tensor(gi).long(),
                      torch.as_tensor(pts).double())
    np.testing.assert_allclose(grid, ref.numpy(), atol=2e-6)


def test_grid_penetration_term_values_and_gradient(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays([0, 1, 1, 0], seed=4)
    batch = kc.to_batch(arr, device)
    energy = GraspEnergy(objs, hand, 4)
    energy.evaluate(batch)
    ref = tr.energy_terms(tr.TorchObjects.from_model(objs, dtype=torch.float64), kc.torch_hand(), kc.torch_batch(arr))
    np.testing.assert_allclose(energy.values["pen"].numpy(), ref["pen"].numpy(), rtol=1e-4, atol=1e-6)
    assert energy.values["pen"].numpy().max() > 0
    for seed in (0, 1):
        kc.check_gradient(energy, batch, "pen", "surface_points", seed=seed)


def test_exact_depth_metric_vs_reference(device):
    objs = kc.build_objects(device)
    arr = kc.batch_arrays([0, 1, 1], seed=5)
    g = wp.array(arr["grasp_object"], dtype=wp.int32, device=device)
    depth = exact_penetration_depth(objs, g, _pts(arr["surface_points"], device))
    ref = tr.exact_penetration_depth(tr.TorchObjects.from_model(objs, dtype=torch.float64),
                                     torch.as_tensor(arr["grasp_object"]), torch.as_tensor(arr["surface_points"]))
    np.testing.assert_allclose(depth, ref.numpy(), atol=2e-6)
    assert depth.max() > 0


def test_sdf_deterministic(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    batch = kc.to_batch(kc.batch_arrays([0, 1, 0], seed=6), device)
    e = GraspEnergy(objs, hand, 3, weights=LossWeights(lambda_f=0, lambda_g=0, lambda_fc=0, lambda_contact=0,
                                                       lambda_ip=0, lambda_sp=0))
    a = e.evaluate(batch).numpy().copy()
    b = e.evaluate(batch).numpy().copy()
    np.testing.assert_array_equal(a, b)
    other = kc.build_objects(device)
    np.testing.assert_array_equal(objs.sdf_values.numpy(), other.sdf_values.numpy())


def _rigid_candidates(seed: int):
    from adfg_warp.rotations import quat_to_matrix

    rng = np.random.default_rng(seed)
    C, P = 6, 40
    quat = rng.normal(size=(C, 4))
    rot = quat_to_matrix(quat / np.linalg.norm(quat, axis=1, keepdims=True))
    local = rng.uniform(-0.03, 0.03, size=(P, 3))
    origin = rng.uniform(-0.02, 0.02, size=(C, 3))
    direction = rng.normal(size=(C, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    distances = np.linspace(0.0, 0.08, 5)
    obj = np.array([0, 1, 1, 0, 1, 0], np.int32)
    return rot, local, origin, direction, distances, obj


def _candidate_depths(model, rot, local, origin, direction, distances, obj, device):
    from adfg_warp.kernels import sdf as sdf_kernels

    out = wp.zeros((len(rot), len(distances)), dtype=float, device=device)
    wp.launch(sdf_kernels.rigid_candidates_max_depth_kernel, dim=(len(rot), len(local)),
              inputs=[model.sdf_values, model.sdf_origin, model.sdf_cell, model.sdf_res,
                      wp.array(local.astype(np.float32), dtype=wp.vec3, device=device),
                      wp.array(distances.astype(np.float32), dtype=float, device=device),
                      wp.array(obj, dtype=wp.int32, device=device),
                      wp.array(rot.astype(np.float32), dtype=wp.mat33, device=device),
                      wp.array(origin.astype(np.float32), dtype=wp.vec3, device=device),
                      wp.array(direction.astype(np.float32), dtype=wp.vec3, device=device)],
              outputs=[out], device=device)
    return out.numpy()


def test_rigid_candidate_depth_matches_reference_and_is_deterministic(device):
    model = kc.build_objects(device)
    rot, local, origin, direction, distances, obj = _rigid_candidates(7)
    got = _candidate_depths(model, rot, local, origin, direction, distances, obj, device)
    # Reference: place every point explicitly, sample the grid with the torch reference, max depth per row.
    pts = (np.einsum("cij,pj->cpi", rot, local)[:, None] + origin[:, None, None]
           + distances[None, :, None, None] * direction[:, None, None])  # [C, S, P, 3]
    C, S, P = pts.shape[:3]
    to = tr.TorchObjects.from_model(model, dtype=torch.float64)
    sdf = tr.grid_sdf(to.sdf_values, to.sdf_origin, to.sdf_cell, torch.as_tensor(np.repeat(obj, S)).long(),
                      torch.as_tensor(pts.reshape(C * S, P, 3)))
    ref = np.maximum(-sdf.numpy().min(axis=1), 0.0).reshape(C, S)
    np.testing.assert_allclose(got, ref, atol=2e-6)
    assert (ref > 0).any() and (ref == 0).any()  # the case has both penetrating and free placements
    again = _candidate_depths(model, rot, local, origin, direction, distances, obj, device)
    np.testing.assert_array_equal(got, again)

"""Hand primitives: analytic SDFs, L_IP (hand-part SDF at object points, culled), self-penetration L_SP / d_SP."""

from __future__ import annotations

import kernel_cases as kc
import numpy as np
import pytest
import reference_kernels
import torch
import torch_reference as tr
import warp as wp

from adfg_warp.energy import GraspEnergy, HandBatch, HandGeometry, LossWeights, primitive_sdf
from adfg_warp.hands.model import PrimType


def test_primitive_sdf_vs_torch(device):
    hand = kc.build_hand(device)
    arr = kc.batch_arrays([0, 1], seed=7)
    pts = wp.array(arr["surface_points"].astype(np.float32), dtype=wp.vec3, device=device)
    X = wp.array(arr["link_X_world"].astype(np.float32), dtype=wp.transform, device=device)
    got = primitive_sdf(hand, X, pts)
    th = kc.torch_hand()
    ref = tr.prim_sdf_at(torch.as_tensor(arr["surface_points"]), torch.as_tensor(arr["link_X_world"]),
                         th["prim_link"], th["prim_type"], th["prim_X_link"], th["prim_size"])
    np.testing.assert_allclose(got, ref.numpy(), atol=2e-6)
    assert (got < 0).any() and (got > 0).any()


def test_analytic_shapes_known_values():
    # identity frames: sphere r=0.02, capsule (0.01, hh 0.03), box (0.01, 0.02, 0.03)
    hand = HandGeometry.from_arrays(
        link_count=1, prim_link=[0, 0, 0], prim_type=[PrimType.SPHERE, PrimType.CAPSULE, PrimType.BOX],
        prim_X_link=np.tile([0, 0, 0, 0, 0, 0, 1.0], (3, 1)),
        prim_size=[[0.02, 0, 0], [0.01, 0.03, 0], [0.01, 0.02, 0.03]], prim_pair=np.zeros((0, 2)), surface_link=[],
        anchor_func_offsets=[0, 0], anchor_grasp_count=0, contact_count=0, device="cpu")
    p = np.array([[[0, 0, 0], [0.05, 0, 0], [0, 0, 0.05], [0.015, 0.025, 0.0]]], np.float32)
    X = wp.array(np.array([[[0, 0, 0, 0, 0, 0, 1.0]]], np.float32), dtype=wp.transform)
    d = primitive_sdf(hand, X, wp.array(p, dtype=wp.vec3))[0]
    np.testing.assert_allclose(d[:, 0], [-0.02, 0.03, 0.03, np.hypot(0.015, 0.025) - 0.02], atol=1e-7)
    np.testing.assert_allclose(d[:, 1], [-0.01, 0.04, 0.01, np.hypot(0.015, 0.025) - 0.01], atol=1e-7)
    np.testing.assert_allclose(d[:, 2], [-0.01, 0.04, 0.02, np.hypot(0.005, 0.005)], atol=1e-7)


def test_hand_part_penetration_vs_dense_reference(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    for seed in (8, 9):
        arr = kc.batch_arrays([0, 1, 1, 0], seed=seed)
        energy = GraspEnergy(objs, hand, 4)
        energy.evaluate(kc.to_batch(arr, device))
        to = tr.TorchObjects.from_model(objs, dtype=torch.float64)
        th = kc.torch_hand()
        ref = tr.hand_part_penetration(to, torch.as_tensor(arr["grasp_object"]).long(),
                                       torch.as_tensor(arr["link_X_world"].astype(np.float32)).double(),
                                       th["prim_link"], th["prim_type"], th["prim_X_link"], th["prim_size"])
        np.testing.assert_allclose(energy.values["ip"].numpy(), ref.numpy(), rtol=1e-4, atol=1e-7)
        assert ref.numpy().max() > 0


def _two_capsules(depth: float, device: str):
    """Capsule A (link 0) at the origin along z, r = 0.01, hh = 0.02; link 1 carries capsule B and 3 surface
    points, one of them `depth` inside A."""
    hand = HandGeometry.from_arrays(
        link_count=2, prim_link=[0, 1], prim_type=[PrimType.CAPSULE] * 2,
        prim_X_link=np.tile([0, 0, 0, 0, 0, 0, 1.0], (2, 1)),
        prim_size=[[0.01, 0.02, 0], [0.01, 0.02, 0]], prim_pair=[[0, 1]], surface_link=[0, 1, 1, 1],
        anchor_func_offsets=[0, 1], anchor_grasp_count=1, contact_count=1, device=device)
    link = np.array([[[0, 0, 0, 0, 0, 0, 1.0], [0.02, 0, 0.005, 0, 0, 0, 1.0]]], np.float32)
    surf = np.array([[[0.0, 0.0, 0.031], [0.01 - depth, 0.0, 0.005], [0.02, 0.0, 0.03], [0.03, 0.0, 0.0]]],
                    np.float32)
    z = wp.zeros((1, 1), dtype=wp.vec3, device=device, requires_grad=True)
    batch = HandBatch(
        grasp_object=wp.zeros(1, dtype=wp.int32, device=device),
        surface_points=wp.array(surf, dtype=wp.vec3, device=device, requires_grad=True),
        link_X_world=wp.array(link, dtype=wp.transform, device=device, requires_grad=True),
        anchor_func=z, anchor_grasp=z, contact_points=z, grasp_finger=wp.zeros(1, dtype=wp.int32, device=device))
    return hand, batch


def test_capsule_pair_known_overlap(device):
    objs = kc.build_objects(device)
    hand, batch = _two_capsules(0.003, device)
    assert hand.sp_pair.numpy().tolist() == [[0, 1], [1, 0]]
    only_sp = LossWeights(lambda_f=0, lambda_g=0, lambda_fc=0, lambda_contact=0, lambda_ip=0, lambda_pen=0)
    e = GraspEnergy(objs, hand, 1, weights=only_sp)
    m = e.metrics(batch)
    # point 1 (link 1) is 3 mm inside capsule A; point 0 (link 0) is 1 mm inside capsule B? no: B spans x ∈ [0.01,
    # 0.03] around x=0.02 → point 0 at distance hypot(0.02, 0.006)-0.01 > 0; so only the 3 mm overlap counts
    np.testing.assert_allclose(m["d_SP"], [0.003], atol=1e-6)
    np.testing.assert_allclose(m["sp"], [0.003], atol=1e-6)


def test_penetration_gradients(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    batch = kc.to_batch(kc.batch_arrays([0, 1, 1], seed=10), device)
    energy = GraspEnergy(objs, hand, 3)
    for seed in (0, 1):
        kc.check_gradient(energy, batch, "ip", "link_X_world", seed=seed)
        kc.check_gradient(energy, batch, "sp", "link_X_world", seed=seed)
        kc.check_gradient(energy, batch, "sp", "surface_points", seed=seed)


def test_self_penetration_vs_reference_and_deterministic(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays([0, 1, 0, 1], seed=11)
    batch = kc.to_batch(arr, device)
    energy = GraspEnergy(objs, hand, 4)
    m = energy.metrics(batch)
    th, tb = kc.torch_hand(), kc.torch_batch(arr)
    sp, d_sp = tr.self_penetration(tb["surface_points"], th["surface_link"], tb["link_X_world"], th["prim_link"],
                                   th["prim_type"], th["prim_X_link"], th["prim_size"], th["prim_pair"])
    np.testing.assert_allclose(m["sp"], sp.numpy(), rtol=1e-4, atol=1e-7)
    np.testing.assert_allclose(m["d_SP"], d_sp.numpy(), rtol=1e-4, atol=1e-7)
    assert sp.numpy().max() > 0
    again = energy.metrics(batch)
    for k in ("sp", "ip", "d_SP", "d_IP_object"):
        np.testing.assert_array_equal(m[k], again[k])


def test_bad_hand_arrays_raise():
    from adfg_warp.errors import KernelInputError

    with pytest.raises(KernelInputError, match="prim_type"):
        HandGeometry.from_arrays(link_count=1, prim_link=[0], prim_type=[7], prim_X_link=[[0, 0, 0, 0, 0, 0, 1]],
                                 prim_size=[[0.01, 0, 0]], prim_pair=np.zeros((0, 2)), surface_link=[0],
                                 anchor_func_offsets=[0, 1], anchor_grasp_count=1, contact_count=1, device="cpu")


def test_culled_kernels_equal_unculled(device):
    """The culled L_SP / flagged L_IP path gives bit-identical partials and depths to the plain kernels, and the
    culling is actually exercised (some pairs culled by the spheres, some active, some inactive after the scan)."""
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays([0, 1, 1, 0, 1, 0], seed=31)
    batch = kc.to_batch(arr, device)
    e = GraspEnergy(objs, hand, 6)
    e.evaluate(batch)
    B, S, C = 6, hand.sp_pair.shape[0], hand.prim_count
    part, depth = wp.zeros((B, S), dtype=float, device=device), wp.zeros((B, S), dtype=float, device=device)
    wp.launch(reference_kernels.self_penetration_kernel, dim=(B, S),
              inputs=[hand.prim_link, hand.prim_type, hand.prim_X_link, hand.prim_size, hand.sp_pair,
                      hand.link_point_offsets, hand.link_point_index, batch.link_X_world, batch.surface_points,
                      batch.surface_points], outputs=[part, depth], device=device)
    np.testing.assert_array_equal(e.sp_partial.numpy(), part.numpy())
    np.testing.assert_array_equal(e.sp_depth.numpy(), depth.numpy())
    active = e.sp_active.numpy()
    assert 0 < active.sum() < active.size
    # sphere test: the link point spheres really bound the points
    sp, link = arr["surface_points"], np.repeat(np.arange(kc.LINK_COUNT), kc.SURFACE_PER_LINK)
    centre, radius = e.link_center.numpy(), e.link_radius.numpy()
    for l in range(kc.LINK_COUNT):
        dist = np.linalg.norm(sp[:, link == l] - centre[:, l:l + 1], axis=2)
        assert np.all(dist <= radius[:, l:l + 1])
    ip_part, ip_depth = wp.zeros((B, C), dtype=float, device=device), wp.zeros((B, C), dtype=float, device=device)
    wp.launch(reference_kernels.hand_part_penetration_kernel, dim=(B, C),
              inputs=[objs.points, objs.sdf_origin, objs.cell_size, objs.cell_res, objs.cell_offsets,
                      objs.cell_points, hand.prim_link, hand.prim_type, hand.prim_X_link, hand.prim_size,
                      batch.grasp_object, batch.link_X_world], outputs=[ip_part, ip_depth], device=device)
    np.testing.assert_array_equal(e.ip_partial.numpy(), ip_part.numpy())
    np.testing.assert_array_equal(e.ip_depth.numpy(), ip_depth.numpy())
    ip_active = e.ip_active.numpy()
    assert 0 < ip_active.sum() < ip_active.size
    np.testing.assert_array_equal(ip_active != 0, ip_part.numpy() > 0)


def test_primitive_world_box_is_the_tight_bound(device):
    """The culling box of L_IP: equals the exact world AABB of the primitive (NumPy, from dense surface samples
    and box corners) at random poses, so no point inside a primitive can fall outside it."""
    from adfg_warp.kernels.primitives import prim_world_half_extent
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(11)
    types = np.array([0, 1, 1, 2, 2, 2], np.int32)
    sizes = np.array([[0.01, 0, 0], [0.008, 0.02, 0], [0.01, 0.005, 0], [0.02, 0.01, 0.004], [0.01, 0.01, 0.01],
                      [0.03, 0.002, 0.015]], np.float32)
    rots = Rotation.random(len(types), random_state=3)
    quat = rots.as_quat().astype(np.float32)  # x, y, z, w (Warp's order)
    poses = np.concatenate([rng.uniform(-0.1, 0.1, (len(types), 3)).astype(np.float32), quat], axis=1)
    out = wp.zeros(len(types), dtype=wp.vec3, device=device)

    @wp.kernel
    def half_kernel(t: wp.array(dtype=wp.int32), s: wp.array(dtype=wp.vec3), X: wp.array(dtype=wp.transform),
                    o: wp.array(dtype=wp.vec3)):
        i = wp.tid()
        o[i] = prim_world_half_extent(t[i], s[i], X[i])

    wp.launch(half_kernel, dim=len(types), inputs=[wp.array(types, dtype=wp.int32, device=device),
                                                   wp.array(sizes, dtype=wp.vec3, device=device),
                                                   wp.array(poses, dtype=wp.transform, device=device)],
              outputs=[out], device=device)
    got = out.numpy()
    R = rots.as_matrix()
    for i, (t, size) in enumerate(zip(types, sizes.astype(np.float64))):
        if t == 0:
            ref = np.full(3, size[0])
        elif t == 1:
            # capsule = segment ± radius: the AABB of the two end spheres
            ends = np.array([[0, 0, -size[1]], [0, 0, size[1]]]) @ R[i].T
            ref = np.abs(ends).max(axis=0) + size[0]
        else:
            corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * size
            ref = np.abs(corners @ R[i].T).max(axis=0)
        np.testing.assert_allclose(got[i], ref, rtol=1e-5, atol=1e-7)

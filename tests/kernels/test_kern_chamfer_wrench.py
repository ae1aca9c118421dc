"""Chamfer (L_F per finger, L_G, d_F, d_G) and force closure (L_FC, contact distance): values, gradients, edges."""

from __future__ import annotations

import kernel_cases as kc
import numpy as np
import pytest
import torch
import torch_reference as tr
import warp as wp
from adfg_warp.kernels.enums import PrimType
from scipy.spatial import cKDTree

from adfg_warp.energy import GraspEnergy, HandBatch, HandGeometry, LossOptions, LossWeights
from adfg_warp.errors import KernelInputError
from adfg_warp.objects.asset import ObjectAsset
from adfg_warp.objects.model import ObjectModel

MESH = LossOptions(contact_query="mesh")
"""The exact contact query (the torch reference is exact brute force); the grid query is compared to it below."""


def _terms(device, objects=(0, 1, 1, 0), seed=12):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays(list(objects), seed=seed)
    batch = kc.to_batch(arr, device)
    energy = GraspEnergy(objs, hand, len(objects), options=MESH)
    m = energy.metrics(batch)
    ref = tr.energy_terms(tr.TorchObjects.from_model(objs, dtype=torch.float64), kc.torch_hand(), kc.torch_batch(arr))
    return objs, arr, energy, batch, m, ref


def test_chamfer_values_vs_cdist_and_kdtree(device):
    objs, arr, energy, batch, m, ref = _terms(device)
    np.testing.assert_allclose(m["L_F"], ref["func_per_finger"].numpy(), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(m["func"], ref["func"].numpy(), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(m["grasp"], ref["grasp"].numpy(), rtol=1e-5, atol=1e-9)
    # d_F / d_G: mean hand → object nearest distance (documented in kernels/chamfer.py), via a k-d tree
    fo, fp = objs.host["func_offsets"], objs.func_points.numpy()
    go, gp = objs.host["grasp_offsets"], objs.grasp_points.numpy()
    off = kc.ANCHOR_FUNC_OFFSETS
    for b, o in enumerate(arr["grasp_object"]):
        anchors = arr["anchor_func"][b].astype(np.float32)
        tree = cKDTree(fp[fo[o] : fo[o + 1]])
        for f in range(len(off) - 1):
            np.testing.assert_allclose(m["d_F"][b, f], tree.query(anchors[off[f] : off[f + 1]])[0].mean(), rtol=1e-5)
        gtree = cKDTree(gp[go[o] : go[o + 1]])
        np.testing.assert_allclose(m["d_G"][b], gtree.query(arr["anchor_grasp"][b].astype(np.float32))[0].mean(),
                                   rtol=1e-5)
    # the energy column holds the grasp's own finger
    np.testing.assert_allclose(m["func"], m["L_F"][np.arange(4), arr["grasp_finger"]])


def test_chamfer_anchors_on_the_set_give_zero(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays([1], seed=0)
    gp = objs.grasp_points.numpy()[objs.host["grasp_offsets"][1] :]
    arr["anchor_grasp"][0] = gp[:kc.ANCHOR_GRASP_COUNT]
    m = GraspEnergy(objs, hand, 1).metrics(kc.to_batch(arr, device))
    assert m["d_G"][0] == 0.0 and m["grasp"][0] > 0.0  # object → hand side stays positive
    # L_G is then the object → hand mean squared nearest distance alone (k-d tree over the anchors)
    o2h = cKDTree(gp[:kc.ANCHOR_GRASP_COUNT]).query(gp)[0]
    np.testing.assert_allclose(m["grasp"][0], np.mean(o2h.astype(np.float64) ** 2), rtol=1e-5)


def test_chamfer_and_fc_gradients(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    batch = kc.to_batch(kc.batch_arrays([0, 1, 1], seed=13), device)
    energy = GraspEnergy(objs, hand, 3)
    for seed in (0, 1):
        kc.check_gradient(energy, batch, "func", "anchor_func", seed=seed)
        kc.check_gradient(energy, batch, "grasp", "anchor_grasp", seed=seed)
        kc.check_gradient(energy, batch, "contact", "contact_points", seed=seed)


def _box_face_contacts(rng, count):
    """Contacts 2–8 mm off (in or out of) random box faces, away from edges: nearest point inside a flat face, so
    the inward normal is locally constant and finite differences see the same constant-normal energy as the tape."""
    axis = rng.integers(0, 3, size=count)
    side = rng.choice([-1.0, 1.0], size=count)
    p = rng.uniform(-0.6, 0.6, size=(count, 3)) * kc.BOX_HALF
    off = rng.uniform(0.002, 0.008, size=count) * rng.choice([-1.0, 1.0], size=count)
    p[np.arange(count), axis] = side * (kc.BOX_HALF[axis] + off)
    return p


def test_force_closure_gradient_constant_normals(device):
    # exact query: finite differences recompute the normals, so the flat-face normals must be exactly constant
    # (the grid's normals vary slightly from cell to cell near the box edges on this coarse 24³ grid)
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    rng = np.random.default_rng(23)
    for seed in (0, 1):
        arr = kc.batch_arrays([1, 1, 1], seed=seed)
        arr["contact_points"] = np.stack([_box_face_contacts(rng, kc.CONTACT_COUNT) for _ in range(3)])
        batch = kc.to_batch(arr, device)
        energy = GraspEnergy(objs, hand, 3, options=MESH)
        kc.check_gradient(energy, batch, "fc", "contact_points", seed=seed, h=1e-3)
        kc.check_gradient(energy, batch, "contact", "contact_points", seed=seed, h=1e-3)


def test_empty_affordance_set_raises():
    bare = ObjectAsset("unlabelled", "test", kc.sphere_asset().vertices, kc.sphere_asset().faces, None)
    objs = ObjectModel.build([kc.sphere_asset(), bare], "cpu", point_count=64, sdf_res=8)
    hand = kc.build_hand("cpu")
    energy = GraspEnergy(objs, hand, 2)
    batch = kc.to_batch(kc.batch_arrays([0, 1], seed=0), "cpu")
    with pytest.raises(KernelInputError, match="unlabelled.*empty func affordance set"):
        energy.evaluate(batch)
    arr = kc.batch_arrays([0, 0], seed=0)
    total = energy.evaluate(kc.to_batch(arr, "cpu")).numpy()  # labelled object only: fine, and the right value
    ref = tr.energy_terms(tr.TorchObjects.from_model(objs, dtype=torch.float64), kc.torch_hand(), kc.torch_batch(arr))
    np.testing.assert_allclose(energy.values["func"].numpy(), ref["func"].numpy(), rtol=1e-5)
    np.testing.assert_allclose(total, energy.energy.numpy().sum(axis=1), rtol=1e-6)


@pytest.mark.parametrize("query", ["mesh", "grid"])
def test_force_closure_values_and_known_case(device, query):
    objs, arr, energy, batch, m, ref = _terms(device, seed=14)
    np.testing.assert_allclose(m["fc"], ref["fc"].numpy(), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(m["contact"], ref["contact"].numpy(), rtol=1e-4, atol=1e-7)
    # six contacts 1 cm outside the box faces, centred: normals cancel and torques vanish → L_FC = eps
    hand = HandGeometry.from_arrays(
        link_count=1, prim_link=[0], prim_type=[PrimType.SPHERE], prim_X_link=[[0, 0, 0, 0, 0, 0, 1]],
        prim_size=[[0.001, 0, 0]],
        prim_pair=np.zeros((0, 2)), surface_link=[0], anchor_func_offsets=[0, 1], anchor_grasp_count=1,
        contact_count=6, device=device)
    h = kc.BOX_HALF + 0.01
    contacts = np.array([[[h[0], 0, 0], [-h[0], 0, 0], [0, h[1], 0], [0, -h[1], 0], [0, 0, h[2]], [0, 0, -h[2]]]])
    one = wp.zeros((1, 1), dtype=wp.vec3, device=device, requires_grad=True)
    b = HandBatch(grasp_object=wp.array([1], dtype=wp.int32, device=device),
                  surface_points=one, link_X_world=wp.zeros((1, 1), dtype=wp.transform, device=device),
                  anchor_func=one, anchor_grasp=one,
                  contact_points=wp.array(contacts.astype(np.float32), dtype=wp.vec3, device=device,
                                          requires_grad=True),
                  grasp_finger=wp.zeros(1, dtype=wp.int32, device=device))
    e = GraspEnergy(objs, hand, 1, weights=LossWeights(lambda_f=0, lambda_g=0, lambda_ip=0, lambda_pen=0, lambda_sp=0),
                    options=LossOptions(contact_query=query))
    e.evaluate(b)
    np.testing.assert_allclose(e.values["fc"].numpy(), [1e-6], atol=1e-6)
    np.testing.assert_allclose(e.values["contact"].numpy(), [0.01], atol=1e-6)
    # shift one contact sideways: unbalanced torque → L_FC = |r × c|
    contacts[0, 0, 1] = 0.005
    b.contact_points.assign(contacts.astype(np.float32))
    e.evaluate(b)
    np.testing.assert_allclose(e.values["fc"].numpy(), [0.005], rtol=1e-4)


def _near_surface_points(objs, rng, count, band=0.02):
    """Points within ``band`` [m] of each object's surface: surface samples moved along ±normal, object-major."""
    pts, nrm, off = objs.points.numpy(), objs.normals.numpy(), objs.host["point_offsets"]
    out = []
    for o in range(objs.object_count):
        pick = rng.integers(off[o], off[o + 1], size=count)
        out.append(pts[pick] + nrm[pick] * rng.uniform(-band, band, size=(count, 1)))
    return np.stack(out)


def _contact_query(objs, contacts, query):
    """(closest [B, K, 3], inward normal [B, K, 3]) of ``contacts [O, K, 3]`` (row o on object o)."""
    O, K = contacts.shape[:2]
    hand = HandGeometry.from_arrays(
        link_count=1, prim_link=[0], prim_type=[PrimType.SPHERE], prim_X_link=[[0, 0, 0, 0, 0, 0, 1]],
        prim_size=[[0.001, 0, 0]],
        prim_pair=np.zeros((0, 2)), surface_link=[0], anchor_func_offsets=[0, 1], anchor_grasp_count=1,
        contact_count=K, device=str(objs.device))
    d = objs.device
    one = wp.zeros((O, 1), dtype=wp.vec3, device=d, requires_grad=True)
    b = HandBatch(grasp_object=wp.array(np.arange(O), dtype=wp.int32, device=d), surface_points=one,
                  link_X_world=wp.zeros((O, 1), dtype=wp.transform, device=d), anchor_func=one, anchor_grasp=one,
                  contact_points=wp.array(contacts.astype(np.float32), dtype=wp.vec3, device=d, requires_grad=True),
                  grasp_finger=wp.zeros(O, dtype=wp.int32, device=d))
    e = GraspEnergy(objs, hand, O, weights=LossWeights(lambda_f=0, lambda_g=0, lambda_ip=0, lambda_pen=0, lambda_sp=0),
                    options=LossOptions(contact_query=query))
    e.evaluate(b)
    return e._closest.numpy(), e._normals.numpy(), e.values["contact"].numpy()


def test_grid_contact_query_close_to_mesh(device):
    """Grid nearest point / normal vs the exact BVH query, points within 2 cm of the sphere and box (24³ grid,
    cells 5.1 mm / 6.4 mm). Bounds are from measured values with ~2× headroom (docs/kernels.md has the numbers)."""
    objs = kc.build_objects(device)
    rng = np.random.default_rng(5)
    contacts = _near_surface_points(objs, rng, 400)
    cg, ng, contact_g = _contact_query(objs, contacts, "grid")
    cm, nm, contact_m = _contact_query(objs, contacts, "mesh")
    cell = objs.sdf_cell.numpy()
    for o in range(objs.object_count):
        err = np.linalg.norm(cg[o] - cm[o], axis=1) / cell[o]
        cos = np.clip((ng[o] * nm[o]).sum(axis=1), -1, 1)
        angle = np.degrees(np.arccos(cos))
        assert np.median(err) < 0.1 and np.percentile(err, 95) < 0.6, (o, np.median(err), np.percentile(err, 95))
        # p95 of the box is at its edges, where the grid rounds the exact (edge-normal) direction: measured 30°
        assert np.median(angle) < 3.0 and np.percentile(angle, 95) < 45.0, (o, np.median(angle),
                                                                            np.percentile(angle, 95))
        np.testing.assert_allclose(np.linalg.norm(ng[o], axis=1), 1.0, atol=1e-5)
    np.testing.assert_allclose(contact_g, contact_m, rtol=0.02)


def test_grid_contact_query_far_points_are_exact(device):
    """Outside the grid box the grid query falls back to the exact BVH query (bit-identical results)."""
    objs = kc.build_objects(device)
    rng = np.random.default_rng(6)
    dirs = rng.normal(size=(objs.object_count, 32, 3))
    contacts = 0.3 * dirs / np.linalg.norm(dirs, axis=2, keepdims=True)  # 30 cm out: beyond both grid boxes
    cg, ng, _ = _contact_query(objs, contacts, "grid")
    cm, nm, _ = _contact_query(objs, contacts, "mesh")
    np.testing.assert_array_equal(cg, cm)
    np.testing.assert_array_equal(ng, nm)


def test_grid_contact_query_deterministic(device):
    objs = kc.build_objects(device)
    contacts = _near_surface_points(objs, np.random.default_rng(7), 64)
    a = _contact_query(objs, contacts, "grid")
    b = _contact_query(objs, contacts, "grid")
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_contact_query_option_is_checked():
    objs, hand = kc.build_objects("cpu"), kc.build_hand("cpu")
    with pytest.raises(KernelInputError, match="contact_query"):
        GraspEnergy(objs, hand, 1, options=LossOptions(contact_query="bvh"))

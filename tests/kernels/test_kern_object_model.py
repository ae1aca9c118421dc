"""ObjectModel: surface samples, affordance CSR sets, COM, extent, dense SDF grid vs exact queries."""

from __future__ import annotations

import kernel_cases as kc
import numpy as np
import pytest
import torch
import torch_reference as tr
import trimesh
import warp as wp

from adfg_warp.energy import exact_object_sdf, grid_object_sdf
from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import ObjectAsset, PartLabel
from adfg_warp.objects.model import ObjectModel, is_watertight


def test_surface_samples_normals_labels(device):
    model = kc.build_objects(device)
    pts, nrm, lab = model.points.numpy(), model.normals.numpy(), model.point_label.numpy()
    off = model.host["point_offsets"]
    assert list(off) == [0, 192, 384]
    sphere = pts[off[0] : off[1]]
    r = np.linalg.norm(sphere, axis=1)
    # icosphere (subdiv 3) chords lie within 0.5 % of the radius
    assert np.all(r <= kc.SPHERE_RADIUS + 1e-6) and np.all(r >= 0.995 * kc.SPHERE_RADIUS)
    assert np.all(np.einsum("ij,ij->i", sphere, nrm[off[0] : off[1]]) > 0.0), "normals must point outward"
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5)
    # labels follow the face labels: on the test sphere FUNCTIONAL faces have centroid z > 0.3 r, GRASP z < 0
    zs = sphere[:, 2]
    assert np.all(zs[lab[off[0] : off[1]] == PartLabel.FUNCTIONAL] > 0.25 * kc.SPHERE_RADIUS)
    assert np.all(zs[lab[off[0] : off[1]] == PartLabel.GRASP] < 0.05 * kc.SPHERE_RADIUS)
    # CSR affordance sets are exactly the labelled samples, object by object
    fo, go = model.host["func_offsets"], model.host["grasp_offsets"]
    fp, gp = model.func_points.numpy(), model.grasp_points.numpy()
    for o in range(2):
        sel = lab[off[o] : off[o + 1]]
        np.testing.assert_array_equal(fp[fo[o] : fo[o + 1]], pts[off[o] : off[o + 1]][sel == PartLabel.FUNCTIONAL])
        np.testing.assert_array_equal(gp[go[o] : go[o + 1]], pts[off[o] : off[o + 1]][sel == PartLabel.GRASP])
    assert model.mesh_id.numpy().dtype == np.uint64


def test_sampling_deterministic_by_seed():
    a = kc.build_objects("cpu", seed=5).points.numpy()
    b = kc.build_objects("cpu", seed=5).points.numpy()
    c = kc.build_objects("cpu", seed=6).points.numpy()
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_com_extent_watertight():
    cone = trimesh.creation.cone(radius=0.03, height=0.08, sections=24)
    cone.apply_translation([0.01, -0.02, 0.0])
    asset = ObjectAsset("cone", "test", np.asarray(cone.vertices), np.asarray(cone.faces, dtype=np.int64), None)
    model = ObjectModel.build([asset, kc.open_sphere_asset()], "cpu", point_count=64, sdf_res=8)
    np.testing.assert_allclose(model.com.numpy()[0], cone.center_mass, atol=1e-6)
    assert model.watertight == [True, False]
    # not watertight: area-weighted surface centroid
    sphere = kc.open_sphere_asset()
    m = trimesh.Trimesh(sphere.vertices, sphere.faces, process=False)
    np.testing.assert_allclose(model.com.numpy()[1], (m.triangles_center * m.area_faces[:, None]).sum(0) / m.area,
                               atol=1e-7)
    np.testing.assert_allclose(model.extent.numpy()[0], asset.extent, rtol=1e-6)
    assert is_watertight(kc.box_asset().faces) and not is_watertight(sphere.faces)


def test_sdf_grid_matches_exact_queries(device):
    model = kc.build_objects(device, sdf_res=24)
    res = model.sdf_res
    vals = model.sdf_values.numpy().reshape(2, res, res, res)
    origin, cell = model.sdf_origin.numpy(), model.sdf_cell.numpy()
    # grid nodes vs analytic sphere SDF (within the icosphere's tessellation error)
    i = np.arange(res)
    nodes = origin[0] + cell[0] * np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1)
    analytic = np.linalg.norm(nodes, axis=-1) - kc.SPHERE_RADIUS
    assert np.abs(vals[0] - analytic).max() < 0.01 * kc.SPHERE_RADIUS + 1e-5
    # padded: every boundary sample is outside
    for o in range(2):
        v = vals[o]
        assert min(v[0].min(), v[-1].min(), v[:, 0].min(), v[:, -1].min(), v[:, :, 0].min(), v[:, :, -1].min()) > 0
    # trilinear samples at random points vs exact BVH queries: error bounded by the cell size
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.06, 0.06, size=(2, 400, 3)).astype(np.float32)
    g = wp.array(np.array([0, 1], dtype=np.int32), dtype=wp.int32, device=device)
    p = wp.array(pts, dtype=wp.vec3, device=device)
    exact = exact_object_sdf(model, g, p)
    grid = grid_object_sdf(model, g, p).numpy()
    err = np.abs(grid - exact)
    assert err.max() < 0.5 * cell.max(), err.max()
    assert np.median(err) < 0.05 * cell.max()
    assert np.all(np.sign(grid[np.abs(exact) > cell.max()]) == np.sign(exact[np.abs(exact) > cell.max()]))


def test_degenerate_triangle_is_harmless():
    base = kc.sphere_asset(subdivisions=2)
    v = np.vstack([base.vertices, base.vertices[:1] * 1.0])  # duplicate of vertex 0
    f = np.vstack([base.faces, [[0, len(v) - 1, 1]], [[2, 2, 3]]])  # zero-area slivers
    lab = np.concatenate([base.face_labels, [PartLabel.FUNCTIONAL, PartLabel.GRASP]]).astype(np.int8)
    asset = ObjectAsset("degenerate", "test", v, f, lab)
    model = ObjectModel.build([asset], "cpu", point_count=128, sdf_res=12)
    # as if the slivers were not there: samples on the sphere's surface with unit normals, and grid nodes equal to
    # the brute-force exact SDF of the mesh without the slivers
    verts, tris = torch.as_tensor(v, dtype=torch.float64), torch.as_tensor(base.faces)
    on, _, _ = tr.mesh_sdf(torch.as_tensor(model.points.numpy(), dtype=torch.float64), verts, tris)
    np.testing.assert_allclose(on.numpy(), 0.0, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(model.normals.numpy(), axis=1), 1.0, atol=1e-5)
    res, origin, cell = model.sdf_res, model.sdf_origin.numpy()[0], model.sdf_cell.numpy()[0]
    i = np.arange(res)
    nodes = origin + cell * np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 3)
    ref, _, _ = tr.mesh_sdf(torch.as_tensor(nodes), verts, tris)
    np.testing.assert_allclose(model.sdf_values.numpy(), ref.numpy(), atol=2e-6)
    g = wp.array([0], dtype=wp.int32)
    d = exact_object_sdf(model, g, wp.array(np.array([[[0, 0, 0], [0.1, 0, 0]]], np.float32), dtype=wp.vec3))
    np.testing.assert_allclose(d[0], [-kc.SPHERE_RADIUS, 0.1 - kc.SPHERE_RADIUS], atol=0.02 * kc.SPHERE_RADIUS)


@pytest.mark.parametrize(
    "vertices,faces,match",
    [
        (np.zeros((3, 3)), np.array([[0, 1, 5]]), "out of range"),
        (np.full((3, 3), np.nan), np.array([[0, 1, 2]]), "NaN"),
        (np.zeros((3, 3)), np.array([[0, 1, 2]]), "degenerate"),
    ],
)
def test_bad_assets_raise(vertices, faces, match):
    with pytest.raises(AssetError, match=match):
        ObjectModel.build([ObjectAsset("bad", "test", vertices, faces, None)], "cpu", point_count=8, sdf_res=4)

"""Feature extractors: geometry helpers vs NumPy references, rotation invariance, determinism, the file adapter."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
import torch
from affordance_shapes import toy_drill
from scipy.spatial.transform import Rotation

from adfg_warp.affordance import geometry as geo
from adfg_warp.affordance.features import (
    FileFeatures,
    GeometricConfig,
    GeometricFeatures,
    load_feature_file,
    local_descriptors,
    save_feature_file,
)
from adfg_warp.affordance.sampling import sample_surface
from adfg_warp.errors import AssetError

FAST = dict(align_points=256, icp_iterations=12, icp_coarse_iterations=4, icp_coarse_points=64, hypotheses="all")


def _cloud(seed: int = 0, count: int = 768):
    asset = toy_drill(seed)
    s = sample_surface(asset.vertices, asset.faces, count, seed=seed)
    return s.points, s.normals, asset.face_labels[s.face_index]


def test_sample_surface_is_area_weighted_and_seeded():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [3, 0, 0], [0, 3, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    a = sample_surface(vertices, faces, 20000, seed=3)
    b = sample_surface(vertices, faces, 20000, seed=3)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.face_index, b.face_index)
    assert abs(np.mean(a.face_index == 1) - 0.9) < 0.01  # areas 0.5 and 4.5
    assert np.allclose(a.normals, [0, 0, 1])
    inside = (a.points[:, 0] >= -1e-6) & (a.points[:, 1] >= -1e-6) & (a.points.sum(axis=1) <= 3 + 1e-5)
    assert inside.all()


def test_knn_matches_brute_force_numpy():
    rng = np.random.default_rng(1)
    q, r = rng.normal(size=(2, 50, 3)), rng.normal(size=(2, 70, 3))
    d, i = geo.knn(torch.tensor(q, dtype=torch.float32), torch.tensor(r, dtype=torch.float32), 4, chunk=16)
    ref = ((q[:, :, None] - r[:, None]) ** 2).sum(-1)
    assert np.array_equal(i.numpy(), np.argsort(ref, axis=-1)[..., :4])
    assert np.allclose(d.numpy(), np.sort(ref, axis=-1)[..., :4], rtol=1e-4, atol=1e-5)


def test_pca_frame_is_proper_and_moment_signed():
    points, _, _ = _cloud()
    centroid, axes = geo.pca_frame(torch.tensor(points)[None])
    axes = axes[0].numpy().astype(np.float64)
    assert np.allclose(axes.T @ axes, np.eye(3), atol=1e-5) and np.linalg.det(axes) > 0.999
    local = (points - centroid[0].numpy()) @ axes
    var = local.var(axis=0)
    assert var[0] >= var[1] >= var[2]
    assert np.all((local[:, :2] ** 3).mean(axis=0) > 0)
    # numpy reference of the principal axes (up to sign)
    _, vecs = np.linalg.eigh(np.cov((points - points.mean(0)).T, bias=True))
    assert np.allclose(np.abs(vecs[:, ::-1].T @ axes).diagonal(), 1.0, atol=1e-4)


def test_kabsch_recovers_a_rigid_map():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(1, 40, 3))
    rot = Rotation.random(random_state=2).as_matrix()
    y = x @ rot + np.array([0.1, -0.2, 0.3])
    r, t = geo.kabsch(torch.tensor(x, dtype=torch.float32), torch.tensor(y, dtype=torch.float32))
    assert np.allclose(r[0].numpy(), rot, atol=1e-4) and np.allclose(t[0].numpy(), [0.1, -0.2, 0.3], atol=1e-4)


def test_local_descriptors_vs_numpy_on_a_plane_and_sphere():
    rng = np.random.default_rng(0)
    plane = np.c_[rng.uniform(-1, 1, (300, 2)), np.zeros(300)]
    sphere = rng.normal(size=(300, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    for pts, nrm in ((plane, np.tile([0, 0, 1.0], (300, 1))), (sphere, sphere)):
        p = torch.tensor(pts, dtype=torch.float32)[None]
        n = torch.tensor(nrm, dtype=torch.float32)[None]
        _, nb = geo.knn(p, p, 12)
        curv, fpfh = local_descriptors(p, n, nb)
        # numpy reference of the surface variation
        idx = nb[0].numpy()
        ref = []
        for row in idx:
            c = pts[row] - pts[row].mean(0)
            ev = np.linalg.eigvalsh(c.T @ c)
            ref.append(max(ev[0], 0) / ev.sum())
        assert np.allclose(curv[0, :, 0].numpy(), ref, atol=1e-4)
        assert np.allclose(fpfh.sum(-1).numpy(), 3.0, atol=1e-4)  # three normalised histograms
    # a plane has parallel normals: the θ angle is 0 everywhere → one θ bin holds everything
    p = torch.tensor(plane, dtype=torch.float32)[None]
    _, nb = geo.knn(p, p, 12)
    _, fpfh = local_descriptors(p, torch.tensor(np.tile([0, 0, 1.0], (1, 300, 1)), dtype=torch.float32), nb)
    assert np.allclose(fpfh[0, :, 12], 1.0)


def test_geometric_features_are_rotation_invariant_and_deterministic():
    points, normals, _ = _cloud(0)
    cfg = GeometricConfig(**FAST, weight_curvature=0.5, weight_fpfh=0.3)
    ext = GeometricFeatures(cfg, seed=4).fit(points, normals)
    rot = Rotation.random(random_state=7).as_matrix().astype(np.float32)
    base = ext.features(points, normals)
    turned = ext.features(points @ rot.T + np.float32(0.3), normals @ rot.T)
    assert base.shape == (len(points), 3 + 3 + 1 + 15) and base.dtype == np.float32
    assert np.allclose(base[:, :6], turned[:, :6], atol=1e-4)  # aligned coordinates and normals
    # k-NN ties and histogram bins may flip for a few points under float rounding: compare on average
    assert np.mean(np.abs(base[:, 6] - turned[:, 6]) < 1e-4) > 0.99
    assert np.abs(base[:, 7:] - turned[:, 7:]).mean() < 2e-3
    again = GeometricFeatures(cfg, seed=4).fit(points, normals).features(points @ rot.T + np.float32(0.3),
                                                                          normals @ rot.T)
    assert np.array_equal(again, turned)  # same seed, same output
    # the template's own features equal its features computed through the alignment
    assert np.allclose(ext.template_features()[:, :6], base[:, :6], atol=1e-2)  # ICP ends near identity


def test_heat_kernel_signature_is_rigid_invariant():
    points, normals, _ = _cloud(0, 400)
    cfg = GeometricConfig(**FAST, weight_fpfh=0.0, weight_hks=1.0, hks_eigen_count=12, hks_times=4)
    ext = GeometricFeatures(cfg).fit(points, normals)
    rot = Rotation.random(random_state=1).as_matrix().astype(np.float32)
    a = ext.features(points, normals)[:, 6:]
    b = ext.features(points @ rot.T, normals @ rot.T)[:, 6:]
    assert a.shape[1] == 4 and np.all(np.isfinite(a))
    assert np.allclose(a, b, atol=1e-2)


@pytest.mark.parametrize("suffix", [".npy", ".h5"])
def test_file_features_round_trip(tmp_path, suffix):
    data = np.random.default_rng(0).normal(size=(64, 5)).astype(np.float32)
    path = save_feature_file(tmp_path / f"f{suffix}", data)
    adapter = FileFeatures(path)
    points = np.zeros((64, 3), dtype=np.float32)
    assert adapter.dim == 5 and np.array_equal(adapter.features(points, points), data)
    with pytest.raises(AssetError, match=f"f{suffix}: holds features for 64 points but 10"):
        adapter.features(points[:10], points[:10])


def test_file_features_bad_input_names_the_file(tmp_path):
    np.save(tmp_path / "flat.npy", np.zeros(10, dtype=np.float32))
    with pytest.raises(AssetError, match="flat.npy: features must have shape \\[N, D\\]"):
        load_feature_file(tmp_path / "flat.npy")
    bad = np.ones((8, 3), dtype=np.float32)
    bad[3, 1] = np.nan
    np.save(tmp_path / "nan.npy", bad)
    with pytest.raises(AssetError, match="nan.npy: features contain NaN/inf in 1 row\\(s\\) \\(first: \\[3\\]\\)"):
        load_feature_file(tmp_path / "nan.npy")
    with h5py.File(tmp_path / "other.h5", "w") as handle:
        handle.create_dataset("desc", data=np.ones((4, 2)))
    with pytest.raises(AssetError, match="other.h5: no dataset 'features'"):
        load_feature_file(tmp_path / "other.h5")
    assert load_feature_file(tmp_path / "other.h5", key="desc").shape == (4, 2)
    with pytest.raises(AssetError, match="missing.npy: feature file not found"):
        load_feature_file(tmp_path / "missing.npy")
    (tmp_path / "f.txt").write_text("1 2 3")
    with pytest.raises(AssetError, match="unsupported feature file type"):
        load_feature_file(tmp_path / "f.txt")


def test_file_features_drive_the_transfer(tmp_path):
    from adfg_warp.affordance.transfer import AffordanceTransfer, TransferConfig

    points, normals, labels = _cloud(0, 512)
    # "learned" features computed elsewhere: here simply coordinates + normals written to files
    tmpl = save_feature_file(tmp_path / "template.h5", np.c_[points, 0.1 * normals])
    inst = save_feature_file(tmp_path / "instance.npy", np.c_[points, 0.1 * normals])
    engine = AffordanceTransfer(points, normals, labels, extractor=FileFeatures(tmpl), config=TransferConfig())
    result = engine.transfer(points, normals, features=load_feature_file(inst))
    assert np.array_equal(result.point_labels, labels)
    with pytest.raises(AssetError, match="D=3"):
        engine.transfer(points, normals, features=points)

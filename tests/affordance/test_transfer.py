"""Label transfer: template → itself / rotated copy / other seeds, batching, face labels, metrics."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from affordance_shapes import toy_drill
from scipy.spatial.transform import Rotation

from adfg_warp.affordance.evaluate import labelled_samples, random_pose
from adfg_warp.affordance.features import GeometricConfig, GeometricFeatures
from adfg_warp.affordance.metrics import object_scores, part_scores, summarize
from adfg_warp.affordance.sampling import sample_surface
from adfg_warp.affordance.transfer import AffordanceTransfer, TransferConfig, face_labels_from_points
from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import PartLabel


def _engine(points, normals, labels, features: GeometricConfig | None = None, **transfer):
    return AffordanceTransfer(points, normals, labels,
                              extractor=GeometricFeatures(features or GeometricConfig(), seed=0),
                              config=TransferConfig(**transfer))


FAST = GeometricConfig(hypotheses="all", align_points=256, icp_iterations=15)


@pytest.fixture(scope="module")
def toy():
    asset = toy_drill(0)
    s = sample_surface(asset.vertices, asset.faces, 1536, seed=0)
    return asset, s.points, s.normals, asset.face_labels[s.face_index]


def test_metrics_on_hand_made_labels():
    truth = np.array([2, 2, 2, 2, 1, 1, 1, 0, 0, 0])
    pred = np.array([2, 2, 1, 0, 1, 1, 2, 0, 0, 1])
    func = part_scores(pred, truth, 2)
    assert func.accuracy == pytest.approx(2 / 3) and func.recall == pytest.approx(0.5)
    assert func.iou == pytest.approx(0.4)
    row = object_scores(pred, truth)
    assert row["grasp_accuracy"] == pytest.approx(0.5) and row["error"] == 0.0
    missed = object_scores(np.array([1, 1, 1, 2, 1, 1, 1, 0, 0, 0]), truth)
    assert missed["func_recall"] == 0.25 and missed["error"] == 1.0
    none = object_scores(pred, np.ones(10, dtype=int))  # no true functional point: left out of functional means
    assert np.isnan(none["func_accuracy"])
    summary = summarize([row, missed, none])
    assert summary["error_ratio"] == 0.5 and summary["func_object_count"] == 2 and summary["object_count"] == 3


@pytest.mark.parametrize("part_refine", [False, True])
def test_template_to_itself_and_rotated_copy(toy, part_refine):
    _, points, normals, labels = toy
    engine = _engine(points, normals, labels, part_refine=part_refine)
    same = engine.transfer(points, normals)
    rot = Rotation.random(random_state=11).as_matrix().astype(np.float32)
    turned = engine.transfer(points @ rot.T + np.float32([0.2, -0.1, 0.05]), normals @ rot.T)
    for result in (same, turned):
        scores = object_scores(result.point_labels, labels)
        assert scores["func_accuracy"] >= 0.99 and scores["grasp_accuracy"] >= 0.99
        assert np.mean(result.point_labels == labels) >= 0.99
    assert np.allclose(turned.points, points @ rot.T + np.float32([0.2, -0.1, 0.05]))
    assert len(turned.func_points) == np.count_nonzero(turned.point_labels == PartLabel.FUNCTIONAL)


def test_generator_template_to_rotated_copy():
    from adfg_warp.objects.generators import generate

    for category in ("flashlight", "stapler"):
        points, normals, labels = labelled_samples(generate(category, 5), 4096, 5)
        assert np.any(labels == PartLabel.FUNCTIONAL)
        engine = _engine(points, normals, labels)
        p, n = random_pose(points, normals, np.random.default_rng(3), 0.2)
        scores = object_scores(engine.transfer(p, n).point_labels, labels)
        assert scores["func_accuracy"] >= 0.99 and scores["grasp_accuracy"] >= 0.99, category


def test_batch_matches_single_and_is_deterministic(toy):
    _, points, normals, labels = toy
    engine = _engine(points, normals, labels, FAST)
    others = []
    for seed in (1, 2):
        asset = toy_drill(seed)
        s = sample_surface(asset.vertices, asset.faces, 768, seed=seed)
        rot = Rotation.random(random_state=seed).as_matrix().astype(np.float32)
        others.append((s.points @ rot.T, s.normals @ rot.T))
    batch = engine.transfer_batch(torch.tensor(np.stack([o[0] for o in others])),
                                  torch.tensor(np.stack([o[1] for o in others]))).numpy()
    single = [engine.transfer(p, n).point_labels for p, n in others]
    for b, s in zip(batch, single):
        assert np.mean(b == s) >= 0.99  # batched float reductions may differ in the last bits
    again = _engine(points, normals, labels, FAST).transfer(*others[0]).point_labels
    assert np.array_equal(again, single[0])


def test_face_labels_of_the_template_itself():
    from adfg_warp.objects.generators import generate

    asset = generate("stapler", 2)
    points, normals, labels = labelled_samples(asset, 3072, 2)
    result = _engine(points, normals, labels).transfer(points, normals, vertices=asset.vertices, faces=asset.faces)
    assert result.face_labels.shape == (asset.faces.shape[0],)
    tri = asset.vertices[asset.faces]
    areas = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    agree = np.sum(areas * (result.face_labels == asset.face_labels)) / areas.sum()
    assert agree >= 0.97
    # the nearest-sample vote itself against a brute-force reference
    sub = face_labels_from_points(asset.vertices, asset.faces[:300], points, labels, k=1)
    cent = tri[:300].mean(axis=1)
    nearest = np.argmin(((cent[:, None] - points[None]) ** 2).sum(-1), axis=1)
    assert np.array_equal(sub, labels[nearest])


def test_transfer_between_generator_seeds_clears_the_measured_floor():
    """Template seed 0 → 2 randomly posed instances per category. Floors are set below the values measured with
    these seeds (docs/affordance.md records them), so a regression of the method fails here."""
    from adfg_warp.objects.generators import generate

    # measured func acc per seed 1, 2, 3: stapler 0.98, 1.00, 0.98 (grasp 0.987 mean), lotion_bottle 1.00, 1.00,
    # 1.00 (grasp 0.997); spray_bottle 0.987 / 0.998, drill 0.889 / 0.992 — left out to keep the suite fast.
    # Other templates are harder (see docs/affordance.md: 78.5 % average over random templates).
    floors = {"stapler": (0.85, 0.90), "lotion_bottle": (0.85, 0.90)}
    for category, (func_floor, grasp_floor) in floors.items():
        points, normals, labels = labelled_samples(generate(category, 0), 4096, 0)
        engine = _engine(points, normals, labels)
        rows = []
        for seed in (1, 2):
            p, n, truth = labelled_samples(generate(category, seed), 2048, seed)
            p, n = random_pose(p, n, np.random.default_rng(seed), 0.2)
            rows.append(object_scores(engine.transfer(p, n).point_labels, truth))
        summary = summarize(rows)
        assert summary["func_accuracy"] >= func_floor, (category, summary)
        assert summary["grasp_accuracy"] >= grasp_floor, (category, summary)


def test_bad_template_labels_are_rejected(toy):
    _, points, normals, labels = toy
    with pytest.raises(AssetError, match="no FUNCTIONAL point"):
        _engine(points, normals, np.ones_like(labels))
    with pytest.raises(AssetError, match="template labels"):
        _engine(points, normals, labels[:-1])
    with pytest.raises(AssetError, match="NaN"):
        bad = points.copy()
        bad[0, 0] = np.nan
        _engine(bad, normals, labels)

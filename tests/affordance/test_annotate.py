"""Template annotation: region primitives, face labels from regions, label file I/O, error messages."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
import yaml
from affordance_shapes import toy_drill

from adfg_warp.affordance.annotate import (
    annotate_from_regions,
    label_points,
    labels_from_asset,
    load_face_labels,
    load_regions,
    parse_regions,
    save_face_labels,
)
from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import PartLabel


def _regions_for_toy_drill():
    # Boxes enclosing the toy drill's parts in its frame, found from the ground-truth labels.
    asset = toy_drill(3)
    cent = asset.vertices[asset.faces].mean(axis=1)
    regions = []
    for label in (PartLabel.GRASP, PartLabel.FUNCTIONAL):
        pts = cent[asset.face_labels == label]
        lo, hi = pts.min(axis=0) - 1e-4, pts.max(axis=0) + 1e-4
        regions.append({"label": label.name.lower(), "shape": "box", "center": ((lo + hi) / 2).tolist(),
                        "half_extents": ((hi - lo) / 2).tolist()})
    return asset, {"default": "other", "regions": regions}


def test_primitives_match_numpy_reference():
    rng = np.random.default_rng(0)
    points = rng.uniform(-1, 1, (2000, 3))
    data = {"regions": [
        {"label": "grasp", "shape": "sphere", "center": [0.1, 0, 0], "radius": 0.5},
        {"label": "functional", "shape": "capsule", "a": [-0.5, 0, 0], "b": [0.5, 0, 0], "radius": 0.2},
        {"label": "other", "shape": "box", "center": [0, 0.5, 0.5], "half_extents": [0.2, 0.3, 0.1],
         "rotation": [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)]},
    ]}
    regions, default = parse_regions(data)
    labels = label_points(points, regions, default)
    # Reference: apply the same primitives by hand, in order.
    ref = np.zeros(len(points), dtype=np.int8)
    ref[np.linalg.norm(points - [0.1, 0, 0], axis=1) <= 0.5] = 1
    t = np.clip(points[:, 0], -0.5, 0.5)
    seg = np.stack([t, np.zeros_like(t), np.zeros_like(t)], axis=1)
    ref[np.linalg.norm(points - seg, axis=1) <= 0.2] = 2
    angle = np.pi / 4  # about z
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    local = (points - [0, 0.5, 0.5]) @ rot
    ref[np.all(np.abs(local) <= [0.2, 0.3, 0.1], axis=1)] = 0
    assert np.array_equal(labels, ref)
    assert len(np.unique(labels)) == 3


def test_annotate_from_regions_asset_and_mesh_file(tmp_path):
    asset, data = _regions_for_toy_drill()
    labels = annotate_from_regions(asset, data)
    assert labels.shape == (asset.faces.shape[0],) and labels.dtype == np.int8
    agree = np.mean(labels == asset.face_labels)
    assert agree > 0.9  # boxes around parts also catch a few neighbouring faces
    assert np.all(labels[asset.face_labels == PartLabel.FUNCTIONAL] == PartLabel.FUNCTIONAL)
    # Same through files: an OBJ and a YAML.
    mesh_path = tmp_path / "template.obj"
    trimesh.Trimesh(asset.vertices, asset.faces, process=False).export(mesh_path)
    yaml_path = tmp_path / "regions.yaml"
    yaml_path.write_text(yaml.safe_dump(data))
    from_files = annotate_from_regions(mesh_path, yaml_path)
    assert np.array_equal(from_files, labels)


def test_labels_from_procedural_asset():
    asset = toy_drill(1)
    assert np.array_equal(labels_from_asset(asset), asset.face_labels)


def test_face_label_file_round_trip(tmp_path):
    labels = np.array([0, 1, 2, 2, 1], dtype=np.int8)
    path = save_face_labels(tmp_path / "t.npz", labels, template="x.obj")
    assert np.array_equal(load_face_labels(path, 5), labels)
    with pytest.raises(AssetError, match="t.npz.*expected \\[6\\]"):
        load_face_labels(path, 6)


@pytest.mark.parametrize("text, message", [
    ("regions: []", "non-empty list"),
    ("regions: [{label: functional, shape: cone, center: [0,0,0]}]", "shape"),
    ("regions: [{label: handle, shape: sphere, center: [0,0,0], radius: 1}]", "label 'handle'"),
    ("regions: [{label: grasp, shape: sphere, center: [0,0], radius: 1}]", "center"),
    ("regions: [{label: grasp, shape: box, center: [0,0,0], half_extents: [1,-1,1]}]", "half_extents"),
    ("regions: [{label: grasp, shape: capsule, a: [0,0,0], b: [1,0,0]}]", "radius"),
    ("region: []", "unknown top-level"),
])
def test_bad_regions_name_file_and_field(tmp_path, text, message):
    path = tmp_path / "bad_regions.yaml"
    path.write_text(text)
    with pytest.raises(AssetError, match=message) as info:
        load_regions(path)
    assert "bad_regions.yaml" in str(info.value)


def test_regions_without_functional_faces_is_an_error():
    asset = toy_drill(2)
    with pytest.raises(AssetError, match="no face centroid lies inside a functional region"):
        annotate_from_regions(asset, {"regions": [{"label": "functional", "shape": "sphere",
                                                   "center": [5, 5, 5], "radius": 0.01}]})

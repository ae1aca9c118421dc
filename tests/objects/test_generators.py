"""Procedural generators: 50 seeds per category are watertight, labelled, in range, distinct and deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from adfg_warp.errors import AssetError
from adfg_warp.objects.asset import PartLabel
from adfg_warp.objects.categories import CATEGORIES, load_category
from adfg_warp.objects.frame import face_areas_normals, mesh_report, part_axes
from adfg_warp.objects.generators import generate
from adfg_warp.objects.scales import scaled_assets

SEED_COUNT = 50


@pytest.fixture(scope="module", params=CATEGORIES)
def batch(request):
    category = request.param
    return category, [generate(category, seed) for seed in range(SEED_COUNT)]


def _build_rotation(asset) -> np.ndarray:
    t = np.asarray(asset.meta["build_to_canonical"])
    return t[:3, :3] / np.linalg.norm(t[:3, 0])


def test_meshes_are_closed_manifolds_without_slivers(batch):
    category, assets = batch
    spec = load_category(category)
    for asset in assets:
        report = mesh_report(asset.vertices, asset.faces)
        assert report["watertight"] and report["winding_consistent"], (asset.name, report)
        assert report["volume"] > 0, asset.name  # outward (CCW) winding
        areas, _, _ = face_areas_normals(asset.vertices, asset.faces)
        tri = asset.vertices[asset.faces]
        longest = np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2).max(axis=1)
        assert np.min(2 * areas / longest) > 1e-10, asset.name  # no face thinner than 0.1 nm
        assert len(np.unique(np.sort(asset.faces, axis=1), axis=0)) == len(asset.faces), asset.name
        assert spec.generate_face_count[0] <= len(asset.faces) <= spec.generate_face_count[1]
        assert asset.faces.dtype == np.int64 and asset.vertices.dtype == np.float64
        assert asset.face_labels.dtype == np.int8 and asset.face_labels.shape == (len(asset.faces),)


def test_functional_part_nonempty_and_smaller_than_grasp_part(batch):
    category, assets = batch
    for asset in assets:
        areas, _, _ = face_areas_normals(asset.vertices, asset.faces)
        func = areas[asset.face_labels == PartLabel.FUNCTIONAL].sum()
        grasp = areas[asset.face_labels == PartLabel.GRASP].sum()
        assert func > 0 and grasp > 0, asset.name
        assert func < grasp, (asset.name, func, grasp)
        assert set(asset.meta["part_face_count"]) <= set(load_category(category).part_names)


def test_canonical_frame_and_extent_range(batch):
    category, assets = batch
    spec = load_category(category)
    for asset in assets:
        low, high = asset.vertices.min(axis=0), asset.vertices.max(axis=0)
        np.testing.assert_allclose(low + high, 0.0, atol=1e-9)  # centred on the box
        side = high - low
        assert side[0] >= side[1] - 1e-12 and side[1] >= side[2] - 1e-12, asset.name  # x longest, z shortest
        assert spec.scale_low - 1e-9 <= asset.extent <= spec.scale_high + 1e-9
        rotation = _build_rotation(asset)
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(rotation) > 0
    for scaled in scaled_assets(assets[0]):
        assert spec.scale_low - 1e-9 <= scaled.extent <= spec.scale_high + 1e-9
        np.testing.assert_allclose(scaled.extent, scaled.meta["scale_size"], rtol=1e-12)


def test_seeds_give_different_objects(batch):
    _, assets = batch
    volumes = np.array([a.meta["mesh"]["volume"] for a in assets])
    assert len(np.unique(np.round(volumes, 12))) == len(assets)
    params = {tuple(sorted((k, str(v)) for k, v in a.meta["params"].items())) for a in assets}
    assert len(params) == len(assets)
    # Relative spread of the drawn proportions: not just one size scaled.
    ratios = np.array([np.ptp(a.vertices, axis=0)[1] / a.extent for a in assets])
    assert ratios.std() > 0.02


def test_functional_part_placed_for_its_finger(batch):
    """FA (push direction) in the build frame (z up, x forward) matches the object's design."""
    category, assets = batch
    for asset in assets:
        gf, fa = part_axes(asset)
        rotation = _build_rotation(asset)
        fa_build, gf_build = rotation.T @ fa, rotation.T @ gf
        if category in ("drill", "spray_bottle"):
            assert fa_build[0] < -0.7, (asset.name, fa_build)  # the index finger pulls the trigger backwards
            assert gf_build[0] > 0.5, (asset.name, gf_build)  # the trigger is in front of the grasping part
        elif category in ("stapler", "lotion_bottle"):
            assert fa_build[2] < -0.9, (asset.name, fa_build)  # the thumb presses down
            assert gf_build[2] > 0.5, (asset.name, gf_build)  # the pad / pump head is above the grasping part
        elif category == "flashlight":
            assert abs(fa_build[2]) < 0.2 and fa_build[0] < -0.9, (asset.name, fa_build)  # towards the tube axis
            assert gf_build[2] > 0.1 and gf_build[0] > 0.1, (asset.name, gf_build)  # switch: head end, on the side


@pytest.mark.parametrize("category", CATEGORIES)
def test_generate_is_deterministic(category):
    a, b = generate(category, 7), generate(category, 7)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.face_labels, b.face_labels)
    assert a.name == f"{category}_0000007" and a.seed == 7 and a.source == "procedural"


def test_categories_draw_independent_streams():
    # Same seed, different category: different parameter streams (not the same numbers reused).
    spray, lotion = generate("spray_bottle", 3), generate("lotion_bottle", 3)
    assert spray.meta["params"]["body_height"] != lotion.meta["params"]["body_height"]


@pytest.mark.parametrize("category, seed", [("kettle", 0), ("drill", -1), ("drill", 1.5), ("drill", True)])
def test_generate_rejects_bad_input(category, seed):
    with pytest.raises(AssetError):
        generate(category, seed)

"""Scale grids, category configs and the asset directory format."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adfg_warp.errors import AssetError, ConfigError
from adfg_warp.objects.categories import CATEGORIES, FINGERS, load_category, spec_from_dict
from adfg_warp.objects.generators import generate
from adfg_warp.objects.scales import scale_sizes, scaled_assets
from adfg_warp.objects.store import list_asset_files, load_asset, load_asset_dir, save_assets, write_ply


@pytest.mark.parametrize("category", CATEGORIES)
def test_scale_grid_is_geometric_between_the_bounds(category):
    spec = load_category(category)
    sizes = scale_sizes(category)
    assert sizes.shape == (15,)
    np.testing.assert_allclose(sizes[[0, -1]], [spec.scale_low, spec.scale_high], rtol=1e-12)
    ratios = sizes[1:] / sizes[:-1]
    np.testing.assert_allclose(ratios, (spec.scale_high / spec.scale_low) ** (1 / 14), rtol=1e-12)
    linear = scale_sizes(category, 5, spacing="uniform")
    np.testing.assert_allclose(np.diff(linear), (spec.scale_high - spec.scale_low) / 4, rtol=1e-12)


def test_scaled_assets_record_index_and_size():
    asset = generate("flashlight", 2)
    copies = scaled_assets(asset, 4)
    assert [c.meta["scale_index"] for c in copies] == [0, 1, 2, 3]
    for copy, size in zip(copies, scale_sizes("flashlight", 4)):
        assert copy.extent == pytest.approx(size, rel=1e-12) and copy.meta["scale_size"] == size
        np.testing.assert_array_equal(copy.face_labels, asset.face_labels)


@pytest.mark.parametrize("count, spacing", [(0, "log"), (2.5, "log"), (3, "cubic")])
def test_scale_sizes_rejects_bad_arguments(count, spacing):
    with pytest.raises(AssetError):
        scale_sizes("drill", count, spacing=spacing)


@pytest.mark.parametrize("category", CATEGORIES)
def test_category_configs_load(category):
    spec = load_category(category)
    assert spec.name == category and spec.functional_finger in FINGERS
    assert 0.05 <= spec.scale_low < spec.scale_high <= 0.5
    assert spec.ingest_file_size_mb is None and spec.ingest_face_count == (4, 2_000_000)  # keep what is given


def test_malformed_category_config_is_reported():
    good = {"name": "x", "scale_range": [0.1, 0.2], "parts": {"functional": "a", "grasp": "b"},
            "functional_finger": "index"}
    assert spec_from_dict(good, source="x.yaml").scale_high == 0.2
    with pytest.raises(ConfigError, match="x.yaml: field 'scale_range'"):
        spec_from_dict({**good, "scale_range": [0.3, 0.2]}, source="x.yaml")
    with pytest.raises(ConfigError, match="functional_finger 'pinky'"):
        spec_from_dict({**good, "functional_finger": "pinky"}, source="x.yaml")
    with pytest.raises(ConfigError, match="missing field 'parts'"):
        spec_from_dict({k: v for k, v in good.items() if k != "parts"}, source="x.yaml")
    with pytest.raises(AssetError, match="category 'kettle' is unknown"):
        load_category("kettle")


def test_store_round_trip_is_exact(tmp_path):
    assets = [generate("lotion_bottle", s) for s in range(2)]
    save_assets(assets[:1], tmp_path)
    save_assets(assets[1:], tmp_path)  # merges into the existing index
    index = json.loads((tmp_path / "assets.json").read_text())
    assert [e["name"] for e in index["assets"]] == ["lotion_bottle_0000000", "lotion_bottle_0000001"]
    loaded = load_asset_dir(tmp_path)
    assert [p.name for p in list_asset_files(tmp_path)] == ["lotion_bottle_0000000.ply", "lotion_bottle_0000001.ply"]
    for a, b in zip(assets, loaded):
        assert (a.name, a.category, a.seed, a.source) == (b.name, b.category, b.seed, b.source)
        np.testing.assert_array_equal(a.vertices, b.vertices)
        np.testing.assert_array_equal(a.faces, b.faces)
        np.testing.assert_array_equal(a.face_labels, b.face_labels)
        assert a.meta["params"] == b.meta["params"]


def test_store_detects_mismatch_and_unlabelled_meshes(tmp_path):
    a, b = generate("drill", 0), generate("drill", 1)
    save_assets([a, b], tmp_path)
    (tmp_path / "drill_0000001.ply").replace(tmp_path / "drill_0000000.ply")
    with pytest.raises(AssetError, match="drill_0000000.ply: mesh does not match drill_0000000.npz"):
        load_asset(tmp_path / "drill_0000000.ply")
    bare = tmp_path / "bare"
    bare.mkdir()
    write_ply(bare / "thing.ply", a.vertices, a.faces)
    with pytest.raises(AssetError, match="pass the category"):
        load_asset_dir(bare)
    (only,) = load_asset_dir(bare, category="drill")
    assert only.face_labels is None and only.name == "thing"
    with pytest.raises(AssetError, match="no assets"):
        load_asset_dir(_empty(tmp_path))


def _empty(tmp_path):
    path = tmp_path / "empty"
    path.mkdir()
    return path

"""`adfg-warp synth --mesh-dir`: an external, unlabelled mesh is ingested, labelled by template transfer,
synthesized; a folder of several categories uses each asset's own category."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import ConfigError
from adfg_warp.objects.asset import PartLabel
from adfg_warp.objects.categories import CATEGORIES
from adfg_warp.objects.generators import generate
from adfg_warp.objects.scales import scale_sizes
from adfg_warp.objects.store import list_asset_files, save_assets, write_ply
from adfg_warp.synthesis.plan import file_objects


def test_synth_on_an_ingested_unlabelled_mesh(tmp_path, capsys):
    source = generate("spray_bottle", 7)
    # An "external" mesh: millimetres, arbitrary pose, no labels.
    rot = trimesh.transformations.rotation_matrix(0.7, [0.3, 1.0, 0.2])[:3, :3]
    mesh = trimesh.Trimesh(vertices=(source.vertices @ rot.T + [0.05, -0.02, 0.1]) * 1000.0, faces=source.faces)
    raw = tmp_path / "raw" / "bottle.stl"
    raw.parent.mkdir()
    mesh.export(raw)
    assets = tmp_path / "assets"
    assert main(["assets", "ingest", str(raw), "--category", "spray_bottle", "--out", str(assets), "--json"]) == 0
    ingest = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert ingest.get("rejected", []) == [] or not ingest["rejected"], ingest

    out = tmp_path / "g.h5"
    assert main(["synth", "--mesh-dir", str(assets), "--category", "spray_bottle", "--scale-subset", "14",
                 "--grasps", "2", "--steps", "10", "--keep-rejected", "--no-progress", "--out", str(out)]) == 0
    store = GraspStore.open(out)
    assert store.grasp_count() == 2
    objects = store.read_objects()
    assert list(objects["name"]) == ["spray_bottle_bottle"] and objects["seed"][0] == -1  # ingest names it
    vertices, _, labels = store.object_mesh(0)
    # /objects/raw_to_canonical maps the user's file (mm, posed) onto the stored mesh.
    matrix = objects["raw_to_canonical"][0]
    raw_vertices = np.asarray(trimesh.load(str(raw), force="mesh", process=False).vertices, np.float64)
    mapped = raw_vertices @ matrix[:3, :3].T + matrix[:3, 3]
    assert cKDTree(mapped).query(vertices)[0].max() < 1e-7  # stored float32
    # The transferred labels: both parts present, the functional part small.
    assert np.any(labels == PartLabel.FUNCTIONAL) and np.any(labels == PartLabel.GRASP)
    assert np.count_nonzero(labels == PartLabel.FUNCTIONAL) < np.count_nonzero(labels == PartLabel.GRASP)
    assert np.isfinite(store.read_grasps(["q"])["q"]).all()


def test_mesh_dir_errors(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["synth", "--mesh-dir", str(empty), "--category", "drill", "--out", str(tmp_path / "x.h5")]) == 2
    assert "no assets found" in capsys.readouterr().err
    assets = tmp_path / "assets"
    save_assets([generate("drill", 1)], assets)
    assert main(["synth", "--mesh-dir", str(assets), "--category", "stapler", "--out", str(tmp_path / "x.h5")]) == 2
    assert capsys.readouterr().err.strip().endswith("no asset of category stapler (its assets are drill); choose "
                                                    "--category from those")
    assert not (tmp_path / "x.h5").exists()


def test_each_stored_asset_keeps_its_own_category(tmp_path):
    mixed = tmp_path / "mixed"
    save_assets([generate("drill", 1), generate("stapler", 2), generate("drill", 3)], mixed)
    paths = list_asset_files(mixed)
    every = file_objects(paths, CATEGORIES)
    assert [(o.name, o.category) for o in every] == [("drill_0000001", "drill"), ("drill_0000003", "drill"),
                                                     ("stapler_0000002", "stapler")]
    assert [o.name for o in file_objects(paths, ("stapler",))] == ["stapler_0000002"]
    (mixed / "assets.json").unlink()  # without the index, each asset's .npz says it
    assert file_objects(list_asset_files(mixed), CATEGORIES) == every
    bare = tmp_path / "bare"
    bare.mkdir()
    write_ply(bare / "thing.ply", generate("drill", 1).vertices, generate("drill", 1).faces)
    with pytest.raises(ConfigError, match="thing.ply: no category recorded .* pass exactly one --category"):
        file_objects([bare / "thing.ply"], CATEGORIES)
    assert file_objects([bare / "thing.ply"], ("drill",))[0].category == "drill"


def test_synth_on_a_folder_of_several_categories(tmp_path, capsys):
    assets = tmp_path / "assets"
    for category, seed in (("stapler", 4), ("drill", 2)):
        assert main(["assets", "generate", "--category", category, "--count", "1", "--seed", str(seed),
                     "--out", str(assets), "--json"]) == 0
    capsys.readouterr()
    out = tmp_path / "g.h5"
    assert main(["synth", "--mesh-dir", str(assets), "--scale-subset", "0", "--grasps", "1", "--steps", "2",
                 "--keep-rejected", "--out", str(out), "--json"]) == 0  # --category: all (the default)
    assert json.loads(capsys.readouterr().out)["grasps_run"] == 2
    objects = GraspStore.open(out).read_objects()
    assert list(objects["name"]) == ["drill_0000002", "stapler_0000004"]
    assert list(objects["category"]) == ["drill", "stapler"]
    np.testing.assert_allclose(objects["scale_sizes"][:, 0], [scale_sizes(c, 15)[0] for c in ("drill", "stapler")])

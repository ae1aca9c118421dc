"""The ``adfg-warp affordance`` sub-commands end to end on tiny inputs."""

from __future__ import annotations

import json

import numpy as np
import trimesh
import yaml
from affordance_shapes import toy_drill

from adfg_warp.cli import main
from adfg_warp.objects.asset import PartLabel


def test_annotate_writes_face_labels(tmp_path, capsys):
    asset = toy_drill(4)
    mesh = tmp_path / "tmpl.obj"
    trimesh.Trimesh(asset.vertices, asset.faces, process=False).export(mesh)
    cent = asset.vertices[asset.faces].mean(axis=1)
    func = cent[asset.face_labels == PartLabel.FUNCTIONAL]
    regions = tmp_path / "regions.yaml"
    regions.write_text(yaml.safe_dump({"regions": [{"label": "functional", "shape": "sphere",
                                                     "center": func.mean(axis=0).tolist(), "radius": 0.02}]}))
    out = tmp_path / "labels.npz"
    assert main(["affordance", "annotate", str(mesh), "--from-regions", str(regions), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    labels = np.load(out)["face_labels"]
    assert labels.shape == (len(asset.faces),) and summary["faces"]["functional"] == int(np.sum(labels == 2)) > 0


def test_annotate_bad_regions_is_one_line_error(tmp_path, capsys):
    asset = toy_drill(4)
    mesh = tmp_path / "tmpl.obj"
    trimesh.Trimesh(asset.vertices, asset.faces, process=False).export(mesh)
    regions = tmp_path / "bad.yaml"
    regions.write_text("regions: [{label: functional, shape: cube}]")
    assert main(["affordance", "annotate", str(mesh), "--from-regions", str(regions), "--out",
                 str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad.yaml" in err and "shape" in err and len(err.splitlines()) == 1


def test_transfer_labels_an_asset_directory(tmp_path, capsys):
    from adfg_warp.objects import store
    from adfg_warp.objects.generators import generate

    template_dir, assets_dir = tmp_path / "template", tmp_path / "assets"
    store.save_assets([generate("spray_bottle", 0)], template_dir)
    unlabelled = []
    for seed in (1, 2):
        a = generate("spray_bottle", seed)
        unlabelled.append(type(a)(name=a.name, category=a.category, vertices=a.vertices, faces=a.faces,
                                  face_labels=None, source=a.source, seed=a.seed, meta=a.meta))
    store.save_assets(unlabelled, assets_dir)
    template_ply = store.list_asset_files(template_dir)[0]
    code = main(["affordance", "transfer", str(assets_dir), "--template", str(template_ply), "--device", "cpu",
                 "--set", "sample.point_count=1024", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["asset_count"] == 2
    for asset in store.load_asset_dir(assets_dir):
        truth = generate("spray_bottle", asset.seed).face_labels
        assert asset.face_labels is not None and np.any(asset.face_labels == PartLabel.FUNCTIONAL)
        assert np.mean(asset.face_labels == truth) > 0.8


def test_eval_prints_table_and_summary(capsys):
    code = main(["affordance", "eval", "--category", "spray_bottle", "--count", "2", "--device", "cpu",
                 "--set", "sample.point_count=1024", "--set", "sample.template_point_count=2048", "--json"])
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[0].split()[:3] == ["category", "func", "acc"] and any(line.startswith("spray_bottle") for line in out)
    summary = json.loads(out[-1])
    assert summary["categories"]["spray_bottle"]["object_count"] == 2
    assert 0.0 <= summary["func_accuracy"] <= 1.0 and 0.0 <= summary["grasp_accuracy"] <= 1.0


def test_eval_unknown_category_is_an_error(capsys):
    assert main(["affordance", "eval", "--category", "hammer", "--count", "1"]) == 2
    assert "hammer" in capsys.readouterr().err

"""`adfg-warp synth --mesh-dir`: an external, unlabelled mesh is ingested, labelled by template transfer, synthesized."""

from __future__ import annotations

import json

import numpy as np
import trimesh

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.objects.asset import PartLabel
from adfg_warp.objects.generators import generate


def test_synth_on_an_ingested_unlabelled_mesh(tmp_path, capsys):
    source = generate("spray_bottle", 7)
    # An "external" mesh: millimetres, arbitrary pose, no labels.
    rot = trimesh.transformations.rotation_matrix(0.7, [0.3, 1.0, 0.2])[:3, :3]
    mesh = trimesh.Trimesh(vertices=(source.vertices @ rot.T + [0.05, -0.02, 0.1]) * 1000.0, faces=source.faces)
    raw = tmp_path / "raw" / "bottle.stl"
    raw.parent.mkdir()
    mesh.export(raw)
    assets = tmp_path / "assets"
    assert main(["assets", "ingest", str(raw), "--category", "spray_bottle", "--out", str(assets),
                 "--file-size-mb", "none", "--json"]) == 0
    ingest = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert ingest.get("rejected", []) == [] or not ingest["rejected"], ingest

    out = tmp_path / "g.h5"
    assert main(["synth", "--mesh-dir", str(assets), "--category", "spray_bottle", "--scale-subset", "14",
                 "--grasps", "2", "--steps", "10", "--keep-rejected", "--no-progress", "--out", str(out)]) == 0
    store = GraspStore.open(out)
    assert store.grasp_count() == 2
    objects = store.read_objects()
    assert list(objects["name"]) == ["spray_bottle_bottle"] and objects["seed"][0] == -1  # ingest names it
    _, _, labels = store.object_mesh(0)
    # The transferred labels: both parts present, the functional part small.
    assert np.any(labels == PartLabel.FUNCTIONAL) and np.any(labels == PartLabel.GRASP)
    assert np.count_nonzero(labels == PartLabel.FUNCTIONAL) < np.count_nonzero(labels == PartLabel.GRASP)
    assert np.isfinite(store.read_grasps(["q"])["q"]).all()


def test_mesh_dir_errors(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["synth", "--mesh-dir", str(empty), "--category", "drill", "--out", str(tmp_path / "x.h5")]) == 2
    assert "no assets found" in capsys.readouterr().err
    assert main(["synth", "--mesh-dir", str(empty), "--category", "drill,stapler", "--out", str(tmp_path / "x.h5")]) == 2

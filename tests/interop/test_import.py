"""``dataset import``: exports of both formats read back to the same q (1e-6), wrist pose, objects and results;
foreign files without our metadata; bad input is one clear error with nothing written."""

from __future__ import annotations

import json

import numpy as np
import pytest
from interop_data import make_dataset

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands.layout import rot6d_to_matrix
from adfg_warp.rotations import quat_to_matrix


def _export_order(out, fmt):
    """Dataset rows of the exported grasps in the order the importer reads them (sorted files, records in order)."""
    if fmt == "dexgraspbench":
        files = sorted((out / "graspdata").rglob("*.npy"))
        return [int(np.load(p, allow_pickle=True).item()["adfg_row"]) for p in files]
    return [int(r["adfg"]["row"]) for p in sorted(out.glob("*.npy")) for r in np.load(p, allow_pickle=True)]


@pytest.mark.parametrize("fmt", ["dexgraspbench", "dexgraspnet"])
@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_round_trip(tmp_path, hand, fmt):
    path, _, _ = make_dataset(tmp_path / "d.h5", hand)
    out, back = tmp_path / "out", tmp_path / "back.h5"
    assert main(["dataset", "export", str(path), str(out), "--format", fmt, "--json"]) == 0
    src = out / "graspdata" if fmt == "dexgraspbench" else out
    assert main(["dataset", "import", str(src), "--format", fmt, "--hand", hand, "--out", str(back), "--json"]) == 0
    rows = _export_order(out, fmt)
    fields = ["q", "wrist_translation", "wrist_quat", "joint_angles", "scale_factor", "scale_index", "d_g",
              "validated", "valid_success", "object_index"]
    a, b = GraspStore.open(path), GraspStore.open(back)
    ga, gb = a.read_grasps(fields), b.read_grasps(fields)
    assert len(gb["q"]) == len(rows) == 4
    np.testing.assert_allclose(gb["q"], ga["q"][rows], atol=1e-6)
    np.testing.assert_allclose(gb["joint_angles"], ga["joint_angles"][rows], atol=1e-6)
    np.testing.assert_allclose(gb["wrist_translation"], ga["wrist_translation"][rows], atol=1e-6)
    np.testing.assert_allclose(quat_to_matrix(gb["wrist_quat"].astype(float)),
                               quat_to_matrix(ga["wrist_quat"][rows].astype(float)), atol=1e-6)
    np.testing.assert_allclose(rot6d_to_matrix(gb["q"][:, 3:9].astype(float)),
                               quat_to_matrix(gb["wrist_quat"].astype(float)), atol=1e-6)
    for k in ("scale_factor", "scale_index", "d_g", "validated", "valid_success"):
        np.testing.assert_array_equal(gb[k], ga[k][rows])
    oa, ob = a.read_objects(), b.read_objects()
    for i, j in zip(ga["object_index"][rows], gb["object_index"]):
        assert ob["name"][j] == oa["name"][i] and ob["category"][j] == oa["category"][i]
        np.testing.assert_array_equal(ob["raw_to_canonical"][j], oa["raw_to_canonical"][i])
        for x, y in zip(a.object_mesh(int(i)), b.object_mesh(int(j))):
            np.testing.assert_array_equal(x, y)
    assert b.attrs()["config"]["format"] == fmt


def test_foreign_files_without_our_metadata(tmp_path):
    """A DexGraspBench file as BODex writes it: no adfg_* keys, object folder with pieces only, a non-identity
    object pose; the grasp lands in the object's frame."""
    import trimesh

    obj = tmp_path / "objs" / "cube"
    (obj / "urdf" / "meshes").mkdir(parents=True)
    (obj / "info").mkdir()
    trimesh.creation.box(extents=(1, 1, 1)).export(obj / "urdf" / "meshes" / "convex_piece_000.obj")
    (obj / "info" / "simplified.json").write_text(json.dumps({"mass": 1.0, "density": 1.0, "scale": 1.0}))
    grasp = np.zeros(29)
    grasp[:3] = [0.1, 0.2, 0.334]  # root 34 mm below the palm along z (identity rotation)
    grasp[3] = 1.0
    grasp[7] = -0.2  # rh_FFJ4, flipped: our FFJ4 = +0.2
    rec = {"obj_path": str(obj), "obj_scale": 0.05, "obj_pose": np.array([0, 0, 0.3, 1, 0, 0, 0.0]),
           "pregrasp_qpos": grasp, "grasp_qpos": grasp, "squeeze_qpos": grasp}
    (tmp_path / "g" / "cube" / "scale005_pose000").mkdir(parents=True)
    np.save(tmp_path / "g" / "cube" / "scale005_pose000" / "0.npy", rec, allow_pickle=True)
    back = tmp_path / "b.h5"
    assert main(["dataset", "import", str(tmp_path / "g"), "--format", "dexgraspbench", "--hand", "shadow", "--out",
                 str(back), "--json"]) == 0
    store = GraspStore.open(back)
    g = store.read_grasps(["wrist_translation", "joint_angles", "scale_factor", "accepted", "validated"])
    np.testing.assert_allclose(g["wrist_translation"][0], [0.1, 0.2, 0.068], atol=1e-6)
    assert g["joint_angles"][0, 0] == pytest.approx(0.2) and g["scale_factor"][0] == pytest.approx(0.05)
    assert g["accepted"][0] and not g["validated"][0]
    o = store.read_objects()
    assert o["name"][0] == "cube" and o["category"][0] == "unknown"
    assert o["scale_sizes"][0][0] == pytest.approx(0.05)


def test_bad_input_is_one_clear_error(tmp_path, capsys):
    out = tmp_path / "x.h5"
    args = ["--format", "dexgraspbench", "--hand", "shadow", "--out", str(out)]
    assert main(["dataset", "import", str(tmp_path / "missing"), *args]) == 2
    assert "no such folder" in capsys.readouterr().err
    (tmp_path / "g").mkdir()
    np.save(tmp_path / "g" / "0.npy", np.arange(3))
    assert main(["dataset", "import", str(tmp_path / "g"), *args]) == 2
    err = capsys.readouterr().err
    assert "0.npy: not a DexGraspBench grasp file" in err and err.count("\n") == 1
    assert main(["dataset", "import", str(tmp_path / "g"), "--format", "dexgraspnet", "--hand", "shadow", "--out",
                 str(out)]) == 2
    assert "0.npy" in capsys.readouterr().err
    assert not out.exists()


def test_foreign_dexgraspnet_layout(tmp_path):
    """DexGraspNet's own layout: data/dataset/<code>.npy beside data/meshdata/<code>/coacd/decomposed.obj."""
    import trimesh

    from adfg_warp.hands.spec import load_hand_spec
    from adfg_warp.rotations import rpy_to_matrix

    (tmp_path / "data" / "meshdata" / "sem-Cup" / "coacd").mkdir(parents=True)
    (tmp_path / "data" / "dataset").mkdir()
    trimesh.creation.box(extents=(1, 2, 3)).export(tmp_path / "data" / "meshdata" / "sem-Cup" / "coacd" /
                                                    "decomposed.obj")
    names = [j.name for j in load_hand_spec("shadow").joints if j.movable]
    qpos = {"WRJTx": 0.1, "WRJTy": -0.2, "WRJTz": 0.3, "WRJRx": 0.4, "WRJRy": -0.5, "WRJRz": 0.6,
            **{f"robot0:{n[:-1]}{int(n[-1]) - 1}": 0.01 * k for k, n in enumerate(names)}}
    np.save(tmp_path / "data" / "dataset" / "sem-Cup.npy", np.array([{"scale": 0.08, "qpos": qpos}] * 2),
            allow_pickle=True)
    back = tmp_path / "b.h5"
    assert main(["dataset", "import", str(tmp_path / "data" / "dataset"), "--format", "dexgraspnet", "--hand",
                 "shadow", "--out", str(back), "--json"]) == 0
    g = GraspStore.open(back).read_grasps(["q", "joint_angles", "scale_factor"])
    np.testing.assert_allclose(g["q"][0, :3], [0.1, -0.2, 0.3], atol=1e-6)
    np.testing.assert_allclose(rot6d_to_matrix(g["q"][:1, 3:9].astype(float))[0],
                               rpy_to_matrix(np.array([[0.4, -0.5, 0.6]]))[0], atol=1e-6)
    np.testing.assert_allclose(g["joint_angles"][0], 0.01 * np.arange(22), atol=1e-6)
    assert g["scale_factor"][0] == pytest.approx(0.08)
    assert str(GraspStore.open(back).read_objects()["name"][0]) == "sem-Cup"

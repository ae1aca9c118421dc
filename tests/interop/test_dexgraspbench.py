"""``dataset export --format dexgraspbench``: the layout of ../shared/DEXGRASPBENCH_FORMAT.md key by key (one grasp
per file, shapes, dtypes, w-first quaternions, the tool's joint order and signs, its root frame), object folders,
pregrasp and squeeze, our results in the file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from interop_data import make_dataset

from adfg_warp.cli import main
from adfg_warp.hands.layout import rot6d_to_matrix
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.synthesis.poses import BACK_OFFS, PREGRASP_OPEN

SHADOW_ORDER = ["FFJ4", "FFJ3", "FFJ2", "FFJ1", "MFJ4", "MFJ3", "MFJ2", "MFJ1", "RFJ4", "RFJ3", "RFJ2", "RFJ1",
                "LFJ5", "LFJ4", "LFJ3", "LFJ2", "LFJ1", "THJ5", "THJ4", "THJ3", "THJ2", "THJ1"]
"""DexGraspBench's Shadow qpos[7:] (its hand XML's joint order)."""
SHADOW_FLIPPED = {"FFJ4", "MFJ4", "THJ2", "THJ1"}
ALLEGRO_ORDER = [f"{f}j{i}" for f in ("ff", "mf", "rf", "th") for i in range(4)]


def _wxyz_matrix(q):
    return quat_to_matrix(np.asarray(q, np.float64)[None, [1, 2, 3, 0]])[0]


def _export(tmp_path, hand, *extra):
    path, q, angles = make_dataset(tmp_path / f"{hand}.h5", hand)
    out = tmp_path / f"dgb_{hand}"
    assert main(["dataset", "export", str(path), str(out), "--format", "dexgraspbench", "--json", *extra]) == 0
    return out, q, angles


def _files(out: Path) -> dict[int, dict]:
    return {int(p.stem): np.load(p, allow_pickle=True).item() for p in (out / "graspdata").rglob("*.npy")}


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_layout_key_by_key(tmp_path, hand):
    out, q, angles = _export(tmp_path, hand)
    files = _files(out)
    assert sorted(files) == [0, 1, 2, 3]  # accepted rows only, one file each
    assert not list(out.glob("objects/**/*.npy"))  # DexGraspBench evaluates every *.npy below the folder it is given
    for row, rec in files.items():
        path = next((out / "graspdata").rglob(f"{row}.npy"))
        assert path.parent.name == f"scale{row % 2:03d}_pose000" and path.parent.parent.name == rec["adfg_object"]
        assert isinstance(rec["obj_path"], str) and Path(rec["obj_path"]).is_dir()
        assert (path.parent / rec["adfg_obj_dir"]).resolve() == Path(rec["obj_path"]).resolve()
        assert isinstance(rec["obj_scale"], float) and rec["obj_scale"] == pytest.approx(0.8 if row % 2 == 0 else 1.2)
        assert rec["obj_pose"].shape == (7,) and rec["obj_pose"].tolist() == [0, 0, 0, 1, 0, 0, 0]
        nq = 7 + (22 if hand == "shadow" else 16)
        for key in ("pregrasp_qpos", "grasp_qpos", "squeeze_qpos"):
            assert rec[key].shape == (nq,) and rec[key].dtype == np.float64
            assert np.linalg.norm(rec[key][3:7]) == pytest.approx(1.0)
        g = rec["grasp_qpos"]
        r_wrist = rot6d_to_matrix(np.asarray(q[row, 3:9], np.float64)[None])[0]
        if hand == "shadow":  # root = Menagerie wrist frame: rh_palm 34 mm along its z, same axes
            np.testing.assert_allclose(_wxyz_matrix(g[3:7]), r_wrist, atol=1e-6)
            np.testing.assert_allclose(g[:3], q[row, :3] - r_wrist @ [0, 0, 0.034], atol=1e-6)
            signs = np.array([-1.0 if n in SHADOW_FLIPPED else 1.0 for n in SHADOW_ORDER])
            np.testing.assert_allclose(g[7:], signs * angles[row], atol=1e-6)  # our spec order == SHADOW_ORDER
            assert rec["adfg_joint_names"] == [f"rh_{n}" for n in SHADOW_ORDER]
        else:  # palm body quat="0 1 0 1" (wxyz) in the root: R_root = R_palm · R(0,1,0,1)ᵀ
            np.testing.assert_allclose(_wxyz_matrix(g[3:7]), r_wrist @ _wxyz_matrix([0, 1, 0, 1] / np.sqrt(2)).T,
                                       atol=1e-6)
            np.testing.assert_allclose(g[:3], q[row, :3], atol=1e-6)
            np.testing.assert_allclose(g[7:], angles[row], atol=1e-6)
            assert rec["adfg_joint_names"] == ALLEGRO_ORDER
        np.testing.assert_array_equal(rec["squeeze_qpos"][:7], g[:7])  # squeeze: same wrist
        assert rec["adfg_pregrasp_back_off"] in BACK_OFFS
        assert np.linalg.norm(rec["pregrasp_qpos"][:3] - g[:3]) == pytest.approx(rec["adfg_pregrasp_back_off"])
        assert rec["adfg_row"] == row and rec["adfg_scale_index"] == row % 2
        assert rec["adfg_validated"] == (row == 0) and rec["adfg_valid_success"] == (row == 0)
        assert rec["adfg_d_ip"] == pytest.approx(0.001)
    for name in ("box_a", "box_b"):
        folder = out / "objects" / name
        info = json.loads((folder / "info" / "simplified.json").read_text())
        assert set(info) >= {"mass", "density", "scale"} and info["density"] == 1.0 and info["scale"] == 1.0
        pieces = sorted((folder / "urdf" / "meshes").iterdir())
        assert pieces and all(p.suffix == ".obj" and p.stat().st_size > 0 for p in pieces)
        assert info["mass"] == pytest.approx(np.prod((0.05, 0.03, 0.12) if name == "box_a" else (0.04, 0.04, 0.08)),
                                             rel=0.05)  # the pieces' volume at unit scale
        assert (folder / "mesh" / "simplified.obj").is_file()
    catalogue = json.loads((out / "objects.json").read_text())
    assert catalogue["box_a"]["folder"] == "objects/box_a" and catalogue["box_a"]["raw_to_canonical"][0][0] == 2.0


def test_squeeze_and_pregrasp_joints_in_the_tools_signs(tmp_path):
    """With ``--set six_axis.squeeze=uniform`` (the default is the contact squeeze, which needs the object: its own
    tests are in tests/validation/test_squeeze.py), squeeze = grasp + flex_extra (0.5, configs/validation.yaml) on our
    flexion joints, pregrasp = grasp − 0.3, both clamped to our limits, then written with DexGraspBench's signs."""
    from adfg_warp.hands.spec import load_hand_spec

    out, q, angles = _export(tmp_path, "shadow", "--set", "six_axis.squeeze=uniform")
    assert json.loads((out / "export.json").read_text())["squeeze"] == "uniform"  # the --set reached the export
    spec = load_hand_spec("shadow")
    flex = dict(spec.flexion)
    lower = np.array([j.lower for j in spec.joints if j.movable])
    upper = np.array([j.upper for j in spec.joints if j.movable])
    sign = np.array([flex.get(n, 0.0) for n in SHADOW_ORDER])
    tool_sign = np.array([-1.0 if n in SHADOW_FLIPPED else 1.0 for n in SHADOW_ORDER])
    for row, rec in _files(out).items():
        np.testing.assert_allclose(rec["squeeze_qpos"][7:] * tool_sign, np.clip(angles[row] + 0.5 * sign, lower, upper),
                                   atol=1e-6)
        np.testing.assert_allclose(rec["pregrasp_qpos"][7:] * tool_sign,
                                   np.clip(angles[row] - PREGRASP_OPEN * sign, lower, upper), atol=1e-6)


def test_second_export_reuses_the_object_folders(tmp_path):
    out, _, _ = _export(tmp_path, "allegro")
    stamp = (out / "objects" / "box_a" / "info" / "adfg.json").stat().st_mtime_ns
    assert main(["dataset", "export", str(tmp_path / "allegro.h5"), str(out), "--format", "dexgraspbench",
                 "--json"]) == 0
    assert json.loads((out / "export.json").read_text())["objects_reused"] == 2
    assert (out / "objects" / "box_a" / "info" / "adfg.json").stat().st_mtime_ns == stamp


def test_hand_option_takes_the_interop_section_of_a_yaml(tmp_path, capsys):
    """A hand YAML's interop: section is not in the dataset's stored spec; --hand names the YAML to convert with."""
    import yaml

    from adfg_warp.hands.spec import load_hand_spec, spec_to_dict

    path, q, _ = make_dataset(tmp_path / "d.h5", "allegro")
    data = spec_to_dict(load_hand_spec("allegro"))
    data["interop"] = {"dexgraspbench": {"hand": "allegro", "root": {"xyz": [0, 0, 0.05]},
                                         "joints": {f"x{n}": n for n in ALLEGRO_ORDER}}}
    custom = tmp_path / "mine.yaml"
    custom.write_text(yaml.safe_dump(data))
    out = tmp_path / "o"
    assert main(["dataset", "export", str(path), str(out), "--format", "dexgraspbench", "--hand", str(custom),
                 "--json"]) == 0
    rec = _files(out)[0]
    r_wrist = rot6d_to_matrix(np.asarray(q[0, 3:9], np.float64)[None])[0]
    np.testing.assert_allclose(rec["grasp_qpos"][:3], q[0, :3] - r_wrist @ [0, 0, 0.05], atol=1e-6)
    assert rec["adfg_joint_names"][0] == "xffj0"
    capsys.readouterr()
    assert main(["dataset", "export", str(path), str(tmp_path / "p"), "--format", "dexgraspbench", "--hand",
                 "shadow"]) == 2
    assert "joints differ" in capsys.readouterr().err and not (tmp_path / "p").exists()

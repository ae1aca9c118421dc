"""``dataset export --format usd``: stages open, prims valid, part colours per face, link poses = our FK, metadata."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import warp as wp
from grasp_data import make_dataset
from pxr import Usd, UsdGeom, UsdPhysics

from adfg_warp.cli import main as cli_main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import DatasetError
from adfg_warp.hands.fk import HandFK, link_q_to_numpy
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.usd.grasp_stage import PART_COLOURS, export_usd, select_rows

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("ds") / "d.h5")


@pytest.fixture(scope="module")
def exported(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("usd")
    return export_usd(dataset, out, select="0:6"), out


def test_select_rows():
    g = {"accepted": np.array([1, 0, 1, 0, 1, 1], bool), "validated": np.array([1, 1, 0, 0, 0, 1], bool),
         "valid_success": np.array([1, 0, 0, 0, 0, 0], bool)}
    np.testing.assert_array_equal(select_rows(None, g), [0, 2, 4, 5])
    np.testing.assert_array_equal(select_rows("0:2,4", g), [0, 1, 4])
    np.testing.assert_array_equal(select_rows(":3,accepted", g), [0, 2])
    np.testing.assert_array_equal(select_rows("validated", g), [0, 1, 5])
    np.testing.assert_array_equal(select_rows("3:,success", g), [])
    for bad in ("7", "x", "1-3"):
        with pytest.raises(DatasetError, match="--select"):
            select_rows(bad, g)


def test_stages_are_valid_and_match_fk(dataset, exported):
    summary, out = exported
    index = json.loads((out / "index.json").read_text())
    assert index["files"] == 2 and index["grasps"] == 6
    assert summary["hand_asset"] == str((REPO / "usd_assets" / "shadow.usda").resolve())  # referenced, not copied
    assert not (out / "shadow.usda").exists()
    store = GraspStore.open(dataset)
    g = store.read_grasps()
    spec = load_hand_spec("shadow")
    hand = HandModel.from_spec(spec, "cpu")
    fk = HandFK(hand, len(g["q"]), requires_grad=False)
    pos, rot = link_q_to_numpy(fk.forward(wp.array(g["q"], dtype=float, device="cpu")))
    frames = 0
    for name, entry in index["stages"].items():
        stage = Usd.Stage.Open(str(out / entry["stage"]))
        assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
        prims = list(stage.Traverse())
        assert all(p.IsValid() for p in prims)
        assert stage.GetPrimAtPath("/World/hand").HasAPI(UsdPhysics.ArticulationRootAPI)
        bodies = [p for p in prims if p.HasAPI(UsdPhysics.RigidBodyAPI)]
        assert [p.GetName() for p in bodies] == list(spec.link_names)
        assert all(UsdPhysics.RigidBodyAPI(p) and UsdPhysics.MassAPI(p).GetMassAttr().Get() > 0 for p in bodies)
        joints = [p for p in prims if p.IsA(UsdPhysics.Joint)]
        assert joints and all(UsdPhysics.Joint(p).GetBody1Rel().GetTargets() for p in joints)
        colliders = [p for p in prims if p.HasAPI(UsdPhysics.CollisionAPI)]
        assert colliders and all(p.IsA(UsdGeom.Gprim) for p in colliders)
        assert all(0 < UsdGeom.Gprim(p).GetDisplayOpacityPrimvar().Get()[0] < 1 for p in colliders)  # translucent
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/object/mesh"))
        obj = store.read_objects()["name"].tolist().index(name)
        _, faces, labels = store.object_mesh(obj)
        colour = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("displayColor")
        assert colour.GetInterpolation() == UsdGeom.Tokens.uniform
        colours = np.array(colour.Get())
        assert len(colours) == len(faces) == len(mesh.GetFaceVertexCountsAttr().Get())
        np.testing.assert_allclose(colours, [PART_COLOURS[int(lab)] for lab in labels], atol=1e-6)
        meta = stage.GetPrimAtPath("/World/grasp")
        assert stage.GetEndTimeCode() == len(entry["rows"]) - 1
        for frame, row in enumerate(entry["rows"]):
            t = Usd.TimeCode(frame)
            cache = UsdGeom.XformCache(t)
            for l, link in enumerate(spec.link_names):
                m = np.array(cache.GetLocalToWorldTransform(stage.GetPrimAtPath(f"/World/hand/links/{link}")))
                np.testing.assert_allclose(m[3, :3], pos[row, l], atol=1e-5, err_msg=f"{name} frame {frame} {link}")
                np.testing.assert_allclose(m[:3, :3].T, rot[row, l], atol=1e-5)
            s = np.array(cache.GetLocalToWorldTransform(stage.GetPrimAtPath("/World/object")))
            np.testing.assert_allclose(np.diag(s)[:3], g["scale_factor"][row], rtol=1e-6)
            assert meta.GetAttribute("adfg:row").Get(t) == row
            for key in ("d_g", "d_f", "d_ip", "d_sp"):
                assert meta.GetAttribute(f"adfg:{key}").Get(t) == pytest.approx(float(g[key][row]), rel=1e-7)
            assert meta.GetAttribute("adfg:validated").Get(t) == bool(g["validated"][row])
            assert meta.GetAttribute("adfg:success").Get(t) == bool(g["valid_success"][row])
            angles = stage.GetPrimAtPath("/World/hand").GetAttribute("adfg:jointAngles").Get(t)
            np.testing.assert_allclose(np.array(angles), g["joint_angles"][row], rtol=1e-7)
            frames += 1
        validated = np.array(entry["rows"])[g["validated"][entry["rows"]]]
        sr = meta.GetAttribute("adfg:SR")
        assert sr.IsValid() == bool(len(validated))
        if len(validated):
            assert sr.Get() == pytest.approx(g["valid_success"][validated].mean())
    assert frames == 6


def test_cli_usd_select_and_refusal(dataset, tmp_path, capsys):
    assert cli_main(["dataset", "export", str(dataset), str(tmp_path / "o"), "--format", "usd", "--select",
                     "validated", "--json"]) == 0
    index = json.loads((tmp_path / "o" / "index.json").read_text())
    assert sorted(r for e in index["stages"].values() for r in e["rows"]) == [0, 3]
    code = cli_main(["dataset", "export", str(dataset), str(tmp_path / "p"), "--format", "usd",
                     "--select", "4:5,success"])
    assert code == 2
    assert "picks no grasp" in capsys.readouterr().err
    assert cli_main(["dataset", "export", str(dataset), str(tmp_path / "q"), "--format", "dexgraspnet",
                     "--select", "0"]) == 2
    assert "--select applies to --format usd or html" in capsys.readouterr().err
    assert cli_main(["dataset", "export", str(tmp_path / "none.h5"), str(tmp_path / "r"), "--format", "usd"]) == 2


def test_custom_hand_gets_its_own_asset(tmp_path):
    def widen(d):
        d["joints"][1]["limits"] = [0.0, 1.7]

    dataset = make_dataset(tmp_path / "c.h5", count=2, spec_edit=widen)
    summary = export_usd(dataset, tmp_path / "o", select="0:2")
    assert summary["hand_asset"] == str((tmp_path / "o" / "shadow.usda").resolve())
    stage = Usd.Stage.Open(str(tmp_path / "o" / summary["stages"][next(iter(summary["stages"]))]["stage"]))
    joint = UsdPhysics.RevoluteJoint(stage.GetPrimAtPath("/World/hand/joints/FFJ3"))
    assert joint.GetUpperLimitAttr().Get() == pytest.approx(np.degrees(1.7), rel=1e-6)

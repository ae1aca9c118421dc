"""Recorded six-axis motion as USD: ``validate --record --select`` and ``dataset export --format usd --motion``.

The stages open with pxr, every prim is valid, the referenced hand keeps its UsdPhysics bodies and joints, frame 0
equals the Newton state the recorder was shown (1e-5 m), only the chosen grasps are recorded, stored verdicts stay
as they were, and bad rows exit 2 with nothing written.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from motion_data import SHORT, STORED_RESULTS, make_box_dataset
from pxr import Usd, UsdGeom, UsdPhysics

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands.spec import load_hand_spec
from adfg_warp.rotations import quat_to_matrix
from adfg_warp.validation import record


@pytest.fixture
def seen(monkeypatch):
    """The ``state.body_q`` of every recorder call (host copies), in call order."""
    shown = []
    original = record.UsdRecorder.__call__

    def spy(self, model, state, time):
        shown.append(state.body_q.numpy().astype(np.float64))
        original(self, model, state, time)

    monkeypatch.setattr(record.UsdRecorder, "__call__", spy)
    return shown


def _check_stage(path, rows, first_state, link_names):
    """Open the motion stage; every prim valid; groups = ``rows``; frame 0 = ``first_state`` (the Newton body_q)."""
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z and UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    prims = list(stage.Traverse())
    assert prims and all(p.IsValid() for p in prims)
    groups = [p for p in stage.GetPrimAtPath("/World").GetChildren() if p.GetName().startswith("grasp_")]
    assert sorted(p.GetAttribute("adfg:row").Get() for p in groups) == sorted(rows)
    assert sorted(p.GetName() for p in groups) == sorted(f"grasp_{r}" for r in rows)
    bodies = [p for p in prims if p.HasAPI(UsdPhysics.RigidBodyAPI)]
    assert len(bodies) == len(rows) * len(link_names)
    joints = [p for p in prims if p.IsA(UsdPhysics.Joint)]
    for j in joints:  # the reference remaps the joints' bodies into each grasp's copy of the hand
        target = UsdPhysics.Joint(j).GetBody1Rel().GetTargets()[0]
        assert stage.GetPrimAtPath(target).HasAPI(UsdPhysics.RigidBodyAPI)
        assert str(target).startswith(str(j.GetPath().GetParentPath().GetParentPath()))
    meshes = [p for p in prims if p.IsA(UsdGeom.Mesh) and p.GetPath().name == "mesh"]
    assert len(meshes) == len(rows)
    for mesh in meshes:
        colours = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("displayColor")
        assert colours.GetInterpolation() == UsdGeom.Tokens.uniform
        assert len(colours.Get()) == len(UsdGeom.Mesh(mesh).GetFaceVertexCountsAttr().Get())
    assert stage.GetEndTimeCode() > stage.GetStartTimeCode()
    cache = UsdGeom.XformCache(Usd.TimeCode(0))
    labels = None
    for w, group in enumerate(sorted(groups, key=lambda p: rows.index(p.GetAttribute("adfg:row").Get()))):
        offset = np.array(cache.GetLocalToWorldTransform(group))[3, :3]
        prims_w = [stage.GetPrimAtPath(f"{group.GetPath()}/hand/links/{n}") for n in link_names]
        prims_w.append(stage.GetPrimAtPath(f"{group.GetPath()}/object"))
        labels = labels or len(prims_w)
        body_q = first_state[w * (len(first_state) // len(rows)):][:labels]  # a world's hand links, then its object
        for prim, q in zip(prims_w, body_q):
            m = np.array(cache.GetLocalToWorldTransform(prim))
            np.testing.assert_allclose(m[3, :3] - offset, q[:3], atol=1e-5, err_msg=str(prim.GetPath()))
            np.testing.assert_allclose(m[:3, :3].T, quat_to_matrix(q[3:]), atol=1e-5, err_msg=str(prim.GetPath()))
    return stage


def test_validate_record_select_records_the_chosen_grasps_only(tmp_path, capsys, seen):
    """Rows 0 (validated) and 2 (not): both recorded, row 1 not; row 0's stored results unchanged, row 2 validated."""
    data = make_box_dataset(tmp_path / "d.h5")
    before = GraspStore.open(data).read_grasps(STORED_RESULTS)
    out = tmp_path / "rec" / "run.usda"
    assert main(["validate", str(data), "--device", "cpu", "--json", "--record", str(out), "--select", "0,2",
                 *SHORT]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["recorded_rows"] == [0, 2] and summary["validated"] == 1 and summary["already_validated"] == 1
    assert summary["recorded_frames"] == len(seen) > 5
    after = GraspStore.open(data).read_grasps(STORED_RESULTS)
    for name in STORED_RESULTS:
        assert after[name][:2].tobytes() == before[name][:2].tobytes(), name  # row 0 kept, row 1 never simulated
    assert after["validated"][2] and not after["validated"][1]
    stage = _check_stage(out, [0, 2], seen[0], load_hand_spec("allegro").link_names)
    assert not (tmp_path / "rec" / "allegro.usda").exists()  # the packaged hand is referenced, not copied
    assert stage.GetPrimAtPath("/World/grasp_2").GetAttribute("adfg:success").Get() == bool(after["valid_success"][2])


def test_export_usd_motion_writes_the_stage_and_leaves_the_dataset(tmp_path, capsys, seen):
    data = make_box_dataset(tmp_path / "d.h5")
    before = data.read_bytes()
    out = tmp_path / "usd"
    assert main(["dataset", "export", str(data), str(out), "--format", "usd", "--select", "1:3", "--motion",
                 "--device", "cpu", "--json", *SHORT]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    index = json.loads((out / "index.json").read_text())
    assert index["motion"] == str(out / "motion.usda") and index["motion_rows"] == [1, 2] == summary["motion_rows"]
    assert index["motion_frames"] == len(seen) and len(index["motion_success"]) == 2
    assert [r for e in index["stages"].values() for r in e["rows"]] == [1, 2]  # the posed stage of the same rows
    _check_stage(out / "motion.usda", [1, 2], seen[0], load_hand_spec("allegro").link_names)
    assert data.read_bytes() == before


@pytest.mark.parametrize("argv, message", [
    (["validate", "{data}", "--record", "{out}", "--select", "5"], "row 5 is out of range"),
    (["validate", "{data}", "--record", "{out}", "--select", "0,x"], "cannot read 'x'"),
    (["validate", "{data}", "--record", "{out}", "--select", "2,success"], "picks no grasp"),
    (["validate", "{data}", "--select", "0:2", "--all"], "--select and --all"),
    (["dataset", "export", "{data}", "{out}", "--format", "usd", "--motion", "--select", "9"], "out of range"),
    (["dataset", "export", "{data}", "{out}", "--format", "html", "--motion"], "--motion applies to --format usd"),
])
def test_bad_rows_exit_2_and_write_nothing(tmp_path, capsys, argv, message):
    data = make_box_dataset(tmp_path / "d.h5")
    before = data.read_bytes()
    out = tmp_path / "out" / "run.usda"
    code = main([a.format(data=data, out=out) for a in argv] + ["--device", "cpu", *SHORT])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists() and data.read_bytes() == before


def test_a_recording_holds_one_batch(tmp_path, capsys):
    data = make_box_dataset(tmp_path / "d.h5")
    code = main(["validate", str(data), "--device", "cpu", "--record", str(tmp_path / "r.usda"), "--select", "0:3",
                 "--set", "six_axis.worlds_per_batch=2"])
    assert code == 2 and "at most 2" in capsys.readouterr().err
    assert not (tmp_path / "r.usda").exists()


def test_validate_select_without_record_validates_the_chosen_rows(tmp_path, capsys):
    """``--select`` alone chooses what is validated: row 2 (rejected, so outside the default) and nothing else."""
    data = make_box_dataset(tmp_path / "d.h5")
    assert main(["validate", str(data), "--device", "cpu", "--json", "--select", "1:3,validated", *SHORT]) == 0
    assert json.loads(capsys.readouterr().out)["validated"] == 0  # no row of 1:3 is validated: nothing picked
    assert main(["validate", str(data), "--device", "cpu", "--json", "--select", "2", *SHORT]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["validated"] == 1 and summary["recorded_rows"] == []
    assert GraspStore.open(data).read_grasps(["validated"])["validated"].tolist() == [True, False, True]

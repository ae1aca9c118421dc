"""The HDF5 store: schema, commit/resume bookkeeping, rollback of uncommitted rows, rebuild from the journal."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import DatasetError

DOF, JOINTS = 4, 5


def _make(path, **kw):
    return GraspStore.create(path, hand="toy", hand_spec="name: toy", joint_names=[f"j{i}" for i in range(JOINTS)],
                             dof_names=[f"d{i}" for i in range(DOF)], functional_fingers=["index"],
                             loss_terms=["f", "g"], scale_count=3, config={"a": 1}, plan_hash="abc", **kw)


def _obj(name, n=4):
    rng = np.random.default_rng(len(name))
    return {"name": name, "category": "drill", "source": "procedural", "seed": 7, "extent": 0.2,
            "scale_sizes": np.array([0.1, 0.2, 0.3]), "vertices": rng.normal(size=(n, 3)),
            "faces": np.array([[0, 1, 2], [0, 2, 3]]), "face_labels": np.array([1, 2])}


def _grasps(unit, count, obj):
    return {"q": np.full((count, 9 + DOF), unit, np.float32), "object_name": [obj] * count,
            "scale_index": np.full(count, unit % 3), "unit_id": np.full(count, unit), "d_g": np.arange(count) * 0.1}


def test_commit_and_read_back(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 3, "a"), [_obj("a")])
    store.commit_unit(1, _grasps(1, 2, "b"), [_obj("a"), _obj("b", 5)])  # "a" again: stored once
    g = store.read_grasps(["q", "object_index", "d_g", "validated", "d_ip"])
    assert g["q"].shape == (5, 9 + DOF)
    np.testing.assert_array_equal(g["object_index"], [0, 0, 0, 1, 1])
    assert not g["validated"].any() and np.isnan(g["d_ip"]).all()  # fill values for fields not given
    objs = store.read_objects()
    assert list(objs["name"]) == ["a", "b"]
    v, f, lab = store.object_mesh(1)
    assert v.shape == (5, 3) and f.shape == (2, 3) and list(lab) == [1, 2]
    assert store.committed_units() == {0, 1}
    assert store.attrs()["joint_names"] == [f"j{i}" for i in range(JOINTS)]


def test_refuses_to_overwrite(tmp_path):
    _make(tmp_path / "d.h5")
    with pytest.raises(DatasetError, match="exists"):
        _make(tmp_path / "d.h5")


def test_uncommitted_rows_are_rolled_back(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 3, "a"), [_obj("a")])
    # Simulate a writer killed after appending rows but before recording progress.
    with h5py.File(store.path, "a") as f:
        for ds in f["grasps"].values():
            ds.resize(ds.shape[0] + 4, axis=0)
    (store.journal / "unit_00000000.npz").unlink()  # the rollback must not need the journal
    store = GraspStore.open(store.path)
    assert store.grasp_count() == 3


def test_rebuild_from_journal_when_file_is_corrupt(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 3, "a"), [_obj("a")])
    store.commit_unit(1, _grasps(1, 2, "b"), [_obj("b")])
    before = store.read_grasps()
    store.path.write_bytes(b"\x00" * 100)  # a killed write left garbage
    (store.journal / "unit_00000002.tmp.npz").write_bytes(b"half")  # and a half-written journal entry
    store = GraspStore.open(store.path)
    after = store.read_grasps()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k])


def test_journal_units_missing_from_file_are_reappended(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 3, "a"), [_obj("a")])
    store.commit_unit(1, _grasps(1, 2, "b"), [_obj("b")])
    with h5py.File(store.path, "a") as f:  # drop unit 1 from the file: killed before its append finished
        for k in f["progress"]:
            f["progress"][k].resize(1, axis=0)
    store = GraspStore.open(store.path)
    assert store.grasp_count() == 5 and store.committed_units() == {0, 1}


def test_mark_complete_removes_journal(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 1, "a"), [_obj("a")])
    store.mark_complete()
    assert not store.journal.exists() and store.attrs()["complete"]


def test_not_a_dataset(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "something-else"
    with pytest.raises(DatasetError, match="not an adfg-warp grasp dataset"):
        GraspStore.open(path)
    with pytest.raises(DatasetError, match="no such dataset"):
        GraspStore.open(tmp_path / "missing.h5")


def test_unknown_object_name(tmp_path):
    store = _make(tmp_path / "d.h5")
    with pytest.raises(DatasetError, match="refers to object 'zzz'"):
        store.commit_unit(0, _grasps(0, 1, "zzz"), [])


def test_update_grasps_in_place(tmp_path):
    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _grasps(0, 4, "a"), [_obj("a")])
    store.update_grasps(np.array([3, 1]), {"validated": np.array([True, True]),
                                           "valid_displacement": np.full((2, 6), 0.01)})
    g = store.read_grasps(["validated", "valid_displacement"])
    assert list(g["validated"]) == [False, True, False, True]
    np.testing.assert_allclose(g["valid_displacement"][1], 0.01)


def _full_grasps(unit, count, obj):
    rng = np.random.default_rng(unit)
    quat = rng.normal(size=(count, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return dict(_grasps(unit, count, obj), wrist_quat=quat, wrist_translation=rng.normal(size=(count, 3)),
                joint_angles=rng.uniform(-1, 1, size=(count, JOINTS)), accepted=np.arange(count) % 2 == 0,
                reject_mask=np.where(np.arange(count) % 2 == 0, 0, 1 << 1), scale_factor=np.full(count, 0.5))


def test_stats(tmp_path):
    """Counts and filter pass rates; the exports are tested in tests/interop (the layouts the tools load)."""
    from adfg_warp.cli import main
    from adfg_warp.dataset.export import dataset_stats

    store = _make(tmp_path / "d.h5")
    store.commit_unit(0, _full_grasps(0, 4, "a"), [_obj("a")])
    stats = dataset_stats(store.path)
    assert stats["grasps"] == 4 and stats["accepted"] == 2
    assert stats["filters"]["d_f"]["failed"] == 2 and stats["filters"]["d_g"]["failed"] == 0
    assert stats["cells"]["toy/drill/scale00"]["grasps"] == 4
    assert main(["dataset", "stats", str(store.path)]) == 0


def test_export_bad_format_is_a_clear_error(tmp_path, capsys):
    from adfg_warp.cli import main

    store = _make(tmp_path / "d.h5")
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "export", str(store.path), str(tmp_path / "x"), "--format", "nope"])
    assert exc.value.code == 2
    assert main(["dataset", "stats", str(tmp_path / "missing.h5")]) == 2
    assert "no such dataset" in capsys.readouterr().err

"""Checksums, journal repair, the writer lock, journalled updates, `dataset verify|repair`, stats basis, exports."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from test_store import _full_grasps, _grasps, _make, _obj

from adfg_warp.cli import main
from adfg_warp.dataset.export import dataset_stats
from adfg_warp.dataset.integrity import digest
from adfg_warp.dataset.store import GraspStore
from adfg_warp.errors import DatasetError


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _two_units(path, complete=False):
    store = _make(path)
    store.commit_unit(0, _full_grasps(0, 3, "a"), [_obj("a")], synthesized=np.array([0, 2, 0, 2, 2, 6]))
    store.commit_unit(1, _full_grasps(1, 4, "b"), [_obj("b", 6)], synthesized=np.array([0, 0, 1, 2]))
    if complete:
        store.mark_complete()
    store.close()
    return store


def _poke(path, field, row, value):
    """Change one stored value behind the store's back (what a torn HDF5 write does)."""
    with h5py.File(path, "a") as f:
        f[field][row] = value


def test_digest_sees_dtype_shape_and_bytes():
    a = np.arange(6, dtype=np.float32)
    assert digest(a) == digest(a.copy())
    assert digest(a) != digest(a.astype(np.float64))
    assert digest(a) != digest(a.reshape(2, 3))
    b = a.copy()
    b[3] = np.nextafter(b[3], np.float32(10))  # one ulp
    assert digest(a) != digest(b)


def test_damage_is_rewritten_from_the_journal_on_open(tmp_path):
    store = _two_units(tmp_path / "d.h5")
    before = store.read_grasps()
    objects = store.read_objects()
    _poke(store.path, "grasps/d_g", 1, 99.0)  # unit 0's row: committed long before
    _poke(store.path, "objects/vertices", 2, [9.0, 9.0, 9.0])
    report = store.verify()
    assert not report.intact and sorted(report.damaged) == [0]
    assert "grasps/d_g" in report.damaged[0] and "objects/vertices" in report.damaged[0]
    store = GraspStore.open(store.path)  # a resume: checks, rebuilds from the journal
    after = store.read_grasps()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)
    np.testing.assert_array_equal(objects["raw_to_canonical"], store.read_objects()["raw_to_canonical"])
    assert store.verify().clean


def test_half_written_progress_row_is_rolled_back(tmp_path):
    store = _two_units(tmp_path / "d.h5")
    with h5py.File(store.path, "a") as f:  # killed after the digest row, before the unit_id row of a third unit
        for name in ("digest", "bounds"):
            ds = f["progress"][name]
            ds.resize(ds.shape[0] + 1, axis=0)
    assert store.verify().trailing
    store = GraspStore.open(store.path)
    assert store.verify().clean and store.grasp_count() == 7 and store.committed_units() == {0, 1}


def test_unreadable_file_is_rebuilt_from_the_journal(tmp_path):
    store = _two_units(tmp_path / "d.h5")
    before = store.read_grasps()
    raw = bytearray(store.path.read_bytes())
    raw[len(raw) // 2: len(raw) // 2 + 4096] = b"\xff" * 4096  # what "filter returned failure" files look like
    store.path.write_bytes(bytes(raw))
    store = GraspStore.open(store.path)
    after = store.read_grasps()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)


def test_complete_file_damage_is_reported_not_hidden(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5", complete=True)
    assert not store.journal.exists()
    assert main(["dataset", "verify", str(store.path)]) == 0
    _poke(store.path, "grasps/q", 5, np.full(13, 7.0))  # unit 1 (rows 3..6)
    sha = _sha(store.path)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "verify", str(store.path)])
    assert exc.value.code == 1
    out = capsys.readouterr().out
    assert "DAMAGED" in out and "unit 1: damaged: grasps/q" in out
    with pytest.raises(SystemExit) as exc:  # no journal: nothing to rewrite it from
        main(["dataset", "repair", str(store.path)])
    assert exc.value.code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unit(s) [1]" in err[0] and "nothing was changed" in err[0]
    assert _sha(store.path) == sha


def test_repair_command_rewrites_from_journal(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5")
    good = store.read_grasps(["q"])["q"]
    _poke(store.path, "grasps/q", 0, np.full(13, 5.0))
    with pytest.raises(SystemExit):
        main(["dataset", "verify", str(store.path)])
    capsys.readouterr()
    assert main(["dataset", "repair", str(store.path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["repaired"] and summary["rewritten_units"] == [0]
    np.testing.assert_array_equal(GraspStore.open(store.path).read_grasps(["q"])["q"], good)
    assert main(["dataset", "repair", str(store.path)]) == 0
    assert "nothing to repair" in capsys.readouterr().out


def test_unreadable_file_without_journal_is_one_line_error(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5", complete=True)
    store.path.write_bytes(store.path.read_bytes()[:2000])
    sha = _sha(store.path)
    for argv in (["dataset", "stats", str(store.path)], ["validate", str(store.path), "--device", "cpu"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "d.h5" in err[0] and "verify" in err[0]
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "verify", str(store.path)])
    assert exc.value.code == 1 and "cannot be read" in capsys.readouterr().out
    assert _sha(store.path) == sha
    assert main(["dataset", "verify", str(tmp_path / "none.h5")]) == 2


def test_second_writer_is_refused_and_nothing_changes(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5")
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from adfg_warp.dataset.store import GraspStore; "
        f"s = GraspStore.open({str(store.path)!r}, write=True); print('held', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        sha = _sha(store.path)
        t0 = time.monotonic()
        with pytest.raises(DatasetError, match=f"in use by pid {holder.pid}"):
            GraspStore.open(store.path).commit_unit(2, _grasps(2, 1, "a"), [])
        assert time.monotonic() - t0 < 2  # a writer is not waited for
        assert main(["dataset", "repair", str(store.path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"in use by pid {holder.pid}" in err[0] and "nothing was changed" in err[0]
        assert main(["dataset", "stats", str(store.path)]) == 2  # readers do not see half-written rows either
        capsys.readouterr()
        assert main(["validate", str(store.path), "--device", "cpu"]) == 2  # refused before any simulation
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"in use by pid {holder.pid}" in err[0]
        assert _sha(store.path) == sha
    finally:
        holder.kill()
        holder.wait()
    GraspStore.open(store.path).commit_unit(2, _grasps(2, 1, "a"), [])  # the kernel dropped the dead holder's lock
    assert GraspStore.open(store.path).committed_units() == {0, 1, 2}


def test_updates_never_write_into_the_committed_file(tmp_path):
    store = _two_units(tmp_path / "d.h5", complete=True)
    old = tmp_path / "old.h5"
    os.link(store.path, old)  # the inode the update must leave alone
    sha = _sha(old)
    store.update_grasps(np.array([4, 0]), {"validated": np.array([True, True]),
                                           "valid_displacement": np.full((2, 6), 0.25)})
    assert _sha(old) == sha and os.stat(old).st_ino != os.stat(store.path).st_ino
    g = GraspStore.open(store.path).read_grasps(["validated", "valid_displacement"])
    assert g["validated"].tolist() == [True, False, False, False, True, False, False]
    assert GraspStore.open(store.path).verify().clean  # the unit checksums follow the update
    assert not store.journal.exists()


def test_journalled_update_is_applied_after_a_kill(tmp_path):
    from adfg_warp.dataset.journal import Journal

    store = _two_units(tmp_path / "d.h5", complete=True)
    Journal(store.path).write_update(np.array([2]), {"valid_success": np.array([True])})  # killed right after
    assert store.verify().pending_updates == 1
    assert GraspStore.open(store.path).read_grasps(["valid_success"])["valid_success"][2]
    assert not store.journal.exists()


def test_update_on_an_unfinished_file_updates_its_journal(tmp_path):
    store = _two_units(tmp_path / "d.h5")
    store.update_grasps(np.array([5]), {"q": np.full((1, 13), 3.0, np.float32)})
    store.path.write_bytes(b"\0" * 64)  # rebuilt from the journal: the update must survive
    assert GraspStore.open(store.path).read_grasps(["q"])["q"][5, 0] == 3.0


def test_bad_updates_change_nothing(tmp_path):
    store = _two_units(tmp_path / "d.h5", complete=True)
    sha = _sha(store.path)
    for rows, values, match in ((np.array([1]), {"nope": np.ones(1)}, "cannot update grasp field 'nope'"),
                                (np.array([1]), {"object_index": np.ones(1)}, "cannot update"),
                                (np.array([99]), {"validated": np.ones(1, bool)}, "distinct and in 0..6"),
                                (np.array([1, 1]), {"validated": np.ones(2, bool)}, "distinct"),
                                (np.array([1]), {"valid_rotation": np.ones((1, 5))}, "shape")):
        with pytest.raises(DatasetError, match=match):
            store.update_grasps(rows, values)
    assert _sha(store.path) == sha and not store.journal.exists()


def test_duplicate_unit_is_refused(tmp_path):
    store = _two_units(tmp_path / "d.h5")
    with pytest.raises(DatasetError, match="unit 1 is already in the dataset"):
        store.commit_unit(1, _grasps(1, 2, "a"), [])
    assert store.grasp_count() == 7


def test_stats_pass_rates_are_over_what_was_synthesized(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5")
    store.update_grasps(np.array([0, 1, 3]), {"validated": np.ones(3, bool),
                                              "valid_success": np.array([True, False, True]),
                                              "valid_func_success": np.array([True, False, False])})
    stats = dataset_stats(store.path)
    # unit 0 synthesized 6 grasps (masks 0, 2, 0, 2, 2, 6), unit 1 four (0, 0, 1, 2): 10 in all, 5 failed d_f.
    assert stats["filter_basis"] == "synthesized" and stats["synthesized"] == 10
    assert stats["filters"]["d_f"]["failed"] == 5 and stats["filters"]["d_f"]["pass_rate"] == pytest.approx(0.5)
    assert stats["filters"]["d_g"]["failed"] == 1 and stats["filters"]["d_ip"]["failed"] == 1
    assert stats["synthesized_accepted"] == 4
    cell = stats["cells"]["toy/drill/scale00"]
    assert cell["validated"] == 2 and cell["sr"] == 0.5 and cell["sr_func"] == 0.5
    assert main(["dataset", "stats", str(store.path)]) == 0
    out = capsys.readouterr().out
    assert "of 10 grasps synthesized" in out and "SR_func" in out
    other = _make(tmp_path / "old.h5")  # a writer that did not say what it synthesized
    other.commit_unit(0, _full_grasps(0, 4, "a"), [_obj("a")])
    assert dataset_stats(other.path)["filter_basis"] == "stored rows"


def test_raw_to_canonical_is_stored(tmp_path):
    store = _make(tmp_path / "d.h5")
    ingested = dict(_obj("a"), raw_to_canonical=np.diag([0.001, 0.001, 0.001, 1.0]))
    store.commit_unit(0, _full_grasps(0, 2, "a"), [ingested, _obj("b")])
    store.commit_unit(1, dict(_full_grasps(1, 2, "b"), accepted=np.ones(2, bool)), [])
    r2c = store.read_objects()["raw_to_canonical"]
    assert r2c.shape == (2, 4, 4) and r2c.dtype == np.float64
    np.testing.assert_array_equal(r2c[0], np.diag([0.001, 0.001, 0.001, 1.0]))
    np.testing.assert_array_equal(r2c[1], np.eye(4))  # procedural: identity
    # The exports carry it too: tests/interop (DexGraspBench catalogue, import round trip of both formats).
    with pytest.raises(DatasetError, match="raw_to_canonical has shape"):
        store.commit_unit(2, _grasps(2, 1, "c"), [dict(_obj("c"), raw_to_canonical=np.eye(3))])
    assert store.committed_units() == {0, 1} and not (store.journal / "unit_00000002.npz").exists()


def test_no_in_place_write_without_a_journal(tmp_path):
    store = _two_units(tmp_path / "d.h5", complete=True)
    sha = _sha(store.path)
    store.mark_complete()  # a re-run of a finished command: nothing to do, nothing written
    assert _sha(store.path) == sha
    with pytest.raises(DatasetError, match="has no journal"):
        store.commit_unit(2, _grasps(2, 1, "a"), [])
    assert _sha(store.path) == sha


def test_file_from_before_checksums_reads_and_verifies_its_structure(tmp_path, capsys):
    store = _two_units(tmp_path / "d.h5", complete=True)
    before = store.read_grasps()
    with h5py.File(store.path, "a") as f:  # the layout of e57eda8: no digests, counts or raw_to_canonical
        p = f["progress"]
        bounds = p["bounds"][:]
        for name in ("bounds", "digest", "synthesized"):
            del p[name]
        for k, name in enumerate(("row_start", "row_stop", "object_start", "object_stop")):
            p[name] = bounds[:, k]
        del f["objects/raw_to_canonical"]
    store = GraspStore.open(store.path)
    after = store.read_grasps()
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)
    np.testing.assert_array_equal(store.read_objects()["raw_to_canonical"], np.tile(np.eye(4), (2, 1, 1)))
    report = store.verify()
    assert report.intact and not report.checksums and report.units == [0, 1]
    assert dataset_stats(store.path)["filter_basis"] == "stored rows"
    assert main(["dataset", "verify", str(store.path)]) == 0
    assert "structure only" in capsys.readouterr().out

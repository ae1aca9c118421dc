"""``adfg-warp validate`` on a tiny HDF5 store: results are written back, --record writes a playable USD stage,
the bar moves within a batch on stderr, and with --json stdout holds the JSON line only."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
from pxr import Usd
from validation_cases import ENCLOSE, OPEN, allegro_store

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore, grasp_fields
from adfg_warp.hands.spec import load_hand_spec

RESULT_FIELDS = ["validated", "valid_success", "valid_func_success", "valid_displacement", "valid_rotation",
                 "valid_func_force"]


def _store(path: Path) -> None:
    spec = load_hand_spec("allegro")
    store, obj = allegro_store(path)
    grasps = {"object_name": np.array([obj["name"]] * 2, dtype=object), "q": np.stack([ENCLOSE, OPEN]),
              "scale_factor": np.ones(2, np.float32), "accepted": np.ones(2, bool),
              "functional_finger": np.zeros(2, np.int16)}
    assert set(grasps) - {"object_name"} <= set(grasp_fields(spec.dof_count, spec.dof_count))
    store.commit_unit(0, grasps, [obj])


def test_validate_command_writes_results_and_record(tmp_path, capsys):
    data = tmp_path / "data.h5"
    _store(data)
    record = tmp_path / "run.usda"
    rc = main(["validate", str(data), "--device", "cpu", "--json", "--record", str(record),
               "--set", "six_axis.settle_time=0.2", "--set", "six_axis.phase_time=0.2",
               "--set", "six_axis.max_settle_displacement=0.05",  # ENCLOSE's closing moves the box 3.3 cm
               "--set", "six_axis.squeeze=uniform"])  # ENCLOSE is made for it (test_six_axis.py)
    assert rc == 0
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    assert len(lines) == 1, captured.out  # the JSON line only: no bar, nothing Newton prints (saving the stage)
    summary = json.loads(lines[0])
    assert "%|" not in captured.err and "grasps done" not in captured.err  # --json: no bar on stderr either
    assert summary["validated"] == 2 and summary["success"] == 1 and summary["recorded_grasps"] == 2
    assert set(summary["timings_s"]) == {"build", "settle", "push"} and summary["timings_s"]["push"] > 0
    g = GraspStore.open(data).read_grasps(["validated", "valid_success", "valid_displacement", "valid_func_force"])
    assert g["validated"].all()
    assert list(g["valid_success"]) == [True, False]
    assert np.all(np.isfinite(g["valid_displacement"][0]))
    stage = Usd.Stage.Open(str(record))
    assert stage.GetEndTimeCode() > stage.GetStartTimeCode()
    assert summary["recorded_frames"] > 10


def test_validate_bad_file_is_one_line_error(tmp_path, capsys):
    rc = main(["validate", str(tmp_path / "missing.h5"), "--device", "cpu"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.h5" in err[0]


def test_validate_resumes_and_redo_revalidates(tmp_path, capsys):
    """Results are written per batch; the same command skips what is done; --redo runs it again."""
    data = tmp_path / "data.h5"
    _store(data)
    fast = ["--set", "six_axis.settle_time=0.1", "--set", "six_axis.phase_time=0.1",
            "--set", "six_axis.worlds_per_batch=1"]
    assert main(["validate", str(data), "--device", "cpu", "--json", "--limit", "1", *fast]) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert first["validated"] == 1 and first["already_validated"] == 0
    assert list(GraspStore.open(data).read_grasps(["validated"])["validated"]) == [True, False]
    assert main(["validate", str(data), "--device", "cpu", "--json", *fast]) == 0
    second = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert second["validated"] == 1 and second["already_validated"] == 1
    assert GraspStore.open(data).read_grasps(["validated"])["validated"].all()
    assert main(["validate", str(data), "--device", "cpu", "--json", "--redo", *fast]) == 0
    third = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert third["validated"] == 2 and third["already_validated"] == 0


def test_validate_workers_give_the_same_results(tmp_path, capsys):
    """--workers 2 (two spawned processes, one batch each) writes exactly what one process writes; the bar moves
    with the workers' progress, not only when a batch ends (50 %, 100 %)."""
    fast = ["--set", "six_axis.settle_time=0.1", "--set", "six_axis.phase_time=0.1",
            "--set", "six_axis.worlds_per_batch=1"]
    one, two = tmp_path / "one.h5", tmp_path / "two.h5"
    _store(one)
    _store(two)
    assert main(["validate", str(one), "--device", "cpu", "--json", *fast]) == 0
    capsys.readouterr()
    assert main(["validate", str(two), "--device", "cpu", "--workers", "2", *fast]) == 0
    shown = {int(p) for p in re.findall(r"(\d+)%\|", capsys.readouterr().err)}
    assert shown - {0, 50, 100}, shown
    fields = ["valid_success", "valid_displacement", "valid_rotation", "valid_func_force", "validated"]
    a, b = GraspStore.open(one).read_grasps(fields), GraspStore.open(two).read_grasps(fields)
    for name in fields:
        np.testing.assert_array_equal(a[name], b[name])
    capsys.readouterr()
    assert main(["validate", str(two), "--device", "cpu", "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err


def test_compare_validation_tool(tmp_path, capsys):
    """tools/compare_validation.py counts agreeing verdicts of two validations of the same grasps."""
    import shutil

    import compare_validation  # tools/ is on pytest's pythonpath

    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    _store(a)
    assert compare_validation.main([str(a), str(a)]) == 2  # nothing validated yet
    assert "no grasp is validated" in capsys.readouterr().err
    assert main(["validate", str(a), "--device", "cpu", "--set", "six_axis.settle_time=0.1",
                 "--set", "six_axis.phase_time=0.1"]) == 0
    shutil.copy(a, b)
    flipped = ~GraspStore.open(a).read_grasps(["valid_success"])["valid_success"][1:]
    GraspStore.open(b).update_grasps(np.array([1]), {"valid_success": flipped})
    capsys.readouterr()
    assert compare_validation.main([str(a), str(b)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["validated_both"] == 2 and out["success_agree"] == 1 and out["func_success_agree"] == 2
    assert out["max_abs_displacement_diff_m"] == 0.0
    other = tmp_path / "other.h5"
    _store(other)
    moved = GraspStore.open(other).read_grasps(["q"])["q"][:1] + 0.01
    GraspStore.open(other).update_grasps(np.array([0]), {"q": moved})
    assert compare_validation.main([str(a), str(other)]) == 2
    assert "/grasps/q" in capsys.readouterr().err


def test_validate_bar_moves_within_a_batch_on_stderr(tmp_path, capsys):
    """Without --json the bar (stderr) moves during the one 2-grasp batch, not only when it ends, and shows the
    grasps done and the batch's phase; stdout holds the one-line human summary."""
    data = tmp_path / "data.h5"
    _store(data)
    assert main(["validate", str(data), "--device", "cpu", "--set", "six_axis.settle_time=0.2",
                 "--set", "six_axis.phase_time=0.1"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip().splitlines() == [captured.out.strip()] and "validated 2 grasps" in captured.out
    shown = [int(p) for p in re.findall(r"(\d+)%\|", captured.err)]
    assert shown[0] == 0 and shown[-1] == 100
    assert len({p for p in shown if 0 < p < 100}) >= 3, captured.err  # intermediate states inside one batch
    assert "0/2 grasps done" in captured.err and "2/2 grasps done" in captured.err
    assert "batch 1/1: build" in captured.err and re.search(r"batch 1/1: (settle|[+-][xyz])", captured.err)


def test_record_of_validated_grasps_records_without_changing_results(tmp_path, capsys):
    """--record when every grasp already has results simulates the first batch again for the recording only: exit
    0, a playable stage, stored results bit-identical, nothing counted as validated."""
    data = tmp_path / "data.h5"
    _store(data)
    fast = ["--set", "six_axis.settle_time=0.1", "--set", "six_axis.phase_time=0.1"]
    assert main(["validate", str(data), "--device", "cpu", "--json", *fast]) == 0
    before = GraspStore.open(data).read_grasps(RESULT_FIELDS)
    capsys.readouterr()
    record = tmp_path / "again.usda"
    assert main(["validate", str(data), "--device", "cpu", "--json", "--record", str(record), *fast]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1
    summary = json.loads(lines[0])
    assert summary["validated"] == 0 and summary["already_validated"] == 2
    assert summary["recorded_grasps"] == 2 and summary["recorded_frames"] > 10
    stage = Usd.Stage.Open(str(record))
    assert stage.GetEndTimeCode() > stage.GetStartTimeCode()
    after = GraspStore.open(data).read_grasps(RESULT_FIELDS)
    for name in RESULT_FIELDS:
        assert after[name].tobytes() == before[name].tobytes(), name
    # without --json the one stdout line says what happened
    assert main(["validate", str(data), "--device", "cpu", "--record", str(record), *fast]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and "simulated again" in out[0] and "stored results unchanged" in out[0]


def test_collider_flag_is_six_axis_collider(tmp_path, capsys):
    """``--collider sdf`` runs the same test as ``--set six_axis.collider=sdf``; a bad value is one line, exit 2,
    and the file is untouched."""
    short = ["--set", "six_axis.settle_time=0.1", "--set", "six_axis.phase_time=0.05"]
    flag, setting = tmp_path / "flag.h5", tmp_path / "set.h5"
    _store(flag)
    _store(setting)
    before = flag.read_bytes()
    assert main(["validate", str(flag), "--device", "cpu", "--collider", "voxels", *short]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "six_axis.collider" in err[0] and "sdf" in err[0]
    assert flag.read_bytes() == before
    assert main(["validate", str(flag), "--device", "cpu", "--collider", "sdf", *short]) == 0
    assert main(["validate", str(setting), "--device", "cpu", "--set", "six_axis.collider=sdf", *short]) == 0
    a, b = (GraspStore.open(p).read_grasps(RESULT_FIELDS) for p in (flag, setting))
    assert a["validated"].all()
    for name in RESULT_FIELDS:
        assert np.array_equal(a[name], b[name]), name

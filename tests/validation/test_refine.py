"""Settled-grasp refinement (``validation/refine.py``, ``validation/refine_job.py``, ``adfg-warp refine``): the wrist
re-expression is the exact inverse of the object's motion, an unmoved object gives the grasp back, refined rows
carry their source rows and validate, and bad input is one line and exit 2 with nothing written."""

from __future__ import annotations

import json

import numpy as np
import pytest
from validation_cases import ENCLOSE, OPEN, box

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.hands import layout
from adfg_warp.hands.spec import load_hand_spec, resolve_hand_path
from adfg_warp.rotations import matrix_to_quat, quat_to_matrix, rot6d_to_matrix
from adfg_warp.validation.refine import refined_q, wrist_in_object
from adfg_warp.validation.world import object_pose_in_wrist

SHORT = ["--set", "six_axis.settle_time=0.02", "--set", "six_axis.phase_time=0.02", "--set",
         "six_axis.squeeze=uniform", "--collider", "sdf"]


def _rotation(v: np.ndarray) -> np.ndarray:
    """A rotation matrix from 6 numbers (Gram–Schmidt, as the grasp layout's 6-D rotation)."""
    return rot6d_to_matrix(v[None].astype(np.float64))[0]


def _pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def test_object_motion_maps_to_the_inverse_wrist_motion():
    """Object at T_wo = T_ow⁻¹ (as the test places it), moved by M in the wrist frame: the refined wrist is
    (M T_wo)⁻¹ = T_ow M⁻¹ (numpy 4 × 4 inverses), over 200 random grasp poses and motions (large rotations too)."""
    rng = np.random.default_rng(15)
    for _ in range(200):
        r_grasp, r_move = rng.normal(size=6), rng.normal(size=6)
        t_grasp, t_move = rng.uniform(-0.2, 0.2, 3), rng.uniform(-0.05, 0.05, 3)
        T_ow = _pose(_rotation(r_grasp), t_grasp)
        M = _pose(_rotation(r_move), t_move)
        q = layout.make_q(t_grasp[None], T_ow[:3, :3][None], np.zeros((1, 16)))
        p, quat = object_pose_in_wrist(q.astype(np.float64))
        T_wo = _pose(quat_to_matrix(quat)[0], p[0])
        np.testing.assert_allclose(T_wo, np.linalg.inv(T_ow), atol=1e-6)
        moved = M @ T_wo
        t, R = wrist_in_object(moved[:3, 3][None], matrix_to_quat(moved[:3, :3][None]))
        expected = T_ow @ np.linalg.inv(M)
        np.testing.assert_allclose(R[0], expected[:3, :3], atol=1e-6)
        np.testing.assert_allclose(t[0], expected[:3, 3], atol=1e-6)


def test_unmoved_object_returns_the_grasp_and_unpressed_opens_by_the_press():
    spec = load_hand_spec("allegro")
    from adfg_warp.usd.convert import hand_arrays_from_spec

    hand = hand_arrays_from_spec(spec)
    rng = np.random.default_rng(0)
    q = layout.make_q(rng.uniform(-0.1, 0.1, (5, 3)), layout.random_rotations(5, seed=1),
                      rng.uniform(hand.joint_lower, hand.joint_upper, (5, hand.dof_count)))
    p, quat = object_pose_in_wrist(q)
    back = refined_q(p, quat, layout.joints(q), hand.joint_lower, hand.joint_upper)
    np.testing.assert_allclose(back, q, atol=2e-6)
    opened = refined_q(p, quat, layout.joints(q), hand.joint_lower, hand.joint_upper, flexion=hand.flexion_dof,
                       press=0.2)
    want = np.clip(layout.joints(q) - 0.2 * hand.flexion_dof, hand.joint_lower, hand.joint_upper)
    np.testing.assert_allclose(layout.joints(opened), want, atol=1e-6)
    assert np.any(hand.flexion_dof != 0) and not np.allclose(layout.joints(opened), layout.joints(q))


def _source(path, accepted=(True, True)) -> None:
    """An Allegro dataset of two grasps (ENCLOSE, OPEN) of a 5 × 10 × 5 cm box labelled as a drill."""
    from adfg_warp.synthesis.batch import LOSS_TERMS
    from adfg_warp.synthesis.pipeline import config_for_hand, dataset_config, load_synth_config

    spec = load_hand_spec("allegro")
    far = box("far")
    config = dataset_config(config_for_hand(load_synth_config(), spec))
    store = GraspStore.create(path, hand="allegro", hand_spec=resolve_hand_path("allegro").read_text(),
                              joint_names=[j.name for j in spec.joints if j.movable], dof_names=spec.dof_names,
                              functional_fingers=[f.name for f in spec.functional], loss_terms=list(LOSS_TERMS),
                              scale_count=1, config=config, plan_hash="test")
    obj = {"name": far.name, "category": "drill", "vertices": far.vertices, "faces": far.faces,
           "face_labels": far.face_labels, "extent": far.extent, "scale_sizes": [far.extent]}
    grasps = {"object_name": np.array([far.name] * 2, dtype=object), "q": np.stack([ENCLOSE, OPEN]),
              "scale_factor": np.ones(2, np.float32), "object_scale": np.full(2, far.extent, np.float32),
              "scale_index": np.zeros(2, np.int16), "accepted": np.asarray(accepted),
              "functional_finger": np.zeros(2, np.int16), "init_option": np.zeros(2, np.int16),
              "steps": np.full(2, 7, np.int32)}
    store.commit_unit(0, grasps, [obj])
    store.mark_complete()
    store.close()


def test_refine_writes_a_dataset_that_validates_and_reports(tmp_path, capsys):
    src, out = tmp_path / "src.h5", tmp_path / "refined.h5"
    _source(src)
    assert main(["refine", str(src), "--out", str(out), "--device", "cpu", "--json", *SHORT]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["grasps"] == 2 and summary["units_run"] == 1
    store = GraspStore.open(out)
    attrs, g = store.attrs(), store.read_grasps()
    config = attrs["config"]
    assert config["source"] == "adfg-warp refine" and config["source_rows"] == [0, 1] and config["round"] == 1
    assert len(config["source_sha256"]) == 64 and config["six_axis"]["squeeze"] == "uniform"
    assert list(g["steps"]) == [7, 7] and np.isfinite(g["d_g"]).all() and np.isfinite(g["d_ip"]).all()
    assert not store.journal.exists()  # complete and checked
    # OPEN touches nothing during a 0.02 s settle with no gravity: its object does not move, its wrist is unchanged.
    np.testing.assert_allclose(g["q"][1, :9], OPEN[:9], atol=1e-5)
    assert not np.allclose(g["q"][0, :9], ENCLOSE[:9], atol=1e-4)  # ENCLOSE's closing moves the box
    # The same command again resumes (nothing to do); validate and report read the output unchanged.
    assert main(["refine", str(src), "--out", str(out), "--device", "cpu", "--json", *SHORT]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["units_run"] == 0
    assert main(["validate", str(out), "--device", "cpu", "--all", "--json", *SHORT]) == 0
    assert GraspStore.open(out).read_grasps(["validated"])["validated"].all()
    assert main(["dataset", "report", str(out), "--json"]) == 0
    capsys.readouterr()
    # A second round on a refined file chains the provenance back to the first file's rows: refining only source
    # row 1 gives a file whose row 0 came from it, so the chained origin is [1] (unchained it would read [0]).
    one, first, again = tmp_path / "one.h5", tmp_path / "first.h5", tmp_path / "again.h5"
    _source(one, accepted=(False, True))
    assert main(["refine", str(one), "--out", str(first), "--device", "cpu", "--json", *SHORT]) == 0
    assert main(["refine", str(first), "--out", str(again), "--all", "--device", "cpu", "--json", *SHORT]) == 0
    chained = GraspStore.open(again).attrs()["config"]
    assert chained["round"] == 2 and chained["source_rows"] == [0] and chained["origin_rows"] == [1]


@pytest.mark.parametrize("case", ["missing", "same_file", "no_accepted", "unpressed_balanced"])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, case):
    src, out = tmp_path / "src.h5", tmp_path / "refined.h5"
    _source(src, accepted=(case != "no_accepted", case != "no_accepted"))
    args = {"missing": [str(tmp_path / "nope.h5"), "--out", str(out)], "same_file": [str(src), "--out", str(src)],
            "no_accepted": [str(src), "--out", str(out)],
            "unpressed_balanced": [str(src), "--out", str(out), "--joints", "unpressed", "--set",
                                   "six_axis.squeeze=balanced"]}[case]
    before = src.read_bytes()
    assert main(["refine", *args, "--device", "cpu"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("adfg-warp refine: error:"), err
    assert not out.exists() and src.read_bytes() == before


def test_surface_joints_close_each_finger_back_to_the_object():
    """``--joints surface``: from the opened angles (here OPEN, no finger on the box) every finger closes by at most
    the press (0.6 rad here), only along its inward-flexion joints, and the fingers that reach the box stop at its
    surface: the deepest primitive is within 0.1 mm of it (8 mm inside when closed by the full 0.6 rad)."""
    from adfg_warp.hands.model import HandModel
    from adfg_warp.usd.convert import hand_arrays_from_spec
    from adfg_warp.validation.config import SixAxisConfig
    from adfg_warp.validation.refine import surface_q
    from adfg_warp.validation.squeeze import find_contacts, squeeze_object

    spec = load_hand_spec("allegro")
    hand = hand_arrays_from_spec(spec)
    far = box("far")
    cfg = SixAxisConfig.from_dict({"squeeze": "contact"})
    q_open = OPEN[None].astype(np.float32)
    objects = [squeeze_object(far.vertices, far.faces)]
    out = surface_q(spec, q_open, objects, np.zeros(1, np.int64), cfg, 0.6, "cpu")
    moved = (layout.joints(out) - layout.joints(q_open))[0] * hand.flexion_dof
    np.testing.assert_array_equal(out[:, :9], q_open[:, :9])
    assert np.all(moved >= -1e-6) and np.all(moved <= 0.6 + 1e-6) and np.all(moved[hand.flexion_dof == 0] == 0)
    assert np.any((moved > 0.1) & (moved < 0.55))  # fingers that reached the box before the full closing
    full = q_open.copy()
    layout.joints(full)[:] = np.clip(layout.joints(q_open) + 0.6 * hand.flexion_dof, hand.joint_lower,
                                     hand.joint_upper)
    model = HandModel.from_spec(spec, "cpu", point_count=1)
    deepest = [float(find_contacts(model, x, objects[0].points[None])[1].min()) for x in (q_open, out, full)]
    assert deepest[0] > 5e-3 and abs(deepest[1]) < 1e-4 and deepest[2] < -5e-3, deepest


def test_interrupted_refine_resumes_to_the_uninterrupted_result(tmp_path, capsys, monkeypatch):
    """Two units (one grasp per simulation batch); a run stopped inside the second unit leaves the first committed
    and nothing of the second; the same command then finishes it, bit-identical to a run that was not stopped."""
    import adfg_warp.validation.refine_job as job

    src, whole, cut = tmp_path / "src.h5", tmp_path / "whole.h5", tmp_path / "cut.h5"
    _source(src)
    args = ["--device", "cpu", "--json", *SHORT, "--set", "six_axis.worlds_per_batch=1"]
    assert main(["refine", str(src), "--out", str(whole), *args]) == 0
    real = job.refine_unit

    def stop_at_second(src_, chunk, unit_id, req, cfg):
        if unit_id == 1:
            raise KeyboardInterrupt
        return real(src_, chunk, unit_id, req, cfg)

    monkeypatch.setattr(job, "refine_unit", stop_at_second)
    assert main(["refine", str(src), "--out", str(cut), *args]) == 130
    assert GraspStore.open(cut).committed_units() == {0}
    monkeypatch.setattr(job, "refine_unit", real)
    capsys.readouterr()
    assert main(["refine", str(src), "--out", str(cut), *args]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["units_run"] == 1
    a, b = GraspStore.open(whole).read_grasps(), GraspStore.open(cut).read_grasps()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)

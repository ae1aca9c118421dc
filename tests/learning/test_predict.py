"""predict / evaluate: the synth schema (validate and dataset stats accept it), the hand check, the CLI contract."""

from __future__ import annotations

import json

import numpy as np
import pytest

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.learning.checkpoint import CheckpointError, load_checkpoint
from adfg_warp.learning.predict import scale_size

SHORT_VALIDATION = ["--set", "six_axis.settle_time=0.02", "--set", "six_axis.phase_time=0.01"]


def test_predict_writes_a_dataset_that_validate_accepts(small_model, tiny_data, tmp_path, capsys):
    out = tmp_path / "pred.h5"
    rc = main(["predict", str(small_model), "--dataset", str(tiny_data), "--category", "drill", "--scale", "0,7,3.5",
               "--grasps", "2", "--device", "cpu", "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["grasps"] == 6 and summary["targets"] == 3
    store = GraspStore.open(out)
    attrs, src = store.attrs(), GraspStore.open(tiny_data).attrs()
    assert attrs["complete"] and attrs["hand"] == src["hand"] and attrs["hand_spec"] == src["hand_spec"]
    g = store.read_grasps()
    assert set(g) == set(GraspStore.open(tiny_data).read_grasps())  # every field synth writes
    assert g["scale_index"].tolist() == [0, 0, 7, 7, -1, -1]  # 3.5 lies between grid sizes
    sizes = store.read_objects()["scale_sizes"][0]
    assert np.allclose(g["object_scale"][:4], np.repeat(sizes[[0, 7]], 2))
    assert np.isclose(g["object_scale"][4], np.sqrt(sizes[3] * sizes[4]), rtol=1e-6)
    assert np.all(np.isfinite(g["d_g"])) and np.all(g["steps"] == 0)
    rc = main(["validate", str(out), "--all", "--limit", "2", "--device", "cpu", *SHORT_VALIDATION, "--json"])
    assert rc == 0
    v = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert v["validated"] == 2
    assert GraspStore.open(out).read_grasps(["validated"])["validated"].tolist() == [True, True, False, False,
                                                                                     False, False]
    assert main(["dataset", "stats", str(out), "--json"]) == 0


def test_refine_steps_runs_the_synthesis_optimizer(small_model, tiny_data, tmp_path):
    out = tmp_path / "refined.h5"
    assert main(["predict", str(small_model), "--dataset", str(tiny_data), "--scale", "0", "--grasps", "2",
                 "--refine-steps", "3", "--device", "cpu", "--out", str(out)]) == 0
    plain = tmp_path / "plain.h5"
    assert main(["predict", str(small_model), "--dataset", str(tiny_data), "--scale", "0", "--grasps", "2",
                 "--device", "cpu", "--out", str(plain)]) == 0
    r, p = GraspStore.open(out).read_grasps(), GraspStore.open(plain).read_grasps()
    assert np.all(r["steps"] == 3) and not np.array_equal(r["q"], p["q"])
    assert np.all(r["loss"] < p["loss"])  # 3 Adam steps on the synthesis energy from the same prediction


def test_evaluate_reports_the_table(small_model, tiny_data, tmp_path, capsys):
    out = tmp_path / "eval.h5"
    rc = main(["evaluate", str(small_model), "--test", str(tiny_data), "--include-seen", "--grasps", "2",
               "--device", "cpu", "--validation-set", "six_axis.settle_time=0.02", "--validation-set",
               "six_axis.phase_time=0.01", "--out", str(out), "--json"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [(r["category"], r["scale"]) for r in s["table"]] == [("drill", 0), ("drill", 7)]
    assert s["overall"]["grasps"] == 4 and 0 <= s["overall"]["sr"] <= 1 and s["overall"]["d_g"] > 0
    g = GraspStore.open(out).read_grasps(["validated", "valid_success"])  # the predictions, with their results
    assert g["validated"].all() and g["valid_success"].mean() == s["overall"]["sr"]
    # the tiny dataset's only object is a training object: without --include-seen nothing is left to test
    assert main(["evaluate", str(small_model), "--test", str(tiny_data), "--no-validate"]) == 2
    assert "--include-seen" in capsys.readouterr().err


def test_other_hand_or_changed_spec_is_refused(small_model, tiny_data, tmp_path, capsys):
    from adfg_warp.hands.spec import load_hand_spec, spec_to_dict

    ckpt = load_checkpoint(small_model)
    allegro = json.dumps(spec_to_dict(load_hand_spec("allegro")))
    with pytest.raises(CheckpointError, match="trained for 'shadow'"):
        ckpt.check_hand("allegro", allegro, where="x.h5")
    spec = json.loads(ckpt.hand_spec)
    spec["joints"][0]["limits"] = [float(v) * 0.5 for v in spec["joints"][0]["limits"]]  # a changed limit
    ckpt.hand_spec = json.dumps(spec)
    changed = tmp_path / "changed.pt"
    ckpt.save(changed)
    with pytest.raises(CheckpointError, match="differs from the one the model was trained for"):
        load_checkpoint(changed)
    assert main(["predict", str(changed), "--dataset", str(tiny_data), "--out", str(tmp_path / "p.h5")]) == 2
    assert "retrain the model" in capsys.readouterr().err


def test_scale_size_interpolates_log_sizes():
    sizes = np.array([0.1, 0.2, 0.4])
    assert scale_size(sizes, 1) == (pytest.approx(0.2), 1)
    assert scale_size(sizes, 0.5) == (pytest.approx(np.sqrt(0.02)), -1)
    with pytest.raises(Exception, match="must lie in 0..2"):
        scale_size(sizes, 2.5)


def test_weights_of_another_network_are_refused(small_model, tmp_path):
    ckpt = load_checkpoint(small_model)
    ckpt.model = {k: v for k, v in ckpt.model.items() if not k.startswith("hand_encoder.")}
    other = tmp_path / "other.pt"
    ckpt.save(other)
    with pytest.raises(CheckpointError, match="do not fit this version's network"):
        load_checkpoint(other).build_model()


def test_evaluate_refuses_a_test_file_without_targets(small_model, tiny_data, monkeypatch, capsys):
    """A test file whose (object, scale) entries hold no grasp gives one clear error, not "all objects seen"."""
    from adfg_warp.learning import evaluate

    monkeypatch.setattr(evaluate, "dataset_targets", lambda path, scales=None: [])
    assert main(["evaluate", str(small_model), "--test", str(tiny_data), "--device", "cpu", "--no-validate"]) == 2
    err = capsys.readouterr().err
    assert "no stored grasps" in err and "--keep-rejected" in err

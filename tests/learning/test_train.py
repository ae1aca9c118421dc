"""Training: the model overfits a tiny dataset, resumes exactly, logs, and checkpoints round-trip bit for bit."""

from __future__ import annotations

import csv
import json

import numpy as np
import torch
from learning_cases import small_config

from adfg_warp.learning.checkpoint import load_checkpoint
from adfg_warp.learning.data import GraspData, GraspRows
from adfg_warp.learning.predict import Predictor, dataset_targets
from adfg_warp.learning.train import TrainRequest, reconstruction_chamfer, step_batch, train


def _chamfer(path, data_path) -> float:
    ckpt = load_checkpoint(path)
    data = GraspData([str(data_path)], ckpt.config["data"], seed=ckpt.seed)
    net = ckpt.build_model()
    return reconstruction_chamfer(net, GraspRows(data, np.arange(len(data.q)), "cpu", hand_points=net.hand_points))


def test_overfits_tiny_dataset(tiny_data, tmp_path):
    # From an untrained decoder at the identity rotation (init_from_data off, so the fall is training's alone).
    cfg = small_config("model.init_from_data=false", "train.lr=0.003", "train.checkpoint_every=1000", "train.steps=0")
    out = tmp_path / "m.pt"
    train(TrainRequest(data=[str(tiny_data)], out=out, config=cfg, progress=False))
    before = _chamfer(out, tiny_data)
    cfg["train"]["steps"] = 300
    summary = train(TrainRequest(data=[str(tiny_data)], out=out, config=cfg, progress=False))
    after = _chamfer(out, tiny_data)
    assert summary["resumed"] and summary["steps"] == 300 and summary["steps_run"] == 300
    assert after < before / 10, (before, after)  # measured: 9.4e-3 m² → 4.6e-4 m² (20.5×)


def test_resume_is_exact_and_logs(tiny_data, tmp_path):
    straight, split = tmp_path / "a.pt", tmp_path / "b.pt"
    train(TrainRequest(data=[str(tiny_data)], out=straight, config=small_config("train.steps=12"), progress=False))
    train(TrainRequest(data=[str(tiny_data)], out=split, config=small_config("train.steps=5"), progress=False))
    train(TrainRequest(data=[str(tiny_data)], out=split, config=small_config("train.steps=12"), progress=False))
    a, b = load_checkpoint(straight), load_checkpoint(split)
    assert a.step == b.step == 12
    for k in a.model:
        assert torch.equal(a.model[k], b.model[k]), k
    with open(straight.with_suffix(".csv")) as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["step"]) for r in rows] == [1, 5, 10, 12]
    assert straight.with_suffix(".png").stat().st_size > 0
    logged = json.loads(straight.with_suffix(".log.json").read_text())
    assert [r["step"] for r in logged] == [1, 5, 10, 12] and logged == a.log
    resumed = {r["step"]: r for r in b.log}  # the same loss curve, run to run and across the resume
    for r in a.log:
        assert {k: v for k, v in r.items() if k != "seconds"} == {k: v for k, v in resumed[r["step"]].items()
                                                                   if k != "seconds"}, r["step"]


def test_checkpoint_round_trip_is_bit_exact(small_model, tiny_data, tmp_path):
    ckpt = load_checkpoint(small_model)
    net = ckpt.build_model()
    copy = tmp_path / "copy.pt"
    ckpt.model = {k: v.clone() for k, v in net.state_dict().items()}
    ckpt.save(copy)
    again = load_checkpoint(copy)
    assert again.model.keys() == ckpt.model.keys()
    for k in ckpt.model:
        assert torch.equal(again.model[k], ckpt.model[k]), k
    assert again.split == ckpt.split and again.datasets == ckpt.datasets and again.config == ckpt.config
    assert again.git_rev == ckpt.git_rev and again.hand_spec == ckpt.hand_spec
    targets = dataset_targets(tiny_data)
    p1, p2 = Predictor(ckpt), Predictor(again)
    pts, feats = p1.clouds(targets)
    q1, _ = p1.sample_q(pts, feats, 3, seed=5, batch_size=4)
    q2, _ = p2.sample_q(*p2.clouds(targets), 3, seed=5, batch_size=4)
    assert np.array_equal(q1, q2)
    # the object encoder once per target is the per-grasp forward pass (decode ∘ condition of each grasp's object)
    z = torch.randn(len(targets) * 3, p1.net.latent, generator=torch.Generator().manual_seed(5))
    owner = torch.arange(len(targets)).repeat_interleave(3)
    with torch.no_grad():
        per_grasp = p1.net.decode(p1.net.condition(pts[owner], feats[owner]), z)
    np.testing.assert_allclose(q1, per_grasp.numpy(), rtol=1e-5, atol=1e-6)


def test_step_batch_is_a_function_of_seed_and_step():
    r1, e1 = step_batch(3, 7, 10, 8, 4)
    r2, e2 = step_batch(3, 7, 10, 8, 4)
    r3, _ = step_batch(3, 8, 10, 8, 4)
    assert np.array_equal(r1, r2) and torch.equal(e1, e2) and not np.array_equal(r1, r3)
    assert r1.min() >= 0 and r1.max() < 10 and len(set(r1.tolist())) == 8  # without replacement when rows suffice


def test_warp_terms_are_trained_and_logged(tiny_data, tmp_path):
    out = tmp_path / "pen.pt"
    cfg = small_config("train.steps=2", "train.log_every=1", "train.penetration_weight=100.0",
                       "train.part_chamfer_weight=10.0")
    train(TrainRequest(data=[str(tiny_data)], out=out, config=cfg, progress=False))
    log = load_checkpoint(out).log
    assert [r["step"] for r in log] == [1, 2]
    assert all(np.isfinite(r["penetration"]) and r["penetration"] >= 0 for r in log)
    assert any(r["penetration"] > 0 for r in log) and all(r["part_chamfer"] > 0 for r in log)
    # the weighted sum: loss = w_C·Chamfer + β·KLD + w_P·penetration + w_F·(L_F + L_G)
    r = log[-1]
    expected = 1e4 * r["chamfer"] + 1e-3 * r["kld"] + 100 * r["penetration"] + 10 * r["part_chamfer"]
    assert np.isclose(r["loss"], expected, rtol=1e-4)


def test_chamfer_matches_the_full_distance_matrix(monkeypatch):
    from adfg_warp.learning import model

    gen = torch.Generator().manual_seed(0)
    a = torch.rand(3, 200, 3, generator=gen, dtype=torch.float64, requires_grad=True)
    b = torch.rand(3, 150, 3, generator=gen, dtype=torch.float64)
    d = torch.cdist(a, b).square()
    ref = d.amin(dim=2).mean(dim=1) + d.amin(dim=1).mean(dim=1)
    (ref_grad,) = torch.autograd.grad(ref.sum(), a)
    for chunk in (model.NEAREST_CHUNK, 200 * 150):  # whole batch at once, and one batch row per chunk
        monkeypatch.setattr(model, "NEAREST_CHUNK", chunk)
        value = model.chamfer(a, b)
        (grad,) = torch.autograd.grad(value.sum(), a)
        torch.testing.assert_close(value, ref, rtol=1e-12, atol=1e-15)
        torch.testing.assert_close(grad, ref_grad, rtol=1e-12, atol=1e-15)
    assert torch.equal(model.chamfer(a, b), model.chamfer(a, b))  # deterministic


def test_pointnet_pools_before_its_last_relu_with_the_same_values_and_gradients():
    from adfg_warp.learning.model import PointNet, mlp

    torch.manual_seed(0)
    net = PointNet(6, [16, 32, 64]).double()
    reference = mlp([6, 16, 32, 64], last_activation=True).double()  # relu on every point, then the max pool
    reference.load_state_dict(net.point_mlp.state_dict())  # the same Linear keys: checkpoints load unchanged
    x = torch.rand(4, 300, 6, dtype=torch.float64)
    value, expected = net(x), reference(x).amax(dim=1)
    assert torch.equal(value, expected) and (expected == 0).any() and (expected > 0).any()
    for g, h in zip(torch.autograd.grad(value.square().sum(), list(net.parameters())),
                    torch.autograd.grad(expected.square().sum(), list(reference.parameters()))):
        torch.testing.assert_close(g, h, rtol=1e-12, atol=1e-15)


def test_bench_train_times_the_trainers_steps(tiny_data):
    import sys
    from pathlib import Path

    from learning_cases import SMALL

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
    from bench_train import bench, parser

    args = parser().parse_args(["--data", str(tiny_data), "--device", "cpu", "--batch-size", "4", "--steps", "2",
                                "--warmup", "1", "--breakdown", "1", *[a for s in SMALL for a in ("--set", s)]])
    r = bench(args)
    assert r["steps"] == 2 and r["steps_per_s"] > 0 and r["train_grasps"] == 8 and np.isfinite(r["last_chamfer"])
    assert r["hand_points"] >= 128 and r["hand_cache_bytes"] == 8 * r["hand_points"] * 3 * 4  # every row's, once
    assert all(v > 0 for v in r["breakdown_ms"].values()) and "whole training step" in r["breakdown_ms"]

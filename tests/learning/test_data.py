"""Data: seeded object samples and features, splits by object, the penetration option, config checks."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from learning_cases import small_config

from adfg_warp.cli import main
from adfg_warp.dataset.store import GraspStore
from adfg_warp.learning.data import GraspData, GraspDataset, GraspRows, sample_object, split_objects
from adfg_warp.objects.asset import PartLabel


def test_split_is_by_object_and_seeded():
    names = [f"obj{i % 7}" for i in range(70)]  # 10 grasps of each of 7 objects
    s = split_objects(names, val_fraction=0.2, test_fraction=0.3, seed=1)
    assert s == split_objects(names, val_fraction=0.2, test_fraction=0.3, seed=1)
    assert (len(s["train"]), len(s["val"]), len(s["test"])) == (4, 1, 2)
    assert set(s["train"]) | set(s["val"]) | set(s["test"]) == set(names)
    assert not (set(s["train"]) & set(s["test"])) and not (set(s["train"]) & set(s["val"]))
    assert split_objects(["a"], val_fraction=0.5, test_fraction=0.5, seed=0)["train"] == ["a"]  # train keeps one


def test_items_are_the_stored_object_at_the_grasp_scale(tiny_data):
    cfg = small_config()
    data = GraspData([str(tiny_data)], cfg["data"])
    g = GraspStore.open(tiny_data).read_grasps(["q", "scale_factor"])
    assert np.array_equal(data.q, g["q"]) and len(data.clouds) == 1
    items = GraspDataset(data, np.arange(len(data.q)))
    v, f, labels = GraspStore.open(tiny_data).object_mesh(0)
    for i in (0, len(data.q) - 1):
        item = items[i]
        pts = item["points"].numpy()
        assert pts.shape == (128, 3) and item["features"].shape == (128, 3)
        factor = g["scale_factor"][i]
        assert np.allclose(pts, data.clouds[0].points * factor)
        lo, hi = np.asarray(v).min(0) * factor, np.asarray(v).max(0) * factor  # on the scaled mesh's bounds
        assert np.all(pts >= lo - 1e-6) and np.all(pts <= hi + 1e-6)
        assert torch.equal(item["q"], torch.from_numpy(g["q"][i]))
    one_hot = data.clouds[0].features
    rows = np.array([len(data.q) - 1, 0, 3])  # the device batch: the same items, and the FK of their q once
    on_device = GraspRows(data, rows, "cpu", hand_points=lambda q: q[:, None, :3] * 2.0, chunk=2)
    b = on_device.batch(torch.tensor([2, 0, 0]))
    for k in ("points", "features", "q"):
        assert torch.equal(b[k], torch.stack([items[int(rows[i])][k] for i in (2, 0, 0)])), k
    assert torch.equal(b["hand"], b["q"][:, None, :3] * 2.0)
    assert np.all(one_hot.sum(1) == 1) and one_hot[:, PartLabel.FUNCTIONAL].sum() > 0


def test_feature_kinds(tiny_data):
    v, f, labels = GraspStore.open(tiny_data).object_mesh(0)
    a = sample_object(v, f, labels, count=256, features="affordance", seed=3)
    b = sample_object(v, f, labels, count=256, features="affordance", seed=3)
    assert a.features.shape == (256, 3) and np.array_equal(a.features, b.features)
    assert np.allclose(a.features.std(0), 1.0, atol=1e-4)  # three principal components, unit variance
    assert sample_object(v, f, labels, count=64, features="none", seed=3).features.shape == (64, 0)


def test_penetration_option_measures_depth_inside_the_object(tiny_data):
    from adfg_warp.learning.extra_losses import Penetration

    data = GraspData([str(tiny_data)], small_config()["data"])
    rows = np.arange(len(data.q))
    pen = Penetration(data, rows, "cpu")
    pts = torch.from_numpy(data.clouds[0].points * data.scale_factor[0])[None]
    centre = pts.mean(1, keepdim=True)
    inside = centre + 0.3 * (pts - centre)  # pulled towards the centroid: mostly inside the drill
    outside = pts + torch.tensor([1.0, 0.0, 0.0])
    depth = pen(torch.tensor([0, 0]), torch.cat([inside, outside]))
    assert depth[0] > 1e-3 and depth[1] == 0.0


def test_bad_config_value_exits_2(tiny_data, tmp_path, capsys):
    assert main(["train", str(tiny_data), "--out", str(tmp_path / "m.pt"), "--set", "train.beta=-1"]) == 2
    assert "train.beta" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", str(tiny_data), "--steps", "-3"])


def test_select_rows_by_scale_and_volume():
    from adfg_warp.learning.data import select_rows

    category = np.array(["drill"] * 6 + ["stapler"] * 4, dtype=object)
    scale = np.array([0, 0, 7, 7, 7, 3, 0, 7, 7, 7])
    rows = np.arange(10)
    assert select_rows(rows, category, scale, scales=[], per_category=0, seed=0).tolist() == list(range(10))
    assert select_rows(rows, category, scale, scales=[0], per_category=0, seed=0).tolist() == [0, 1, 6]
    few = select_rows(rows, category, scale, scales=[], per_category=3, seed=4)
    assert len(few) == 6 and sum(category[few] == "drill") == 3 and sum(category[few] == "stapler") == 3
    assert few.tolist() == select_rows(rows, category, scale, scales=[], per_category=3, seed=4).tolist()


def test_train_command_resumes_and_prints_one_json_line(tiny_data, tmp_path, capsys):
    import json

    from learning_cases import SMALL

    out = tmp_path / "cli.pt"
    argv = ["train", str(tiny_data), "--out", str(out), "--device", "cpu", "--json",
            *[a for s in SMALL for a in ("--set", s)]]
    assert main([*argv, "--steps", "2"]) == 0
    first = json.loads(capsys.readouterr().out.strip())
    assert first["steps"] == 2 and not first["resumed"]
    assert main([*argv, "--steps", "3"]) == 0
    second = json.loads(capsys.readouterr().out.strip())
    assert second["resumed"] and second["steps"] == 3 and second["steps_run"] == 1
    assert main([*argv, "--steps", "3", "--set", "train.beta=0.5"]) == 2  # another config: refused, not mixed
    assert "--overwrite" in capsys.readouterr().err


def test_part_chamfer_option_matches_the_warp_energy(tiny_data):
    import json

    import warp as wp

    from adfg_warp.hands.fk import HandFK
    from adfg_warp.hands.model import HandModel
    from adfg_warp.hands.spec import spec_from_dict
    from adfg_warp.learning.extra_losses import PartChamfer
    from adfg_warp.synthesis.optimize import hand_batch

    data = GraspData([str(tiny_data)], small_config()["data"])
    rows = np.arange(len(data.q))
    spec = spec_from_dict(json.loads(data.hand_spec))
    term = PartChamfer(data, rows, "cpu", spec, len(rows), hand_points=128, seed=0)
    q = torch.from_numpy(data.q).requires_grad_(True)
    value = term(torch.as_tensor(rows), q)
    value.sum().backward()
    assert torch.isfinite(q.grad).all() and q.grad.abs().sum() > 0
    # the same two terms from the Warp FK and the energy's own evaluation (unit weights: values == energy)
    energy = term.energy.energy
    idx = term.entries.of(torch.as_tensor(rows))
    fk = HandFK(HandModel.from_spec(spec, "cpu", point_count=128, seed=0), len(rows))
    fk.forward(wp.array(data.q, dtype=float, device="cpu"))
    energy.evaluate(hand_batch(fk, wp.array(idx, dtype=wp.int32), wp.array(term.finger[idx], dtype=wp.int32)))
    expected = energy.values["func"].numpy() + energy.values["grasp"].numpy()
    assert np.all(expected > 0)
    np.testing.assert_allclose(value.detach().numpy(), expected, rtol=1e-4, atol=1e-9)

"""GraspEnergy API: energy layout and weights, batching of mixed objects, determinism, config, input checks."""

from __future__ import annotations

from dataclasses import replace

import kernel_cases as kc
import numpy as np
import pytest
import torch
import torch_reference as tr
import warp as wp

from adfg_warp.config import load_stage_config
from adfg_warp.energy import (
    TERM_NAMES,
    TERM_WEIGHT,
    GraspEnergy,
    LossConfig,
    LossWeights,
    default_loss_config,
    term_column,
)
from adfg_warp.energy.torch_ops import TorchGraspEnergy, grid_sdf
from adfg_warp.errors import ConfigError, KernelInputError

MESH = replace(default_loss_config().options, contact_query="mesh")
"""Exact contact query: the torch reference is exact brute force (the grid query is tested against the
exact one in test_kern_chamfer_wrench.py)."""


def test_energy_columns_weights_total(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    w = LossWeights(lambda_f=2.0, lambda_g=3.0, lambda_fc=0.5, lambda_contact=7.0, lambda_ip=11.0, lambda_pen=13.0,
                    lambda_sp=17.0)
    e = GraspEnergy(objs, hand, 4, weights=w)
    batch = kc.to_batch(kc.batch_arrays([0, 1, 0, 1], seed=15), device)
    total = e.evaluate(batch).numpy()
    energy = e.energy.numpy()
    for t in TERM_NAMES:
        np.testing.assert_allclose(energy[:, term_column(t)], w.of(t) * e.values[t].numpy(), rtol=1e-6)
    np.testing.assert_allclose(total, energy.sum(1), rtol=1e-6)
    assert np.all(energy.max(axis=0) > 0), "the test batch should activate every term"


def test_mixed_batch_equals_one_grasp_at_a_time(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    arr = kc.batch_arrays([1, 0, 0, 1, 1], seed=16)
    big = GraspEnergy(objs, hand, 5).metrics(kc.to_batch(arr, device))
    one = GraspEnergy(objs, hand, 1)
    for b in range(5):
        single = {k: v[b : b + 1] for k, v in arr.items()}
        m = one.metrics(kc.to_batch(single, device))
        for k in (*TERM_NAMES, "d_F", "d_G", "d_IP", "d_SP", "d_IP_object"):
            np.testing.assert_array_equal(m[k][0], big[k][b], err_msg=k)


def test_all_terms_vs_torch_reference_several_configs(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    to = tr.TorchObjects.from_model(objs, dtype=torch.float64)
    e = GraspEnergy(objs, hand, 3, options=MESH)
    for seed in (17, 18, 19):
        arr = kc.batch_arrays([0, 1, 1], seed=seed)
        m = e.metrics(kc.to_batch(arr, device))
        ref = tr.energy_terms(to, kc.torch_hand(), kc.torch_batch(arr))
        for t in TERM_NAMES:
            np.testing.assert_allclose(m[t], ref[t].numpy(), rtol=2e-4, atol=1e-7, err_msg=t)


def test_gradients_deterministic(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    batch = kc.to_batch(kc.batch_arrays([0, 1, 1], seed=20), device)
    e = GraspEnergy(objs, hand, 3)
    grads = []
    for _ in range(2):
        for name in ("surface_points", "link_X_world", "anchor_func", "anchor_grasp", "contact_points"):
            getattr(batch, name).grad.zero_()
        tape = wp.Tape()
        with tape:
            total = e.evaluate(batch)
        tape.backward(grads={total: wp.ones(3, dtype=float, device=device)})
        grads.append([getattr(batch, n).grad.numpy().copy() for n in ("surface_points", "link_X_world",
                                                                      "anchor_func", "anchor_grasp", "contact_points")])
        tape.zero()
    for a, b in zip(*grads):
        np.testing.assert_array_equal(a, b)
        assert np.abs(a).max() > 0


def test_input_checks(device):
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    e = GraspEnergy(objs, hand, 2)
    arr = kc.batch_arrays([0, 1], seed=0)
    bad = dict(arr)
    bad["surface_points"] = arr["surface_points"][:, :5]
    with pytest.raises(KernelInputError, match="surface_points: shape"):
        e.evaluate(kc.to_batch(bad, device))
    bad = dict(arr)
    bad["grasp_object"] = np.array([0, 9], np.int32)
    with pytest.raises(KernelInputError, match="grasp_object"):
        e.evaluate(kc.to_batch(bad, device))


def test_loss_config_is_the_synth_config_sections():
    cfg = load_stage_config("synth")
    loss = default_loss_config()
    assert loss == LossConfig.from_config(cfg)
    assert [loss.weights.of(t) for t in TERM_NAMES] == [float(cfg["weights"][TERM_WEIGHT[t]]) for t in TERM_NAMES]
    assert loss.options.contact_query == cfg["loss_options"]["contact_query"] == "grid"
    changed = LossConfig.from_config(load_stage_config("synth", None, ["weights.lambda_f=5",
                                                                       "loss_options.contact_query=mesh"]))
    assert changed.weights.lambda_f == 5.0 and changed.options.contact_query == "mesh"
    assert changed.weights.lambda_g == loss.weights.lambda_g and changed.options.fc_eps == loss.options.fc_eps
    with pytest.raises(ConfigError, match="lambda_q"):
        load_stage_config("synth", None, ["weights.lambda_q=1"])


@pytest.mark.parametrize("section,key,value,match", [
    ("weights", "lambda_f", "big", "weights.lambda_f='big'; expected a number"),
    ("weights", "lambda_f", True, "expected a number"),
    ("loss_options", "contact_query", 3, "loss_options.contact_query=3; expected a string"),
    ("loss_options", "extra", 1.0, r"unknown keys \['extra'\]"),
])
def test_loss_config_rejects_bad_values(section, key, value, match):
    cfg = load_stage_config("synth")
    cfg[section][key] = value
    with pytest.raises(ConfigError, match=match):
        LossConfig.from_config(cfg)
    del cfg[section]
    with pytest.raises(ConfigError, match=f"section '{section}' is missing"):
        LossConfig.from_config(cfg)


def test_unit_weights_metrics_leave_the_energy_weights_alone(device):
    """metrics() evaluates with unit weights without touching ``weights``: a later evaluate is weighted again."""
    objs, hand = kc.build_objects(device), kc.build_hand(device)
    e = GraspEnergy(objs, hand, 2)
    batch = kc.to_batch(kc.batch_arrays([0, 1], seed=15), device)
    before = e.evaluate(batch).numpy().copy()
    m = e.metrics(batch)
    np.testing.assert_array_equal(e.energy.numpy(), np.stack([m[t] for t in TERM_NAMES], axis=1))
    assert e.weights == default_loss_config().weights
    np.testing.assert_array_equal(e.evaluate(batch).numpy(), before)


def test_torch_energy_matches_reference_gradients():
    objs, hand = kc.build_objects("cpu"), kc.build_hand("cpu")
    arr = kc.batch_arrays([0, 1, 1], seed=21)
    f = TorchGraspEnergy(GraspEnergy(objs, hand, 3, options=MESH))
    names = ("surface_points", "link_X_world", "anchor_func", "anchor_grasp", "contact_points")
    t32 = {k: torch.tensor(arr[k], dtype=torch.float32, requires_grad=True) for k in names}
    energy = f(torch.as_tensor(arr["grasp_object"]), *[t32[k] for k in names], torch.as_tensor(arr["grasp_finger"]))
    w = torch.tensor([f.energy.weights.of(t) for t in TERM_NAMES], dtype=torch.float64)
    energy.sum().backward()
    ref_in = kc.torch_batch(arr)
    t64 = {k: ref_in[k].clone().requires_grad_(True) for k in names}
    ref = tr.energy_terms(tr.TorchObjects.from_model(objs, dtype=torch.float64), kc.torch_hand(), {**ref_in, **t64})
    ref_energy = torch.stack([ref[t] for t in TERM_NAMES], dim=1) * w
    np.testing.assert_allclose(energy.detach().numpy(), ref_energy.detach().numpy(), rtol=2e-4, atol=1e-6)
    ref_energy.sum().backward()
    for k in names:
        g, r = t32[k].grad.numpy(), t64[k].grad.numpy()
        np.testing.assert_allclose(g, r, rtol=1e-3, atol=1e-3 * np.abs(r).max(), err_msg=k)


def test_torch_grid_sdf_gradcheck_style():
    objs = kc.build_objects("cpu")
    rng = np.random.default_rng(22)
    pts = torch.tensor(rng.uniform(-0.05, 0.05, size=(2, 30, 3)), dtype=torch.float32, requires_grad=True)
    g = torch.tensor([0, 1])
    s = grid_sdf(objs, g, pts)
    (s * torch.linspace(0.5, 1.5, 30)).sum().backward()
    to = tr.TorchObjects.from_model(objs, dtype=torch.float64)
    p64 = pts.detach().double().requires_grad_(True)
    ref = tr.grid_sdf(to.sdf_values, to.sdf_origin, to.sdf_cell, g, p64)
    (ref * torch.linspace(0.5, 1.5, 30, dtype=torch.float64)).sum().backward()
    np.testing.assert_allclose(s.detach().numpy(), ref.detach().numpy(), atol=2e-6)
    np.testing.assert_allclose(pts.grad.numpy(), p64.grad.numpy(), rtol=1e-3, atol=1e-4)

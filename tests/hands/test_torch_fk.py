"""Torch FK agrees with the Warp FK (1e-5 m) and its autograd gradient with the Warp tape gradient."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import warp as wp
from hands_helpers import random_q

from adfg_warp.hands.fk import HandFK, link_q_to_numpy
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.torch_fk import TorchHandFK


@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_torch_matches_warp(hand, shadow_spec, allegro_spec):
    spec = {"shadow": shadow_spec, "allegro": allegro_spec}[hand]
    model = HandModel.from_spec(spec, "cpu", seed=4)
    q = random_q(spec, 16, seed=41)
    fk = HandFK(model, 16, requires_grad=False)
    fk.forward(wp.array(q, device="cpu"))
    pos_w, rot_w = link_q_to_numpy(fk.link_q)
    tfk = TorchHandFK(model, dtype=torch.float64)
    pos_t, rot_t = tfk(torch.as_tensor(q, dtype=torch.float64))
    np.testing.assert_allclose(pos_t.numpy(), pos_w, atol=1e-5)
    np.testing.assert_allclose(rot_t.numpy(), rot_w, atol=1e-5)
    for name in ("surface", "contact", "anchor_func", "fa"):
        pts_w, nrm_w = fk.points(name)
        pts_t, nrm_t = tfk.points(name, pos_t, rot_t)
        np.testing.assert_allclose(pts_t.numpy(), pts_w.numpy(), atol=1e-5)
        if nrm_w is not None:
            np.testing.assert_allclose(nrm_t.numpy(), nrm_w.numpy(), atol=1e-5)
    # from_spec with the same sampling arguments gives the same point sets
    again = TorchHandFK.from_spec(spec, seed=4, dtype=torch.float64)
    assert torch.equal(again.surface_local, tfk.surface_local)


def test_torch_gradient_matches_warp_tape(shadow_spec):
    model = HandModel.from_spec(shadow_spec, "cpu", point_count=200)
    q_np = random_q(shadow_spec, 4, seed=42)
    w = np.random.default_rng(43).normal(size=(4, model.point_count("surface"), 3))
    q = wp.array(q_np, device="cpu", requires_grad=True)
    fk = HandFK(model, 4)
    tape = wp.Tape()
    with tape:
        fk.forward(q)
        points, _ = fk.points("surface")
    tape.backward(grads={points: wp.array(w.astype(np.float32), dtype=wp.vec3, device="cpu")})
    qt = torch.as_tensor(q_np, dtype=torch.float64).requires_grad_(True)
    tfk = TorchHandFK(model, dtype=torch.float64)
    pts, _ = tfk.points("surface", *tfk(qt))
    (pts * torch.as_tensor(w)).sum().backward()
    np.testing.assert_allclose(q.grad.numpy(), qt.grad.numpy(), rtol=1e-3, atol=1e-3 * np.abs(qt.grad.numpy()).max())

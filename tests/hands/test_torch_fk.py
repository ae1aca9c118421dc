"""Torch FK agrees with the Warp FK (1e-5 m) and its autograd gradient with the Warp tape gradient; the batched
arithmetic (``batched=True``) agrees with the link-by-link one to rounding, with gradcheck and determinism."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import warp as wp
from hands_helpers import random_q
from test_fk import _toy_spec

from adfg_warp.hands.fk import HandFK, link_q_to_numpy
from adfg_warp.hands.model import HandModel, build_host_arrays
from adfg_warp.hands.spec import load_hand_spec, spec_from_dict
from adfg_warp.hands.torch_fk import TorchHandFK

HANDS = ("shadow", "allegro", "leap", "toy", "root")
"""The three built-in hands, the toy chain of test_fk.py (prismatic joint, mimic coupling, fixed tip) and a lone
root link (no tree levels)."""


@pytest.fixture(scope="module")
def specs():
    root = spec_from_dict({"name": "root", "root": "base", "joints": [],
                           "links": {"base": {"collision": [{"type": "box", "size": [0.02, 0.01, 0.01]}]}}},
                          source="root.yaml")
    return {"shadow": load_hand_spec("shadow"), "allegro": load_hand_spec("allegro"), "leap": load_hand_spec("leap"),
            "toy": _toy_spec(), "root": root}


@pytest.mark.parametrize("batched", [False, True])
@pytest.mark.parametrize("hand", ["shadow", "allegro"])
def test_torch_matches_warp(hand, batched, specs):
    spec = specs[hand]
    model = HandModel.from_spec(spec, "cpu", seed=4)
    q = random_q(spec, 16, seed=41)
    fk = HandFK(model, 16, requires_grad=False)
    fk.forward(wp.array(q, device="cpu"))
    pos_w, rot_w = link_q_to_numpy(fk.link_q)
    tfk = TorchHandFK(model, dtype=torch.float64, batched=batched)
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


def test_torch_gradient_matches_warp_tape(specs):
    model = HandModel.from_spec(specs["shadow"], "cpu", point_count=200)
    q_np = random_q(specs["shadow"], 4, seed=42)
    w = np.random.default_rng(43).normal(size=(4, model.point_count("surface"), 3))
    q = wp.array(q_np, device="cpu", requires_grad=True)
    fk = HandFK(model, 4)
    tape = wp.Tape()
    with tape:
        fk.forward(q)
        points, _ = fk.points("surface")
    tape.backward(grads={points: wp.array(w.astype(np.float32), dtype=wp.vec3, device="cpu")})
    for batched in (False, True):
        qt = torch.as_tensor(q_np, dtype=torch.float64).requires_grad_(True)
        tfk = TorchHandFK(model, dtype=torch.float64, batched=batched)
        pts, _ = tfk.points("surface", *tfk(qt))
        (pts * torch.as_tensor(w)).sum().backward()
        np.testing.assert_allclose(q.grad.numpy(), qt.grad.numpy(), rtol=1e-3,
                                   atol=1e-3 * np.abs(qt.grad.numpy()).max())


@pytest.mark.parametrize("hand", HANDS)
def test_batched_matches_link_by_link(hand, specs):
    """Same links, points and normals to 1e-6 (float32) / 1e-12 (float64); same state dict keys."""
    spec = specs[hand]
    host = build_host_arrays(spec, point_count=256, seed=2)
    q = random_q(spec, 32, seed=44)
    q[:, 3:9] *= 1.3  # the 6-D block need not be normalised
    for dtype, atol in ((torch.float32, 1e-6), (torch.float64, 1e-12)):
        ref, fast = TorchHandFK(host, dtype=dtype), TorchHandFK(host, dtype=dtype, batched=True)
        qt = torch.as_tensor(q, dtype=dtype)
        (pos_r, rot_r), (pos_f, rot_f) = ref(qt), fast(qt)
        assert pos_f.dtype == dtype and pos_f.shape == pos_r.shape and rot_f.shape == rot_r.shape
        torch.testing.assert_close(pos_f, pos_r, atol=atol, rtol=0)
        torch.testing.assert_close(rot_f, rot_r, atol=atol, rtol=0)
        for name in ref.point_names:
            (p_r, n_r), (p_f, n_f) = ref.points(name, pos_r, rot_r), fast.points(name, pos_f, rot_f)
            torch.testing.assert_close(p_f, p_r, atol=atol, rtol=0)
            assert (n_r is None) == (n_f is None)
            if n_r is not None:
                torch.testing.assert_close(n_f, n_r, atol=atol, rtol=0)
    assert ref.state_dict().keys() == fast.state_dict().keys()


@pytest.mark.parametrize("hand", ["shadow", "toy"])
def test_batched_gradcheck(hand, specs):
    """Full Jacobian on the toy chain (prismatic, mimic); Shadow's (~30 s in full) through gradcheck's fast mode
    (random projections of the Jacobian, analytic vs central differences)."""
    spec = specs[hand]
    fk = TorchHandFK(build_host_arrays(spec, point_count=12, seed=3), dtype=torch.float64, batched=True)
    q = torch.as_tensor(random_q(spec, 2, seed=45), dtype=torch.float64).requires_grad_(True)

    def points(q):
        pos, rot = fk(q)
        surface, normals = fk.points("surface", pos, rot)
        return surface, normals, fk.points("contact", pos, rot)[0], rot

    assert torch.autograd.gradcheck(points, (q,), eps=1e-6, atol=1e-7, fast_mode=hand != "toy")


def test_batched_is_deterministic(specs):
    spec = specs["shadow"]
    fk = TorchHandFK(build_host_arrays(spec, point_count=256, seed=5), batched=True)
    q = torch.as_tensor(random_q(spec, 16, seed=46))
    w = torch.as_tensor(np.random.default_rng(47).normal(size=(16, 256, 3)), dtype=torch.float32)

    def run():
        qt = q.clone().requires_grad_(True)
        pts = fk.points("surface", *fk(qt))[0]
        (pts * w).sum().backward()
        return pts.detach(), qt.grad

    (p1, g1), (p2, g2) = run(), run()
    assert torch.equal(p1, p2) and torch.equal(g1, g2)

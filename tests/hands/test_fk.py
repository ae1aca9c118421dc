"""Warp FK kernels: values vs an independent NumPy reference, tape gradients vs central differences, determinism."""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp
from hands_helpers import random_q, reference_fk

from adfg_warp.errors import KernelInputError
from adfg_warp.hands import layout
from adfg_warp.hands.fk import HandFK, link_q_to_numpy, link_transforms
from adfg_warp.hands.model import HandModel
from adfg_warp.hands.spec import spec_from_dict


def _toy_spec():
    """Three-link chain with a prismatic joint, a revolute joint mimicking it and a fixed tip (all joint kinds)."""
    return spec_from_dict({
        "name": "toy", "root": "base",
        "links": {"base": {"collision": [{"type": "box", "size": [0.02, 0.02, 0.01]}]},
                  "slider": {"collision": [{"type": "sphere", "size": [0.01]}]},
                  "arm": {"collision": [{"type": "capsule", "size": [0.005, 0.02], "xyz": [0, 0, 0.02]}]},
                  "tip": {"collision": [{"type": "sphere", "size": [0.006]}]}},
        "joints": [
            {"name": "slide", "type": "prismatic", "parent": "base", "child": "slider", "xyz": [0.01, 0, 0.02],
             "rpy": [0.3, -0.2, 0.5], "axis": [1, 1, 0], "limits": [-0.02, 0.03]},
            {"name": "bend", "type": "revolute", "parent": "slider", "child": "arm", "xyz": [0, 0.01, 0.0],
             "axis": [0, 0, 1], "limits": [-1, 1], "mimic": {"joint": "slide", "scale": 20.0, "offset": 0.1}},
            {"name": "hinge", "type": "revolute", "parent": "arm", "child": "tip", "xyz": [0, 0, 0.04],
             "quat": [0.1, 0.2, 0.3, 0.9], "axis": [1, 0, 0], "limits": [-1.5, 1.5]},
        ],
        "anchors": {"grasp": [{"link": "arm", "xyz": [0.001, 0.002, 0.03]}]},
        "contacts": [{"link": "tip", "xyz": [0, 0, 0.006], "normal": [0, 0, 1]}],
    }, source="toy.yaml")


@pytest.fixture(params=["shadow", "allegro", "toy"])
def spec(request, shadow_spec, allegro_spec):
    return {"shadow": shadow_spec, "allegro": allegro_spec, "toy": _toy_spec()}[request.param]


def test_link_transforms_match_reference(device, spec):
    model = HandModel.from_spec(spec, device, point_count=128)
    q = random_q(spec, 6, seed=11)
    q[:, layout.ROTATION] *= 1.7  # 6-D input need not be normalized
    pos, rot = link_q_to_numpy(link_transforms(model, wp.array(q, device=device)))
    ref_p, ref_r = reference_fk(spec, q)
    np.testing.assert_allclose(pos, ref_p, atol=2e-6)
    np.testing.assert_allclose(rot, ref_r, atol=2e-6)


def test_points_and_normals_match_reference(device, spec):
    model = HandModel.from_spec(spec, device, point_count=128)
    q = random_q(spec, 4, seed=12)
    fk = HandFK(model, 4, requires_grad=False)
    fk.forward(wp.array(q, device=device))
    ref_p, ref_r = reference_fk(spec, q)
    for name in ("surface", "contact", "anchor_grasp"):
        points, normals = fk.points(name)
        link, local = model.host[f"{name}_link"], model.host[f"{name}_local"]
        expect = ref_p[:, link] + np.einsum("bpij,pj->bpi", ref_r[:, link], local)
        np.testing.assert_allclose(points.numpy(), expect, atol=2e-6)
        if normals is not None:
            expect_n = np.einsum("bpij,pj->bpi", ref_r[:, link], model.host[f"{name}_normal"])
            np.testing.assert_allclose(normals.numpy(), expect_n, atol=2e-6)


def _weighted_loss(model, q_np, device, name, w):
    fk = HandFK(model, q_np.shape[0], requires_grad=False)
    fk.forward(wp.array(q_np, device=device))
    return float((fk.points(name)[0].numpy().astype(np.float64) * w).sum())


@pytest.mark.parametrize("name", ["contact", "surface"])
def test_gradient_matches_central_differences(device, spec, name):
    model = HandModel.from_spec(spec, device, point_count=96)
    q_np = random_q(spec, 3, seed=21)
    rng = np.random.default_rng(22)
    w = rng.normal(size=(3, model.point_count(name), 3))
    q = wp.array(q_np, device=device, requires_grad=True)
    fk = HandFK(model, 3)
    tape = wp.Tape()
    with tape:
        fk.forward(q)
        points, _ = fk.points(name)
    tape.backward(grads={points: wp.array(w.astype(np.float32), dtype=wp.vec3, device=device)})
    grad = q.grad.numpy().astype(np.float64)
    eps = 1e-3
    numeric = np.zeros_like(grad)
    for b in range(q_np.shape[0]):
        for c in range(q_np.shape[1]):
            plus, minus = q_np.copy(), q_np.copy()
            plus[b, c] += eps
            minus[b, c] -= eps
            # only grasp b changes, so restrict the loss to its row
            wb = np.zeros_like(w)
            wb[b] = w[b]
            numeric[b, c] = (_weighted_loss(model, plus, device, name, wb)
                             - _weighted_loss(model, minus, device, name, wb)) / (2 * eps)
    scale = np.abs(numeric).max()
    assert scale > 1e-3
    np.testing.assert_allclose(grad, numeric, atol=0.02 * scale, rtol=0.03)


def test_fk_is_deterministic(device, shadow_spec):
    model = HandModel.from_spec(shadow_spec, device)
    q = wp.array(random_q(shadow_spec, 8, seed=31), device=device, requires_grad=True)
    results = []
    fk = HandFK(model, 8)  # reused, as the optimizer does: its backward buffers must not carry over between tapes
    for _ in range(2):
        tape = wp.Tape()
        with tape:
            fk.forward(q)
            points, normals = fk.points("surface")
        tape.backward(grads={points: wp.ones(points.shape, dtype=wp.vec3, device=device)})
        results.append((fk.link_q.numpy().copy(), points.numpy().copy(), normals.numpy().copy(), q.grad.numpy().copy()))
        tape.zero()
    for a, b in zip(*results):
        np.testing.assert_array_equal(a, b)


def test_handfk_reuses_buffers(shadow_spec):
    model = HandModel.from_spec(shadow_spec, "cpu", point_count=64)
    fk = HandFK(model, 4)
    q = wp.array(random_q(shadow_spec, 4, seed=1), device="cpu")
    first = fk.forward(q)
    pts, _ = fk.points("anchor_func")
    assert fk.forward(q) is first and fk.points("anchor_func")[0] is pts
    assert pts.shape == (4, model.point_count("anchor_func"))
    q2 = random_q(shadow_spec, 2, seed=2)
    fk.forward(wp.array(q2, device="cpu"))  # fewer grasps: the buffers are resized, the values are q2's
    assert fk.link_q.shape == (2, model.link_count)
    pos, rot = reference_fk(shadow_spec, q2.astype(np.float64))
    link, local = model.host["anchor_func_link"], model.host["anchor_func_local"].astype(np.float64)
    want = pos[:, link] + np.einsum("blij,lj->bli", rot[:, link], local)
    np.testing.assert_allclose(fk.points("anchor_func")[0].numpy(), want, atol=2e-6)


def test_bad_q_is_rejected(shadow_spec):
    model = HandModel.from_spec(shadow_spec, "cpu", point_count=64)
    with pytest.raises(KernelInputError, match="31 columns"):
        link_transforms(model, wp.zeros((2, 10), dtype=float, device="cpu"))
    with pytest.raises(KernelInputError, match="float32"):
        link_transforms(model, wp.zeros((2, 31), dtype=wp.float64, device="cpu"))


def test_gather_adjoint_matches_generated_adjoint(device, shadow_spec):
    """HandFK's hand-written point adjoint (kernels/fk.py: fk_points_adjoint) equals Warp's generated one."""
    from adfg_warp.hands.fk import link_transforms, transform_points

    model = HandModel.from_spec(shadow_spec, device, point_count=300)
    q_np = random_q(shadow_spec, 4, seed=41)
    rng = np.random.default_rng(42)
    grads = {}
    for name in ("surface", "contact", "anchor_grasp"):
        link, local, normal = model.point_set(name)
        w_p = rng.normal(size=(4, model.point_count(name), 3)).astype(np.float32)
        w_n = rng.normal(size=w_p.shape).astype(np.float32)
        for mode in ("gather", "generated"):
            q = wp.array(q_np, device=device, requires_grad=True)
            tape = wp.Tape()
            with tape:
                link_q = link_transforms(model, q)
                link_q.retain_grad = True  # an intermediate: the tape frees its gradient otherwise
                out = transform_points(link_q, link, local, normal,
                                       by_link=model.point_groups(name) if mode == "gather" else None)
            points, normals = out if normal is not None else (out, None)
            seed = {points: wp.array(w_p, dtype=wp.vec3, device=device)}
            if normals is not None:
                seed[normals] = wp.array(w_n, dtype=wp.vec3, device=device)
            tape.backward(grads=seed)
            grads[mode] = (link_q.grad.numpy().copy(), q.grad.numpy().copy())
        for a, b in zip(grads["gather"], grads["generated"]):
            assert np.abs(b).max() > 1e-3
            np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * np.abs(b).max())
